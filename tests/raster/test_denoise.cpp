// The edge-aware à-trous filter (kiln/raster/denoise.h) on guides whose answers are known: noise
// on a plane goes down and the mean stays; a crease, a chart packed beside another but
// elsewhere in 3D, a shadow edge and uncovered texels all keep the filter from mixing.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/denoise.h"

namespace kiln {
namespace {

constexpr int kSize = 64;

// A plane z = 0, one texel per world unit, one object; normals +z.
DenoiseGuide plane() {
  DenoiseGuide g;
  g.width = g.height = kSize;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      g.position.push_back({double(x), double(y), 0});
      g.normal.push_back({0, 0, 1});
      g.object.push_back(0);
    }
  return g;
}

// Gaussian noise of standard deviation sigma on `signal`, deterministic.
std::vector<float> noisy(const std::vector<float>& signal, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0, sigma);
  std::vector<float> out = signal;
  for (float& v : out) v += float(n(rng));
  return out;
}

double rms(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  return std::sqrt(s / double(a.size()));
}

TEST(Denoise, NoiseOnAPlaneDropsAndTheMeanStays) {
  DenoiseGuide g = plane();
  std::vector<float> truth(size_t(kSize) * kSize, 1.0f), in = noisy(truth, 0.1, 1);
  g.variance.assign(truth.size(), 0.01f);
  std::vector<float> out = denoise(in, 1, in, g);
  EXPECT_LT(rms(out, truth), rms(in, truth) / 5);  // measured: 0.100 -> 0.004
  double mean = 0;
  for (float v : out) mean += v;
  EXPECT_NEAR(mean / double(out.size()), 1.0, 2e-3);
}

TEST(Denoise, ACreaseStopsTheFilter) {
  // Left half faces +z with value 1, right half faces +x with value 0: the normal weight
  // (n.n' = 0 across) keeps each side its own, right up to the crease.
  DenoiseGuide g = plane();
  std::vector<float> truth(size_t(kSize) * kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const size_t i = size_t(y) * kSize + x;
      truth[i] = x < kSize / 2 ? 1.0f : 0.0f;
      if (x >= kSize / 2) g.normal[i] = {1, 0, 0};
    }
  std::vector<float> in = noisy(truth, 0.05, 2);
  std::vector<float> out = denoise(in, 1, in, g);  // no value term: the normals alone
  for (int y = 0; y < kSize; ++y)
    for (int x : {kSize / 2 - 1, kSize / 2}) {
      const size_t i = size_t(y) * kSize + x;
      EXPECT_NEAR(out[i], truth[i], 0.06) << x << "," << y;
    }
  EXPECT_LT(rms(out, truth), rms(in, truth) / 3);
}

TEST(Denoise, AChartPackedBesideAnotherButElsewhereIn3DDoesNotMixIn) {
  // The right half is the same object's other chart, 100 units away on the surface.
  DenoiseGuide g = plane();
  std::vector<float> truth(size_t(kSize) * kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      const size_t i = size_t(y) * kSize + x;
      truth[i] = x < kSize / 2 ? 2.0f : 0.5f;
      if (x >= kSize / 2) g.position[i].z = 100;
    }
  std::vector<float> out = denoise(truth, 1, truth, g);
  for (size_t i = 0; i < truth.size(); ++i) EXPECT_NEAR(out[i], truth[i], 1e-5) << i;
}

TEST(Denoise, AShadowEdgeStopsTheValueWeight) {
  // One plane, one normal, a step from 1 to 0.2 with noise of 0.02: the value term (4 sigma of
  // the difference) keeps the step sharp.
  DenoiseGuide g = plane();
  std::vector<float> truth(size_t(kSize) * kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) truth[size_t(y) * kSize + x] = x < kSize / 2 ? 1.0f : 0.2f;
  std::vector<float> in = noisy(truth, 0.02, 3);
  g.variance.assign(truth.size(), 0.0004f);
  std::vector<float> out = denoise(in, 1, in, g);
  for (int y = 0; y < kSize; ++y)
    for (int x : {kSize / 2 - 1, kSize / 2}) {
      const size_t i = size_t(y) * kSize + x;
      EXPECT_NEAR(out[i], truth[i], 0.04) << x << "," << y;
    }
  EXPECT_LT(rms(out, truth), rms(in, truth) / 2);
}

TEST(Denoise, UncoveredTexelsAreCopiedAndNeverNeighbours) {
  DenoiseGuide g = plane();
  std::vector<float> in(size_t(kSize) * kSize, 1.0f);
  for (int y = 0; y < kSize; y += 3)
    for (int x = 0; x < kSize; ++x) {
      const size_t i = size_t(y) * kSize + x;
      g.object[i] = -1;
      in[i] = 1e9f;
    }
  std::vector<float> out = denoise(in, 1, in, g);
  for (size_t i = 0; i < in.size(); ++i) EXPECT_EQ(out[i], g.object[i] < 0 ? 1e9f : 1.0f) << i;
}

TEST(Denoise, ChannelsShareTheWeightsOfTheLuminance) {
  DenoiseGuide g = plane();
  std::vector<float> lum = noisy(std::vector<float>(size_t(kSize) * kSize, 1.0f), 0.1, 4);
  std::vector<float> two(lum.size() * 2);
  for (size_t i = 0; i < lum.size(); ++i) two[2 * i] = lum[i], two[2 * i + 1] = 3 * lum[i];
  std::vector<float> one = denoise(lum, 1, lum, g), both = denoise(two, 2, lum, g);
  for (size_t i = 0; i < lum.size(); ++i) {
    EXPECT_NEAR(both[2 * i], one[i], 1e-6);
    EXPECT_NEAR(both[2 * i + 1], 3 * one[i], 3e-6);
  }
}

TEST(Denoise, SignalsFilteredTogetherAreEachFilteredAlone) {
  // A map and its two halves in one pass, the guide's weights shared: bit for bit what three
  // calls give, with and without value weights and for several channels.
  DenoiseGuide g = plane();
  const size_t n = size_t(kSize) * kSize;
  std::vector<float> a = noisy(std::vector<float>(n, 1.0f), 0.1, 5), b = noisy(std::vector<float>(n, 1.0f), 0.2, 6);
  std::vector<float> two(2 * n), var(n, 0.01f), none;
  for (size_t i = 0; i < n; ++i) two[2 * i] = a[i], two[2 * i + 1] = b[i];
  std::vector<std::vector<float>> d = denoise_signals({{&a, 1, &a, &var}, {&two, 2, &b, &var}, {&b, 1, &b, &none}}, g);
  ASSERT_EQ(d.size(), 3u);
  DenoiseGuide valued = g;
  valued.variance = var;
  EXPECT_EQ(d[0], denoise(a, 1, a, valued));
  EXPECT_EQ(d[1], denoise(two, 2, b, valued));
  EXPECT_EQ(d[2], denoise(b, 1, b, g));
}

TEST(Denoise, FarFromTheOriginFiltersAsAtIt) {
  // Positions millions of units from the origin, where floats are 0.25 apart, with texels 1 and
  // 1e-3 units apart: the filter works on offsets from the guide's centre, so the far copy
  // filters as the near one (taken as raw floats, it fails).
  for (double texel : {1.0, 1e-3}) {
    DenoiseGuide near = plane(), far = plane();
    for (size_t i = 0; i < near.position.size(); ++i) {
      near.position[i] = near.position[i] * texel;
      far.position[i] = near.position[i] + Vec3{1e6, -2e6, 3e6};
    }
    std::vector<float> in = noisy(std::vector<float>(near.position.size(), 1.0f), 0.1, 7);
    std::vector<float> a = denoise(in, 1, in, near), b = denoise(in, 1, in, far);
    EXPECT_LT(rms(a, b), 1e-4) << texel;
    EXPECT_LT(rms(b, std::vector<float>(in.size(), 1.0f)), rms(in, std::vector<float>(in.size(), 1.0f)) / 5) << texel;
  }
}

// A plane 64 units wide cut at x = 32 into two charts packed far apart in a 160-texel-wide
// texture (columns 0..31 and 120..151): on the surface column 31 meets column 120, in the
// texture they are 89 texels apart, beyond the widest level's reach (2 x 16).
DenoiseGuide seam_plane() {
  DenoiseGuide g;
  g.width = 160, g.height = kSize;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < g.width; ++x) {
      const bool a = x < 32, b = x >= 120 && x < 152;
      g.position.push_back({a ? double(x) : b ? double(x - 88) : 0.0, double(y), 0});
      g.normal.push_back({0, 0, 1});
      g.object.push_back(a || b ? 0 : -1);
    }
  return g;
}

TEST(Denoise, TexelsAcrossAUvSeamFilterTogether) {
  // Chart A holds 0, chart B 1 (no value weight): with seams, A's seam column takes some of
  // B's value, as its neighbours on the surface; without, none reaches it.
  DenoiseGuide g = seam_plane();
  std::vector<float> v(g.object.size(), 0.0f);
  for (size_t i = 0; i < v.size(); ++i)
    if (i % 160 >= 120) v[i] = 1.0f;
  DenoiseOptions with, without;
  without.seams = false;
  std::vector<float> a = denoise(v, 1, v, g, with), b = denoise(v, 1, v, g, without);
  for (int y = 8; y < kSize - 8; ++y) {
    EXPECT_GT(a[size_t(y) * 160 + 31], 0.05f) << y;
    EXPECT_LT(a[size_t(y) * 160 + 120], 0.95f) << y;
    EXPECT_EQ(b[size_t(y) * 160 + 31], 0.0f) << y;
    EXPECT_EQ(a[size_t(y) * 160 + 16], 0.0f) << y;  // far from the seam, as without
  }
}

TEST(Denoise, ASeamsBorderIsLessNoisyWithItsPartners) {
  // Three levels, as AO filters: the two border columns each side of the seam.
  DenoiseGuide g = seam_plane();
  const size_t n = g.object.size();
  std::vector<float> in = noisy(std::vector<float>(n, 1.0f), 0.1, 8);
  g.variance.assign(n, 0.01f);
  DenoiseOptions with, without;
  with.levels = without.levels = 3;
  without.seams = false;
  std::vector<float> a = denoise(in, 1, in, g, with), b = denoise(in, 1, in, g, without);
  double ea = 0, eb = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x : {30, 31, 120, 121}) {
      const size_t i = size_t(y) * 160 + x;
      ea += (a[i] - 1.0) * (a[i] - 1.0), eb += (b[i] - 1.0) * (b[i] - 1.0);
    }
  EXPECT_LT(ea, 0.95 * eb);  // measured: 0.0477 against 0.0522
}

TEST(Denoise, SizesThatDisagreeThrow) {
  DenoiseGuide g = plane();
  std::vector<float> v(10, 0.0f);
  EXPECT_THROW(denoise(v, 1, v, g), Error);
  std::vector<float> ok(size_t(kSize) * kSize, 0.0f);
  g.variance.assign(3, 0.0f);
  EXPECT_THROW(denoise(ok, 1, ok, g), Error);
  std::vector<float> short_variance(5, 0.0f);
  EXPECT_THROW(denoise_signals({{&ok, 1, &ok, &short_variance}}, plane()), Error);
  EXPECT_THROW(denoise_signals({{&ok, 2, &ok, nullptr}}, plane()), Error);
}

}  // namespace
}  // namespace kiln
