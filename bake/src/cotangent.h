// The cotangent weights and mixed Voronoi areas of one triangle (Meyer, Desbrun, Schroeder & Barr
// 2003), shared by the mean-curvature operator (curvature.cpp) and the surface Laplacian of the
// reaction-diffusion simulation (reaction_diffusion.cpp), so both discretize the Laplace-Beltrami
// operator the same way. Private to kiln_bake.
#pragma once

#include <algorithm>
#include <cmath>

#include "kiln/mesh/math.h"

namespace kiln::detail {

struct CotangentTriangle {
  bool valid = false;  // false: zero area (relative to the longest edge) or not finite; nothing else is set
  Vec3 twice_normal;   // cross(x1 - x0, x2 - x0): twice the area times the unit normal
  double twice_area = 0;
  double cot[3] = {0, 0, 0};    // cotangent of the angle at corner c (clamped to +-max_cot)
  double dots[3] = {0, 0, 0};   // dot of the two edges at corner c (< 0: obtuse at c)
  double mixed_area[3] = {0, 0, 0};  // corner c's share of the triangle's area (section 3.3, fig. 4)
};

// Edge c-(c+1) is opposite corner c+2. The mixed areas: the Voronoi area of each corner in a
// non-obtuse triangle, 1/8 sum |x_c - x_j|^2 cot(opposite); area/2 at an obtuse corner and area/4
// at the other two of an obtuse triangle; they always sum to the triangle's area.
inline CotangentTriangle cotangent_triangle(const Vec3 (&x)[3], double max_cot) {
  CotangentTriangle t;
  t.twice_normal = cross(x[1] - x[0], x[2] - x[0]);
  t.twice_area = length(t.twice_normal);
  const double longest =
      std::max({dot(x[1] - x[0], x[1] - x[0]), dot(x[2] - x[1], x[2] - x[1]), dot(x[0] - x[2], x[0] - x[2])});
  if (!std::isfinite(t.twice_area) || !(t.twice_area > 1e-12 * longest)) return t;
  t.valid = true;
  for (int c = 0; c < 3; ++c) {
    const Vec3 u = x[(c + 1) % 3] - x[c], v = x[(c + 2) % 3] - x[c];
    t.dots[c] = dot(u, v);
    t.cot[c] = std::clamp(t.dots[c] / t.twice_area, -max_cot, max_cot);
  }
  const bool obtuse = t.dots[0] < 0 || t.dots[1] < 0 || t.dots[2] < 0;
  for (int c = 0; c < 3; ++c) {
    const int j = (c + 1) % 3, k = (c + 2) % 3;
    if (!obtuse)
      t.mixed_area[c] = (dot(x[c] - x[j], x[c] - x[j]) * t.cot[k] + dot(x[c] - x[k], x[c] - x[k]) * t.cot[j]) / 8;
    else
      t.mixed_area[c] = t.twice_area / 2 * (t.dots[c] < 0 ? 0.5 : 0.25);
  }
  return t;
}

}  // namespace kiln::detail
