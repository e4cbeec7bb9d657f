// Rasterization: exact partition, fill rule, periodic wrap, supersampled area, G-buffer contents.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "kiln/mesh/error.h"
#include "kiln/raster/rasterize.h"
#include "kiln/raster/sample_pattern.h"
#include "test_support.h"

namespace kiln {
namespace {

// A model with one object whose triangles index `uvs` directly (positions = UVs in z = 0).
Model uv_model(const std::vector<Vec2>& uvs, const std::vector<std::array<uint32_t, 3>>& tris) {
  Object o;
  o.name = "uv";
  for (const Vec2& p : uvs) o.positions.push_back({p.x, p.y, 0});
  o.triangles = tris;
  CornerAttribute<Vec2> uv;
  uv.values = uvs;
  for (const auto& t : tris)
    for (uint32_t v : t) uv.index.push_back(v);
  o.uvs.push_back(uv);
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

// A grid of quads on the given vertex coordinates, each split along a random diagonal. When the
// last coordinate is the first plus one period, the grid tiles the torus.
Model grid_model(const std::vector<double>& us, const std::vector<double>& vs, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Vec2> p;
  for (double v : vs)
    for (double u : us) p.push_back({u, v});
  std::vector<std::array<uint32_t, 3>> tris;
  const uint32_t n = uint32_t(us.size());
  for (uint32_t j = 0; j + 1 < vs.size(); ++j)
    for (uint32_t i = 0; i + 1 < n; ++i) {
      uint32_t a = j * n + i, b = a + 1, c = a + n + 1, d = a + n;
      if (rng() & 1) {
        tris.push_back({a, b, c});
        tris.push_back({a, c, d});
      } else {
        tris.push_back({a, b, d});
        tris.push_back({d, c, b});  // clockwise on purpose: the fill rule must not care
      }
    }
  return uv_model(p, tris);
}

// How many triangles claim each sample, counted by rasterizing every triangle alone, so the
// count does not rely on rasterize's own first-wins bookkeeping. `owner` gets the claimant
// (object << 32 | triangle) of each sample claimed at least once.
std::vector<int> claims_per_sample(const Model& m, const RasterOptions& opt, std::vector<uint64_t>* owner = nullptr) {
  std::vector<int> claims(size_t(opt.width) * opt.height * opt.supersample, 0);
  if (owner) owner->assign(claims.size(), ~uint64_t(0));
  for (size_t oi = 0; oi < m.objects.size(); ++oi) {
    const Object& o = m.objects[oi];
    for (size_t t = 0; t < o.triangle_count(); ++t) {
      Model single;
      Object so;
      so.positions = o.positions;
      so.triangles = {o.triangles[t]};
      CornerAttribute<Vec2> uv;
      uv.values = o.uvs[0].values;
      for (int c = 0; c < 3; ++c) uv.index.push_back(o.uvs[0].index[3 * t + c]);
      so.uvs.push_back(uv);
      single.objects.push_back(so);
      GBuffer g = rasterize(single, opt);
      for (size_t i = 0; i < g.samples.size(); ++i)
        if (g.samples[i].covered()) {
          ++claims[i];
          if (owner && (*owner)[i] == ~uint64_t(0)) (*owner)[i] = (uint64_t(oi) << 32) | t;
        }
    }
  }
  return claims;
}

// Checks that `m` covers every sample exactly once, and that rasterizing it whole assigns each
// sample to the triangle that claims it alone.
void expect_partition(const Model& m, const RasterOptions& opt) {
  std::vector<uint64_t> owner;
  std::vector<int> claims = claims_per_sample(m, opt, &owner);
  size_t bad = 0;
  for (size_t i = 0; i < claims.size(); ++i)
    if (claims[i] != 1) {
      if (bad++ < 5)
        ADD_FAILURE() << "sample " << i % opt.supersample << " of texel (" << (i / opt.supersample) % opt.width << ", "
                      << (i / opt.supersample) / opt.width << ") claimed " << claims[i] << " times";
    }
  EXPECT_EQ(bad, 0u) << opt.width << "x" << opt.height << " N=" << opt.supersample;

  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.overlapping_samples, 0u);
  EXPECT_EQ(g.stats.covered_texels, size_t(opt.width) * opt.height);
  EXPECT_EQ(g.stats.degenerate_uv, 0u);
  size_t mismatched = 0;
  for (size_t i = 0; i < g.samples.size(); ++i) {
    const TexelSample& s = g.samples[i];
    if (!s.covered() || ((uint64_t(s.object) << 32) | s.triangle) != owner[i]) ++mismatched;
  }
  EXPECT_EQ(mismatched, 0u);
}

// test::unit_square jitters vertices by up to 0.35 of a cell, which can make a quad non-convex
// and fold one of its triangles over a neighbour; such a mesh is no partition to test against.
bool fold_free(const Model& m) {
  const Object& o = m.objects[0];
  for (size_t t = 0; t < o.triangle_count(); ++t)
    if (cross(o.uvs[0].at(t, 1) - o.uvs[0].at(t, 0), o.uvs[0].at(t, 2) - o.uvs[0].at(t, 0)) <= 0) return false;
  return true;
}

// The first `count` fold-free random unit squares with `cuts` cuts.
std::vector<Model> random_squares(int cuts, int count) {
  std::vector<Model> out;
  for (unsigned seed = 1; int(out.size()) < count && seed < 1000; ++seed) {
    Model m = test::unit_square(cuts, seed);
    if (fold_free(m)) out.push_back(std::move(m));
  }
  EXPECT_EQ(int(out.size()), count);
  return out;
}

TEST(Rasterize, RandomUnitSquareCoversEveryTexelCenterOnce) {
  struct Case {
    int cuts, w, h;
  };
  // Sizes divisible by the cuts put the boundary vertices on texel edges; others anywhere.
  for (Case c : {Case{8, 64, 64}, Case{8, 96, 40}, Case{7, 37, 53}, Case{16, 128, 128}, Case{5, 1, 1}, Case{3, 17, 2}}) {
    int k = 0;
    for (const Model& m : random_squares(c.cuts, 3)) {
      SCOPED_TRACE("cuts " + std::to_string(c.cuts) + " size " + std::to_string(c.w) + "x" + std::to_string(c.h) +
                   " mesh " + std::to_string(k++));
      RasterOptions opt;
      opt.width = c.w;
      opt.height = c.h;
      expect_partition(m, opt);
    }
  }
}

TEST(Rasterize, CoveredBitsMatchTheSamples) {
  // A disk of triangles covering part of the image: covered and uncovered samples in the same
  // 64-bit words, words shared by neighbouring tiles (widths not multiples of 64 or of the
  // tile), with and without supersampling, conservative coverage included.
  std::vector<Vec2> uvs{{0.45, 0.5}};
  std::vector<std::array<uint32_t, 3>> tris;
  for (int k = 0; k < 24; ++k) {
    const double a = 2 * M_PI * k / 24;
    uvs.push_back({0.45 + 0.4 * std::cos(a), 0.5 + 0.3 * std::sin(a)});
    tris.push_back({0, uint32_t(1 + k), uint32_t(1 + (k + 1) % 24)});
  }
  const Model m = uv_model(uvs, tris);
  for (int n : {1, 3, 16})
    for (int w : {1, 63, 97, 200})
      for (bool conservative : {false, true}) {
        RasterOptions opt;
        opt.width = w, opt.height = 71, opt.supersample = n, opt.conservative = conservative;
        const GBuffer g = rasterize(m, opt);
        ASSERT_EQ(g.covered_bits.size(), (g.samples.size() + 63) / 64);
        size_t covered = 0, mismatches = 0;
        for (size_t i = 0; i < g.samples.size(); ++i) {
          const bool bit = (g.covered_bits[i / 64] >> (i % 64)) & 1;
          covered += bit, mismatches += bit != g.samples[i].covered();
        }
        EXPECT_EQ(mismatches, 0u) << "width " << w << ", " << n << " samples, conservative " << conservative;
        EXPECT_GT(covered, 0u);
        EXPECT_LT(covered, g.samples.size());
        // Padding bits past the last sample stay clear.
        if (g.samples.size() % 64) {
          EXPECT_EQ(g.covered_bits.back() >> (g.samples.size() % 64), 0u);
        }
      }
}

TEST(Rasterize, FoldedTriangleIsCountedAsOverlap) {
  // A quad with one corner pushed inside, split along the wrong diagonal: one triangle lies on
  // the other.
  Model m = uv_model({{0, 0}, {1, 0}, {0.3, 0.3}, {0, 1}}, {{0, 1, 3}, {1, 2, 3}});
  RasterOptions opt;
  opt.width = opt.height = 20;
  std::vector<int> claims = claims_per_sample(m, opt);
  size_t extra = 0;
  for (int c : claims) extra += c > 1 ? c - 1 : 0;
  GBuffer g = rasterize(m, opt);
  EXPECT_GT(extra, 0u);
  EXPECT_EQ(g.stats.overlapping_samples, extra);
}

TEST(Rasterize, SupersampledUnitSquareCoversEverySampleOnce) {
  for (int n : {2, 5, 16}) {
    RasterOptions opt;
    opt.width = 48;
    opt.height = 30;
    opt.supersample = n;
    for (const Model& m : random_squares(6, 2)) expect_partition(m, opt);
  }
}

TEST(Rasterize, VerticesOnTexelCentersStillPartition) {
  // Vertices at texel centers, grid wrapping around the torus in both axes: many samples lie
  // exactly on shared vertices and on horizontal, vertical and diagonal shared edges.
  const int w = 16, h = 12;
  std::vector<double> us, vs;
  for (int x : {0, 3, 4, 8, 11, 16}) us.push_back((x + 0.5) / w);
  for (int y : {0, 2, 6, 9, 12}) vs.push_back(1.0 - (y + 0.5) / h);
  std::reverse(vs.begin(), vs.end());  // v increasing; last = first + 1 period
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    SCOPED_TRACE("seed " + std::to_string(seed));
    RasterOptions opt;
    opt.width = w;
    opt.height = h;
    expect_partition(grid_model(us, vs, seed), opt);
  }
}

TEST(Rasterize, FanAroundTexelCenterClaimsCenterOnce) {
  // Eight triangles around a vertex sitting exactly on the center of texel (4, 4) of 8x8, with
  // spokes along axes and diagonals through other texel centers. Together they tile the torus.
  const int w = 8;
  auto c = [&](double x, double y) { return Vec2{(x + 0.5) / w, 1.0 - (y + 0.5) / w}; };
  std::vector<Vec2> p = {c(4, 4), c(0, 0), c(4, 0), c(8, 0), c(8, 4), c(8, 8), c(4, 8), c(0, 8), c(0, 4)};
  std::vector<std::array<uint32_t, 3>> tris;
  for (uint32_t k = 1; k <= 8; ++k) tris.push_back({0, k, k % 8 + 1});
  Model m = uv_model(p, tris);
  RasterOptions opt;
  opt.width = w;
  opt.height = w;
  expect_partition(m, opt);
}

TEST(Rasterize, CoverageOfTriangleMatchesAreaWithinPerimeterOverN) {
  const int w = 64, h = 48;
  const std::vector<Vec2> p = {{0.1234, 0.0831}, {0.8712, 0.3127}, {0.3321, 0.9411}};
  Model m = uv_model(p, {{0, 1, 2}});
  auto texel = [&](Vec2 a) { return Vec2{a.x * w, a.y * h}; };
  const double area = std::abs(cross(texel(p[1]) - texel(p[0]), texel(p[2]) - texel(p[0]))) / 2;
  const double perimeter = length(texel(p[1]) - texel(p[0])) + length(texel(p[2]) - texel(p[1])) +
                           length(texel(p[0]) - texel(p[2]));
  for (int n : {1, 4, 16, 64, 256}) {
    RasterOptions opt;
    opt.width = w;
    opt.height = h;
    opt.supersample = n;
    GBuffer g = rasterize(m, opt);
    double sum = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) sum += g.coverage(x, y);
    EXPECT_NEAR(sum, area, perimeter / n) << "N=" << n;
  }
}

TEST(Rasterize, SampleOffsetsAreRooksLatticeOffDiagonal) {
  for (int n : {1, 2, 3, 8, 13, 100, 256}) {
    RasterOptions opt;
    opt.width = 2;
    opt.height = 2;
    opt.supersample = n;
    GBuffer g = rasterize(Model{}, opt);
    ASSERT_EQ(g.sample_offsets.size(), size_t(n));
    EXPECT_EQ(g.sample_offsets, texel_sample_pattern(n));
    std::set<int> rows;
    for (int i = 0; i < n; ++i) {
      const Vec2 o = g.sample_offsets[i];
      EXPECT_NEAR(o.x, (i + 0.5) / n, 0.5 / 4096);
      rows.insert(int(std::floor(o.y * n)));  // the row stratum
      EXPECT_EQ(o.x * 4096, std::round(o.x * 4096));  // on the fixed-point grid
      EXPECT_EQ(o.y * 4096, std::round(o.y * 4096));
      if (n > 1) {
        // A quarter stratum off the grid: never on either diagonal.
        EXPECT_GE(std::abs(o.y - o.x), 0.2 / n) << "n " << n << " i " << i;
        EXPECT_GE(std::abs(o.x + o.y - 1), 0.2 / n) << "n " << n << " i " << i;
      }
    }
    EXPECT_EQ(rows.size(), size_t(n));
    EXPECT_EQ(*rows.begin(), 0);
    EXPECT_EQ(*rows.rbegin(), n - 1);
  }
  RasterOptions one;
  one.width = one.height = 1;
  GBuffer g = rasterize(Model{}, one);
  EXPECT_EQ(g.sample_offsets[0].x, 0.5);
  EXPECT_EQ(g.sample_offsets[0].y, 0.5);
  EXPECT_EQ(g.sample_uv(0, 0, 0).x, 0.5);
  EXPECT_EQ(g.sample_uv(0, 0, 0).y, 0.5);
}

TEST(Rasterize, SamplePatternSplitsEvenlyAcrossBothDiagonalsForEveryN) {
  for (int n = 2; n <= 256; ++n) {
    int below_main = 0, below_anti = 0;
    for (const Vec2& o : texel_sample_pattern(n)) {
      below_main += o.y > o.x;
      below_anti += o.x + o.y > 1;
    }
    EXPECT_LE(std::abs(2 * below_main - n), n % 2) << "n " << n;
    EXPECT_LE(std::abs(2 * below_anti - n), n % 2) << "n " << n;
  }
}

// Sum of the coverage of every texel.
double coverage_sum(const GBuffer& g) {
  double sum = 0;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) sum += g.coverage(x, y);
  return sum;
}

TEST(Rasterize, FortyFiveDegreeEdgesThroughTexelCornersAreUnbiased) {
  // Half squares whose hypotenuse runs through texel corners along either diagonal, and whose
  // legs lie on texel borders: the coverage sum is the exact area for even N, within half a
  // sample per diagonal texel for odd N, and the error shrinks with N.
  const int w = 50;
  struct Tri {
    std::vector<Vec2> p;
    double area, diagonal_texels;
  };
  const std::vector<Tri> tris = {
      {{{0, 0}, {1, 0}, {0, 1}}, 1250, 50},          // hypotenuse u + v = 1 (raster main diagonal)
      {{{0, 0}, {1, 0}, {1, 1}}, 1250, 50},          // u = v (raster anti-diagonal)
      {{{0.2, 0.2}, {0.8, 0.2}, {0.2, 0.8}}, 450, 30},  // corners on texel corners, inside the image
      {{{0.9, 0.1}, {0.9, 0.7}, {0.3, 0.7}}, 450, 30},
  };
  for (const Tri& t : tris) {
    double last_odd_error = INFINITY;
    for (int n : {2, 3, 4, 5, 8, 9, 16, 25, 64, 81, 256}) {
      RasterOptions opt;
      opt.width = opt.height = w;
      opt.supersample = n;
      const double error = std::abs(coverage_sum(rasterize(uv_model(t.p, {{0, 1, 2}}), opt)) - t.area);
      if (n % 2 == 0) {
        EXPECT_LE(error, 1e-4) << "N=" << n << " corner " << t.p[0].x << "," << t.p[0].y;
      } else {
        EXPECT_LE(error, t.diagonal_texels / (2.0 * n) + 1e-4) << "N=" << n;  // float coverage
        EXPECT_LT(error, last_odd_error) << "N=" << n;
        last_odd_error = error;
      }
    }
  }
}

TEST(Rasterize, QuadGridSplitAlongDiagonalsHasExactCoverage) {
  // Quads of 5x5 texels split along random diagonals, inside a margin: every supersampled
  // texel is covered exactly once (partition) and the total equals the area for even N.
  std::vector<double> c;
  for (int k = 2; k <= 8; ++k) c.push_back(k * 5 / 50.0);
  Model m = grid_model(c, c, 5);
  for (int n : {4, 16}) {
    RasterOptions opt;
    opt.width = opt.height = 50;
    opt.supersample = n;
    EXPECT_NEAR(coverage_sum(rasterize(m, opt)), 30.0 * 30.0, 1e-4) << "N=" << n;
  }
}

TEST(Rasterize, TexelCenterConvention) {
  // One small triangle around the center of texel (5, 2) of a 10x8 image (row 2 from the top).
  const double u = 5.5 / 10, v = 1.0 - 2.5 / 8, e = 0.02;
  Model m = uv_model({{u - e, v - e}, {u + e, v - e}, {u, v + e}}, {{0, 1, 2}});
  RasterOptions opt;
  opt.width = 10;
  opt.height = 8;
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.covered_texels, 1u);
  EXPECT_TRUE(g.sample(5, 2, 0).covered());
  EXPECT_EQ(g.coverage(5, 2), 1.0f);
  EXPECT_EQ(g.coverage(5, 5), 0.0f);
  EXPECT_NEAR(g.sample_uv(5, 2, 0).x, u, 1e-15);
  EXPECT_NEAR(g.sample_uv(5, 2, 0).y, v, 1e-15);
}

TEST(Rasterize, BarycentricsInterpolateSampleUv) {
  RasterOptions opt;
  opt.width = 80;
  opt.height = 56;
  opt.supersample = 3;
  Model m = random_squares(9, 1)[0];
  GBuffer g = rasterize(m, opt);
  const Object& o = m.objects[0];
  double worst = 0;
  for (int y = 0; y < opt.height; ++y)
    for (int x = 0; x < opt.width; ++x)
      for (int s = 0; s < opt.supersample; ++s) {
        const TexelSample& t = g.sample(x, y, s);
        ASSERT_TRUE(t.covered());
        Vec2 uv = o.uvs[0].at(t.triangle, 0) * double(t.b0()) + o.uvs[0].at(t.triangle, 1) * double(t.b1) +
                  o.uvs[0].at(t.triangle, 2) * double(t.b2);
        Vec2 want = g.sample_uv(x, y, s);
        worst = std::max({worst, std::abs(uv.x - want.x), std::abs(uv.y - want.y)});
        EXPECT_GE(std::min({t.b0(), t.b1, t.b2}), -1e-3f);
      }
  EXPECT_LT(worst, 1e-6);
}

TEST(Rasterize, TriangleShiftedByWholePeriodRasterizesIdentically) {
  // Dyadic UVs, so shifting by whole periods is exact in double.
  const std::vector<Vec2> p = {{0.203125, 0.1171875}, {0.7890625, 0.296875}, {0.4140625, 0.87890625}};
  RasterOptions opt;
  opt.width = 40;
  opt.height = 24;
  opt.supersample = 4;
  GBuffer ref = rasterize(uv_model(p, {{0, 1, 2}}), opt);
  ASSERT_GT(ref.stats.covered_texels, 100u);
  for (Vec2 shift : {Vec2{1, 0}, Vec2{-3, 0}, Vec2{0, 2}, Vec2{7, -5}}) {
    std::vector<Vec2> q;
    for (Vec2 a : p) q.push_back(a + shift);
    GBuffer g = rasterize(uv_model(q, {{0, 1, 2}}), opt);
    EXPECT_EQ(g.stats.covered_texels, ref.stats.covered_texels);
    EXPECT_EQ(g.stats.wrapped, 0u);
    for (size_t i = 0; i < g.samples.size(); ++i) {
      ASSERT_EQ(g.samples[i].triangle, ref.samples[i].triangle) << "sample " << i;
      EXPECT_NEAR(g.samples[i].b1, ref.samples[i].b1, 1e-6);
      EXPECT_NEAR(g.samples[i].b2, ref.samples[i].b2, 1e-6);
    }
  }
}

TEST(Rasterize, SeamTriangleLandsOnBothEdgesOnce) {
  // Columns at u = 0.1, 0.5, 0.9 and 1.1 (= 0.1 + one period): the last column of quads spans
  // the seam, and the strip tiles the texture.
  const int w = 32, h = 16;
  Model m = grid_model({0.1, 0.5, 0.9, 1.1}, {0.0, 0.3, 0.65, 1.0}, 7);
  RasterOptions opt;
  opt.width = w;
  opt.height = h;
  expect_partition(m, opt);
  GBuffer g = rasterize(m, opt);
  // The seam quads are triangles 4, 5 in each row of three quads (6 triangles per row).
  auto is_seam = [](uint32_t t) { return t % 6 >= 4; };
  int left = 0, right = 0;
  for (int y = 0; y < h; ++y) {
    left += is_seam(g.sample(0, y, 0).triangle);
    right += is_seam(g.sample(w - 1, y, 0).triangle);
  }
  EXPECT_EQ(left, h);
  EXPECT_EQ(right, h);
  EXPECT_EQ(g.stats.wrapped, 6u);
  // The barycentrics of a wrapped sample interpolate to its UV plus one period.
  const TexelSample& s = g.sample(0, 3, 0);
  const auto& uv = m.objects[0].uvs[0];
  Vec2 at = uv.at(s.triangle, 0) * double(s.b0()) + uv.at(s.triangle, 1) * double(s.b1) +
            uv.at(s.triangle, 2) * double(s.b2);
  EXPECT_NEAR(at.x, g.sample_uv(0, 3, 0).x + 1.0, 1e-6);
  EXPECT_NEAR(at.y, g.sample_uv(0, 3, 0).y, 1e-6);
}

TEST(Rasterize, OverlappingUvsFirstTriangleWinsAndAreCounted) {
  // Object 0 holds a small triangle, object 1 a larger one covering it, plus a duplicate.
  Model a = uv_model({{0.2, 0.2}, {0.6, 0.2}, {0.2, 0.6}}, {{0, 1, 2}});
  Model b = uv_model({{0.1, 0.1}, {0.9, 0.1}, {0.1, 0.9}}, {{0, 1, 2}, {2, 1, 0}});
  Model m;
  m.objects = {a.objects[0], b.objects[0]};
  RasterOptions opt;
  opt.width = opt.height = 50;
  GBuffer g = rasterize(m, opt);
  GBuffer ga = rasterize(a, opt), gb = rasterize(b, opt);
  size_t overlaps = 0;
  for (size_t i = 0; i < g.samples.size(); ++i) {
    if (ga.samples[i].covered()) {
      EXPECT_EQ(g.samples[i].object, 0u);
      overlaps += 2;  // both triangles of object 1 claim it too
    } else if (gb.samples[i].covered()) {
      EXPECT_EQ(g.samples[i].object, 1u);
      EXPECT_EQ(g.samples[i].triangle, 0u);
      overlaps += 1;
    } else {
      EXPECT_FALSE(g.samples[i].covered());
    }
  }
  EXPECT_GT(overlaps, 0u);
  EXPECT_EQ(g.stats.overlapping_samples, overlaps);
  EXPECT_EQ(g.stats.covered_texels, gb.stats.covered_texels);
}

TEST(Rasterize, SameResultForOneAndTwoThreads) {
  Model m = test::unit_square(40, 9);
  Model extra = test::unit_square(13, 4);  // a second, overlapping object: tests first-wins order
  m.objects.push_back(extra.objects[0]);
  RasterOptions opt;
  opt.width = 333;
  opt.height = 270;
  opt.supersample = 2;
  GBuffer one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = rasterize(m, opt);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = rasterize(m, opt);
  }
  ASSERT_EQ(one.samples.size(), two.samples.size());
  size_t differ = 0;
  for (size_t i = 0; i < one.samples.size(); ++i) {
    const TexelSample &a = one.samples[i], &b = two.samples[i];
    differ += a.object != b.object || a.triangle != b.triangle || a.b1 != b.b1 || a.b2 != b.b2;
  }
  EXPECT_EQ(differ, 0u);
  EXPECT_EQ(one.stats.overlapping_samples, two.stats.overlapping_samples);
  EXPECT_GE(one.stats.overlapping_samples, size_t(opt.width) * opt.height * opt.supersample);
  EXPECT_EQ(one.stats.covered_texels, two.stats.covered_texels);
}

// A band of rows (a tile of a tiled bake) holds exactly those rows of the whole image's
// G-buffer: the same samples, barycentrics, covered bits and UVs, exact and conservative, with
// bands that cut the rasterizer's own tiles anywhere; its texel statistics sum to the whole's.
TEST(Rasterize, ABandOfRowsIsThoseRowsOfTheWholeImage) {
  Model m = test::unit_square(40, 9);
  Model extra = test::unit_square(13, 4);  // overlapping: first-wins must hold in every band
  m.objects.push_back(extra.objects[0]);
  for (bool conservative : {false, true}) {
    RasterOptions opt;
    opt.width = 150, opt.height = 97, opt.supersample = 3, opt.conservative = conservative;
    const GBuffer whole = rasterize(m, opt);
    size_t covered = 0, overlapping = 0, conservative_samples = 0;
    for (auto [begin, end] : {std::pair{0, 13}, std::pair{13, 14}, std::pair{14, 70}, std::pair{70, 97}}) {
      SCOPED_TRACE("rows " + std::to_string(begin) + ".." + std::to_string(end));
      opt.row_begin = begin, opt.row_end = end;
      const GBuffer band = rasterize(m, opt);
      ASSERT_EQ(band.height, end - begin);
      ASSERT_EQ(band.first_row, begin);
      ASSERT_EQ(band.image_height, whole.height);
      const size_t row = size_t(whole.width) * whole.samples_per_texel, first = size_t(begin) * row;
      ASSERT_EQ(band.samples.size(), size_t(end - begin) * row);
      size_t differ = 0;
      for (size_t i = 0; i < band.samples.size(); ++i) {
        const TexelSample &a = band.samples[i], &b = whole.samples[first + i];
        differ += a.object != b.object || a.triangle != b.triangle || a.b1 != b.b1 || a.b2 != b.b2;
        const bool bit = band.covered_bits[i / 64] >> (i % 64) & 1;
        differ += bit != a.covered();
      }
      EXPECT_EQ(differ, 0u);
      EXPECT_EQ(band.sample_uv(7, 0, 2).x, whole.sample_uv(7, begin, 2).x);
      EXPECT_EQ(band.sample_uv(7, 0, 2).y, whole.sample_uv(7, begin, 2).y);
      EXPECT_EQ(band.image_texel(7, 0), whole.image_texel(7, begin));
      EXPECT_EQ(band.stats.triangles, whole.stats.triangles);
      covered += band.stats.covered_texels, overlapping += band.stats.overlapping_samples;
      conservative_samples += band.stats.conservative_samples;
    }
    EXPECT_EQ(covered, whole.stats.covered_texels);
    EXPECT_EQ(overlapping, whole.stats.overlapping_samples);
    EXPECT_EQ(conservative_samples, whole.stats.conservative_samples);
  }
  RasterOptions bad;
  bad.width = bad.height = 16;
  bad.row_begin = 10, bad.row_end = 17;
  EXPECT_THROW(rasterize(m, bad), Error);
}

TEST(Rasterize, DegenerateAndHugeTrianglesCoverNothingAndAreCounted) {
  std::vector<Vec2> p = {{0.1, 0.1}, {0.5, 0.5}, {0.9, 0.9},  // collinear
                         {0.2, 0.2}, {NAN, 0.3}, {0.4, 0.2},  // NaN
                         {0.0, 0.0}, {3.5, 0.0}, {0.0, 0.5},  // 3.5 periods wide
                         {0.3, 0.3}, {0.3, 0.3}, {0.6, 0.3}};  // repeated corner
  Model m = uv_model(p, {{0, 1, 2}, {3, 4, 5}, {6, 7, 8}, {9, 10, 11}});
  RasterOptions opt;
  opt.width = opt.height = 32;
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.triangles, 4u);
  EXPECT_EQ(g.stats.degenerate_uv, 3u);
  EXPECT_EQ(g.stats.too_large, 1u);
  EXPECT_EQ(g.stats.covered_texels, 0u);
  for (const TexelSample& s : g.samples) EXPECT_FALSE(s.covered());
}

TEST(Rasterize, ObjectsWithoutTheUvSetAreSkipped) {
  Model m = test::unit_square(4, 1);
  Object no_uv = m.objects[0];
  no_uv.uvs.clear();
  m.objects.insert(m.objects.begin(), no_uv);
  RasterOptions opt;
  opt.width = opt.height = 16;
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.triangles, m.objects[1].triangle_count());
  EXPECT_EQ(g.stats.covered_texels, 256u);
  for (const TexelSample& s : g.samples) EXPECT_EQ(s.object, 1u);
  opt.uv_set = 1;
  EXPECT_EQ(rasterize(m, opt).stats.covered_texels, 0u);
}

// Area of triangle p (texel units, y down) inside the square [x, x+1] x [y, y+1], by
// Sutherland-Hodgman clipping: an independent reference for the conservative test.
double clipped_area(std::vector<Vec2> poly, int x, int y) {
  auto clip = [&](auto inside, auto cut) {
    std::vector<Vec2> out;
    for (size_t i = 0; i < poly.size(); ++i) {
      Vec2 a = poly[i], b = poly[(i + 1) % poly.size()];
      if (inside(a)) out.push_back(a);
      if (inside(a) != inside(b)) out.push_back(cut(a, b));
    }
    poly = out;
  };
  auto at_x = [](double c) {
    return [c](Vec2 a, Vec2 b) { return Vec2{c, a.y + (b.y - a.y) * (c - a.x) / (b.x - a.x)}; };
  };
  auto at_y = [](double c) {
    return [c](Vec2 a, Vec2 b) { return Vec2{a.x + (b.x - a.x) * (c - a.y) / (b.y - a.y), c}; };
  };
  clip([&](Vec2 a) { return a.x >= x; }, at_x(x));
  clip([&](Vec2 a) { return a.x <= x + 1; }, at_x(x + 1));
  clip([&](Vec2 a) { return a.y >= y; }, at_y(y));
  clip([&](Vec2 a) { return a.y <= y + 1; }, at_y(y + 1));
  double area = 0;
  for (size_t i = 0; i < poly.size(); ++i) area += cross(poly[i], poly[(i + 1) % poly.size()]);
  return std::abs(area) / 2;
}

TEST(Rasterize, ConservativeCoversExactlyTheTexelsATriangleOverlaps) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(0.05, 0.95);
  const int w = 40, h = 30;
  for (int k = 0; k < 30; ++k) {
    // Dyadic corners (1/1024 texel) so the fixed-point snap is exact and the reference agrees.
    std::vector<Vec2> p;
    for (int c = 0; c < 3; ++c) p.push_back({std::round(d(rng) * w * 1024) / (w * 1024.0), std::round(d(rng) * h * 1024) / (h * 1024.0)});
    if (k % 3 == 0) p[1] = p[0] + Vec2{0.3 / w, 0.1 / h}, p[2] = p[0] + Vec2{0.1 / w, 0.4 / h};  // sub-texel
    RasterOptions opt;
    opt.width = w;
    opt.height = h;
    opt.supersample = k % 2 ? 1 : 4;
    opt.conservative = true;
    GBuffer g = rasterize(uv_model(p, {{0, 1, 2}}), opt);
    std::vector<Vec2> texel;
    for (Vec2 a : p) texel.push_back({a.x * w, (1 - a.y) * h});
    size_t expected = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const bool touched = clipped_area(texel, x, y) > 1e-9;
        expected += touched;
        EXPECT_EQ(g.coverage(x, y), touched ? 1.0f : 0.0f) << "triangle " << k << " texel " << x << "," << y;
      }
    EXPECT_EQ(g.stats.covered_texels, expected);
    EXPECT_GE(expected, 1u);
  }
}

TEST(Rasterize, ConservativeKeepsEveryExactSampleAndAddsOnlyTouchedOnes) {
  // Two objects of random triangles in a sub-square, so borders cut texels everywhere.
  Model m;
  for (Model& sq : random_squares(7, 2)) {
    for (Vec2& uv : sq.objects[0].uvs[0].values) uv = Vec2{0.13, 0.21} + uv * 0.6;
    m.objects.push_back(sq.objects[0]);
  }
  for (int n : {1, 5}) {
    RasterOptions opt;
    opt.width = 37;
    opt.height = 29;
    opt.supersample = n;
    GBuffer exact = rasterize(m, opt);
    opt.conservative = true;
    GBuffer cons = rasterize(m, opt);
    size_t added = 0;
    for (size_t i = 0; i < exact.samples.size(); ++i) {
      const TexelSample &e = exact.samples[i], &c = cons.samples[i];
      ASSERT_TRUE(c.covered() || !e.covered());
      if (e.covered()) {
        EXPECT_EQ(c.object, e.object);
        EXPECT_EQ(c.triangle, e.triangle);
        EXPECT_EQ(c.b1, e.b1);
        EXPECT_EQ(c.b2, e.b2);
      } else if (c.covered()) {
        ++added;
        // Nearest point of the triangle: barycentrics in [0, 1].
        EXPECT_GE(std::min({c.b0(), c.b1, c.b2}), -1e-6f);
        EXPECT_LE(std::max({c.b0(), c.b1, c.b2}), 1.0f + 1e-6f);
      }
    }
    EXPECT_GT(added, 0u);
    EXPECT_EQ(cons.stats.conservative_samples, added);
    EXPECT_EQ(cons.stats.overlapping_samples, exact.stats.overlapping_samples);
    EXPECT_GT(cons.stats.covered_texels, exact.stats.covered_texels);
  }
}

TEST(Rasterize, SubTexelTriangleIsCoveredOnlyInConservativeMode) {
  // A triangle a fifth of a texel wide, inside texel (3, 4) of 8x8 but away from its center.
  const double x = 3.1 / 8, y = 1.0 - 4.1 / 8;
  Model m = uv_model({{x, y}, {x + 0.2 / 8, y}, {x, y - 0.2 / 8}}, {{0, 1, 2}});
  RasterOptions opt;
  opt.width = opt.height = 8;
  EXPECT_EQ(rasterize(m, opt).stats.covered_texels, 0u);
  opt.conservative = true;
  GBuffer g = rasterize(m, opt);
  EXPECT_EQ(g.stats.covered_texels, 1u);
  ASSERT_TRUE(g.sample(3, 4, 0).covered());
  // The texel center (3.5, 4.5) is nearest the hypotenuse's midpoint: b1 = b2 = 1/2.
  EXPECT_NEAR(g.sample(3, 4, 0).b1, 0.5, 1e-6);
  EXPECT_NEAR(g.sample(3, 4, 0).b2, 0.5, 1e-6);
}

TEST(Rasterize, ConservativeIgnoresTexelsTouchedOnlyAlongTheirBorder) {
  // A triangle with its legs on texel borders owns no texel beyond them.
  Model m = uv_model({{0.25, 0.25}, {0.75, 0.25}, {0.25, 0.75}}, {{0, 1, 2}});
  RasterOptions opt;
  opt.width = opt.height = 8;
  opt.conservative = true;
  GBuffer g = rasterize(m, opt);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      // In raster terms (y down) the triangle is {x >= 2, y <= 6, (x - 2) + (6 - y) <= 4}; texel
      // (x, y) overlaps it iff x in [2, 5], y in [2, 5] and its corner (x, y + 1) is strictly inside.
      const bool inside = x >= 2 && y <= 5 && x <= 5 && y >= 2 && (x - 2) + (5 - y) <= 3;
      EXPECT_EQ(g.coverage(x, y), inside ? 1.0f : 0.0f) << x << "," << y;
    }
}

TEST(Rasterize, RejectsBadSizes) {
  for (auto [w, h, n] : {std::array<int, 3>{0, 8, 1}, {8, 16385, 1}, {-3, 8, 1}, {8, 8, 0}, {8, 8, 257}}) {
    RasterOptions opt;
    opt.width = w;
    opt.height = h;
    opt.supersample = n;
    EXPECT_THROW(rasterize(Model{}, opt), Error);
  }
}

TEST(Rasterize, ReportsProgressPerTileRowUpToOne) {
  RasterOptions opt;
  opt.width = 300;
  opt.height = 200;
  std::vector<double> seen;
  rasterize(test::unit_square(5, 1), opt, [&](std::string_view stage, double f) {
    EXPECT_EQ(stage, "rasterize");
    seen.push_back(f);
  });
  ASSERT_GE(seen.size(), 1u);
  EXPECT_LE(seen.size(), size_t(opt.height));
  EXPECT_GT(seen.front(), 0.0);
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_EQ(seen.back(), 1.0);
}

}  // namespace
}  // namespace kiln
