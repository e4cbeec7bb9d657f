
#include "files.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/outputs.h"

namespace kiln {

void check_output_dir(const std::filesystem::path& dir) {
  if (dir.empty()) throw Error("no output directory given");
  if (std::filesystem::exists(dir) && !std::filesystem::is_directory(dir))
    throw Error(dir.string() + ": exists and is not a directory");
}

namespace detail {

void create_output_dir(const std::filesystem::path& dir) {
  check_output_dir(dir);
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw Error(dir.string() + ": cannot create directory: " + ec.message());
}

std::string source_name(const std::filesystem::path& source, const char* fallback) {
  return source.empty() ? std::string(fallback) : source.string();
}

}  // namespace detail
}  // namespace kiln
