// Whole-file reads (see file.h).
#include "kiln/mesh/file.h"

#include <fstream>
#include <system_error>

#include "kiln/mesh/error.h"
#include "kiln/mesh/memory.h"

namespace kiln {

ReadStatus read_file(const std::filesystem::path& path, std::string& out) {
  out.clear();
  std::ifstream in(path, std::ios::binary);
  if (!in) return ReadStatus::CannotOpen;
  // One read of the size the file has; then whatever follows (a file that grew, or one without
  // a size, such as a pipe). A directory opens but fails to read: ReadError.
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (!ec && size > 0) {
    reserve_touched(out, size_t(size));
    out.resize(size_t(size));
    in.read(out.data(), std::streamsize(size));
    out.resize(size_t(in.gcount()));
  }
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) out.append(buffer, size_t(in.gcount()));
  return in.bad() ? ReadStatus::ReadError : ReadStatus::Ok;
}

std::string read_file(const std::filesystem::path& path) {
  std::string data;
  switch (read_file(path, data)) {
    case ReadStatus::CannotOpen: throw Error(path.string() + ": cannot open file");
    case ReadStatus::ReadError: throw Error(path.string() + ": cannot read file");
    case ReadStatus::Ok: break;
  }
  return data;
}

}  // namespace kiln
