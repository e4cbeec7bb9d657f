// The texel footprint of light bakes (LightBakeSettings::footprint, texel_footprint.h): a texel
// gathers its light at points spread over its footprint, so a hard shadow edge through a texel
// gives it the lit share of its points, as Cycles' jittered bake samples do.
#include <gtest/gtest.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

// The unit floor quad (UV 0.1 + 0.8 xy, test::quad) at N = 40 texels: column i has its centre at
// x = (i - 3.5) / 32, a texel is 1/32 wide; covered rows 4..35. A roof at height 0.5 over
// x < 16.6 / 32 puts the shadow edge of a sun straight above 0.1 texel right of column 20's
// centre.
constexpr int N = 40;

LightBakeResult bake_under_roof(double footprint) {
  Model m;
  m.objects.push_back(test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, "floor"));
  m.objects.push_back(test::quad({-1, -1, 0.5}, {1 + 16.6 / 32, 0, 0}, {0, 3, 0}, "roof"));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 0};
  Light sun;
  sun.type = LightType::Directional;
  sun.name = "sun";
  sun.intensity = 1000;
  sun.direction = {0, 0, -1};
  scene.lights.push_back(sun);
  LightBakeSettings s;
  s.width = s.height = N;
  s.padding = 0;
  s.bounces = 0;
  s.samples = 16;  // a 2x2 grid of points (texel_footprint.h: footprint_grid)
  s.footprint = footprint;
  return bake_lighting(scene, s);
}

TEST(LightFootprint, AHardShadowEdgeThroughATexelGivesItTheLitShareOfItsPoints) {
  const Image centre = test::map_named(bake_under_roof(0), "irradiance").image;
  const Image spread = test::map_named(bake_under_roof(0.5), "irradiance").image;
  for (int y = 4; y < 36; ++y) {
    // The texel centre lies in the shadow; of the 2x2 points 1/8 texel either side, one column is lit.
    EXPECT_EQ(centre.at(20, y)[0], 0.0f) << y;
    EXPECT_NEAR(spread.at(20, y)[0], 500.0, 1e-3) << y;
    for (const Image* e : {&centre, &spread}) {
      EXPECT_EQ(e->at(19, y)[0], 0.0f) << y;
      EXPECT_NEAR(e->at(21, y)[0], 1000.0, 1e-3) << y;
    }
  }
}

}  // namespace
}  // namespace kiln
