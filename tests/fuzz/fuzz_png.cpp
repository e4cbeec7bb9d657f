// libFuzzer target for the PNG reader (raster/src/image_png.cpp, libpng): textures, masks and
// environment maps come from users. A kiln::Error is the expected answer to garbage; anything
// else escaping, a crash, a hang or a sanitizer report is a bug.
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>

#include "fuzz_input.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("kiln-fuzz-" + std::to_string(getpid()) + ".png");
  // Inputs without the PNG signature go to OpenImageIO's readers, which try every format and
  // run at a few inputs per second: keep the fuzzer on kiln's own reader.
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || std::memcmp(data, kSignature, 8) != 0) return 0;
  if (!write_fuzz_input(path, data, size)) return 0;
  try {
    kiln::Image image = kiln::read_image(path);
    for (float v : image.pixels)
      if (!(v >= 0.0f && v <= 1.0f)) __builtin_trap();  // PNG values decode into [0, 1]
  } catch (const kiln::Error&) {
  }
  return 0;
}
