// Least squares conformal maps (Lévy, Petitjean, Ray & Maillot 2002), assembled and solved here
// rather than through CGAL: CGAL 5.5's LSCM_parameterizer_3 ignores its solver parameter (its
// header says so), so a solve can neither start from a guess nor skip OpenNL's row-by-row
// assembly, which with the factorization took 85 % of a million-triangle atlas. Private to
// kiln_param.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln::detail {

// Flattens a disk (positions, counter-clockwise triangles) conformally in the least-squares
// sense. Without a guess: a direct sparse Cholesky solve with the two vertices farthest apart
// along the bounding box's longest axis pinned at their 3D distance. With a guess (one UV per
// position, e.g. two flattened halves put side by side): those two pinned where the guess has
// them and conjugate gradients from the guess, at most `iterations` steps, which costs linear
// time where the direct solve grows like n^1.5. Returns false, with a reason, when the system
// is singular or the result is not finite.
bool lscm(const std::vector<Vec3>& positions, const std::vector<std::array<uint32_t, 3>>& triangles,
          std::vector<Vec2>& uv, std::string& why, const std::vector<Vec2>* guess = nullptr, int iterations = 0);

}  // namespace kiln::detail
