// The edge-aware à-trous filter (see denoise.h). Written here rather than taken from a library:
// the denoisers packaged for Debian (OpenImageDenoise is not) filter camera images, not texels
// whose neighbours are decided by a G-buffer.
#include "kiln/raster/denoise.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

constexpr double kKernel[5] = {1.0 / 16, 1.0 / 4, 3.0 / 8, 1.0 / 4, 1.0 / 16};  // B3 spline

// x^p for x in [0, 1]: by squarings when p is a power of two (the default 64: six products
// instead of a pow per tap, which was most of the filter's time).
double power(double x, double p, int squarings) {
  if (squarings < 0) return std::pow(x, p);
  for (int i = 0; i < squarings; ++i) x *= x;
  return x;
}

int squarings_of(double p) {
  for (int k = 0; k <= 10; ++k)
    if (p == double(1 << k)) return k;
  return -1;
}

}  // namespace

double texel_world_size(const DenoiseGuide& g) {
  std::vector<double> d;
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x + 1 < g.width; ++x) {
      size_t i = size_t(y) * g.width + x;
      if (g.object[i] >= 0 && g.object[i] == g.object[i + 1]) d.push_back(length(g.position[i + 1] - g.position[i]));
    }
  if (d.empty()) return 0;
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

std::vector<float> blur_within_objects(const std::vector<float>& v, const DenoiseGuide& g) {
  std::vector<float> out(v.size(), 0.0f);
  for (int y = 0; y < g.height; ++y)
    for (int x = 0; x < g.width; ++x) {
      const size_t p = size_t(y) * g.width + x;
      if (g.object[p] < 0) continue;
      double s = 0;
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= g.width || qy >= g.height) continue;
          const size_t q = size_t(qy) * g.width + qx;
          if (g.object[q] == g.object[p]) s += v[q], ++n;
        }
      out[p] = float(s / n);
    }
  return out;
}

std::vector<float> denoise(const std::vector<float>& values, int channels, const std::vector<float>& luminance,
                           const DenoiseGuide& g, const DenoiseOptions& o) {
  const size_t n = size_t(g.width) * g.height;
  if (g.position.size() != n || g.normal.size() != n || g.object.size() != n || luminance.size() != n ||
      values.size() != n * size_t(channels) || (!g.variance.empty() && g.variance.size() != n))
    throw Error("denoise: the values, luminance and guide must all be " + std::to_string(g.width) + "x" +
                std::to_string(g.height) + " texels");
  const double texel = texel_world_size(g);
  std::vector<float> cur = values, next(values.size());
  std::vector<float> lum = luminance, lum_next(n);
  std::vector<float> var = g.variance, var_next(var.size());
  const bool valued = !var.empty();
  const int squarings = squarings_of(o.normal_power);
  for (int level = 0; level < o.levels; ++level) {
    const int step = 1 << level;
    const double sp = o.position_sigma * step * texel;
    const double inv_p = sp > 0 ? 1 / (2 * sp * sp) : 0;
    const double vs2 = o.value_sigma * o.value_sigma;
    tbb::parallel_for(0, g.height, [&](int y) {
      std::vector<double> sum(static_cast<size_t>(channels), 0.0);
      for (int x = 0; x < g.width; ++x) {
        const size_t p = size_t(y) * g.width + x;
        if (g.object[p] < 0) {
          for (int c = 0; c < channels; ++c) next[p * channels + c] = cur[p * channels + c];
          lum_next[p] = lum[p];
          if (valued) var_next[p] = var[p];
          continue;
        }
        std::fill(sum.begin(), sum.end(), 0.0);
        double wsum = 0, lsum = 0, vsum = 0;
        for (int dy = -2; dy <= 2; ++dy) {
          const int qy = y + dy * step;
          if (qy < 0 || qy >= g.height) continue;
          for (int dx = -2; dx <= 2; ++dx) {
            const int qx = x + dx * step;
            if (qx < 0 || qx >= g.width) continue;
            const size_t q = size_t(qy) * g.width + qx;
            if (g.object[q] != g.object[p]) continue;
            double w = kKernel[dx + 2] * kKernel[dy + 2];
            if (q != p) {
              // One exponential for the position and value terms; taps whose exponent already
              // makes them negligible (e^-16) are skipped before the rest.
              const Vec3 d = g.position[q] - g.position[p];
              double e = dot(d, d) * inv_p;
              if (e > 16) continue;
              const double cn = dot(g.normal[p], g.normal[q]);
              if (!(cn > 0)) continue;
              if (valued) {
                const double dl = double(lum[q]) - lum[p];
                e += dl * dl / (vs2 * (double(var[p]) + var[q]) + 1e-30);
                if (e > 16) continue;
              }
              w *= std::exp(-e) * power(cn, o.normal_power, squarings);
              if (!(w > 0)) continue;
            }
            wsum += w;
            for (int c = 0; c < channels; ++c) sum[size_t(c)] += w * cur[q * channels + c];
            lsum += w * lum[q];
            if (valued) vsum += w * w * var[q];
          }
        }
        for (int c = 0; c < channels; ++c) next[p * channels + c] = float(sum[size_t(c)] / wsum);
        lum_next[p] = float(lsum / wsum);
        if (valued) var_next[p] = float(vsum / (wsum * wsum));
      }
    });
    std::swap(cur, next);
    std::swap(lum, lum_next);
    std::swap(var, var_next);
  }
  return cur;
}

}  // namespace kiln
