// Reading a whole file into memory, for the parsers that work on bytes.
#pragma once

#include <filesystem>
#include <string>

namespace kiln {

enum class ReadStatus { Ok, CannotOpen, ReadError };

// Reads every byte of the file at `path` into `out` (binary: no newline translation). On
// CannotOpen `out` is empty; on ReadError it holds what was read before the error.
ReadStatus read_file(const std::filesystem::path& path, std::string& out);

// The same, throwing kiln::Error "<path>: cannot open file" or "<path>: cannot read file".
std::string read_file(const std::filesystem::path& path);

}  // namespace kiln
