// Emissive triangles as area lights (private): chosen with probability ∝ area × emission bound,
// then a point uniformly on the triangle (Turk 1990's square-root map), so the density of a
// sampled point is P(triangle) / area in area measure, d² / |cos θ_l| times that per steradian.
#pragma once

#include <vector>

#include "plan_internal.h"

namespace kiln::detail {

struct EmitterSample {
  Vec3 p, n;                  // point and unit geometric normal (CCW)
  uint32_t object, triangle;
  double b1, b2;
  double pdf_area;
};

class EmitterSampler {
 public:
  EmitterSampler(const Scene& scene, const std::vector<ObjectGeometry>& geo, const std::vector<EmissiveTriangle>& tris);
  bool empty() const { return tris_.empty(); }
  EmitterSample sample(Vec2 u) const;
  // Area density of a point on (object, triangle); 0 when it does not emit.
  double pdf_area(uint32_t object, uint32_t triangle) const;

 private:
  const std::vector<ObjectGeometry>& geo_;
  const Scene& scene_;
  std::vector<EmissiveTriangle> tris_;
  std::vector<double> cdf_, prob_, area_;
  std::vector<std::vector<int32_t>> index_;  // per object, per triangle: into tris_, or -1
};

}  // namespace kiln::detail
