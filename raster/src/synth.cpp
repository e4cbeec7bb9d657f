// The seeded 2D generators of kiln/raster/synth.h: periodic fBm, Fourier synthesis and Gray-Scott
// reaction-diffusion. Every one is periodic by construction (wrapping lattice, whole-cycle
// frequencies, toroidal stencil), so the image tiles with no blending, and every pixel is a
// function of the seed and settings alone, so any thread count gives the same bytes.
#include "kiln/raster/synth.h"
#include "synth_util.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <unsupported/Eigen/FFT>

#include "kiln/mesh/error.h"
#include "kiln/raster/noise.h"

namespace kiln {

namespace {

constexpr int kMaxSynthSize = 16384;

void check_size(const char* generator, int size) {
  if (size < 1 || size > kMaxSynthSize)
    throw Error(std::string(generator) + ": size " + std::to_string(size) + " is outside 1.." +
                std::to_string(kMaxSynthSize));
}

// Numbers in metadata: shortest round-trip-safe text, the same on every run.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

void record(SynthInfo* info, const std::string& key, const std::string& value) {
  if (info) info->metadata.emplace_back(key, value);
}

double hash_unit(uint32_t seed, uint64_t index) { return detail::hash_unit(seed, index, 0xbf58476d1ce4e5b9ULL); }
using detail::for_rows;

// (v - lo) / (hi - lo) over the image; a constant image becomes 0. min and max are exact in any
// order, so this is deterministic.
void normalize_to_unit(Image& image, double* lo_out, double* hi_out) {
  const auto [lo, hi] = std::minmax_element(image.pixels.begin(), image.pixels.end());
  const float a = *lo, b = *hi;
  *lo_out = a, *hi_out = b;
  const float scale = b > a ? 1.0f / (b - a) : 0.0f;
  for (float& v : image.pixels) v = (v - a) * scale;
}

}  // namespace

Image synthesize_perlin(const PerlinSynthSettings& s, SynthInfo* info) {
  check_size("perlin", s.size);
  if (s.octaves < 1 || s.octaves > 16) throw Error("perlin: octaves " + std::to_string(s.octaves) + " is outside 1..16");
  if (s.frequency < 1 || s.frequency > 256)
    throw Error("perlin: frequency " + std::to_string(s.frequency) + " is outside 1..256 (whole cycles across the image)");
  // Octave k has frequency F 2^k cycles across the image and a lattice of that period. Octaves
  // whose wavelength is under 2 pixels would alias, and periods over 256 exceed the permutation:
  // both end the sum (at least the first octave is kept).
  int octaves = 1;
  while (octaves < s.octaves && (int64_t(s.frequency) << octaves) <= 256 &&
         double(s.size) / double(int64_t(s.frequency) << octaves) >= 2.0)
    ++octaves;
  const int n = s.size;
  Image image(n, n, 1);
  for_rows(n, [&](int y) {
    for (int x = 0; x < n; ++x) {
      double sum = 0, norm = 0, amp = 1;
      for (int k = 0; k < octaves; ++k) {
        const int period = s.frequency << k;
        // Each octave in its own z slice of the seed's lattice (non-integer, so its gradients
        // matter), so octaves are uncorrelated; x and y span exactly `period` cells: it wraps.
        const Vec3 p{(x + 0.5) / n * period, (y + 0.5) / n * period, 0.371 + 1.618 * k};
        sum += amp * gradient_noise(p, s.seed, period);
        norm += amp;
        amp *= 0.5;
      }
      *image.at(x, y) = float(0.5 + 0.5 * sum / norm);
    }
  });
  record(info, "generator", "perlin");
  record(info, "frequency", std::to_string(s.frequency));
  record(info, "octaves", std::to_string(octaves));
  record(info, "seed", std::to_string(s.seed));
  record(info, "mapping", "0.5 + 0.5 * sum_k 2^-k n(F 2^k p) / sum_k 2^-k");
  return image;
}

namespace {

// The signed frequency of FFT index i of n (0, 1, ..., n/2, -(n/2 - 1), ..., -1).
int signed_frequency(int i, int n) { return i <= n / 2 ? i : i - n; }

// The spectrum of Fourier synthesis: |F(k)| = |k|^(-beta/2) (so the power |F|^2 falls as
// 1/|k|^beta), DC 0, a random phase per frequency pair with F(-k) = conj F(k) so the inverse
// transform is real. Frequencies that are their own negative (0 or n/2 on each axis) get a real
// value of random sign.
std::vector<std::complex<double>> power_law_spectrum(int n, double beta, uint32_t seed) {
  std::vector<std::complex<double>> spectrum(size_t(n) * n);
  for_rows(n, [&](int y) {
    for (int x = 0; x < n; ++x) {
      const int fx = signed_frequency(x, n), fy = signed_frequency(y, n);
      if (fx == 0 && fy == 0) continue;
      const double amplitude = std::pow(double(fx) * fx + double(fy) * fy, -beta / 4);
      const size_t index = size_t(y) * n + x;
      const size_t mirror = size_t((n - y) % n) * n + size_t((n - x) % n);
      const double u = hash_unit(seed, std::min(index, mirror));
      if (index == mirror) {
        spectrum[index] = u < 0.5 ? amplitude : -amplitude;
      } else {
        const double phase = 2 * M_PI * u * (index < mirror ? 1 : -1);
        spectrum[index] = std::polar(amplitude, phase);
      }
    }
  });
  return spectrum;
}

// In-place inverse 2D DFT of a row-major n x n array: every row, then every column, with Eigen's
// FFT (kissfft), one plan per task. Each row and column is transformed alone, so the result does
// not depend on how tasks are split.
void inverse_fft_2d(std::vector<std::complex<double>>& data, int n) {
  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& r) {
    Eigen::FFT<double> fft;
    std::vector<std::complex<double>> in(n), out(n);
    for (int y = r.begin(); y < r.end(); ++y) {
      std::copy_n(data.begin() + size_t(y) * n, n, in.begin());
      fft.inv(out, in);
      std::copy_n(out.begin(), n, data.begin() + size_t(y) * n);
    }
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, n), [&](const tbb::blocked_range<int>& r) {
    Eigen::FFT<double> fft;
    std::vector<std::complex<double>> in(n), out(n);
    for (int x = r.begin(); x < r.end(); ++x) {
      for (int y = 0; y < n; ++y) in[y] = data[size_t(y) * n + x];
      fft.inv(out, in);
      for (int y = 0; y < n; ++y) data[size_t(y) * n + x] = out[y];
    }
  });
}

}  // namespace

Image synthesize_fourier(const FourierSynthSettings& s, SynthInfo* info) {
  check_size("fourier", s.size);
  if (!std::isfinite(s.beta) || s.beta < 0 || s.beta > 8)
    throw Error("fourier: beta " + number(s.beta) + " is outside 0..8");
  const int n = s.size;
  std::vector<std::complex<double>> field = power_law_spectrum(n, s.beta, s.seed);
  inverse_fft_2d(field, n);
  Image image(n, n, 1);
  for (size_t i = 0; i < field.size(); ++i) image.pixels[i] = float(field[i].real());
  double lo = 0, hi = 0;
  normalize_to_unit(image, &lo, &hi);
  record(info, "generator", "fourier");
  record(info, "beta", number(s.beta));
  record(info, "seed", std::to_string(s.seed));
  record(info, "spectrum", "power 1/f^beta, random phases, DC 0");
  record(info, "mapping", "(v - " + number(lo) + ") / (" + number(hi) + " - " + number(lo) + ")");
  return image;
}

namespace {

// Gray-Scott on a grid of spacing h = 1 pixel. D_v is fixed and D_u = ratio * D_v; 0.1 px^2 per
// unit time and ratio 2 is Pearson's (1993) setting (2e-5 and 1e-5 on a 256-cell grid of side 2.5).
constexpr double kDiffusionV = 0.1;
// Explicit Euler with the 5-point Laplacian is stable for diffusion when dt <= h^2 / (4 D_max)
// (von Neumann: the stencil's eigenvalues reach -8 D / h^2, and |1 + dt lambda| <= 1 needs
// dt <= h^2 / (4 D)). Taking 0.8 of it leaves room for the reaction terms, whose Jacobian
// entries (-v^2 - F, 2uv - F - k, ...) are below 1 for u, v in [0, 1]: dt * |lambda| stays < 2.
constexpr double kSafety = 0.8;

struct GrayScottFields {
  int n = 0;
  std::vector<float> u, v;
};

// u = 1, v = 0, with squares of u = 0.5, v = 0.25 (Pearson's perturbation) at seeded places,
// one per 32 x 32 pixels, wrapping across the edges, and +-1 % seeded noise everywhere.
GrayScottFields initial_fields(int n, uint32_t seed) {
  GrayScottFields f{n, std::vector<float>(size_t(n) * n, 1.0f), std::vector<float>(size_t(n) * n, 0.0f)};
  const int squares = std::max(1, (n / 32) * (n / 32));
  const int side = std::max(2, std::min(10, n / 8));
  for (int i = 0; i < squares; ++i) {
    const int cx = int(hash_unit(seed, 2 * uint64_t(i)) * n), cy = int(hash_unit(seed, 2 * uint64_t(i) + 1) * n);
    for (int dy = 0; dy < side; ++dy)
      for (int dx = 0; dx < side; ++dx) {
        const size_t k = size_t((cy + dy) % n) * n + size_t((cx + dx) % n);
        f.u[k] = 0.5f, f.v[k] = 0.25f;
      }
  }
  const uint32_t noise_seed = seed ^ 0x68e31da4U;
  for (size_t k = 0; k < f.u.size(); ++k) {
    f.u[k] += float(0.02 * (hash_unit(noise_seed, 2 * k) - 0.5));
    f.v[k] += float(0.02 * (hash_unit(noise_seed, 2 * k + 1) - 0.5));
  }
  return f;
}

// One explicit Euler step from `f` into `next`, every row on its own (periodic neighbours). The
// interior of a row is a loop of its own so the compiler vectorizes it.
void gray_scott_step(const GrayScottFields& f, GrayScottFields& next, float du, float dv, float feed, float kill, float dt) {
  const int n = f.n;
  for_rows(n, [&](int y) {
    const size_t row = size_t(y) * n, up = size_t((y + n - 1) % n) * n, down = size_t((y + 1) % n) * n;
    const float *u = f.u.data() + row, *v = f.v.data() + row;
    const float *u_up = f.u.data() + up, *v_up = f.v.data() + up, *u_down = f.u.data() + down, *v_down = f.v.data() + down;
    float *u_next = next.u.data() + row, *v_next = next.v.data() + row;
    auto cell = [&](int x, int left, int right) {
      const float lap_u = u[left] + u[right] + u_up[x] + u_down[x] - 4 * u[x];
      const float lap_v = v[left] + v[right] + v_up[x] + v_down[x] - 4 * v[x];
      const float uvv = u[x] * v[x] * v[x];
      u_next[x] = u[x] + dt * (du * lap_u - uvv + feed * (1 - u[x]));
      const float vn = v[x] + dt * (dv * lap_v + uvv - (feed + kill) * v[x]);
      // Where v dies out it decays geometrically into denormals, which cost ~100x per operation
      // on x86; below 1e-20 it is 0 for any pattern.
      v_next[x] = vn < 1e-20f ? 0.0f : vn;
    };
    if (n == 1) return cell(0, 0, 0);
    cell(0, n - 1, 1);
    for (int x = 1; x < n - 1; ++x) cell(x, x - 1, x + 1);
    cell(n - 1, n - 2, 0);
  });
}

}  // namespace

Image synthesize_reaction_diffusion(const ReactionDiffusionSettings& s, SynthInfo* info) {
  check_size("reaction-diffusion", s.size);
  if (!(s.feed > 0 && s.feed <= 0.2)) throw Error("reaction-diffusion: feed " + number(s.feed) + " is outside (0, 0.2]");
  if (!(s.kill > 0 && s.kill <= 0.2)) throw Error("reaction-diffusion: kill " + number(s.kill) + " is outside (0, 0.2]");
  if (!(s.diffusion_ratio >= 0.1 && s.diffusion_ratio <= 10))
    throw Error("reaction-diffusion: diffusion ratio " + number(s.diffusion_ratio) + " is outside 0.1..10");
  if (s.steps < 0 || s.steps > 1000000) throw Error("reaction-diffusion: steps " + std::to_string(s.steps) + " is outside 0..1000000");
  const double du = kDiffusionV * s.diffusion_ratio, dv = kDiffusionV;
  const double bound = 1.0 / (4 * std::max(du, dv));  // h = 1
  const double dt = kSafety * bound;
  GrayScottFields f = initial_fields(s.size, s.seed), next = f;
  for (int step = 0; step < s.steps; ++step) {
    gray_scott_step(f, next, float(du), float(dv), float(s.feed), float(s.kill), float(dt));
    std::swap(f, next);
  }
  Image image(s.size, s.size, 1);
  std::copy(f.v.begin(), f.v.end(), image.pixels.begin());
  double lo = 0, hi = 0;
  normalize_to_unit(image, &lo, &hi);
  record(info, "generator", "reaction-diffusion");
  record(info, "feed", number(s.feed));
  record(info, "kill", number(s.kill));
  record(info, "diffusion_u", number(du));
  record(info, "diffusion_v", number(dv));
  record(info, "grid_spacing", "1");
  record(info, "time_step", number(dt));
  record(info, "stability_bound", number(bound));  // h^2 / (4 max(D_u, D_v)), 5-point Laplacian
  record(info, "steps", std::to_string(s.steps));
  record(info, "seed", std::to_string(s.seed));
  record(info, "v_min", number(lo));
  record(info, "v_max", number(hi));
  record(info, "mapping", "(v - v_min) / (v_max - v_min)");
  return image;
}

}  // namespace kiln
