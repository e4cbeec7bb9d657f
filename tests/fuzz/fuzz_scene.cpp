// libFuzzer target for the JSON scene reader: the input is written as a .json scene beside a
// small mesh it may name ("tri.obj") and loaded. kiln::Error is the expected answer to garbage.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "kiln/bake/scene.h"
#include "fuzz_input.h"
#include "kiln/mesh/error.h"

namespace {
const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path d = [] {
    auto p = std::filesystem::temp_directory_path() / ("kiln-fuzz-scene-" + std::to_string(getpid()));
    std::filesystem::create_directories(p);
    std::ofstream(p / "tri.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    return p;
  }();
  return d;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  auto path = scratch_dir() / "scene.json";
  if (!write_fuzz_input(path, data, size)) return 0;
  try {
    kiln::Scene scene = kiln::load_scene(path);
    (void)scene;
  } catch (const kiln::Error&) {
  }
  return 0;
}
