// What every fuzz target does first: the input bytes become a file the loaders can open.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>

// Writes size bytes to path; false when the file cannot be written (the input is then skipped).
inline bool write_fuzz_input(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return true;
}
