// Needles and slivers in UV space (issue 7, "Triangles"): a sliver of aspect 1e6 whose long edge
// runs exactly through texel centres must not break the partition (every sample claimed once),
// and the barycentrics it or its neighbours hand out must be finite and reproduce the sample UV.
// What rasterize.h documents: UVs are snapped to 1/4096 texel, so a sliver narrower than that
// has zero snapped area, is counted in degenerate_uv and covers nothing; its neighbours, which
// share its snapped edges, cover its samples instead.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/raster/rasterize.h"
#include "test_support.h"

namespace kiln {
namespace {

// n x n cells over the unit square (UV = position), each split into a b m, b c m, a m c (the
// sliver along the diagonal a-c, m being `delta` of a cell below it) and a c d.
Model sliver_grid(int n, double delta) {
  Model m;
  m.objects.push_back(test::sliver_plane(n, delta, [](double, double) { return 0.0; }));
  return m;
}

// Every sample covered exactly once (no overlaps), finite barycentrics interpolating the sample
// UV within `tol`; returns how many samples the slivers (triangle index % 4 == 2) own.
size_t expect_exact_partition(const Model& m, const RasterOptions& opt, double tol) {
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.overlapping_samples, 0u);
  EXPECT_EQ(g.stats.covered_texels, size_t(opt.width) * opt.height);
  const CornerAttribute<Vec2>& uv = m.objects[0].uvs[0];
  size_t uncovered = 0, bad = 0, sliver = 0;
  double worst = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x)
      for (int s = 0; s < g.samples_per_texel; ++s) {
        const TexelSample& t = g.sample(x, y, s);
        if (!t.covered()) {
          ++uncovered;
          continue;
        }
        if (!std::isfinite(t.b1) || !std::isfinite(t.b2)) {
          ++bad;
          continue;
        }
        sliver += t.triangle % 4 == 2;
        Vec2 at = uv.at(t.triangle, 0) * double(t.b0()) + uv.at(t.triangle, 1) * double(t.b1) +
                  uv.at(t.triangle, 2) * double(t.b2);
        Vec2 want = g.sample_uv(x, y, s);
        worst = std::max({worst, std::abs(at.x - want.x), std::abs(at.y - want.y)});
      }
  EXPECT_EQ(uncovered, 0u);
  EXPECT_EQ(bad, 0u);
  EXPECT_LT(worst, tol);
  return sliver;
}

TEST(HardSlivers, SliversThroughTexelCentresKeepThePartition) {
  // Cells are texels, so every texel centre lies on a sliver's long edge. delta = 1e-6 texel
  // snaps to zero area (counted degenerate); 1e-2 texel survives the snap.
  for (int ss : {1, 4}) {
    RasterOptions opt;
    opt.width = opt.height = 32;
    opt.supersample = ss;
    Model thin = sliver_grid(32, 1e-6);
    expect_exact_partition(thin, opt, 1e-6);
    EXPECT_EQ(rasterize(thin, opt).stats.degenerate_uv, 32u * 32u);
    Model wide = sliver_grid(32, 1e-2);
    expect_exact_partition(wide, opt, 1e-6);
    EXPECT_EQ(rasterize(wide, opt).stats.degenerate_uv, 0u);
  }
}

TEST(HardSlivers, NeedleOfAspectAMillionAcrossTheWholeTextureIsRasterizedExactly) {
  // One cell over a 512 x 512 texture: the sliver is 512 texels long and 512e-6 * sqrt(2)/2 ~
  // 3.6e-4 texel (1.5 snap units) wide, aspect ~1e6. It survives the snap, claims at most the
  // samples along the diagonal, and its barycentrics (relative to a triangle 1e6 times longer
  // than wide) still reproduce the sample UV to float precision of the long direction.
  RasterOptions opt;
  opt.width = opt.height = 512;
  for (double delta : {1e-6, 3e-6}) {
    Model m = sliver_grid(1, delta);
    GBuffer g = rasterize(m, opt);
    EXPECT_EQ(g.stats.degenerate_uv, 0u) << delta;
    size_t sliver = expect_exact_partition(m, opt, 1e-5);
    EXPECT_LE(sliver, 512u) << delta;  // the texel centres on the diagonal, at most
  }
}

TEST(HardSlivers, NeedleBetweenTexelCentresCoversNothingExactlyButItsTexelsConservatively) {
  // A lone needle 0.8 long and ~8e-6 wide (aspect 1e5) between two rows of texel centres.
  Object o;
  o.positions = {{0.1, 0.1, 0}, {0.9, 0.1 + 1e-3 / 64, 0}, {0.5, 0.1 + 1e-9, 0}};
  o.triangles = {{0, 1, 2}};
  test::set_planar_uvs(o);
  Model m;
  m.objects.push_back(o);
  RasterOptions opt;
  opt.width = opt.height = 64;
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.covered_texels, 0u);
  opt.conservative = true;  // conservative coverage gives it the texels it touches
  g = rasterize(m, opt);
  EXPECT_GE(g.stats.covered_texels, 1u);
  for (const TexelSample& s : g.samples)
    if (s.covered()) {
      ASSERT_TRUE(std::isfinite(s.b1) && std::isfinite(s.b2));
      ASSERT_GE(std::min({s.b0(), s.b1, s.b2}), -1e-6f);
      ASSERT_LE(std::max({s.b0(), s.b1, s.b2}), 1.0f + 1e-6f);
    }
}

}  // namespace
}  // namespace kiln
