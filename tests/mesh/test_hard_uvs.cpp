// Flipped (mirrored) UVs are reported by inspect() (issue 7, "flipped and overlapping UVs
// (reported)"); overlapping UVs need a texel grid and are reported by the rasterizer and by
// `kiln bake` (tests/raster/test_rasterize.cpp, tests/cli/test_hard_cli.cpp).
#include <gtest/gtest.h>

#include <algorithm>

#include "kiln/mesh/validate.h"
#include "test_support.h"

namespace kiln {
namespace {

TEST(HardUvs, MirroredUvTrianglesAreCountedAsFlippedButNotAsProblems) {
  Model m = test::unit_square(6, 3);  // UV = (x, y): every triangle counter-clockwise in UV
  Object& o = m.objects[0];
  ASSERT_EQ(inspect(o).flipped_uv_triangles, 0u);
  const size_t clean_total = inspect(o).total();
  // Mirror the whole layout (u -> 1 - u), as for the mirrored half of a symmetric model.
  for (Vec2& uv : o.uvs[0].values) uv.x = 1 - uv.x;
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.flipped_uv_triangles, o.triangles.size());
  EXPECT_EQ(p.zero_area_uv_triangles, 0u);
  EXPECT_EQ(p.total(), clean_total);
  auto lines = describe(p);
  EXPECT_NE(std::find(lines.begin(), lines.end(), std::to_string(o.triangles.size()) + " flipped (mirrored) UV triangles"),
            lines.end());
}

TEST(HardUvs, OneFlippedTriangleAmongManyAndZeroAreaOnesAreTellApart) {
  Object o;
  o.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  o.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 1, 2}};
  o.uvs.emplace_back();
  o.uvs[0].values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}};
  o.uvs[0].index = {0, 1, 2,   // counter-clockwise
                    0, 3, 2,   // clockwise: flipped
                    0, 4, 2};  // collinear: zero area, not flipped
  Model m;
  m.objects = {o, o};
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.flipped_uv_triangles, 2u);  // summed over both objects
  EXPECT_EQ(p.zero_area_uv_triangles, 2u);
  auto lines = describe(inspect(o));
  EXPECT_NE(std::find(lines.begin(), lines.end(), "1 flipped (mirrored) UV triangle"), lines.end());
}

}  // namespace
}  // namespace kiln
