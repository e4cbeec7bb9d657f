// libFuzzer target for one mesh loader. KILN_FUZZ_EXTENSION picks the format (".obj", ".glb",
// ...): the input bytes are written to a file of that extension and loaded. A kiln::Error is the
// expected answer to garbage; anything else escaping, a crash, a hang or a sanitizer report is a bug.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz_input.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/validate.h"

namespace {
std::filesystem::path scratch_path() {
  static const std::filesystem::path p = std::filesystem::temp_directory_path() /
                                         ("kiln-fuzz-" + std::to_string(getpid()) + KILN_FUZZ_EXTENSION);
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto& path = scratch_path();
  if (!write_fuzz_input(path, data, size)) return 0;
  try {
    kiln::Model m = kiln::load_mesh(path);
    kiln::inspect(m);
  } catch (const kiln::Error&) {
  }
  return 0;
}
