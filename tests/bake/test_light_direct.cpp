// Analytic direct light: point, directional, spot, range, per-light sums.
#include <gtest/gtest.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

LightBakeSettings settings(int size) {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = size;
  s.padding = 0;
  s.samples = 16;
  return s;
}

TEST(LightDirect, PointLightOverPlaneIsIhOverDCubed) {
  Scene scene = scene_from_model(test::unit_square(5, 7));
  const double I = 120, h = 0.4;
  const Vec3 P{0.3, 0.6, h};
  scene.lights.push_back(test::point_light(P, I));
  const int N = 32;
  LightBakeResult r = bake_lighting(scene, settings(N));
  const Image& e = test::map_named(r, "irradiance").image;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      Vec3 c = test::texel_center(x, y, N, N);
      double d = length(P - c), expect = I * h / (d * d * d);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(e.at(x, y)[k], expect, 1e-4 * expect) << x << "," << y;
    }
  // A lone plane cannot shadow itself: nothing is traced, nothing sampled.
  EXPECT_EQ(r.rays, 0u);
  EXPECT_FALSE(r.plan.indirect);
  EXPECT_FALSE(r.plan.sampled);
  EXPECT_EQ(r.plan.sources.at(0).reach[0], Reach::Unshadowed);
}

TEST(LightDirect, DirectionalLightIsE0CosTheta) {
  for (double theta : {0.0, 0.3, 1.1, 1.5}) {
    Scene scene = scene_from_model(test::unit_square(3, 2));
    Light l;
    l.type = LightType::Directional;
    l.intensity = 1000;
    l.color = {1, 0.5, 0.25};
    l.direction = {std::sin(theta), 0, -std::cos(theta)};
    scene.lights.push_back(l);
    LightBakeResult r = bake_lighting(scene, settings(8));
    const Image& e = test::map_named(r, "irradiance").image;
    double expect = 1000 * std::cos(theta);
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        ASSERT_FLOAT_EQ(e.at(x, y)[0], float(expect));
        ASSERT_FLOAT_EQ(e.at(x, y)[1], float(expect * 0.5));
        ASSERT_FLOAT_EQ(e.at(x, y)[2], float(expect * 0.25));
      }
  }
}

TEST(LightDirect, LightFromBelowIsCulledAsFacingAway) {
  Scene scene = scene_from_model(test::unit_square(3, 2));
  scene.lights.push_back(test::point_light({0.5, 0.5, -1}, 10));
  LightBakeResult r = bake_lighting(scene, settings(8));
  EXPECT_TRUE(r.plan.sources.empty());
  ASSERT_EQ(r.plan.culled.size(), 2u);
  EXPECT_NE(r.plan.culled[0].find("faces away"), std::string::npos) << r.plan.culled[0];
  for (float v : test::map_named(r, "irradiance").image.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(LightDirect, SpotConeLeavesOutsideTexelsAtZero) {
  Scene scene = scene_from_model(test::unit_square(4, 3));
  Light l;
  l.type = LightType::Spot;
  l.intensity = 50;
  l.position = {0.5, 0.5, 0.5};
  l.direction = {0, 0, -1};
  l.inner_cone = 0.3;
  l.outer_cone = 0.5;
  scene.lights.push_back(l);
  const int N = 32;
  LightBakeResult r = bake_lighting(scene, settings(N));
  const Image& e = test::map_named(r, "irradiance").image;
  int outside = 0, inside = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      Vec3 c = test::texel_center(x, y, N, N);
      Vec3 d = c - l.position;
      double angle = std::acos(dot(normalize(d), l.direction));
      double dist = length(d);
      if (angle >= l.outer_cone) {
        ASSERT_EQ(e.at(x, y)[0], 0.0f) << x << "," << y;
        ++outside;
      } else if (angle <= l.inner_cone) {
        double expect = 50 * 0.5 / (dist * dist * dist);
        ASSERT_NEAR(e.at(x, y)[0], expect, 1e-5 * expect);
        ++inside;
      } else {
        ASSERT_GT(e.at(x, y)[0], 0.0f);
      }
    }
  EXPECT_GT(outside, 100);
  EXPECT_GT(inside, 50);
}

TEST(LightDirect, RangeCutsOffLightAndCullsReceiversBeyondIt) {
  Scene scene = scene_from_model(test::unit_square(4, 5));
  Light l = test::point_light({0.2, 0.2, 0.3}, 10);
  l.range = 0.7;
  scene.lights.push_back(l);
  const int N = 32;
  LightBakeResult r = bake_lighting(scene, settings(N));
  const Image& e = test::map_named(r, "irradiance").image;
  int dark = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      Vec3 c = test::texel_center(x, y, N, N);
      double d = length(c - l.position);
      double window = std::clamp(1 - std::pow(d / l.range, 4), 0.0, 1.0);
      double expect = 10 * 0.3 / (d * d * d) * window;
      if (d >= l.range) {
        ASSERT_EQ(e.at(x, y)[0], 0.0f);
        ++dark;
      } else {
        ASSERT_NEAR(e.at(x, y)[0], expect, 1e-4 * expect + 1e-6);
      }
    }
  EXPECT_GT(dark, 100);
  // Moved so the whole square lies beyond its range: culled before any work.
  scene.lights[0].position = {5, 5, 0.3};
  r = bake_lighting(scene, settings(N));
  EXPECT_TRUE(r.plan.sources.empty());
  EXPECT_NE(r.plan.culled.at(0).find("out of range"), std::string::npos);
}

TEST(LightDirect, LightOnTheSurfaceAndEnormousIntensityStayFinite) {
  Scene scene = scene_from_model(test::unit_square(4, 5));
  scene.lights.push_back(test::point_light({0.5, 0.5, 0}, 100));  // in the plane
  scene.lights.push_back(test::point_light({0.5, 0.5, 1e-3}, 1e300));
  LightBakeResult r = bake_lighting(scene, settings(16));
  ASSERT_EQ(r.plan.sources.size(), 1u);  // the one in the plane faces every triangle edge-on
  for (float v : test::map_named(r, "irradiance").image.pixels) ASSERT_TRUE(std::isfinite(v));
  EXPECT_FALSE(r.warnings.empty());  // clamped to the float range
}

}  // namespace
}  // namespace kiln
