// Directional lightmaps: L1 SH of the cosine-weighted incident radiance per texel (lighting.h).
#include <gtest/gtest.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

const double kY00 = 0.5 / std::sqrt(M_PI), kY1 = std::sqrt(3 / (4 * M_PI));

LightBakeSettings directional(int size) {
  LightBakeSettings s;
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = size;
  s.padding = 0;
  s.directional = true;
  return s;
}

TEST(LightDirectional, DeltaLightGivesItsDirectionAndReconstructsE0CosTheta) {
  const double theta = 0.6, E0 = 1000;
  const Vec3 color{1, 0.5, 0.25};
  Scene scene = scene_from_model(test::unit_square(3, 2));
  Light l;
  l.type = LightType::Directional;
  l.intensity = E0;
  l.color = color;
  l.direction = {std::sin(theta), 0, -std::cos(theta)};
  scene.lights.push_back(l);
  LightBakeResult r = bake_lighting(scene, directional(8));
  const Image& e = test::map_named(r, "irradiance").image;
  const Image& sh = test::map_named(r, "irradiance_sh").image;
  const Image& dir = test::map_named(r, "irradiance_dir").image;
  ASSERT_EQ(sh.channels, 12);
  ASSERT_EQ(dir.channels, 4);
  const Vec3 to_light = -l.direction, n{0, 0, 1};
  const double c[3] = {color.x, color.y, color.z};
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      const float* s = sh.at(x, y);
      const float* d = dir.at(x, y);
      // The dominant direction is the light's, from one direction only.
      EXPECT_NEAR(d[0], to_light.x, 1e-6);
      EXPECT_NEAR(d[1], to_light.y, 1e-6);
      EXPECT_NEAR(d[2], to_light.z, 1e-6);
      EXPECT_NEAR(d[3], 1.0, 1e-6);
      for (int k = 0; k < 3; ++k) {
        const double E = E0 * c[k] * std::cos(theta);
        // L0 reconstructs E(n) at the surface normal (the irradiance map's value).
        ASSERT_NEAR(2 * std::sqrt(M_PI) * s[k], E, 1e-6 * E);
        ASSERT_NEAR(s[k], e.at(x, y)[k] * kY00, 1e-6 * E);
        // L1 is E Y1(ωl) per channel.
        ASSERT_NEAR(s[3 + k], E * kY1 * to_light.x, 1e-6 * E);
        ASSERT_NEAR(s[6 + k], 0.0, 1e-6 * E);
        ASSERT_NEAR(s[9 + k], E * kY1 * to_light.z, 1e-6 * E);
        // The dominant-direction reconstruction at perturbed normals is E0 cos of their angle.
        for (double tilt : {-0.4, 0.2, 0.7}) {
          Vec3 np{std::sin(tilt), 0, std::cos(tilt)};
          Vec3 dd{d[0], d[1], d[2]};
          double rec = 2 * std::sqrt(M_PI) * s[k] * std::max(0.0, dot(dd, np)) / dot(dd, n);
          double expect = E0 * c[k] * std::max(0.0, dot(to_light, np));
          ASSERT_NEAR(rec, expect, 1e-3 * E) << tilt;
        }
      }
    }
  // The lightmap's SH is the irradiance's times albedo / π (default albedo of a bare mesh).
  const Image& lsh = test::map_named(r, "lightmap_sh").image;
  const Image& lm = test::map_named(r, "lightmap").image;
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(lsh.at(3, 3)[k], lm.at(3, 3)[k] * kY00, 1e-6 * lm.at(3, 3)[k]);
}

TEST(LightDirectional, UniformSkyOverAPlaneHasDirectionalityTwoThirdsAlongTheNormal) {
  Scene scene = scene_from_model(test::unit_square(3, 2));
  scene.env.present = true;
  scene.env.color = {0.5, 0.5, 0.5};
  LightBakeResult r = bake_lighting(scene, directional(8));
  const Image& sh = test::map_named(r, "irradiance_sh").image;
  const Image& dir = test::map_named(r, "irradiance_dir").image;
  const double E = M_PI * 0.5;
  EXPECT_NEAR(2 * std::sqrt(M_PI) * sh.at(2, 5)[0], E, 1e-6 * E);
  EXPECT_NEAR(sh.at(2, 5)[9], E * kY1 * 2 / 3, 1e-6 * E);  // ∫ L cos² dω = 2π/3 L along n
  EXPECT_NEAR(dir.at(2, 5)[2], 1.0, 1e-6);
  EXPECT_NEAR(dir.at(2, 5)[3], 2.0 / 3, 1e-6);
}

TEST(LightDirectional, SampledLightConvergesToTheSameProjection) {
  // A point light behind an occluder's edge is exact; the sky around a box is sampled: its L0
  // stays the irradiance map's value exactly (the same estimates), whatever the paths.
  Model m;
  m.objects.push_back(test::unit_square(3, 2).objects[0]);
  m.objects.push_back(test::polyhedron(test::box_faces({0.3, 0.3, 0.2}, {0.6, 0.6, 0.4}), "box", 3));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 0};
  scene.env.present = true;
  scene.env.color = {0.2, 0.4, 0.6};
  scene.lights.push_back(test::point_light({0.8, 0.2, 1.0}, 4));
  LightBakeSettings s = directional(16);
  s.samples = 32;
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_TRUE(r.plan.sampled);
  const Image& e = test::map_named(r, "irradiance").image;
  const Image& sh = test::map_named(r, "irradiance_sh").image;
  const Image& dir = test::map_named(r, "irradiance_dir").image;
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x)
      for (int k = 0; k < 3; ++k) {
        ASSERT_NEAR(2 * std::sqrt(M_PI) * sh.at(x, y)[k], e.at(x, y)[k], 1e-5 * e.at(x, y)[k] + 1e-7);
        ASSERT_LE(dir.at(x, y)[3], 1.0f);
        ASSERT_GE(dir.at(x, y)[2], 0.0f);  // everything arrives from above the floor
      }
}

}  // namespace
}  // namespace kiln
