// kiln synth's generators (kiln/raster/synth.h): every one tiles, Fourier synthesis has the power
// spectrum it was asked for, Gray-Scott forms patterns within its stability bound, and all are
// deterministic for a seed and any thread count.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <map>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/raster/noise.h"
#include "kiln/raster/synth.h"

namespace kiln {
namespace {

// Mean |I(x+1, y) - I(x, y)| over y for each column pair x = 0..w-1, the last pair (w-1, 0)
// across the wrap; along y for `rows`.
std::vector<double> neighbour_differences(const Image& im, bool rows) {
  const int n = rows ? im.height : im.width, m = rows ? im.width : im.height;
  std::vector<double> d(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    for (int k = 0; k < m; ++k)
      d[i] += std::abs(rows ? *im.at(k, j) - *im.at(k, i) : *im.at(j, k) - *im.at(i, k));
    d[i] /= m;
  }
  return d;
}

// How the wrap's difference compares with the interior's: its rank among the interior column
// (row) pairs' mean differences, as a fraction. A texture that tiles is stationary across the
// wrap, so the wrap pair is one more draw of the same distribution and lands inside it; a seam
// lands above every interior pair.
struct WrapFigures {
  double wrap = 0, interior_mean = 0, interior_max = 0;
};
WrapFigures wrap_figures(const Image& im, bool rows) {
  const std::vector<double> d = neighbour_differences(im, rows);
  WrapFigures f;
  f.wrap = d.back();
  for (size_t i = 0; i + 1 < d.size(); ++i) f.interior_mean += d[i], f.interior_max = std::max(f.interior_max, d[i]);
  f.interior_mean /= double(d.size() - 1);
  return f;
}

void expect_tiles(const Image& im, const std::string& what) {
  for (bool rows : {false, true}) {
    const WrapFigures f = wrap_figures(im, rows);
    SCOPED_TRACE(what + (rows ? " (last row vs first)" : " (last column vs first)"));
    ASSERT_GT(f.interior_mean, 1e-4) << "a flat image says nothing about tiling";
    EXPECT_LE(f.wrap, f.interior_max);
    EXPECT_NEAR(f.wrap / f.interior_mean, 1.0, 0.5);
  }
}

// The top-left quarter of a texture twice the size: not periodic (its wrap joins pixels half the
// big texture apart), the control that the tiling measure sees a seam.
Image top_left_quarter(const Image& big) {
  Image q(big.width / 2, big.height / 2, 1);
  for (int y = 0; y < q.height; ++y)
    for (int x = 0; x < q.width; ++x) *q.at(x, y) = *big.at(x, y);
  return q;
}

void expect_seam(const Image& im, const std::string& what) {
  for (bool rows : {false, true}) {
    const WrapFigures f = wrap_figures(im, rows);
    SCOPED_TRACE(what + (rows ? " rows" : " columns"));
    EXPECT_GT(f.wrap, f.interior_max);
    EXPECT_GT(f.wrap / f.interior_mean, 2.0);
  }
}

PerlinSynthSettings perlin(int size, uint32_t seed) {
  PerlinSynthSettings s;
  s.size = size, s.seed = seed, s.octaves = 5, s.frequency = 4;
  return s;
}
FourierSynthSettings fourier(int size, double beta, uint32_t seed) {
  FourierSynthSettings s;
  s.size = size, s.beta = beta, s.seed = seed;
  return s;
}
ReactionDiffusionSettings gray_scott(int size, double feed, double kill, int steps, uint32_t seed) {
  ReactionDiffusionSettings s;
  s.size = size, s.feed = feed, s.kill = kill, s.steps = steps, s.seed = seed;
  return s;
}

std::map<std::string, std::string> as_map(const SynthInfo& info) {
  return {info.metadata.begin(), info.metadata.end()};
}

TEST(GradientNoise, WrapsWithItsPeriod) {
  for (int period : {1, 3, 4, 17, 256})
    for (double x : {0.13, 1.5, 2.77})
      for (double y : {0.21, 0.9}) {
        const Vec3 p{x, y, 0.4};
        EXPECT_NEAR(gradient_noise(p, 7, period), gradient_noise(p + Vec3{double(period), 0, 0}, 7, period), 1e-12);
        EXPECT_NEAR(gradient_noise(p, 7, period), gradient_noise(p + Vec3{0, -double(period), 0}, 7, period), 1e-12);
      }
  // Not periodic at another period: the lattice repeats every 256 cells by default, not every 4.
  EXPECT_NE(gradient_noise({0.3, 0.6, 0.4}, 7), gradient_noise({4.3, 0.6, 0.4}, 7));
  EXPECT_THROW(gradient_noise({0, 0, 0}, 1, 0), Error);
  EXPECT_THROW(gradient_noise({0, 0, 0}, 1, 257), Error);
}

TEST(Synth, PerlinTiles) {
  expect_tiles(synthesize_perlin(perlin(128, 1)), "perlin");
  expect_tiles(synthesize_perlin(perlin(96, 2)), "perlin 96");
  expect_seam(top_left_quarter(synthesize_perlin(perlin(256, 1))), "perlin quarter");
}

TEST(Synth, PerlinDropsOctavesFinerThanTwoPixels) {
  SynthInfo info;
  PerlinSynthSettings s = perlin(64, 1);
  s.octaves = 8, s.frequency = 4;  // 4, 8, 16, 32 cycles fit in 64 pixels; 64 would be 1 px a cycle
  synthesize_perlin(s, &info);
  EXPECT_EQ(as_map(info)["octaves"], "4");
}

TEST(Synth, FourierTiles) {
  for (double beta : {1.0, 2.0, 3.0}) {
    expect_tiles(synthesize_fourier(fourier(128, beta, 3)), "fourier beta " + std::to_string(beta));
    // The control needs a smooth field: at beta 1 the finest frequencies dominate the
    // neighbour differences and a cut is barely larger than them.
    if (beta >= 2) expect_seam(top_left_quarter(synthesize_fourier(fourier(256, beta, 3))), "fourier quarter " + std::to_string(beta));
  }
}

// The 2D DFT power |F(k)|^2 radially averaged over rings round(|k|) = 1..n/2, by a direct
// separable DFT (the test's own, independent of the FFT under test).
std::vector<double> radial_power(const Image& im) {
  const int n = im.width;
  std::vector<std::complex<double>> rows(size_t(n) * n), full(size_t(n) * n);
  auto dft = [n](const std::function<double(int)>& re, const std::function<std::complex<double>(int)>& c, int k,
                 bool complex_in) {
    std::complex<double> s = 0;
    for (int x = 0; x < n; ++x) {
      const std::complex<double> w = std::polar(1.0, -2 * M_PI * double(k) * x / n);
      s += (complex_in ? c(x) : std::complex<double>(re(x))) * w;
    }
    return s;
  };
  for (int y = 0; y < n; ++y)
    for (int k = 0; k < n; ++k)
      rows[size_t(y) * n + k] = dft([&](int x) { return double(*im.at(x, y)); }, nullptr, k, false);
  for (int kx = 0; kx < n; ++kx)
    for (int ky = 0; ky < n; ++ky)
      full[size_t(ky) * n + kx] = dft(nullptr, [&](int y) { return rows[size_t(y) * n + kx]; }, ky, true);
  std::vector<double> sum(n / 2 + 1, 0.0), count(n / 2 + 1, 0.0);
  for (int ky = 0; ky < n; ++ky)
    for (int kx = 0; kx < n; ++kx) {
      const int fx = kx <= n / 2 ? kx : kx - n, fy = ky <= n / 2 ? ky : ky - n;
      const int ring = int(std::lround(std::sqrt(double(fx) * fx + double(fy) * fy)));
      if (ring < 1 || ring > n / 2) continue;
      sum[ring] += std::norm(full[size_t(ky) * n + kx]);
      count[ring] += 1;
    }
  for (int r = 1; r <= n / 2; ++r) sum[r] /= count[r];
  return sum;
}

// Least-squares slope of log P against log f over rings 2..n/2.
double spectrum_slope(const std::vector<double>& power) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
  for (size_t r = 2; r < power.size(); ++r) {
    const double x = std::log(double(r)), y = std::log(power[r]);
    sx += x, sy += y, sxx += x * x, sxy += x * y, m += 1;
  }
  return (m * sxy - sx * sy) / (m * sxx - sx * sx);
}

TEST(Synth, FourierPowerSpectrumFallsAsOneOverFToTheBeta) {
  for (double beta : {0.5, 1.0, 2.0, 3.0}) {
    const double slope = spectrum_slope(radial_power(synthesize_fourier(fourier(64, beta, 11))));
    EXPECT_NEAR(slope, -beta, 0.1) << "beta " << beta;
  }
  // The measure itself: white noise (beta 0) is flat.
  EXPECT_NEAR(spectrum_slope(radial_power(synthesize_fourier(fourier(64, 0.0, 11)))), 0.0, 0.1);
}

TEST(Synth, FourierIsNormalizedToTheUnitRange) {
  const Image im = synthesize_fourier(fourier(64, 2.0, 5));
  const auto [lo, hi] = std::minmax_element(im.pixels.begin(), im.pixels.end());
  EXPECT_EQ(*lo, 0.0f);
  EXPECT_EQ(*hi, 1.0f);
}

TEST(Synth, ReactionDiffusionTilesFormsAPatternAndStatesItsStableStep) {
  SynthInfo info;
  const Image im = synthesize_reaction_diffusion(gray_scott(96, 0.037, 0.06, 6000, 2), &info);
  expect_tiles(im, "gray-scott");
  // A pattern, not a uniform state: the values span the unit range (normalized) with a spread.
  double mean = 0, dev = 0;
  for (float v : im.pixels) mean += v;
  mean /= double(im.pixels.size());
  for (float v : im.pixels) dev += std::abs(v - mean);
  dev /= double(im.pixels.size());
  EXPECT_GT(dev, 0.15);
  // The explicit step and the 5-point stencil's bound h^2 / (4 max D) it stays below.
  auto m = as_map(info);
  EXPECT_EQ(m["steps"], "6000");
  const double dt = std::stod(m["time_step"]), bound = std::stod(m["stability_bound"]);
  EXPECT_NEAR(bound, 1.0 / (4 * std::stod(m["diffusion_u"])), 1e-9);
  EXPECT_LE(dt, bound);
}

TEST(Synth, SameSeedSameBytesForAnyThreadCountAnotherSeedAnotherTexture) {
  const std::vector<std::pair<std::string, std::function<Image(uint32_t)>>> generators{
      {"perlin", [](uint32_t seed) { return synthesize_perlin(perlin(64, seed)); }},
      {"fourier", [](uint32_t seed) { return synthesize_fourier(fourier(64, 2.0, seed)); }},
      {"reaction-diffusion", [](uint32_t seed) { return synthesize_reaction_diffusion(gray_scott(48, 0.037, 0.06, 1500, seed)); }},
  };
  for (const auto& [name, run] : generators) {
    SCOPED_TRACE(name);
    Image one;
    {
      tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
      one = run(7);
    }
    const Image many = run(7);
    EXPECT_TRUE(one.pixels == many.pixels);
    EXPECT_FALSE(run(8).pixels == many.pixels);
  }
}

TEST(Synth, BadSettingsAreRefused) {
  EXPECT_THROW(synthesize_perlin(perlin(0, 1)), Error);
  EXPECT_THROW(synthesize_fourier(fourier(64, -1.0, 1)), Error);
  EXPECT_THROW(synthesize_reaction_diffusion(gray_scott(32, -0.1, 0.06, 10, 1)), Error);
  ReactionDiffusionSettings unstable = gray_scott(32, 0.037, 0.06, 10, 1);
  unstable.diffusion_ratio = 0;
  EXPECT_THROW(synthesize_reaction_diffusion(unstable), Error);
}

}  // namespace
}  // namespace kiln
