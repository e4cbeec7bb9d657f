// Solid textures (kiln/bake/solid.h). Implemented here from Perlin 1985 and Worley 1996: no library
// Debian packages offers these seeded, thread-safe patterns. The noise itself is raster's
// (kiln/raster/noise.h), shared with kiln synth.
#include "kiln/bake/solid.h"

#include <algorithm>
#include <cmath>

#include "kiln/mesh/error.h"
#include "sampling.h"

namespace kiln {

SolidPattern parse_solid_pattern(const std::string& n) {
  if (n == "noise") return SolidPattern::Noise;
  if (n == "fbm") return SolidPattern::Fbm;
  if (n == "turbulence") return SolidPattern::Turbulence;
  if (n == "marble") return SolidPattern::Marble;
  if (n == "wood") return SolidPattern::Wood;
  if (n == "cells") return SolidPattern::Cells;
  throw Error("unknown solid texture '" + n + "' (noise, fbm, turbulence, marble, wood, cells)");
}

namespace {

// The mean of |n| over space: what a faded turbulence octave is replaced by. Measured once on a
// fixed grid of 32^3 points at irrational offsets (deterministic; about 0.19).
double mean_abs_noise() {
  static const double mean = [] {
    double sum = 0;
    const int n = 32;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j)
        for (int k = 0; k < n; ++k)
          sum += std::abs(gradient_noise({i * 0.618034 + 0.1, j * 0.414214 + 0.2, k * 0.732051 + 0.3}, 0));
    return sum / (n * n * n);
  }();
  return mean;
}

// The weight of an octave of wavelength `lambda` for a texel footprint: 1 at four footprints and
// above, 0 at two and below, linear between.
double octave_weight(double lambda, double footprint) {
  if (footprint <= 0) return 1;
  return std::clamp(lambda / (2 * footprint) - 1, 0.0, 1.0);
}

// Sum over octaves of g^k f(n(F L^k p)), faded octaves replaced by `faded_mean`, divided by
// the sum of g^k: in [-1, 1] for f = identity, [0, 1] for f = abs.
template <class F>
double octaves_sum(Vec3 p, const SolidSettings& s, double footprint, double faded_mean, const F& f, double* used) {
  double sum = 0, norm = 0, amp = 1, freq = s.frequency, count = 0;
  for (int k = 0; k < std::max(1, s.octaves); ++k) {
    const double w = octave_weight(1 / freq, footprint);
    // Each octave at its own offset into the one lattice of the seed, so octaves are uncorrelated.
    const Vec3 offset{37.1 * k, 71.3 * k, 13.7 * k};
    const double v = w > 0 ? f(gradient_noise(p * freq + offset, s.seed)) : faded_mean;
    sum += amp * (w * v + (1 - w) * faded_mean);
    norm += amp;
    count += w;
    amp *= s.gain;
    freq *= s.lacunarity;
  }
  if (used) *used = count;
  return norm > 0 ? sum / norm : 0;
}

// Worley's F1 with one feature point per cell of the unit lattice, at p (cell units).
double worley_f1(Vec3 p, uint32_t seed) {
  const double fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
  double best = 1e30;
  for (int dz = -1; dz <= 1; ++dz)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int64_t cx = int64_t(fx) + dx, cy = int64_t(fy) + dy, cz = int64_t(fz) + dz;
        uint32_t h = detail::hash_combine(detail::hash_combine(detail::hash_combine(seed, uint32_t(cx)), uint32_t(cy)),
                                          uint32_t(cz));
        const double ox = (h & 1023) / 1024.0, oy = ((h >> 10) & 1023) / 1024.0, oz = ((h >> 20) & 1023) / 1024.0;
        const Vec3 d{double(cx) + ox - p.x, double(cy) + oy - p.y, double(cz) + oz - p.z};
        best = std::min(best, dot(d, d));
      }
  return std::sqrt(best);
}

}  // namespace

double solid_value(Vec3 p, const SolidSettings& s, double footprint, double* used) {
  if (!std::isfinite(footprint)) footprint = 1e300;  // a texel without a world size: everything fades
  auto identity = [](double n) { return n; };
  auto absolute = [](double n) { return std::abs(n); };
  const Vec3 axis = normalize(s.axis);
  switch (s.pattern) {
    case SolidPattern::Noise: {
      SolidSettings one = s;
      one.octaves = 1;
      return 0.5 + 0.5 * octaves_sum(p, one, footprint, 0.0, identity, used);
    }
    case SolidPattern::Fbm: return 0.5 + 0.5 * octaves_sum(p, s, footprint, 0.0, identity, used);
    case SolidPattern::Turbulence: return octaves_sum(p, s, footprint, mean_abs_noise(), absolute, used);
    case SolidPattern::Marble: {
      const double t = octaves_sum(p, s, footprint, mean_abs_noise(), absolute, used);
      // The veins themselves have wavelength 1/F along the axis: faded like an octave.
      const double w = octave_weight(1 / s.frequency, footprint);
      return 0.5 + 0.5 * w * std::sin(2 * M_PI * (s.frequency * dot(p, axis) + t));
    }
    case SolidPattern::Wood: {
      const double f = octaves_sum(p, s, footprint, 0.0, identity, used);
      const Vec3 radial = p - axis * dot(p, axis);
      const double ring = s.frequency * length(radial) + 0.25 * f;
      const double w = octave_weight(1 / s.frequency, footprint);
      return w * (ring - std::floor(ring)) + (1 - w) * 0.5;
    }
    case SolidPattern::Cells: {
      const double w = octave_weight(1 / s.frequency, footprint);
      if (used) *used = w;
      const double f1 = w > 0 ? std::min(1.0, worley_f1(p * s.frequency, s.seed)) : 0.0;
      return w * f1 + (1 - w) * 0.5;
    }
  }
  return 0.5;
}

}  // namespace kiln
