// Radiance lookup and importance sampling of an equirectangular environment (private).
//
// The map is treated as piecewise constant per texel (nearest lookup), so the sampling density
// can be exactly proportional to radiance: a texel is chosen with probability ∝ luminance ×
// sin θ (its solid angle) through a marginal distribution over rows and a conditional one over
// the columns of each row (Pharr, Jakob & Humphreys, PBRT 3rd ed., §13.6.7 and §14.2.4), and a
// point uniformly within it; the density per solid angle is p_uv / (2π² sin θ).
// Direction convention and rotation as in kiln/bake/scene.h.
#pragma once

#include <vector>

#include "kiln/bake/scene.h"

namespace kiln::detail {

class EnvSampler {
 public:
  explicit EnvSampler(const Environment& env);
  bool uniform() const { return uniform_; }
  // Radiance arriving from world direction d (unit).
  Vec3 radiance(Vec3 d) const;
  // A direction with density ∝ radiance; pdf per steradian.
  Vec3 sample(Vec2 u, double& pdf) const;
  double pdf(Vec3 d) const;

  // Equirect pixel coordinates of direction d (for env-irradiance): u, v in [0,1).
  static Vec2 to_uv(Vec3 d_local);
  static Vec3 from_uv(Vec2 uv);

 private:
  Vec3 to_local(Vec3 d) const;
  Vec3 to_world(Vec3 d) const;
  bool uniform_ = true;
  Vec3 color_;
  const Image* image_ = nullptr;
  double scale_ = 1, cos_r_ = 1, sin_r_ = 0;
  int w_ = 0, h_ = 0;
  std::vector<double> row_cdf_;   // h+1
  std::vector<double> col_cdf_;   // h * (w+1)
  std::vector<double> row_sum_;   // h
  double total_ = 0;
};

}  // namespace kiln::detail
