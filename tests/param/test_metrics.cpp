#include <gtest/gtest.h>

#include <cmath>

#include "kiln/param/metrics.h"
#include "test_support.h"

namespace kiln {
namespace {

// One object: the unit square in z = 0 as two triangles, UVs = f(x, y).
template <class F>
Model square_with_uvs(F f, bool split_diagonal = false) {
  Object o;
  o.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  o.triangles = {{0, 1, 2}, {0, 2, 3}};
  CornerAttribute<Vec2> uv;
  for (const Vec3& p : o.positions) uv.values.push_back(f(p));
  uv.index = {0, 1, 2, 0, 2, 3};
  if (split_diagonal) {
    uv.values.push_back(uv.values[0]);
    uv.values.push_back(uv.values[2]);
    uv.index = {0, 1, 2, 4, 5, 3};
  }
  o.uvs.push_back(uv);
  Model m;
  m.objects.push_back(o);
  return m;
}

TEST(Metrics, UniformScaleIsIsometric) {
  Model m = square_with_uvs([](Vec3 p) { return Vec2{0.1 + 0.37 * p.x, 0.2 + 0.37 * p.y}; });
  UvMetrics r = measure_uvs(m, 0, 0, 0);
  EXPECT_NEAR(r.stretch_l2, 1.0, 1e-12);
  EXPECT_NEAR(r.stretch_linf, 1.0, 1e-12);
  EXPECT_NEAR(r.angle_distortion, 0.0, 1e-12);
  EXPECT_NEAR(r.utilization, 0.37 * 0.37, 1e-12);
  EXPECT_EQ(r.flipped, 0u);
  EXPECT_EQ(r.seam_ratio, 0.0);
}

TEST(Metrics, AnisotropicScaleMatchesSanderFormula) {
  // u = 0.5 x, v = 0.25 y: the UV->surface map has singular values 2 and 4.
  // L2(T)^2 = (4 + 16) / 2 = 10, normalization sqrt(A2 / A3) = sqrt(1/8).
  Model m = square_with_uvs([](Vec3 p) { return Vec2{0.5 * p.x, 0.25 * p.y}; });
  UvMetrics r = measure_uvs(m, 0, 0, 0);
  EXPECT_NEAR(r.stretch_l2, std::sqrt(10.0 / 8.0), 1e-12);
  EXPECT_NEAR(r.stretch_linf, 4.0 * std::sqrt(1.0 / 8.0), 1e-12);
  EXPECT_NEAR(r.angle_distortion, std::log(2.0), 1e-12);
}

TEST(Metrics, TriangleStretchSingularValues) {
  Vec3 q[3] = {{0, 0, 0}, {3, 0, 0}, {0, 0, 2}};  // in the xz plane
  Vec2 p[3] = {{0, 0}, {1, 0}, {0, 1}};
  TriangleStretch s = triangle_stretch(q, p);
  EXPECT_NEAR(s.sigma_max, 3.0, 1e-12);
  EXPECT_NEAR(s.sigma_min, 2.0, 1e-12);
  EXPECT_NEAR(s.area3d, 3.0, 1e-12);
  EXPECT_NEAR(s.area2d, 0.5, 1e-12);
  Vec2 degenerate[3] = {{0, 0}, {1, 1}, {2, 2}};
  s = triangle_stretch(q, degenerate);
  EXPECT_EQ(s.area2d, 0.0);
  EXPECT_EQ(s.sigma_max, 0.0);
}

TEST(Metrics, MirroredUvsCountAsFlipped) {
  Model m = square_with_uvs([](Vec3 p) { return Vec2{1 - p.x, p.y}; });
  UvMetrics r = measure_uvs(m, 0, 0, 0);
  EXPECT_EQ(r.flipped, 2u);
  EXPECT_EQ(r.utilization, 0.0);
}

TEST(Metrics, SeamRatioIsCutLengthOverTotal) {
  Model m = square_with_uvs([](Vec3 p) { return Vec2{p.x, p.y}; }, /*split_diagonal=*/true);
  // Moving one side's diagonal makes the diagonal a seam.
  m.objects[0].uvs[0].values[4] = {0.5, 0.0};
  UvMetrics r = measure_uvs(m, 0, 0, 0);
  EXPECT_NEAR(r.seam_ratio, std::sqrt(2.0) / (4 + std::sqrt(2.0)), 1e-12);
}

TEST(Metrics, SharedEdgeTexelCoveredOnce) {
  // Diagonal through texel centers of an 8x8 grid: every center on it lies on the shared edge.
  std::vector<std::array<Vec2, 3>> tris = {{Vec2{0.0625, 0.0625}, Vec2{0.9375, 0.0625}, Vec2{0.9375, 0.9375}},
                                           {Vec2{0.0625, 0.0625}, Vec2{0.9375, 0.9375}, Vec2{0.0625, 0.9375}}};
  EXPECT_EQ(count_overlapping_texels(tris, 8, 8), 0u);
}

TEST(Metrics, FanAroundTexelCenterClaimsItOnce) {
  // Eight triangles around the center of texel (2, 2) of a 4x4 texture, at u = v = 0.625.
  Vec2 c{0.625, 0.625};
  std::vector<std::array<Vec2, 3>> tris;
  for (int i = 0; i < 8; ++i) {
    double a0 = i * M_PI / 4, a1 = (i + 1) * M_PI / 4;
    tris.push_back({c, c + Vec2{0.2 * std::cos(a0), 0.2 * std::sin(a0)}, c + Vec2{0.2 * std::cos(a1), 0.2 * std::sin(a1)}});
  }
  EXPECT_EQ(count_overlapping_texels(tris, 4, 4), 0u);
  // The fan again: now the center is claimed twice (and only it: the fan covers no other center).
  std::vector<std::array<Vec2, 3>> twice = tris;
  twice.insert(twice.end(), tris.begin(), tris.end());
  EXPECT_EQ(count_overlapping_texels(twice, 4, 4), 1u);
}

TEST(Metrics, DuplicateTriangleOverlapsEveryCoveredTexel) {
  std::array<Vec2, 3> t = {Vec2{0.1, 0.1}, Vec2{0.9, 0.1}, Vec2{0.1, 0.9}};
  // Centers strictly inside u + v < 1 on a 10x10 grid: (i+.5)/10 + (j+.5)/10 < 1 minus those
  // outside [0.1, 0.9]: i, j >= 1 and i + j <= 8 ... counted directly.
  size_t expected = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      double u = (i + 0.5) / 10, v = (j + 0.5) / 10;
      if (u > 0.1 && v > 0.1 && u + v < 1.0) ++expected;
    }
  EXPECT_EQ(count_overlapping_texels({t, t}, 10, 10), expected);
  EXPECT_EQ(count_overlapping_texels({t}, 10, 10), 0u);
}

TEST(Metrics, WrappedTriangleOverlapsItsPeriodicCopy) {
  // A triangle reaching past u = 1 lands on the left edge too; a second one there overlaps it.
  std::array<Vec2, 3> wrap = {Vec2{0.8, 0.1}, Vec2{1.3, 0.1}, Vec2{0.8, 0.9}};
  std::array<Vec2, 3> left = {Vec2{0.0, 0.1}, Vec2{0.2, 0.1}, Vec2{0.0, 0.3}};
  EXPECT_EQ(count_overlapping_texels({wrap}, 16, 16), 0u);
  EXPECT_GT(count_overlapping_texels({wrap, left}, 16, 16), 0u);
}

}  // namespace
}  // namespace kiln
