// LSCM (see lscm.h). Per triangle with corners z_k in an isometric local frame (complex
// numbers), the map U = u + i v is conformal where dU/dz̄ = 0, which for the linear interpolant
// is sum_k U_k (z_{k+2} - z_{k+1}) = 0; its squared modulus over 4A is the triangle's conformal
// energy (area-weighted). The two real rows of each triangle go straight into the normal
// matrix A^T A (lower triangle, pattern from the vertex neighbourhoods); the pinned unknowns
// move to the right-hand side.
#include "lscm.h"

#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>

namespace kiln::detail {

namespace {

// The two pinned vertices: extremes along the longest axis of the bounding box.
std::array<uint32_t, 2> pins(const std::vector<Vec3>& p) {
  Vec3 lo = p[0], hi = p[0];
  for (const Vec3& q : p) {
    lo = {std::min(lo.x, q.x), std::min(lo.y, q.y), std::min(lo.z, q.z)};
    hi = {std::max(hi.x, q.x), std::max(hi.y, q.y), std::max(hi.z, q.z)};
  }
  Vec3 d = hi - lo;
  int axis = d.x >= d.y && d.x >= d.z ? 0 : d.y >= d.z ? 1 : 2;
  auto coord = [axis](const Vec3& q) { return axis == 0 ? q.x : axis == 1 ? q.y : q.z; };
  uint32_t a = 0, b = 0;
  for (uint32_t i = 0; i < p.size(); ++i) {
    if (coord(p[i]) < coord(p[a])) a = i;
    if (coord(p[i]) > coord(p[b])) b = i;
  }
  return {a, b};
}

// Column-major lower-triangle pattern of the normal matrix: unknowns (i, c) and (j, d) couple
// when vertices i and j share a triangle. Built from per-vertex neighbour lists, in a fraction
// of the memory of triplets (a million-triangle chart would need 36 M of them).
Eigen::SparseMatrix<double> normal_pattern(size_t n, const std::vector<std::array<uint32_t, 3>>& triangles,
                                           const std::vector<int>& column, int unknowns) {
  std::vector<std::vector<uint32_t>> adjacent(n);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) adjacent[t[k]].push_back(t[l]);
  for (auto& a : adjacent) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  Eigen::SparseMatrix<double> m(unknowns, unknowns);
  Eigen::VectorXi per_column = Eigen::VectorXi::Zero(unknowns);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
      if (int ci = column[2 * i + c]; ci >= 0)
        for (uint32_t j : adjacent[i])
          for (int d = 0; d < 2; ++d) per_column[ci] += column[2 * j + d] >= ci;
  m.reserve(per_column);
  // Rows ascend within a column: neighbours are sorted and d ascends within one.
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c)
      if (int ci = column[2 * i + c]; ci >= 0)
        for (uint32_t j : adjacent[i])
          for (int d = 0; d < 2; ++d)
            if (int rj = column[2 * j + d]; rj >= ci) m.insert(rj, ci) = 0;
  return m;
}

}  // namespace

bool lscm(const std::vector<Vec3>& positions, const std::vector<std::array<uint32_t, 3>>& triangles,
          std::vector<Vec2>& uv, std::string& why, const std::vector<Vec2>* guess, int iterations) {
  const size_t n = positions.size();
  auto [pa, pb] = pins(positions);
  if (pa == pb) {
    why = "chart has no extent";
    return false;
  }
  Vec2 pinned_at[2] = {{0, 0}, {length(positions[pb] - positions[pa]), 0}};
  if (guess) pinned_at[0] = (*guess)[pa], pinned_at[1] = (*guess)[pb];
  auto pinned = [&](uint32_t i, int c) {
    Vec2 p = pinned_at[i == pa ? 0 : 1];
    return c == 0 ? p.x : p.y;
  };
  // Unknowns: u_i at 2 i, v_i at 2 i + 1, renumbered without the four pinned ones.
  std::vector<int> column(2 * n);
  int unknowns = 0;
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 2; ++c) column[2 * i + c] = (i == pa || i == pb) ? -1 : unknowns++;

  Eigen::SparseMatrix<double> m = normal_pattern(n, triangles, column, unknowns);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(unknowns);
  for (const auto& t : triangles) {
    Vec3 e1 = positions[t[1]] - positions[t[0]], e2 = positions[t[2]] - positions[t[0]];
    double l1 = length(e1), area2 = length(cross(e1, e2));
    if (!(l1 > 0) || !(area2 > 0)) continue;  // no conformal energy to speak of
    Vec3 x = e1 / l1;
    double zx[3] = {0, l1, dot(e2, x)}, zy[3] = {0, 0, area2 / l1};
    double scale = 1 / std::sqrt(2 * area2);  // 1 / (2 sqrt A), A = area2 / 2
    // W_k = (z_{k+2} - z_{k+1}) scale = a_k + i b_k: real row a u - b v, imaginary row b u + a v.
    int col[6];
    double row[2][6];
    for (int k = 0; k < 3; ++k) {
      double a = (zx[(k + 2) % 3] - zx[(k + 1) % 3]) * scale, b = (zy[(k + 2) % 3] - zy[(k + 1) % 3]) * scale;
      col[2 * k] = column[2 * t[k]], col[2 * k + 1] = column[2 * t[k] + 1];
      row[0][2 * k] = a, row[0][2 * k + 1] = -b;
      row[1][2 * k] = b, row[1][2 * k + 1] = a;
    }
    for (int i = 0; i < 6; ++i) {
      if (col[i] < 0) continue;
      for (int j = 0; j < 6; ++j) {
        double product = row[0][i] * row[0][j] + row[1][i] * row[1][j];
        if (col[j] < 0)
          rhs[col[i]] -= product * pinned(t[j / 2], j % 2);
        else if (col[j] <= col[i])
          m.coeffRef(col[i], col[j]) += product;
      }
    }
  }

  Eigen::VectorXd x;
  bool ok;
  if (guess) {
    Eigen::VectorXd x0(unknowns);
    for (uint32_t i = 0; i < n; ++i)
      for (int c = 0; c < 2; ++c)
        if (column[2 * i + c] >= 0) x0[column[2 * i + c]] = c == 0 ? (*guess)[i].x : (*guess)[i].y;
    Eigen::ConjugateGradient<Eigen::SparseMatrix<double>, Eigen::Lower> cg;
    cg.setMaxIterations(std::max(1, iterations));
    cg.setTolerance(1e-7);
    cg.compute(m);
    x = cg.solveWithGuess(rhs, x0);
    ok = cg.info() != Eigen::NumericalIssue;
  } else {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> solver;
    solver.compute(m);
    ok = solver.info() == Eigen::Success;
    if (ok) x = solver.solve(rhs);
  }
  if (!ok) {
    why = "LSCM system is singular";
    return false;
  }
  uv.resize(n);
  for (uint32_t i = 0; i < n; ++i) {
    double value[2];
    for (int c = 0; c < 2; ++c) value[c] = column[2 * i + c] < 0 ? pinned(i, c) : x[column[2 * i + c]];
    uv[i] = {value[0], value[1]};
    if (!std::isfinite(uv[i].x) || !std::isfinite(uv[i].y)) {
      why = "solver produced non-finite UVs";
      return false;
    }
  }
  return true;
}

}  // namespace kiln::detail
