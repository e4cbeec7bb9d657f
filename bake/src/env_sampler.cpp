// Environment lookup and importance sampling (see env_sampler.h).
#include "env_sampler.h"

#include <algorithm>
#include <cmath>

#include "scene_geometry.h"

namespace kiln::detail {

namespace {
// Index i with cdf[i] <= x < cdf[i+1] among n bins (cdf has n+1 entries, cdf[n] = 1).
int find_bin(const double* cdf, int n, double x) {
  int i = int(std::upper_bound(cdf, cdf + n + 1, x) - cdf) - 1;
  return std::clamp(i, 0, n - 1);
}
}  // namespace

Vec2 EnvSampler::to_uv(Vec3 d) {
  double u = 0.5 + std::atan2(d.x, -d.z) / (2 * M_PI);
  double v = std::acos(std::clamp(d.y, -1.0, 1.0)) / M_PI;
  if (u >= 1) u -= 1;
  if (u < 0) u += 1;
  return {u, v};
}

Vec3 EnvSampler::from_uv(Vec2 uv) {
  double phi = (uv.x - 0.5) * 2 * M_PI, theta = uv.y * M_PI;
  double s = std::sin(theta);
  return {s * std::sin(phi), std::cos(theta), -s * std::cos(phi)};
}

EnvSampler::EnvSampler(const Environment& env) : uniform_(env.uniform()), color_(env.color * env.intensity) {
  double r = env.rotation_deg * M_PI / 180;
  cos_r_ = std::cos(r), sin_r_ = std::sin(r);
  scale_ = env.intensity;
  if (uniform_) return;
  image_ = &env.image;
  w_ = image_->width, h_ = image_->height;
  row_cdf_.assign(size_t(h_) + 1, 0.0);
  col_cdf_.assign(size_t(h_) * (w_ + 1), 0.0);
  row_sum_.assign(size_t(h_), 0.0);
  for (int y = 0; y < h_; ++y) {
    double s = std::sin(M_PI * (y + 0.5) / h_);
    double* c = &col_cdf_[size_t(y) * (w_ + 1)];
    for (int x = 0; x < w_; ++x) {
      const float* p = image_->at(x, y);
      Vec3 v = image_->channels >= 3 ? Vec3{p[0], p[1], p[2]} : Vec3{p[0], p[0], p[0]};
      // A floor keeps every texel samplable (so the density is never zero where light is).
      c[x + 1] = c[x] + (std::max(luminance(v), 0.0) + 1e-9) * s;
    }
    row_sum_[size_t(y)] = c[w_];
    for (int x = 1; x <= w_; ++x) c[x] /= row_sum_[size_t(y)];
    row_cdf_[size_t(y) + 1] = row_cdf_[size_t(y)] + row_sum_[size_t(y)];
  }
  total_ = row_cdf_[size_t(h_)];
  for (double& v : row_cdf_) v /= total_;
}

// Rotation about +Y by the environment's angle: world = R * local.
Vec3 EnvSampler::to_local(Vec3 d) const { return {cos_r_ * d.x - sin_r_ * d.z, d.y, sin_r_ * d.x + cos_r_ * d.z}; }
Vec3 EnvSampler::to_world(Vec3 d) const { return {cos_r_ * d.x + sin_r_ * d.z, d.y, -sin_r_ * d.x + cos_r_ * d.z}; }

Vec3 EnvSampler::radiance(Vec3 d) const {
  if (uniform_) return color_;
  Vec2 uv = to_uv(to_local(d));
  int x = std::clamp(int(uv.x * w_), 0, w_ - 1), y = std::clamp(int(uv.y * h_), 0, h_ - 1);
  const float* p = image_->at(x, y);
  Vec3 v = image_->channels >= 3 ? Vec3{p[0], p[1], p[2]} : Vec3{p[0], p[0], p[0]};
  return v * scale_;
}

double EnvSampler::pdf(Vec3 d) const {
  if (uniform_) return 1 / (4 * M_PI);
  Vec2 uv = to_uv(to_local(d));
  int x = std::clamp(int(uv.x * w_), 0, w_ - 1), y = std::clamp(int(uv.y * h_), 0, h_ - 1);
  double s = std::sqrt(std::max(0.0, 1 - d.y * d.y));
  if (s <= 0) return 0;
  const double* c = &col_cdf_[size_t(y) * (w_ + 1)];
  double p_texel = (row_sum_[size_t(y)] / total_) * (c[x + 1] - c[x]);
  return p_texel * w_ * h_ / (2 * M_PI * M_PI * s);
}

Vec3 EnvSampler::sample(Vec2 u, double& pdf_out) const {
  if (uniform_) {
    double z = 1 - 2 * u.x, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = 2 * M_PI * u.y;
    pdf_out = 1 / (4 * M_PI);
    return {r * std::cos(phi), z, r * std::sin(phi)};
  }
  int y = find_bin(row_cdf_.data(), h_, u.y);
  double ry = (u.y - row_cdf_[size_t(y)]) / std::max(row_cdf_[size_t(y) + 1] - row_cdf_[size_t(y)], 1e-300);
  const double* c = &col_cdf_[size_t(y) * (w_ + 1)];
  int x = find_bin(c, w_, u.x);
  double rx = (u.x - c[x]) / std::max(c[x + 1] - c[x], 1e-300);
  Vec2 uv{(x + std::clamp(rx, 0.0, 1.0 - 1e-12)) / w_, (y + std::clamp(ry, 0.0, 1.0 - 1e-12)) / h_};
  Vec3 d = to_world(from_uv(uv));
  double s = std::sin(uv.y * M_PI);
  double p_texel = (row_sum_[size_t(y)] / total_) * (c[x + 1] - c[x]);
  pdf_out = s > 0 ? p_texel * w_ * h_ / (2 * M_PI * M_PI * s) : 0;
  return d;
}

}  // namespace kiln::detail
