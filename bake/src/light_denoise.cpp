// The two halves of a denoised light bake (see light_denoise.h). Why two halves: a texel's own
// sample variance says nothing about what the filter leaves, while two independent estimates
// of the same map do, before and after filtering alike (their difference has twice the variance
// of either, four times that of their mean).
#include "light_denoise.h"

#include <algorithm>
#include <cmath>

#include "kiln/mesh/timer.h"
#include "scene_geometry.h"

namespace kiln::detail {

namespace {

// Per texel, the luminance of the summed groups of `irr`.
std::vector<float> total_luminance(const ImageTexels& t) {
  std::vector<float> out(t.filled.size(), 0.0f);
  for (size_t i = 0; i < out.size(); ++i) out[i] = float(texel_luminance(t, i));
  return out;
}

// RMS over covered texels with signal (above 1e-4 of the mean) of ((x - y) / 2) / ref.
double rms_half_difference(const std::vector<float>& x, const std::vector<float>& y, const std::vector<float>& ref,
                           const std::vector<uint8_t>& filled) {
  // Texels darker than 1e-4 of the mean have no meaningful relative error: a denoised texel
  // that came out at 1e-15 lux made Suzanne's figure 1e15.
  double mean = 0;
  size_t m = 0;
  for (size_t i = 0; i < ref.size(); ++i)
    if (filled[i]) mean += ref[i], ++m;
  const double floor = m ? 1e-4 * mean / double(m) : 0.0;
  double sum = 0;
  size_t n = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (!filled[i] || !(ref[i] > floor)) continue;
    const double r = 0.5 * (double(x[i]) - y[i]) / ref[i];
    sum += r * r, ++n;
  }
  return n ? std::sqrt(sum / double(n)) : 0.0;
}

// RMS over covered texels of (x - y) / 2, over the mean of ref.
double normalized_half_difference(const std::vector<float>& x, const std::vector<float>& y,
                                  const std::vector<float>& ref, const std::vector<uint8_t>& filled) {
  double sum = 0, mean = 0;
  size_t n = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (!filled[i]) continue;
    const double d = 0.5 * (double(x[i]) - y[i]);
    sum += d * d, mean += ref[i], ++n;
  }
  return n && mean > 0 ? std::sqrt(sum / double(n)) / (mean / double(n)) : 0.0;
}

// The Vec3 arrays (G per texel) as floats, and back.
std::vector<float> flatten(const std::vector<Vec3>& v) {
  std::vector<float> out(v.size() * 3);
  for (size_t i = 0; i < v.size(); ++i) out[3 * i] = float(v[i].x), out[3 * i + 1] = float(v[i].y), out[3 * i + 2] = float(v[i].z);
  return out;
}
void unflatten(const std::vector<float>& f, std::vector<Vec3>& v) {
  for (size_t i = 0; i < v.size(); ++i) v[i] = Vec3{f[3 * i], f[3 * i + 1], f[3 * i + 2]};
}

}  // namespace

double halves_normalized_error(const ImageTexels& a, const ImageTexels& b, const ImageTexels& mean) {
  return normalized_half_difference(total_luminance(a), total_luminance(b), total_luminance(mean), mean.filled);
}

void denoise_halves(ImageTexels& a, const ImageTexels& b, DenoiseGuide guide, DenoiseStats& stats) {
  Stopwatch timer;
  const size_t G = std::max<size_t>(a.groups, 1), n = a.filled.size();
  const std::vector<float> lum_a = total_luminance(a), lum_b = total_luminance(b);
  add_samples(a, b);  // the sample-weighted mean, and its standard errors
  const std::vector<float> lum = total_luminance(a);
  // The mean's variance from the halves' difference, smoothed; either half has twice as much
  // (for equal halves).
  std::vector<float> var(n, 0.0f);
  for (size_t i = 0; i < n; ++i)
    if (a.filled[i]) var[i] = 0.25f * (lum_a[i] - lum_b[i]) * (lum_a[i] - lum_b[i]);
  guide.variance = blur_within_objects(var, guide);
  stats.rms_relative_error_before = rms_half_difference(lum_a, lum_b, lum, a.filled);
  stats.normalized_rmse_before = normalized_half_difference(lum_a, lum_b, lum, a.filled);

  // The maps (every group of irradiance and lightmap with the weights of the total) and, for
  // the error after, each half alone (its variance twice the mean's): one filter pass, whose
  // guide weights serve all three.
  std::vector<float> both = flatten(a.irr), lit = flatten(a.lit);
  const size_t c = 3 * G;
  std::vector<float> packed(n * 2 * c);
  for (size_t i = 0; i < n; ++i) {
    std::copy_n(both.begin() + long(i * c), c, packed.begin() + long(2 * i * c));
    std::copy_n(lit.begin() + long(i * c), c, packed.begin() + long(2 * i * c + c));
  }
  std::vector<float> half_variance = guide.variance;
  for (float& v : half_variance) v *= 2;
  std::vector<std::vector<float>> d = denoise_signals({{&packed, int(2 * c), &lum, &guide.variance},
                                                       {&lum_a, 1, &lum_a, &half_variance},
                                                       {&lum_b, 1, &lum_b, &half_variance}},
                                                      guide);
  for (size_t i = 0; i < n; ++i) {
    std::copy_n(d[0].begin() + long(2 * i * c), c, both.begin() + long(i * c));
    std::copy_n(d[0].begin() + long(2 * i * c + c), c, lit.begin() + long(i * c));
  }
  unflatten(both, a.irr);
  unflatten(lit, a.lit);
  const std::vector<float>&da = d[1], &db = d[2];
  const std::vector<float> denoised = total_luminance(a);
  stats.rms_relative_error_after = rms_half_difference(da, db, denoised, a.filled);
  stats.normalized_rmse_after = normalized_half_difference(da, db, denoised, a.filled);
  stats.seconds = timer.seconds();
}

}  // namespace kiln::detail
