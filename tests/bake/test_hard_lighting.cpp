// Hard cases for the lighting bake (issue 7, "Lighting") beyond test_light_*.cpp: enormous
// intensities of every light kind through bounces, zero intensity of every kind, an enormous light
// inside a closed mesh seen from a floor outside (no leak through the mesh's edges), a light on
// the surface of a closed mesh, and environment images with NaN or -Inf texels.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/error.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

// The closed L prism standing on a floor quad 0.5 below it; each object in its own image.
Scene prism_on_floor() {
  Model m;
  m.objects.push_back(test::polyhedron(test::l_prism_faces(), "prism", 4));
  m.objects.push_back(test::quad({-1, -1, -0.5}, {4, 0, 0}, {0, 4, 0}, "floor"));
  return scene_from_model(std::move(m));
}

LightBakeSettings per_object(int size, int bounces) {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = size;
  s.per_object = true;
  s.bounces = bounces;
  s.samples = 8;
  return s;
}

std::vector<Light> every_kind(double intensity) {
  Light sun;
  sun.type = LightType::Directional;
  sun.name = "sun";
  sun.direction = normalize(Vec3{0.3, 0.2, -1});
  sun.intensity = intensity;
  Light spot;
  spot.type = LightType::Spot;
  spot.name = "spot";
  spot.position = {2.5, 2.5, 3};
  spot.direction = normalize(Vec3{-0.5, -0.5, -1});
  spot.intensity = intensity;
  Light point = test::point_light({-0.5, 1.5, 2}, intensity);
  return {sun, spot, point};
}

TEST(HardLighting, EnormousIntensityOfEveryLightKindScalesLinearlyThroughBounces) {
  // 1e30 is far above any real light yet leaves 1e8 of float headroom: the bake must be the
  // unit-intensity bake times 1e30 (same paths: the sampling does not depend on intensity).
  Scene unit = prism_on_floor(), huge = prism_on_floor();
  unit.lights = every_kind(1.0);
  huge.lights = every_kind(1e30);
  LightBakeSettings s = per_object(24, 2);
  LightBakeResult a = bake_lighting(unit, s), b = bake_lighting(huge, s);
  ASSERT_EQ(a.maps.size(), b.maps.size());
  size_t lit = 0;
  for (size_t m = 0; m < a.maps.size(); ++m) {
    const auto &pa = a.maps[m].image.pixels, &pb = b.maps[m].image.pixels;
    ASSERT_EQ(pa.size(), pb.size());
    for (size_t i = 0; i < pa.size(); ++i) {
      ASSERT_TRUE(std::isfinite(pb[i])) << a.maps[m].name;
      ASSERT_GE(pb[i], 0.0f) << a.maps[m].name;
      if (pa[i] == 0) {
        ASSERT_EQ(pb[i], 0.0f) << a.maps[m].name;
        continue;
      }
      ++lit;
      ASSERT_NEAR(double(pb[i]) / (double(pa[i]) * 1e30), 1.0, 1e-5) << a.maps[m].name << " pixel " << i;
    }
  }
  EXPECT_GT(lit, 1000u);
}

TEST(HardLighting, ZeroIntensityOrBlackLightsOfEveryKindBakeExactZero) {
  Scene scene = prism_on_floor();
  scene.lights = every_kind(0.0);
  for (Light l : every_kind(5.0)) {
    l.name += "-black";
    l.color = {0, 0, 0};
    scene.lights.push_back(l);
  }
  LightBakeResult r = bake_lighting(scene, per_object(16, 2));
  EXPECT_TRUE(r.plan.sources.empty());
  EXPECT_EQ(r.plan.culled.size(), 6u);
  std::string passes;
  for (const LightPassStats& p : r.passes) passes += p.name + ": " + std::to_string(p.rays) + " rays; ";
  // No light pass traces anything (other passes, such as leak probes, may run regardless).
  for (const LightPassStats& p : r.passes) {
    if (p.name.rfind("light", 0) == 0) {
      EXPECT_EQ(p.rays, 0u) << passes;
    }
  }
  EXPECT_FALSE(r.plan.indirect) << r.plan.indirect_reason;
  for (const BakedMap& m : r.maps)
    for (float v : m.image.pixels) ASSERT_EQ(v, 0.0f) << m.name;
}

TEST(HardLighting, EnormousLightInsideAClosedMeshLeaksNothingToTheFloor) {
  // The floor sees the light's position above it, so every floor point traces a shadow ray that
  // the prism's bottom must stop; at 1e30 candela a single leak through a crack between the
  // prism's triangles would show. Indirect paths cannot enter the prism either.
  Scene scene = prism_on_floor();
  scene.lights.push_back(test::point_light({0.5, 0.5, 0.5}, 1e30));
  // Exactly above the bottom cap's diagonal edge (0,0,0)-(2,1,0): the shadow ray from the floor
  // point below it runs through that edge.
  scene.lights.push_back(test::point_light({1.0, 0.5, 0.5}, 1e30));
  LightBakeResult r = bake_lighting(scene, per_object(48, 3));
  ASSERT_FALSE(r.maps.empty());
  for (const BakedMap& m : r.maps)
    for (float v : m.image.pixels) ASSERT_EQ(v, 0.0f) << m.name;
}

TEST(HardLighting, LightOnTheSurfaceOfAClosedMeshLightsTheOutsideItFaces) {
  // A point light exactly on the prism's +x wall (x = 2): the wall sees it edge-on (cos = 0),
  // the other faces have it behind them, and the floor beyond the wall (x > 2) sees it
  // unshadowed: E = I cos(theta) / d^2 = I dz / d^3 with dz = 1, direct light only. The shadow
  // ray ends on the wall the light sits on; it must not count that wall as a blocker.
  Scene scene = prism_on_floor();
  const Vec3 light{2.0, 0.5, 0.5};
  const double intensity = 100;
  scene.lights.push_back(test::point_light(light, intensity));
  LightBakeSettings s = per_object(32, 0);
  s.maps = {MapKind::Irradiance};
  s.padding = 0;
  LightBakeResult r = bake_lighting(scene, s);
  for (const BakedMap& m : r.maps)
    for (float v : m.image.pixels) {
      ASSERT_TRUE(std::isfinite(v)) << m.name;
      ASSERT_GE(v, 0.0f) << m.name;
    }
  const Image& floor = test::map_named(r, "floor_irradiance").image;
  const Image& prism = test::map_named(r, "prism_irradiance").image;
  size_t checked = 0;
  double worst = 0, prism_max = 0;
  size_t dark = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      double u = (x + 0.5) / 32, v = 1 - (y + 0.5) / 32;
      prism_max = std::max(prism_max, double(prism.at(x, y)[0]));
      // The floor quad over [-1,3]^2 fills UV [0.1, 0.9]^2 (light_fixtures.h polyhedron()).
      if (u < 0.1 + 1.0 / 32 || u > 0.9 - 1.0 / 32 || v < 0.1 + 1.0 / 32 || v > 0.9 - 1.0 / 32) continue;
      Vec3 p{-1 + 4 * (u - 0.1) / 0.8, -1 + 4 * (v - 0.1) / 0.8, -0.5};
      if (p.x < 2.1) continue;
      double d = length(light - p), expected = intensity * (light.z - p.z) / (d * d * d);
      worst = std::max(worst, std::abs(floor.at(x, y)[0] - expected) / expected);
      ++checked;
      dark += floor.at(x, y)[0] == 0;
    }
  std::string plan = "sources " + std::to_string(r.plan.sources.size()) + "; culled:";
  for (const std::string& c : r.plan.culled) plan += " " + c;
  for (const std::string& w : r.warnings) plan += "; warning: " + w;
  EXPECT_GT(checked, 100u);
  EXPECT_LT(worst, 1e-4) << plan << "; " << dark << " of " << checked << " floor texels dark";
  EXPECT_LT(prism_max, 1e-6 * intensity);
}

TEST(HardLighting, EnvironmentWithNanOrNegativeInfinityIsRefusedNamingTheTexel) {
  // The image reader turns NaN into 0, so NaN can only arrive in memory (a caller building the
  // image); check_environment_image is the gate both paths go through.
  for (float bad : {NAN, -INFINITY}) {
    Image img(8, 4, 3, 0.5f);
    img.at(5, 1)[2] = bad;
    try {
      check_environment_image(img, "sky.exr");
      FAIL() << "expected kiln::Error for " << bad;
    } catch (const Error& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find("sky.exr"), std::string::npos) << msg;
      EXPECT_NE(msg.find("(5, 1)"), std::string::npos) << msg;
    }
  }
  Image ok(8, 4, 3, 0.5f);
  EXPECT_NO_THROW(check_environment_image(ok, "sky.exr"));
}

}  // namespace
}  // namespace kiln
