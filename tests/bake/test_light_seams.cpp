// Seam stitching of the lit maps (LightBakeSettings::stitch_seams, kiln bake --stitch-seams).
#include <gtest/gtest.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

// A flat 2 x 1 floor cut into two charts along x = 1 (one grid cell each): the light is smooth
// across the cut, the texels on its two sides are not the same points, so the seam differs.
Scene cut_floor() {
  test::FaceList f;
  f.faces.push_back({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  f.faces.push_back({{1, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}});
  Model m;
  m.objects.push_back(test::polyhedron(f, "floor", 2));
  Scene scene = scene_from_model(std::move(m));
  scene.lights.push_back(test::point_light({1.3, 0.3, 0.4}, 10));
  return scene;
}

TEST(LightSeams, StitchingLowersTheSeamDifferenceOfEveryLitMap) {
  Scene scene = cut_floor();
  LightBakeSettings s;
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = 32;
  LightBakeResult plain = bake_lighting(scene, s);
  EXPECT_TRUE(plain.seams.empty());  // off by default
  s.stitch_seams = 30;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.seams.size(), 2u);
  for (const LightSeamStats& st : r.seams) {
    EXPECT_EQ(st.before.edges, 1u) << st.map;
    EXPECT_GT(st.before.mean, 0.01) << st.map;
    EXPECT_LT(st.after.mean, 0.3 * st.before.mean) << st.map;
    EXPECT_LT(st.after.max, st.before.max) << st.map;
  }
  // Only texels the seam's lookups read change: the ones a texel or more away from the seam's
  // footprint keep the plain bake's values exactly.
  const Image& a = test::map_named(plain, "irradiance").image;
  const Image& b = test::map_named(r, "irradiance").image;
  size_t same = 0, changed = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) (a.pixels[i] == b.pixels[i] ? same : changed) += 1;
  EXPECT_GT(changed, 0u);
  EXPECT_GT(same, 10 * changed);
}

}  // namespace
}  // namespace kiln
