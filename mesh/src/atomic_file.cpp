#include "kiln/mesh/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <string>
#include <system_error>

#include "kiln/mesh/error.h"

namespace kiln {

void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& write) {
  static std::atomic<unsigned> counter{0};
  // Keep the real extension last: format-sniffing writers (OpenImageIO) choose by it.
  std::string name = ".";
  name.append(path.stem().string())
      .append(".kiln-tmp-")
      .append(std::to_string(getpid()))
      .append("-")
      .append(std::to_string(counter++))
      .append(path.extension().string());
  std::filesystem::path tmp = path;
  tmp.replace_filename(name);
  try {
    write(tmp);
  } catch (...) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw Error(path.string() + ": cannot write: " + ec.message());
  }
}

void write_text_atomically(const std::filesystem::path& path, const std::string& text, const std::string& what) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    f.close();
    if (!f) throw Error(path.string() + ": cannot write " + what);
  });
}

}  // namespace kiln
