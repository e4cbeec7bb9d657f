// UVs outside [0,1] through a whole bake (issue 7, "Triangles"). raster/rasterize.h documents
// repeat wrapping: a layout shifted by whole periods bakes the same maps, a triangle reaching
// past the unit square lands on both edges of the image, and one spanning more than two periods
// is skipped and counted (too_large).
#include <gtest/gtest.h>

#include <cmath>

#include "bake_fixtures.h"

namespace kiln {
namespace {

BakeSettings position_settings(int size) {
  BakeSettings s;
  s.maps = {MapKind::Position, MapKind::Coverage};
  s.width = s.height = size;
  s.padding = 0;
  return s;
}

TEST(HardUvWrap, LayoutShiftedByWholePeriodsBakesTheSameMaps) {
  Model low = test::unit_square(6, 4);
  BakeResult ref = bake(low, position_settings(40));
  for (Vec2 shift : {Vec2{3, -2}, Vec2{-1, 0}, Vec2{0, 7}}) {
    Model moved = low;
    for (Vec2& uv : moved.objects[0].uvs[0].values) uv = uv + shift;
    BakeResult r = bake(moved, position_settings(40));
    EXPECT_EQ(r.raster.covered_texels, ref.raster.covered_texels);
    EXPECT_EQ(r.raster.overlapping_samples, 0u);
    for (size_t m = 0; m < r.maps.size(); ++m)
      for (size_t i = 0; i < r.maps[m].image.pixels.size(); ++i)
        ASSERT_NEAR(r.maps[m].image.pixels[i], ref.maps[m].image.pixels[i], 1e-6) << r.maps[m].name << " " << i;
  }
}

TEST(HardUvWrap, QuadAcrossTheImageEdgeCoversBothEdgesOnce) {
  // The unit square with u = x + 0.5: x in [0, 0.5) lands at u in [0.5, 1), x in (0.5, 1] wraps
  // to u in (0, 0.5]. Every texel is covered once, and the position map reads x = u - 0.5 on the
  // right half and x = u + 0.5 on the left.
  Model low = test::unit_square(4, 9);
  for (Vec2& uv : low.objects[0].uvs[0].values) uv.x += 0.5;
  const int n = 32;
  BakeResult r = bake(low, position_settings(n));
  EXPECT_EQ(r.raster.covered_texels, size_t(n) * n);
  EXPECT_EQ(r.raster.overlapping_samples, 0u);
  EXPECT_GT(r.raster.wrapped, 0u);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double u = (x + 0.5) / n, v = 1 - (y + 0.5) / n;
      const float* p = r.maps[0].image.at(x, y);
      ASSERT_NEAR(p[0], u >= 0.5 ? u - 0.5 : u + 0.5, 1e-6) << x << "," << y;
      ASSERT_NEAR(p[1], v, 1e-6) << x << "," << y;
    }
}

TEST(HardUvWrap, TriangleSpanningMoreThanTwoPeriodsIsSkippedAndCounted) {
  Model low = test::unit_square(2, 1);
  Object& o = low.objects[0];
  o.uvs[0].values[o.uvs[0].index[0]].x = -2.0;  // first triangle (and the corners it shares) now span > 2 periods
  BakeResult r = bake(low, position_settings(16));
  EXPECT_GE(r.raster.too_large, 1u);
  for (float v : r.maps[0].image.pixels) ASSERT_TRUE(std::isfinite(v));
  for (float v : r.maps[1].image.pixels) ASSERT_TRUE(v == 0.0f || v == 1.0f);
}

}  // namespace
}  // namespace kiln
