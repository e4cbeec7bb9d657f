// Topology by position in the curvature baker (issue 14): a low split at every corner, as glTF
// exporters split vertices at UV seams, has the welded low's curvature at every corner and bakes
// the same curvature map byte for byte.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/bake.h"
#include "kiln/bake/geometry_maps.h"
#include "kiln/param/projection.h"
#include "test_support.h"

namespace kiln {
namespace {

// A bumpy sphere (curvature varies over it), spherical UVs (split at their own seam and poles).
Model bumpy_sphere() {
  Model m = test::uv_sphere(24, 48, 1.0);
  for (Vec3& p : m.objects[0].positions) {
    const double r = length(p);
    p = p * (1 + 0.08 * std::sin(5 * std::atan2(p.y, p.x)) * std::cos(3 * std::asin(std::clamp(p.z / r, -1.0, 1.0))));
  }
  project(m, ProjectionOptions{});
  return m;
}

TEST(SplitCurvature, SplitEveryCornerHasTheWeldedCurvature) {
  const Model welded = bumpy_sphere();
  const Model split = test::split_every_corner(welded);
  ASSERT_EQ(split.objects[0].positions.size(), 3 * welded.objects[0].triangles.size());
  const auto hw = vertex_mean_curvature(welded), hs = vertex_mean_curvature(split);
  const Object &w = welded.objects[0], &s = split.objects[0];
  size_t differ = 0;
  double lo = INFINITY, hi = -INFINITY;
  for (size_t t = 0; t < w.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const double a = hw[0][w.triangles[t][c]], b = hs[0][s.triangles[t][c]];
      differ += a != b;
      lo = std::min(lo, b), hi = std::max(hi, b);
    }
  EXPECT_EQ(differ, 0u);
  EXPECT_LT(lo, 0.5);  // the bumps: curvature varies, so equality means something
  EXPECT_GT(hi, 1.5);
}

TEST(SplitCurvature, SplitEveryCornerBakesTheSameMap) {
  const Model welded = bumpy_sphere();
  const Model split = test::split_every_corner(welded);
  BakeSettings settings;
  settings.maps = {MapKind::Curvature};
  settings.width = settings.height = 96;
  const BakeResult a = bake(welded, settings), b = bake(split, settings);
  ASSERT_EQ(a.maps.size(), 1u);
  ASSERT_EQ(b.maps.size(), 1u);
  ASSERT_TRUE(a.stats[0].range && b.stats[0].range);
  EXPECT_EQ(a.stats[0].range->second, b.stats[0].range->second);  // the automatic scale
  ASSERT_EQ(a.maps[0].image.pixels.size(), b.maps[0].image.pixels.size());
  size_t differ = 0, curved = 0;
  for (size_t i = 0; i < a.maps[0].image.pixels.size(); ++i) {
    differ += a.maps[0].image.pixels[i] != b.maps[0].image.pixels[i];
    curved += std::abs(a.maps[0].image.pixels[i] - 0.5f) > 0.05f;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_GT(curved, 1000u);
}

}  // namespace
}  // namespace kiln
