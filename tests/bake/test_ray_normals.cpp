#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cstring>

#include "bake_fixtures.h"
#include "kiln/mesh/error.h"
#include "kiln/param/projection.h"

namespace kiln {
namespace {

using test::angle_deg;
using test::decode;

BakeSettings normal_settings(const Model* high, int size = 64) {
  BakeSettings s;
  s.maps = {MapKind::Normal};
  s.width = s.height = size;
  s.padding = 0;
  s.high = high;
  return s;
}

Model sphere_with_uvs(int rings, int segments, double radius) {
  Model m = test::uv_sphere(rings, segments, radius);
  ProjectionOptions po;
  project(m, po);
  return m;
}

TEST(RayNormals, CoincidentLowAndHighGiveFlatTangentMap) {
  Model sphere = sphere_with_uvs(12, 24, 1.0);
  for (RayMode mode : {RayMode::FrontBack, RayMode::Extrusion}) {
    BakeSettings s = normal_settings(&sphere, 128);
    s.rays.mode = mode;  // extrusion 0, unbounded: the ray starts on the surface itself
    BakeResult r = bake(sphere, s);
    GBuffer g = test::gbuffer(sphere, 128);
    EXPECT_EQ(r.missed_texels, 0u);
    size_t checked = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        if (!g.sample(x, y, 0).covered()) continue;
        const float* c = r.maps[0].image.at(x, y);
        ASSERT_NEAR(c[0], 0.5f, 1e-4) << x << "," << y;
        ASSERT_NEAR(c[1], 0.5f, 1e-4) << x << "," << y;
        ASSERT_NEAR(c[2], 1.0f, 1e-4) << x << "," << y;
        ++checked;
      }
    EXPECT_GT(checked, 5000u);
  }
}

TEST(RayNormals, BumpOverPlaneGivesAnalyticNormal) {
  test::Bump bump;
  Model high = bump.mesh(300);
  Model low = test::unit_square(6, 2);
  BakeSettings s = normal_settings(&high, 96);
  s.maps = {MapKind::Normal, MapKind::NormalObject, MapKind::Height};
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.1;
  s.rays.max_distance = 0.2;
  s.height_range = std::pair{0.0, 0.1};
  BakeResult r = bake(low, s);
  double worst = 0, worst_object = 0, worst_height = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      double u = (x + 0.5) / 96, v = 1 - (y + 0.5) / 96;
      Vec3 expected = bump.normal(u, v);
      worst = std::max(worst, angle_deg(decode(r.maps[0].image.at(x, y)), expected));
      worst_object = std::max(worst_object, angle_deg(decode(r.maps[1].image.at(x, y)), expected));
      double height = r.maps[2].image.at(x, y)[0] * 0.1;
      worst_height = std::max(worst_height, std::abs(height - bump.h(u, v)));
    }
  EXPECT_LT(worst, 0.5);
  EXPECT_LT(worst_object, 0.5);
  EXPECT_LT(worst_height, 1e-4);  // the grid's chordal error is below 3e-5 here
  EXPECT_EQ(r.missed_texels, 0u);
  ASSERT_TRUE(r.stats[2].range);
  EXPECT_EQ(r.stats[2].range->second, 0.1);
}

// Hits on triangles whose vertex normals are all zero fall back to the face normal; they lie
// among ordinary hits on the same rows, so the batched decode (one sample per texel) and its
// per-sample fallback meet in one batch.
TEST(RayNormals, ZeroHighNormalsFallBackToTheFaceNormalAmongOrdinaryHits) {
  test::Bump bump;
  Model high = bump.mesh(300);
  Object& o = high.objects[0];
  for (size_t v = 0; v < o.positions.size(); ++v)
    if (o.positions[v].x < 0.5) o.normals.values[v] = Vec3{};
  ASSERT_EQ(o.normals.values.size(), o.positions.size());
  Model low = test::unit_square(6, 2);
  BakeSettings s = normal_settings(&high, 96);
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.1;
  s.rays.max_distance = 0.2;
  BakeResult r = bake(low, s);
  double worst_smooth = 0, worst_faceted = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      const double u = (x + 0.5) / 96, v = 1 - (y + 0.5) / 96;
      const float* c = r.maps[0].image.at(x, y);
      ASSERT_TRUE(std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2])) << x << "," << y;
      const double a = angle_deg(decode(c), bump.normal(u, v));
      // Away from the seam between the halves, by more than a grid cell (1.5 / 300).
      if (u < 0.49) worst_faceted = std::max(worst_faceted, a);
      if (u > 0.51) worst_smooth = std::max(worst_smooth, a);
    }
  EXPECT_LT(worst_smooth, 0.5);
  EXPECT_LT(worst_faceted, 1.5);  // the face normals of a 300-cell grid over the bump
  EXPECT_GT(worst_faceted, 1e-3);  // faceted: not the interpolated normal
  EXPECT_EQ(r.missed_texels, 0u);
}

TEST(RayNormals, GreenConventionsMirrorEachOther) {
  test::Bump bump;
  Model high = bump.mesh(100);
  Model low = test::unit_square(4, 5);
  BakeSettings s = normal_settings(&high);
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.1;
  BakeResult up = bake(low, s);
  ASSERT_EQ(up.missed_texels, 0u);
  s.normal_y_down = true;
  BakeResult down = bake(low, s);
  int tilted = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const float *a = up.maps[0].image.at(x, y), *b = down.maps[0].image.at(x, y);
      ASSERT_FLOAT_EQ(a[0], b[0]);
      ASSERT_NEAR(a[1], 1.0f - b[1], 1e-6);
      ASSERT_FLOAT_EQ(a[2], b[2]);
      if (std::abs(a[1] - 0.5f) > 0.02f) ++tilted;
    }
  EXPECT_GT(tilted, 200);  // the bump really tilts normals in y
}

TEST(RayNormals, TranslationByAMillionLeavesMapsUnchanged) {
  test::Bump bump;
  Model high = bump.mesh(100);
  Model low = test::unit_square(5, 7);
  BakeSettings s = normal_settings(&high);
  s.maps = {MapKind::Normal, MapKind::NormalObject, MapKind::Ao};
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.1;
  s.occlusion.samples = 32;
  s.occlusion.distance = 0.3;
  BakeResult a = bake(low, s);
  const Vec3 far{1e6, -2e6, 5e5};
  test::translate(high, far);
  test::translate(low, far);
  BakeResult b = bake(low, s);
  for (size_t m = 0; m < a.maps.size(); ++m) {
    const auto &pa = a.maps[m].image.pixels, &pb = b.maps[m].image.pixels;
    ASSERT_EQ(pa.size(), pb.size());
    double worst = 0;
    for (size_t i = 0; i < pa.size(); ++i) worst = std::max(worst, double(std::abs(pa[i] - pb[i])));
    EXPECT_LT(worst, 1e-3) << a.maps[m].name;
  }
}

TEST(RayNormals, OneAndTwoThreadsGiveIdenticalImages) {
  test::Bump bump;
  Model high = bump.mesh(120);
  Model low = test::unit_square(6, 11);
  BakeSettings s = normal_settings(&high, 80);
  s.maps = {MapKind::Normal, MapKind::Height, MapKind::Ao, MapKind::BentNormal, MapKind::Thickness};
  s.supersample = 4;
  s.padding = 3;
  s.occlusion.target_error = 0.02;
  s.occlusion.max_samples = 256;
  BakeResult one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = bake(low, s);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = bake(low, s);
  }
  ASSERT_EQ(one.maps.size(), two.maps.size());
  for (size_t m = 0; m < one.maps.size(); ++m) {
    const auto &a = one.maps[m].image.pixels, &b = two.maps[m].image.pixels;
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << one.maps[m].name;
    EXPECT_EQ(one.stats[m].rays, two.stats[m].rays) << one.maps[m].name;
  }
}

TEST(RayNormals, CageAndMaxDistanceModesAgreeWhereBothHit) {
  // A coarse low sphere inside a finer, slightly larger high sphere; the cage is the low pushed
  // out along its vertex normals, so cage rays run along the same lines as extrusion rays.
  Model low = sphere_with_uvs(10, 20, 1.0);
  Model high = test::uv_sphere(40, 80, 1.02);
  const double e = 0.05;
  Model cage = low;
  for (Vec3& p : cage.objects[0].positions) p += normalize(p) * e;
  BakeSettings s = normal_settings(&high, 96);
  s.maps = {MapKind::Normal, MapKind::Height};
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = e;
  s.rays.max_distance = 0.2;
  BakeResult ext = bake(low, s);
  s.rays.mode = RayMode::Cage;
  s.cage = &cage;
  s.rays.max_distance = 0.0;  // twice the cage distance
  BakeResult cg = bake(low, s);
  GBuffer g = test::gbuffer(low, 96);
  EXPECT_EQ(ext.missed_texels, 0u);
  EXPECT_EQ(cg.missed_texels, 0u);
  size_t compared = 0;
  for (int y = 0; y < 96; ++y)
    for (int x = 0; x < 96; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      ASSERT_LT(angle_deg(decode(ext.maps[0].image.at(x, y)), decode(cg.maps[0].image.at(x, y))), 0.01) << x << "," << y;
      ++compared;
    }
  EXPECT_GT(compared, 3000u);
}

TEST(RayNormals, MissesCountedWhereTheLowSticksOutOfTheHigh) {
  // The high covers x < 0.5 only: every texel whose centre has u > 0.5 misses.
  Model high = test::height_field(10, -0.1, 1.1, [](double, double) { return 0.01; },
                                  [](double, double) { return Vec3{0, 0, 1}; });
  for (Vec3& p : high.objects[0].positions) p.x = -0.1 + (p.x + 0.1) * (0.6 / 1.2);
  Model low = test::unit_square(3, 4);
  BakeSettings s = normal_settings(&high, 64);
  s.maps = {MapKind::Normal, MapKind::Miss};
  BakeResult r = bake(low, s);
  EXPECT_EQ(r.missed_texels, 32u * 64u);
  EXPECT_EQ(r.missed_samples, 32u * 64u);
  EXPECT_EQ(r.stats[0].misses, 32u * 64u);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(r.maps[1].image.at(x, y)[0], x >= 32 ? 1.0f : 0.0f) << x << "," << y;
}

TEST(RayNormals, CageWithOtherTopologyIsRefused) {
  Model low = test::unit_square(4, 1), high = test::unit_square(4, 1), cage = test::unit_square(5, 1);
  cage.source = "cage.obj";
  BakeSettings s = normal_settings(&high);
  s.rays.mode = RayMode::Cage;
  s.cage = &cage;
  try {
    bake(low, s);
    FAIL() << "expected kiln::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cage.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("topology"), std::string::npos) << e.what();
  }
}

TEST(RayNormals, NormalMapWithoutHighIsRefused) {
  Model low = test::unit_square(2, 1);
  BakeSettings s = normal_settings(nullptr);
  EXPECT_THROW(bake(low, s), Error);
}

}  // namespace
}  // namespace kiln
