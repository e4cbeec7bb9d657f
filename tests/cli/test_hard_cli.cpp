// Overlapping and flipped UVs of an input mesh are reported by the command line (issue 7):
// `kiln bake` warns about overlapping UVs and counts them in --report; `kiln info` lists
// flipped (mirrored) UV triangles.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <fstream>

#include "kiln/mesh/io.h"
#include "kiln/raster/rasterize.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

// A unit quad (triangles A, B) plus triangle C elsewhere in space whose UVs repeat A's exactly.
const char* kOverlapObj =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3 1 0\n"
    "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 5/1 6/2 7/3\n";

TEST(HardCli, OverlappingUvsAreWarnedByBakeAndCountedInTheReport) {
  fs::path dir = test::temp_dir("hard-overlap");
  fs::path obj = test::write_file(dir / "overlap.obj", kOverlapObj);
  test::Run r = test::run_kiln("bake --low " + test::shell_quote(obj) + " --maps position --size 16 --report " +
                               test::shell_quote(dir / "report.json") + " --out " + test::shell_quote(dir / "maps"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The expected count: the samples triangle C claims, which are exactly those A claims.
  Model m = load_mesh(obj);
  RasterOptions opt;
  opt.width = opt.height = 16;
  Model a = m;
  a.objects[0].triangles = {m.objects[0].triangles[0]};
  a.objects[0].uvs[0].index = {m.objects[0].uvs[0].index[0], m.objects[0].uvs[0].index[1], m.objects[0].uvs[0].index[2]};
  const size_t expected = rasterize(a, opt).stats.covered_texels;
  ASSERT_GE(expected, 120u);  // the 120 texel centres strictly below the diagonal, plus its own share of it
  EXPECT_NE(r.err.find("overlapping UVs: " + std::to_string(expected) + " samples"), std::string::npos) << r.err;
  std::ifstream in(dir / "report.json");
  nlohmann::json j = nlohmann::json::parse(in);
  std::string text = j.dump();
  EXPECT_NE(text.find("\"overlapping_samples\":" + std::to_string(expected)), std::string::npos) << text;
}

TEST(HardCli, InfoListsFlippedUvTriangles) {
  fs::path dir = test::temp_dir("hard-flipped");
  // The quad's second triangle has its UVs mirrored.
  fs::path obj = test::write_file(dir / "flipped.obj",
                                  "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                  "f 1/1 2/2 3/3\nf 1/2 3/4 4/3\n");
  test::Run r = test::run_kiln("info " + test::shell_quote(obj));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 flipped (mirrored) UV triangle"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace kiln
