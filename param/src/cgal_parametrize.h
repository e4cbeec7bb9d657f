// kiln-only interface to CGAL's Surface_mesh_parameterization. Every CGAL include lives in
// cgal_parametrize.cpp (CGAL is header-only and slow to compile); nothing else sees CGAL types.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln::detail {

enum class SolverMethod {
  LSCM,               // least squares conformal maps, free boundary (Lévy et al. 2002)
  ARAP,               // as-rigid-as-possible (Liu et al. 2008), free boundary
  Conformal,          // discrete conformal map (Eck et al. 1995), boundary on a circle
  Authalic,           // discrete authalic (Desbrun et al. 2002), boundary on a circle
  MeanValue,          // mean value coordinates (Floater 2003), boundary on a circle: always injective
};

// Parametrizes one chart. `positions` are the chart's vertices, `triangles` index them,
// counter-clockwise; the chart must be a topological disk (one boundary loop, connected,
// manifold). Returns false, with a reason in `why`, if CGAL refuses or its solve fails; `uv` is
// then unspecified. On success uv has one entry per position (any scale and rotation).
bool cgal_parametrize(const std::vector<Vec3>& positions, const std::vector<std::array<uint32_t, 3>>& triangles,
                      SolverMethod method, std::vector<Vec2>& uv, std::string& why);

}  // namespace kiln::detail
