// Flags of the curvature and id maps, through the command line.
#include <gtest/gtest.h>

#include <set>

#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

// Two quads, objects "a" and "b", both of material "m", side by side in UV space.
const char* kTwoObjects = R"(mtllib none.mtl
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0.05 0.05
vt 0.45 0.05
vt 0.45 0.95
vt 0.05 0.95
vt 0.55 0.05
vt 0.95 0.05
vt 0.95 0.95
vt 0.55 0.95
o a
usemtl m
f 1/1 2/2 3/3
f 1/1 3/3 4/4
o b
usemtl m
f 1/5 2/6 3/7
f 1/5 3/7 4/8
)";

std::set<std::array<int, 3>> colours(const fs::path& png) {
  Image img = read_image(png);
  std::set<std::array<int, 3>> c;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) {
      const float* p = img.at(x, y);
      if (p[0] > 0 || p[1] > 0 || p[2] > 0) c.insert({int(p[0] * 1000), int(p[1] * 1000), int(p[2] * 1000)});
    }
  return c;
}

TEST(BakeMapFlags, IdByObjectOrMaterialColoursObjectsOrMaterials) {
  const fs::path dir = test::temp_dir("bake_id_by");
  const fs::path mesh = dir / "two.obj";
  test::write_file(mesh, kTwoObjects);
  for (const char* by : {"object", "material"}) {
    test::Run r = test::run_kiln("bake --quiet --low " + mesh.string() + " --maps id --size 64 --padding 0 --id-by " +
                                 by + " --out " + (dir / by).string());
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(colours(dir / "object" / "id.png").size(), 2u);
  EXPECT_EQ(colours(dir / "material" / "id.png").size(), 1u);
  test::Run bad = test::run_kiln("bake --quiet --low " + mesh.string() + " --maps id --id-by vertex --out " +
                                 (dir / "bad").string());
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_FALSE(fs::exists(dir / "bad" / "id.png"));
}

TEST(BakeMapFlags, CurvatureScaleOfAPlaneLeavesItFlat) {
  const fs::path dir = test::temp_dir("bake_curvature_scale");
  const fs::path mesh = dir / "two.obj";
  test::write_file(mesh, kTwoObjects);
  test::Run r = test::run_kiln("bake --quiet --low " + mesh.string() +
                               " --maps curvature --size 32 --curvature-scale 10 --out " + dir.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image img = read_image(dir / "curvature.png");
  for (float v : img.pixels) EXPECT_NEAR(v, 0.5, 1.0 / 65535);
  EXPECT_NE(test::run_kiln("bake --quiet --low " + mesh.string() + " --maps curvature --curvature-scale -1 --out " +
                           dir.string()).exit_code, 0);
}

}  // namespace
}  // namespace kiln
