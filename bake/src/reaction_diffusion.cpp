// Gray-Scott reaction-diffusion (kiln/bake/reaction_diffusion.h): the Laplacian of a grid and of
// a surface mesh as one sparse operator, explicit Euler steps over it, the wavelength calibration
// on a grid, and the surface simulation.
#include "kiln/bake/reaction_diffusion.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "cotangent.h"
#include "kiln/bake/solid.h"
#include "kiln/mesh/error.h"
#include "rd_refinement.h"
#include "row_progress.h"

namespace kiln {

namespace {

// A Laplacian lap(x)_i = sum_j w_ij x_j - diag_i x_i in compressed rows (weights already divided
// by the vertex's area), summed in a fixed order, so a step gives the same floats for any
// partition of the vertices among threads.
struct Laplacian {
  std::vector<uint32_t> row_start, col;
  std::vector<float> weight, diag;
  size_t size() const { return diag.size(); }
};

// The periodic 5-point Laplacian of a size x size grid of unit spacing.
Laplacian grid_laplacian(int size) {
  Laplacian L;
  const size_t n = size_t(size) * size;
  L.row_start.reserve(n + 1);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      L.row_start.push_back(uint32_t(L.col.size()));
      for (auto [dx, dy] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
        L.col.push_back(uint32_t(((y + dy + size) % size) * size + (x + dx + size) % size));
        L.weight.push_back(1);
      }
      L.diag.push_back(4);
    }
  L.row_start.push_back(uint32_t(L.col.size()));
  return L;
}

// The cotangent Laplacian over mixed Voronoi areas (Meyer et al. 2003, shared with curvature:
// cotangent.h): w_ij = (cot a_ij + cot b_ij) / (2 A_i). Negative cotangents (angles over 90
// degrees) are clamped to 0, so every weight is >= 0: the explicit step then stays a convex
// combination for dt below its bound and cannot oscillate, at the cost of some accuracy on
// obtuse triangles (bisection keeps the input's angles, so it cannot remove them). A vertex
// without area (only in degenerate triangles) does not diffuse.
Laplacian cotangent_laplacian(const std::vector<Vec3>& positions, const std::vector<std::array<uint32_t, 3>>& triangles) {
  constexpr double kMaxCot = 100;  // as curvature: slivers stay finite
  const size_t n = positions.size();
  std::vector<double> area(n, 0.0);
  struct Entry {
    uint64_t key;  // row << 32 | col
    double w;
  };
  std::vector<Entry> entries;
  entries.reserve(triangles.size() * 6);
  for (const auto& t : triangles) {
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
    const Vec3 x[3] = {positions[t[0]], positions[t[1]], positions[t[2]]};
    const detail::CotangentTriangle ct = detail::cotangent_triangle(x, kMaxCot);
    if (!ct.valid) continue;
    for (int c = 0; c < 3; ++c) {
      area[t[c]] += ct.mixed_area[c];
      const uint32_t i = t[c], j = t[(c + 1) % 3];
      const double w = std::max(0.0, ct.cot[(c + 2) % 3]) / 2;  // edge (c, c+1) is opposite corner c+2
      entries.push_back({uint64_t(i) << 32 | j, w});
      entries.push_back({uint64_t(j) << 32 | i, w});
    }
  }
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) { return a.key < b.key; });
  Laplacian L;
  L.row_start.assign(n + 1, 0);
  L.diag.assign(n, 0);
  std::vector<double> sum(n, 0.0);
  for (size_t a = 0; a < entries.size();) {
    size_t b = a;
    double w = 0;
    for (; b < entries.size() && entries[b].key == entries[a].key; ++b) w += entries[b].w;
    const uint32_t i = uint32_t(entries[a].key >> 32);
    if (w > 0 && area[i] > 0) {
      L.col.push_back(uint32_t(entries[a].key & 0xffffffffu));
      L.weight.push_back(float(w / area[i]));
      sum[i] += w / area[i];
      ++L.row_start[i + 1];
    }
    a = b;
  }
  for (size_t i = 0; i < n; ++i) L.row_start[i + 1] += L.row_start[i], L.diag[i] = float(sum[i]);
  return L;
}

struct GrayScott {
  double feed, kill, diffusion_u;  // D_v = D_u / 2
};

// Euler steps of dt. Explicit where it is stable: dt * D_u * lambda_max < 2, and every
// eigenvalue of a vertex's nonnegative-weight row lies within [0, 2 diag] (Gershgorin), so a
// vertex with dt D_u diag <= 0.8 steps explicitly (and dt <= 1 keeps the reaction terms stable:
// |d(uv^2)/dv| and F + K stay below 1 for u, v in [0, 1]). A stiffer vertex (a sliver's corner,
// whose tiny area makes its weights large) takes its own diffusion term implicitly:
//   x' = (x + dt (D sum_j w_ij x_j + R(x))) / (1 + dt D diag_i),
// a convex combination of x and its neighbours for any dt, so one sliver no longer dictates the
// step of the whole mesh (the step is set by the 90th percentile of diag: see
// simulate_reaction_diffusion), at the cost of less diffusion at those few vertices.
void integrate(const Laplacian& L, const GrayScott& gs, double dt, int steps, std::vector<float>& u,
               std::vector<float>& v, const ProgressFn& progress, const char* stage) {
  std::vector<float> u2(u.size()), v2(v.size());
  const float F = float(gs.feed), FK = float(gs.feed + gs.kill), Du = float(gs.diffusion_u),
              Dv = float(gs.diffusion_u / 2), h = float(dt);
  std::vector<uint8_t> stiff(L.size());
  // (The margin keeps the calibration grid's dt D diag = 0.8, rounded in float, explicit.)
  for (size_t i = 0; i < L.size(); ++i) stiff[i] = double(h) * Du * L.diag[i] > 0.8 * (1 + 1e-5);
  detail::RowProgress report(progress, stage, steps);
  for (int s = 0; s < steps; ++s) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, L.size(), 4096), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) {
        float lu = -L.diag[i] * u[i], lv = -L.diag[i] * v[i];
        for (uint32_t k = L.row_start[i]; k < L.row_start[i + 1]; ++k) {
          lu += L.weight[k] * u[L.col[k]];
          lv += L.weight[k] * v[L.col[k]];
        }
        const float uvv = u[i] * v[i] * v[i];
        if (!stiff[i]) {
          u2[i] = u[i] + h * (Du * lu - uvv + F * (1 - u[i]));
          v2[i] = v[i] + h * (Dv * lv + uvv - FK * v[i]);
        } else {  // sum_j w_ij x_j = lap + diag x
          const float su = lu + L.diag[i] * u[i], sv = lv + L.diag[i] * v[i];
          u2[i] = (u[i] + h * (Du * su - uvv + F * (1 - u[i]))) / (1 + h * Du * L.diag[i]);
          v2[i] = (v[i] + h * (Dv * sv + uvv - FK * v[i])) / (1 + h * Dv * L.diag[i]);
        }
      }
    });
    u.swap(u2);
    v.swap(v2);
    report.row_done();
  }
}

// The starting state: u = 1, v = 0, with blobs (0.5, 0.25) where seeded gradient noise at p
// (about one lattice cell per wavelength) exceeds a threshold: about a fifth of the surface,
// finite perturbations (the uniform state is stable, so infinitesimal noise would decay).
void seed_state(const std::vector<Vec3>& p, uint32_t seed, std::vector<float>& u, std::vector<float>& v) {
  u.assign(p.size(), 1.0f);
  v.assign(p.size(), 0.0f);
  for (size_t i = 0; i < p.size(); ++i)
    if (gradient_noise(p[i], seed) > 0.25) u[i] = 0.5f, v[i] = 0.25f;
}

}  // namespace

void check_rd_settings(const SurfaceRdSettings& s) {
  if (!(s.feed > 0 && s.feed <= kRdMaxFeed))
    throw Error("reaction-diffusion feed must be within (0, " + std::to_string(kRdMaxFeed) + "], got " + std::to_string(s.feed));
  if (!(s.kill > 0 && s.kill <= kRdMaxKill))
    throw Error("reaction-diffusion kill must be within (0, " + std::to_string(kRdMaxKill) + "], got " + std::to_string(s.kill));
  if (!(s.scale > 0) || !std::isfinite(s.scale))
    throw Error("reaction-diffusion scale must be a positive wavelength in world units, got " + std::to_string(s.scale));
  if (!(s.duration > 0) || !std::isfinite(s.duration)) throw Error("reaction-diffusion duration must be > 0");
}

double pattern_wavelength(const std::vector<float>& values, int width, int height, double dx, double dy, bool periodic) {
  if (width < 2 || height < 2 || values.size() != size_t(width) * height) return 0;
  double mean = 0;
  for (float x : values) mean += x;
  mean /= double(values.size());
  // The 2D DFT as row transforms then column transforms (Eigen's FFT, kissfft).
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> grid(values.size()), line, out;
  const double pi = 3.14159265358979323846;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double wx = periodic ? 1 : 0.5 - 0.5 * std::cos(2 * pi * (x + 0.5) / width);
      const double wy = periodic ? 1 : 0.5 - 0.5 * std::cos(2 * pi * (y + 0.5) / height);
      grid[size_t(y) * width + x] = (values[size_t(y) * width + x] - mean) * wx * wy;
    }
  line.resize(width);
  for (int y = 0; y < height; ++y) {
    std::copy_n(grid.begin() + size_t(y) * width, width, line.begin());
    fft.fwd(out, line);
    std::copy_n(out.begin(), width, grid.begin() + size_t(y) * width);
  }
  line.resize(height);
  double power = 0, weighted = 0;
  for (int x = 0; x < width; ++x) {
    for (int y = 0; y < height; ++y) line[y] = grid[size_t(y) * width + x];
    fft.fwd(out, line);
    const double fx = (x <= width / 2 ? x : x - width) / (width * dx);
    for (int y = 0; y < height; ++y) {
      const double fy = (y <= height / 2 ? y : y - height) / (height * dy);
      const double f = std::sqrt(fx * fx + fy * fy), p = std::norm(out[y]);
      if (f == 0) continue;
      power += p, weighted += p * f;
    }
  }
  return weighted > 0 && power > 1e-12 * double(values.size()) ? power / weighted : 0;
}

RdGrid simulate_rd_grid(double feed, double kill, int size, uint32_t seed, double duration) {
  RdGrid g;
  g.size = size;
  g.steps = int(std::ceil(duration));
  std::vector<Vec3> p;
  p.reserve(size_t(size) * size);
  // Noise at one lattice cell per 10 cells, about the wavelength D_u = kGridDiffusion gives.
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) p.push_back({x / 10.0, y / 10.0, 0.5});
  std::vector<float> u;
  seed_state(p, seed, u, g.v);
  integrate(grid_laplacian(size), {feed, kill, kGridDiffusion}, 1.0, g.steps, u, g.v, {}, "");
  g.wavelength = pattern_wavelength(g.v, size, size, 1, 1, true);
  return g;
}

namespace {

// The diagonal the time step is set by: the 90th percentile of the vertices' (those that
// diffuse), so the stiffest tenth, slivers' corners in a scan, step implicitly (integrate); but
// at most 4 times the median, so a mesh with more slivers than that still takes a bounded number
// of steps (its stiff vertices diffuse less: the price of the bound). On a regular mesh (and the
// calibration grid, where every diagonal is 4) it is the largest.
double stiff_diagonal(const Laplacian& L) {
  std::vector<float> d;
  for (float x : L.diag)
    if (x > 0) d.push_back(x);
  if (d.empty()) return 1e-30;
  auto percentile = [&](double q) {
    const size_t k = std::min(d.size() - 1, size_t(std::ceil(q * double(d.size() - 1))));
    std::nth_element(d.begin(), d.begin() + std::ptrdiff_t(k), d.end());
    return double(d[k]);
  };
  const double p90 = percentile(0.9), p50 = percentile(0.5);
  return std::max(std::min(p90, 4 * p50), 1e-30);
}

}  // namespace

SurfaceReactionDiffusion simulate_reaction_diffusion(const Model& surface, const SurfaceRdSettings& settings,
                                                     double texel_footprint, const ProgressFn& progress) {
  check_rd_settings(settings);
  if (progress) progress("reaction-diffusion calibration", 0.0);
  // 128 cells hold about 13 wavelengths: enough for a stable mean frequency.
  const RdGrid grid = simulate_rd_grid(settings.feed, settings.kill, 128, settings.seed, settings.duration);
  if (!(grid.wavelength > 0))
    throw Error("reaction-diffusion: feed " + std::to_string(settings.feed) + " and kill " + std::to_string(settings.kill) +
                " form no pattern (Gray-Scott decays to a uniform state there)");
  SurfaceReactionDiffusion rd;
  const double S = settings.scale;
  const double edge = std::clamp(texel_footprint > 0 ? texel_footprint : S / 8, S / 16, S / 8);
  detail::build_rd_mesh(surface, edge, settings.max_vertices, rd);
  const Laplacian L = cotangent_laplacian(rd.positions, rd.triangles);
  GrayScott gs{settings.feed, settings.kill, kGridDiffusion * (S / grid.wavelength) * (S / grid.wavelength)};
  const double dt = std::min(1.0, 0.8 / (gs.diffusion_u * stiff_diagonal(L)));
  const int steps = int(std::ceil(settings.duration / dt));
  std::vector<Vec3> noise_points(rd.positions.size());
  for (size_t i = 0; i < noise_points.size(); ++i) noise_points[i] = rd.positions[i] / S;  // one noise cell per wavelength
  std::vector<float> u;
  seed_state(noise_points, settings.seed, u, rd.v);
  integrate(L, gs, settings.duration / steps, steps, u, rd.v, progress, "reaction-diffusion");
  rd.stats.steps = steps;
  rd.stats.dt = settings.duration / steps;
  rd.stats.diffusion_u = gs.diffusion_u;
  rd.stats.grid_wavelength = grid.wavelength;
  rd.stats.scale = S;
  if (!rd.v.empty()) {
    const auto [lo, hi] = std::minmax_element(rd.v.begin(), rd.v.end());
    rd.stats.v_min = *lo, rd.stats.v_max = *hi;
  }
  return rd;
}

}  // namespace kiln
