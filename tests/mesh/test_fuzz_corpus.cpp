// Every seed and every input the fuzzers found (tests/fuzz/corpus/<format>/) loads or is refused
// with kiln::Error — never a crash, a hang or another exception. Found inputs are named for what
// they did (hang-*, crash-*).
#include <gtest/gtest.h>

#include <filesystem>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

TEST(FuzzCorpus, EveryInputLoadsOrIsRefusedCleanly) {
  fs::path corpus = test::data_dir().parent_path() / "fuzz" / "corpus";
  fs::path scratch = test::temp_dir("fuzz-corpus");
  size_t inputs = 0, refused = 0;
  for (auto& dir : fs::directory_iterator(corpus)) {
    if (dir.path().filename() == "scene") continue;  // scene files: bake's reader, not a mesh
    for (auto& file : fs::directory_iterator(dir.path())) {
      // The loader picks the reader by extension: give every input its directory's.
      fs::path copy = scratch / (file.path().stem().string() + "." + dir.path().filename().string());
      fs::copy_file(file.path(), copy, fs::copy_options::overwrite_existing);
      ++inputs;
      try {
        Model m = load_mesh(copy);
        EXPECT_GT(m.triangle_count(), 0u) << file.path();
      } catch (const Error& e) {
        ++refused;
        EXPECT_NE(std::string(e.what()).find(copy.filename().string()), std::string::npos) << e.what();
      }
    }
  }
  EXPECT_GE(inputs, 7u);
  EXPECT_GE(refused, 1u);  // the found hang is refused
}

}  // namespace
}  // namespace kiln
