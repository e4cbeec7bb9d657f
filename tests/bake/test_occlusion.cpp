#include <gtest/gtest.h>

#include "bake_fixtures.h"
#include "kiln/param/projection.h"

namespace kiln {
namespace {

TEST(Occlusion, OpenPlaneHasAoOneEverywhere) {
  Model plane = test::unit_square(6, 3);
  BakeSettings s;
  s.maps = {MapKind::Ao, MapKind::BentNormal};
  s.width = s.height = 48;
  s.occlusion.samples = 64;
  for (const Model* high : {static_cast<const Model*>(nullptr), static_cast<const Model*>(&plane)}) {
    s.high = high;  // the low on itself, and a coincident high
    BakeResult r = bake(plane, s);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 48; ++x) {
        ASSERT_EQ(r.maps[0].image.at(x, y)[0], 1.0f) << x << "," << y;
        // Unoccluded cosine-weighted directions average to the normal.
        ASSERT_LT(test::angle_deg(test::decode(r.maps[1].image.at(x, y)), {0, 0, 1}), 12.0) << x << "," << y;
      }
    EXPECT_EQ(r.stats[0].rays, 48u * 48u * 64u);
    EXPECT_LT(r.stats[0].rms_error, 0.002);  // all rays agree: only the smoothed binomial floor
  }
}

TEST(Occlusion, InsideOfClosedSphereHasAoZero) {
  // A sphere turned inside out: its normals face the centre, so every hemisphere ray crosses it.
  Model sphere = test::uv_sphere(16, 32, 1.0);
  Object& o = sphere.objects[0];
  for (auto& t : o.triangles) std::swap(t[1], t[2]);
  for (size_t t = 0; t < o.triangles.size(); ++t) std::swap(o.normals.index[3 * t + 1], o.normals.index[3 * t + 2]);
  for (Vec3& n : o.normals.values) n = -n;
  ProjectionOptions po;
  project(sphere, po);
  BakeSettings s;
  s.maps = {MapKind::Ao};
  s.width = s.height = 64;
  s.occlusion.samples = 48;
  s.occlusion.distance = 2.0;  // the diameter
  BakeResult r = bake(sphere, s);
  GBuffer g = test::gbuffer(sphere, 64);
  size_t covered = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      if (g.sample(x, y, 0).covered()) {
        ASSERT_EQ(r.maps[0].image.at(x, y)[0], 0.0f) << x << "," << y;
        ++covered;
      }
  EXPECT_GT(covered, 2000u);
}

// A plane crossed by a wall at x = 0.5, as the high.
Model plane_with_wall(Model& high) {
  Model low = test::unit_square(4, 9);
  high = low;
  Object wall;
  wall.positions = {{0.5, -1, 0}, {0.5, 2, 0}, {0.5, 2, 3}, {0.5, -1, 3}};
  wall.triangles = {{0, 1, 2}, {0, 2, 3}};
  high.objects.push_back(wall);
  return low;
}

// An n x n AO bake of the plane beside the wall (high from plane_with_wall), rays D long,
// without padding (so every texel is compared).
BakeSettings wall_ao(const Model& high, int n, double D) {
  BakeSettings s;
  s.maps = {MapKind::Ao};
  s.width = s.height = n;
  s.padding = 0;
  s.high = &high;
  s.occlusion.distance = D;
  return s;
}

// The RMS difference of map 0 of r from the analytic visibility beside the wall (the corner
// test below, on both sides), over an n x n map.
double wall_rmse(const BakeResult& r, int n, double D) {
  double err2 = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const double a = std::abs((x + 0.5) / n - 0.5) / D;
      const double v = a >= 1 ? 1.0 : 1 - (std::acos(a) - a * std::sqrt(1 - a * a)) / M_PI;
      const double d = r.maps[0].image.at(x, y)[0] - v;
      err2 += d * d;
    }
  return std::sqrt(err2 / (double(n) * n));
}

TEST(Occlusion, AdaptiveSamplingStopsOpenTexelsEarlyAndMeetsTarget) {
  // Texels near the wall are partly occluded and need more rays.
  Model high;
  Model low = plane_with_wall(high);
  BakeSettings s;
  s.maps = {MapKind::Ao, MapKind::Ao};
  s.width = s.height = 32;
  s.high = &high;
  s.occlusion.distance = 0.2;
  s.occlusion.target_error = 0.02;
  s.occlusion.min_samples = 32;
  s.occlusion.max_samples = 2048;
  s.error_map = true;
  BakeResult r = bake(low, s);
  ASSERT_EQ(r.maps.back().name, "ao-error");
  const Image &ao = r.maps[0].image, &err = r.maps.back().image;
  int open_texels = 0, shaded = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      EXPECT_LE(err.at(x, y)[0], 0.02f);
      double d = std::abs((x + 0.5) / 32 - 0.5);  // distance to the wall
      if (d > 0.21) {
        ASSERT_EQ(ao.at(x, y)[0], 1.0f) << x << "," << y;  // out of the rays' reach
        ++open_texels;
      } else if (d < 0.1 && ao.at(x, y)[0] < 0.95f) {
        ++shaded;
      }
    }
  EXPECT_EQ(r.stats[0].samples_max > 32, true);
  EXPECT_LT(r.stats[0].samples_mean, 0.75 * r.stats[0].samples_max);
  EXPECT_GT(open_texels, 0);
  EXPECT_GT(shaded, 100);
}

// --target-rmse: the map's error, judged from two halves of every texel's rays, below the target
// with rays where AO is uncertain; the halves' estimate agrees with the analytic answer where
// each texel's own sample variance overstates it. Measured: 0.0244 and 0.0144 after the pilot's
// 16 and 32 rays, then 0.00398 at 118.8 rays per texel on average (the most 304); against the
// analytic AO 0.00401, where the sample variance said 0.0148.
TEST(Occlusion, MapRmsTargetIsMetAndSpendsRaysNearTheWall) {
  Model high;
  Model low = plane_with_wall(high);
  const double D = 0.2;
  BakeSettings s = wall_ao(high, 64, D);
  s.occlusion.min_samples = 32;
  s.occlusion.max_samples = 2048;
  s.occlusion.target_rmse = 0.004;
  BakeResult r = bake(low, s);
  const auto& passes = r.stats[0].target_passes;
  ASSERT_GE(passes.size(), 3u);  // the pilot's two steps, then passes
  EXPECT_EQ(passes[0].first, 16.0);
  EXPECT_EQ(passes[1].first, 32.0);
  EXPECT_GT(passes[1].second, 0.004);
  EXPECT_LE(passes.back().second, 0.004);
  EXPECT_NEAR(passes.back().first, r.stats[0].samples_mean, 1e-9);
  EXPECT_TRUE(r.maps[0].warnings.empty());
  // Rays went where AO is uncertain: the texels out of the wall's reach (about half of them) keep
  // their 32 pilot rays, so the mean is far below the most any texel took.
  EXPECT_GT(r.stats[0].samples_max, 32);
  EXPECT_LT(r.stats[0].samples_mean, 0.6 * r.stats[0].samples_max);
  const double actual = wall_rmse(r, 64, D);
  EXPECT_NEAR(actual / passes.back().second, 1.0, 0.3) << actual;
  EXPECT_GT(r.stats[0].rms_error, 1.5 * passes.back().second);
  // A target the pilot rays already meet: no texel takes more.
  s.occlusion.target_rmse = 1.0;
  EXPECT_EQ(bake(low, s).stats[0].samples_max, 32);
}

// --target-rmse with --denoise: rounds of more rays until the denoised map's error, estimated
// from the two halves, is below the target; the map is then that close to the analytic answer
// (the estimate does not see the filter's bias, which is small beside a straight wall).
TEST(Occlusion, DenoisedMapRmsTargetIsReachedInRounds) {
  Model high;
  Model low = plane_with_wall(high);
  const double D = 0.2;
  BakeSettings s = wall_ao(high, 64, D);
  s.occlusion.denoise = true;
  s.occlusion.target_rmse = 0.002;
  s.occlusion.max_samples = 4096;
  const BakeResult r = bake(low, s);
  ASSERT_TRUE(r.stats[0].denoise);
  const DenoiseFigures& d = *r.stats[0].denoise;
  // Measured: 32 rays 0.00469, then 194 rays 0.00199; against the analytic AO 0.00244.
  ASSERT_GE(d.rounds.size(), 2u);
  EXPECT_EQ(d.rounds.front().first, s.occlusion.min_samples);
  for (size_t k = 1; k < d.rounds.size(); ++k) EXPECT_GT(d.rounds[k].first, d.rounds[k - 1].first);
  EXPECT_EQ(d.samples[0] + d.samples[1], d.rounds.back().first);
  EXPECT_LE(d.rounds.back().second, 0.002);
  EXPECT_EQ(d.rms_error_after, d.rounds.back().second);
  for (size_t k = 0; k + 1 < d.rounds.size(); ++k) EXPECT_GT(d.rounds[k].second, 0.002) << k;
  EXPECT_EQ(r.stats[0].samples_mean, double(d.rounds.back().first));
  const double actual = wall_rmse(r, 64, D);
  EXPECT_LT(actual, 1.5 * 0.002) << actual;
  EXPECT_TRUE(r.maps[0].warnings.empty());
  // A target out of reach: the rounds stop at max_samples and say so.
  s.occlusion.target_rmse = 1e-6;
  s.occlusion.max_samples = 64;
  const BakeResult capped = bake(low, s);
  EXPECT_EQ(capped.stats[0].denoise->rounds.back().first, 64);
  ASSERT_EQ(capped.maps[0].warnings.size(), 1u);
  EXPECT_NE(capped.maps[0].warnings[0].find("not reached"), std::string::npos) << capped.maps[0].warnings[0];
}

TEST(Occlusion, WallCornerMatchesAnalyticVisibility) {
  // Floor z = 0 meeting a wall x = 0, AO rays of length D. Cosine-weighted directions project
  // to points uniform in the unit disk; a ray from distance d is blocked when its x component is
  // below -d/D, so the visibility is V(d) = 1 - (acos(a) - a sqrt(1 - a^2)) / pi, a = d/D < 1.
  Model floor = test::height_field(4, 0.0, 1.0, [](double, double) { return 0.0; },
                                   [](double, double) { return Vec3{0, 0, 1}; });
  const double big = 1e3, D = 1.0;
  Model high;
  Object ground, wall;
  ground.positions = {{0, -big, 0}, {big, -big, 0}, {big, big, 0}, {0, big, 0}};
  ground.triangles = {{0, 1, 2}, {0, 2, 3}};
  wall.positions = {{0, -big, 0}, {0, big, 0}, {0, big, big}, {0, -big, big}};
  wall.triangles = {{0, 2, 1}, {0, 3, 2}};
  high.objects = {ground, wall};
  BakeSettings s;
  s.maps = {MapKind::Ao};
  s.width = s.height = 16;
  s.padding = 0;
  s.high = &high;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 1e-3;
  s.occlusion.samples = 256;
  s.occlusion.distance = D;
  BakeResult r = bake(floor, s);
  EXPECT_EQ(r.missed_texels, 0u);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      double a = (x + 0.5) / 16 / D;
      double expected = 1 - (std::acos(a) - a * std::sqrt(1 - a * a)) / M_PI;
      // The Monte Carlo standard error of 256 independent rays (scrambled Sobol points do better).
      double se = std::sqrt(expected * (1 - expected) / 256);
      EXPECT_NEAR(r.maps[0].image.at(x, y)[0], expected, 3 * se + 1e-6) << x << "," << y;
    }
}

}  // namespace
}  // namespace kiln
