// Emissive-triangle sampling (see emitters.h).
#include "emitters.h"

#include <algorithm>
#include <cmath>

namespace kiln::detail {

EmitterSampler::EmitterSampler(const Scene& scene, const std::vector<ObjectGeometry>& geo,
                               const std::vector<EmissiveTriangle>& tris)
    : geo_(geo), scene_(scene), tris_(tris) {
  std::vector<Vec3> bounds = material_emission_bounds(scene);
  index_.resize(scene.model.objects.size());
  cdf_.assign(tris_.size() + 1, 0.0);
  for (size_t i = 0; i < tris_.size(); ++i) {
    const auto& [o, t] = tris_[i];
    const auto& tri = scene.model.objects[o].triangles[t];
    double a = length(cross(geo[o].world[tri[1]] - geo[o].world[tri[0]], geo[o].world[tri[2]] - geo[o].world[tri[0]])) / 2;
    double w = a * std::max(luminance(triangle_emission_bound(scene, bounds, o, t)), 1e-12) *
               (triangle_double_sided(scene, o, t) ? 2 : 1);
    area_.push_back(a);
    cdf_[i + 1] = cdf_[i] + w;
    if (index_[o].empty()) index_[o].assign(scene.model.objects[o].triangles.size(), -1);
    index_[o][t] = int32_t(i);
  }
  double total = cdf_.back();
  prob_.resize(tris_.size());
  for (size_t i = 0; i < tris_.size(); ++i) prob_[i] = (cdf_[i + 1] - cdf_[i]) / total;
  for (double& c : cdf_) c /= total;
}

EmitterSample EmitterSampler::sample(Vec2 v) const {
  // The first coordinate picks the triangle and is stretched back to [0,1) within its bin, so
  // one stratified 2D point places both the choice and the point.
  size_t i = size_t(std::upper_bound(cdf_.begin(), cdf_.end(), v.x) - cdf_.begin());
  i = std::clamp<size_t>(i == 0 ? 0 : i - 1, 0, tris_.size() - 1);
  v.x = std::clamp((v.x - cdf_[i]) / std::max(cdf_[i + 1] - cdf_[i], 1e-300), 0.0, 1.0 - 1e-16);
  const auto& [o, t] = tris_[i];
  const auto& tri = scene_.model.objects[o].triangles[t];
  double su = std::sqrt(v.x);
  double b1 = v.y * su, b2 = 1 - su;  // b0 = 1 - b1 - b2 = su (1 - v.y)
  const auto& w = geo_[o].world;
  EmitterSample s;
  s.p = w[tri[0]] * (1 - b1 - b2) + w[tri[1]] * b1 + w[tri[2]] * b2;
  s.n = geo_[o].face_normal[t];
  s.object = o, s.triangle = t, s.b1 = b1, s.b2 = b2;
  s.pdf_area = prob_[i] / area_[i];
  return s;
}

double EmitterSampler::pdf_area(uint32_t object, uint32_t triangle) const {
  if (object >= index_.size() || index_[object].empty()) return 0;
  int32_t i = index_[object][triangle];
  return i < 0 ? 0 : prob_[size_t(i)] / area_[size_t(i)];
}

}  // namespace kiln::detail
