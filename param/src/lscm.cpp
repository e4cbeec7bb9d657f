// LSCM (see lscm.h). Per triangle with corners z_k in an isometric local frame (complex
// numbers), the map U = u + i v is conformal where dU/dz̄ = 0, which for the linear interpolant
// is sum_k U_k (z_{k+2} - z_{k+1}) = 0; its squared modulus over 4A is the triangle's conformal
// energy (area-weighted). Each triangle's complex row goes straight into the Hermitian normal
// matrix A^H A (lower triangle, pattern from the vertex neighbourhoods); the pinned unknowns
// move to the right-hand side.
#include "lscm.h"

#include <emmintrin.h>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>

namespace kiln::detail {

namespace {

using Complex = std::complex<double>;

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

// Column-major lower-triangle pattern of the normal matrix: unknowns ci and cj couple when
// their vertices share a triangle. Built from per-vertex neighbour lists, in a fraction of the
// memory of triplets (a million-triangle chart would need 9 M of them).
Eigen::SparseMatrix<Complex> normal_pattern(size_t n, const std::vector<std::array<uint32_t, 3>>& triangles,
                                            const std::vector<int>& column, int unknowns) {
  std::vector<std::vector<uint32_t>> adjacent(n);
  for (const auto& t : triangles)
    for (int k = 0; k < 3; ++k)
      for (int l = 0; l < 3; ++l) adjacent[t[k]].push_back(t[l]);
  for (auto& a : adjacent) {
    std::sort(a.begin(), a.end());
    a.erase(std::unique(a.begin(), a.end()), a.end());
  }
  Eigen::SparseMatrix<Complex> m(unknowns, unknowns);
  Eigen::VectorXi per_column = Eigen::VectorXi::Zero(unknowns);
  for (uint32_t i = 0; i < n; ++i)
    if (int ci = column[i]; ci >= 0)
      for (uint32_t j : adjacent[i]) per_column[ci] += column[j] >= ci;
  m.reserve(per_column);
  // Rows ascend within a column: the unknowns are numbered in vertex order and neighbours are
  // sorted.
  for (uint32_t i = 0; i < n; ++i)
    if (int ci = column[i]; ci >= 0)
      for (uint32_t j : adjacent[i])
        if (int rj = column[j]; rj >= ci) m.insert(rj, ci) = 0;
  return m;
}

// Jacobi-preconditioned conjugate gradients on the Hermitian positive semi-definite m (lower
// triangle stored), from x, for at most `iterations` steps or until |r| <= tolerance |rhs|: the
// iteration of Eigen's ConjugateGradient, written out because Eigen's, on complex scalars,
// takes its step lengths as complex numbers and spills them in its vector updates (on the 1M
// sphere's merges its complex CG took more time than the real one of twice the size).
// Here the step lengths are real, as they are for a Hermitian matrix (p^H M p is real), and
// the product reads both triangles from rows of their own (a gather per row, no scatter).
void hermitian_cg(const Eigen::SparseMatrix<Complex>& m, const Eigen::VectorXcd& rhs, Eigen::VectorXcd& x,
                  int iterations, double tolerance) {
  const int n = int(m.rows());
  // Full rows: row r holds M_rc for every c; the lower entry (r, c) gives M_rc and its mirror
  // M_cr = conj(M_rc).
  std::vector<int> start(n + 1, 0);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<Complex>::InnerIterator it(m, c); it; ++it) {
      ++start[it.row() + 1];
      if (it.row() != c) ++start[c + 1];
    }
  for (int r = 0; r < n; ++r) start[r + 1] += start[r];
  std::vector<int> col(start[n]), fill(start.begin(), start.end() - 1);
  std::vector<Complex> value(start[n]);
  Eigen::VectorXd inverse_diagonal = Eigen::VectorXd::Ones(n);
  for (int c = 0; c < n; ++c)
    for (Eigen::SparseMatrix<Complex>::InnerIterator it(m, c); it; ++it) {
      const int r = int(it.row());
      col[fill[r]] = c, value[fill[r]++] = it.value();
      if (r != c) col[fill[c]] = r, value[fill[c]++] = std::conj(it.value());
      else if (it.value().real() != 0) inverse_diagonal[r] = 1 / it.value().real();
    }
  // out = M v. Complex products in SSE2 lanes (re, im): GCC's own code for them went through
  // the stack (a store-forwarding stall per entry, 3x slower).
  auto multiply = [&](const Eigen::VectorXcd& v, Eigen::VectorXcd& out) {
    const double* a = reinterpret_cast<const double*>(value.data());
    const double* b = reinterpret_cast<const double*>(v.data());
    double* o = reinterpret_cast<double*>(out.data());
    for (int r = 0; r < n; ++r) {
      // sum of a * b = sum (a * b.re) + (i a) * b.im, the two sums kept apart.
      __m128d by_re = _mm_setzero_pd(), by_im = _mm_setzero_pd();
      for (int k = start[r]; k < start[r + 1]; ++k) {
        const __m128d ak = _mm_loadu_pd(a + 2 * k), bk = _mm_loadu_pd(b + 2 * size_t(col[k]));
        by_re = _mm_add_pd(by_re, _mm_mul_pd(ak, _mm_unpacklo_pd(bk, bk)));
        by_im = _mm_add_pd(by_im, _mm_mul_pd(_mm_shuffle_pd(ak, ak, 1), _mm_unpackhi_pd(bk, bk)));
      }
      double re[2], im[2];  // (a.re b.re, a.im b.re), (a.im b.im, a.re b.im)
      _mm_storeu_pd(re, by_re), _mm_storeu_pd(im, by_im);
      o[2 * r] = re[0] - im[0], o[2 * r + 1] = re[1] + im[1];
    }
  };
  // Re(a^H b): the real inner product of the vectors as 2n reals.
  auto real_dot = [](const Eigen::VectorXcd& a, const Eigen::VectorXcd& b) {
    const Eigen::Map<const Eigen::VectorXd> ra(reinterpret_cast<const double*>(a.data()), 2 * a.size());
    const Eigen::Map<const Eigen::VectorXd> rb(reinterpret_cast<const double*>(b.data()), 2 * b.size());
    return ra.dot(rb);
  };
  Eigen::VectorXcd residual(n), tmp(n);
  multiply(x, tmp);
  residual = rhs - tmp;
  const double rhs_norm2 = rhs.squaredNorm();
  if (rhs_norm2 == 0) return x.setZero(), void();
  const double threshold = std::max(tolerance * tolerance * rhs_norm2, std::numeric_limits<double>::min());
  if (residual.squaredNorm() < threshold) return;
  Eigen::VectorXcd p = inverse_diagonal.cwiseProduct(residual), z(n);
  double abs_new = real_dot(residual, p);
  for (int i = 0; i < iterations; ++i) {
    multiply(p, tmp);
    const double curvature = real_dot(p, tmp);
    if (!(curvature > 0)) return;  // p in the null space (or not finite): nothing left to descend
    const double alpha = abs_new / curvature;
    x += alpha * p;
    residual -= alpha * tmp;
    if (residual.squaredNorm() < threshold) return;
    z = inverse_diagonal.cwiseProduct(residual);
    const double abs_old = abs_new;
    abs_new = real_dot(residual, z);
    p = z + (abs_new / abs_old) * p;
  }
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
  auto pinned = [&](uint32_t i) {
    const Vec2 p = pinned_at[i == pa ? 0 : 1];
    return Complex(p.x, p.y);
  };
  // Unknowns: U_i = u_i + i v_i, numbered in vertex order without the two pinned vertices.
  std::vector<int> column(n);
  int unknowns = 0;
  for (uint32_t i = 0; i < n; ++i) column[i] = (i == pa || i == pb) ? -1 : unknowns++;

  // The system is complex Hermitian, M_ij = sum over triangles of conj(W_i) W_j, rather than its
  // real form of twice the size (u and v apart, each complex entry a 2x2 block [Re -Im; Im Re]):
  // the same solution and the same conjugate-gradient iterates, with half the indices and a
  // quarter of the entries to store, order, factorize and multiply.
  Eigen::SparseMatrix<Complex> m = normal_pattern(n, triangles, column, unknowns);
  Eigen::VectorXcd rhs = Eigen::VectorXcd::Zero(unknowns);
  for (const auto& t : triangles) {
    Vec3 e1 = positions[t[1]] - positions[t[0]], e2 = positions[t[2]] - positions[t[0]];
    double l1 = length(e1), area2 = length(cross(e1, e2));
    if (!(l1 > 0) || !(area2 > 0)) continue;  // no conformal energy to speak of
    Vec3 x = e1 / l1;
    double zx[3] = {0, l1, dot(e2, x)}, zy[3] = {0, 0, area2 / l1};
    double scale = 1 / std::sqrt(2 * area2);  // 1 / (2 sqrt A), A = area2 / 2
    // W_k = (z_{k+2} - z_{k+1}) scale; the triangle's energy is |sum_k W_k U_k|^2.
    Complex w[3];
    for (int k = 0; k < 3; ++k)
      w[k] = Complex(zx[(k + 2) % 3] - zx[(k + 1) % 3], zy[(k + 2) % 3] - zy[(k + 1) % 3]) * scale;
    for (int i = 0; i < 3; ++i) {
      const int ci = column[t[i]];
      if (ci < 0) continue;
      for (int j = 0; j < 3; ++j) {
        const int cj = column[t[j]];
        const Complex product = std::conj(w[i]) * w[j];
        if (cj < 0)
          rhs[ci] -= product * pinned(t[j]);
        else if (cj <= ci)
          m.coeffRef(ci, cj) += product;
      }
    }
  }

  Eigen::VectorXcd x;
  bool ok;
  if (guess) {
    Eigen::VectorXcd x0(unknowns);
    for (uint32_t i = 0; i < n; ++i)
      if (column[i] >= 0) x0[column[i]] = Complex((*guess)[i].x, (*guess)[i].y);
    x = x0;
    hermitian_cg(m, rhs, x, std::max(1, iterations), 1e-7);
    ok = true;
  } else {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<Complex>, Eigen::Lower> solver;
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
    const Complex value = column[i] < 0 ? pinned(i) : x[column[i]];
    uv[i] = {value.real(), value.imag()};
    if (!std::isfinite(uv[i].x) || !std::isfinite(uv[i].y)) {
      why = "solver produced non-finite UVs";
      return false;
    }
  }
  return true;
}

}  // namespace kiln::detail
