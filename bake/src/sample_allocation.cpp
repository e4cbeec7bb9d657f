// Sample counts for error targets (sample_allocation.h).
#include "sample_allocation.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace kiln::detail {

std::vector<float> neighbourhood_max(const std::vector<float>& values, const std::vector<uint8_t>& has, int width,
                                     int height) {
  std::vector<float> out(values.size(), 0.0f);
  tbb::parallel_for(0, height, [&](int y) {
    for (int x = 0; x < width; ++x) {
      const size_t t = size_t(y) * width + x;
      if (!has[t]) continue;
      float v = 0;
      for (int ny = std::max(0, y - 1); ny <= std::min(height - 1, y + 1); ++ny)
        for (int nx = std::max(0, x - 1); nx <= std::min(width - 1, x + 1); ++nx)
          if (const size_t nt = size_t(ny) * width + nx; has[nt]) v = std::max(v, values[nt]);
      out[t] = v;
    }
  });
  return out;
}

std::vector<int> rays_for_texel_error(const std::vector<float>& var, const std::vector<uint8_t>& has, double target,
                                      int min_n, int max_n) {
  std::vector<int> counts(var.size(), min_n);
  tbb::parallel_for(size_t(0), var.size(), [&](size_t t) {
    if (!has[t]) return;
    int n = min_n;
    while (n < max_n && std::sqrt(var[t] / n) >= target) n *= 2;
    counts[t] = std::min(n, max_n);
  });
  return counts;
}

// With n_t rays a texel's error is var_t / n_t, so for a given total the sum is least with n_t
// proportional to sqrt(var_t) (a Lagrange multiplier; Neyman allocation in survey sampling): texels that are fully open or fully blocked take min_n rays,
// those half in shadow take the most. n_t = c sqrt(var_t), rounded up to a multiple of 16 and
// clamped to [min_n, max_n]; c is the smallest that meets the target, found by bisection. Where
// even max_n everywhere cannot meet it, every texel takes max_n.
std::vector<int> rays_for_map_error(const std::vector<float>& var, const std::vector<uint8_t>& has,
                                    double target, int min_n, int max_n, const std::vector<int>* floor,
                                    const std::vector<float>* judged) {
  std::vector<float> sd, judge;
  std::vector<size_t> where;
  for (size_t t = 0; t < var.size(); ++t)
    if (has[t]) sd.push_back(std::sqrt(var[t])), judge.push_back(judged ? (*judged)[t] : var[t]), where.push_back(t);
  auto count = [&](double c, size_t i) {
    const double lowest = floor ? std::max(min_n, (*floor)[where[i]]) : min_n;
    double n = std::ceil(c * sd[i] / 16) * 16;
    return int(std::clamp(n, lowest, std::max(lowest, double(max_n))));
  };
  auto mse = [&](double c) {
    double sum = 0;
    for (size_t i = 0; i < sd.size(); ++i) sum += double(judge[i]) / count(c, i);
    return sd.empty() ? 0.0 : sum / double(sd.size());
  };
  const double goal = target * target;
  float sd_min = INFINITY;
  for (float s : sd)
    if (s > 0) sd_min = std::min(sd_min, s);
  double lo = 0, hi = std::isfinite(sd_min) ? double(max_n) / sd_min : 0;  // hi: every texel at max_n
  if (mse(lo) > goal)
    for (int i = 0; i < 60 && hi - lo > 1e-6 * hi; ++i) {
      const double mid = 0.5 * (lo + hi);
      (mse(mid) > goal ? lo : hi) = mid;
    }
  else
    hi = lo;
  std::vector<int> counts(var.size(), min_n);
  for (size_t i = 0; i < sd.size(); ++i) counts[where[i]] = count(hi, i);
  return counts;
}

std::vector<int> counts_for_halves_target(const std::vector<float>& var, const std::vector<float>& shape_var,
                                          const std::vector<uint8_t>& has, double goal, int min_n, int max_n,
                                          const std::vector<int>& taken,
                                          const std::vector<std::pair<double, double>>& passes, double e_var) {
  const auto [n_now, e] = passes.back();
  double a = 0.5;
  if (passes.size() >= 2) {
    const auto [n0, e0] = passes[passes.size() - 2];
    if (n_now > n0 && e0 > 0 && e > 0) a = std::log(e0 / e) / std::log(n_now / n0);
    a = std::clamp(std::isfinite(a) ? a : 0.5, 0.5, 1.0);
  }
  const double kappa = e_var > 0 ? std::clamp(e / e_var, 0.05, 2.0) : 1.0;
  std::vector<float> judged(var.size());
  std::vector<int> counts;
  double ratio = 1;  // the counts' mean over n_now, iterated to a fixed point (damped)
  for (int k = 0; k < 8; ++k) {
    const double k2 = kappa * kappa * std::pow(ratio, 1 - 2 * a);
    for (size_t t = 0; t < var.size(); ++t) judged[t] = float(var[t] * k2);
    counts = rays_for_map_error(shape_var, has, goal, min_n, max_n, &taken, &judged);
    double sum = 0;
    size_t n = 0;
    for (size_t t = 0; t < counts.size(); ++t)
      if (has[t]) sum += counts[t], ++n;
    const double r = n && n_now > 0 ? sum / double(n) / n_now : 1.0;
    if (std::abs(r - ratio) < 0.01 * ratio) break;
    ratio = std::sqrt(ratio * std::max(r, 1.0));
  }
  return counts;
}

int next_round_samples(const std::vector<std::pair<int, double>>& rounds, double target, int max_n) {
  const auto [n, e] = rounds.back();
  double a = 0.5;
  if (rounds.size() >= 2) {
    const auto [n0, e0] = rounds[rounds.size() - 2];
    a = e0 > 0 && e > 0 && n > n0 ? std::log(e0 / e) / std::log(double(n) / n0) : 0.5;
    a = std::clamp(std::isfinite(a) ? a : 0.5, 0.2, 1.0);  // 0.2: an error that stalls still moves on
  }
  // 10 % beyond the prediction: a round that falls just short costs a whole extra round. From
  // one round at most 8 times its samples (where the error falls faster than 1/sqrt(n), as
  // stratified samples' does, a = 1/2 would overshoot), from two at most 16 times.
  double next = e > target && target > 0 ? 1.1 * n * std::pow(e / target, 1 / a) : double(max_n);
  next = std::min(next, (rounds.size() >= 2 ? 16.0 : 8.0) * n);
  next = std::clamp(std::ceil(std::max(next, 1.25 * n)), 0.0, double(max_n));
  return std::min(max_n, int(next) + (int(next) & 1));
}

}  // namespace kiln::detail
