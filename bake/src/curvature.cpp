// Mean curvature of a triangle mesh and the curvature map read off it.
//
// Meyer, Desbrun, Schroeder & Barr, "Discrete Differential-Geometry Operators for Triangulated
// 2-Manifolds" (VisMath 2002 / 2003): the mean-curvature normal at vertex i is
//   K(x_i) = 1 / (2 A_mixed) * sum_j (cot a_ij + cot b_ij) (x_i - x_j)  = 2 H n,
// the sum over the one-ring edges, a_ij and b_ij the angles opposite edge ij. A_mixed is the
// Voronoi area of i inside each non-obtuse triangle (1/8 sum |x_i - x_j|^2 cot(opposite)),
// area/2 of a triangle obtuse at i, area/4 of a triangle obtuse elsewhere (section 3.3, fig. 4),
// so the areas tile the surface even on obtuse triangulations. H = dot(K, n) / 2 with n the
// area-weighted vertex normal, which gives the sign (convex about n: positive).
//
// Robustness (the paper assumes a closed 2-manifold of non-degenerate triangles):
// - Exactly equal positions are welded (kiln/mesh/weld.h), so a file that splits vertices at UV
//   seams (glTF) is still closed there.
// - A triangle with a repeated vertex or zero area (relative to its longest edge) adds nothing;
//   cotangents are clamped to +-100 (angles under ~0.6 degrees), so slivers stay finite.
// - Vertices on a boundary edge (one triangle) or a non-manifold edge (three or more), or with
//   no area or no normal, have no meaningful one-ring: they take the mean H of their regular
//   neighbours, or 0.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "cotangent.h"
#include "kiln/bake/geometry_maps.h"
#include "kiln/mesh/weld.h"

namespace kiln {

namespace {

constexpr double kMaxCot = 100.0;
constexpr double kFlat = 1e-9;  // |H| * diagonal below this is rounding noise of a flat surface

std::vector<double> object_curvature(const Object& o) {
  const size_t nv = o.positions.size();
  std::vector<Vec3> p(nv);
  Bounds3 box;
  for (size_t v = 0; v < nv; ++v) {
    p[v] = o.transform.is_identity() ? o.positions[v] : transform_point(o.transform, o.positions[v]);
    if (isfinite(p[v])) box.extend(p[v]);
  }
  uint32_t nw = 0;
  // Welded in the object's own coordinates, as the file gave them: the transform could round two
  // distinct positions onto one.
  std::vector<uint32_t> w = weld_positions(o.positions, &nw);
  std::vector<Vec3> wp(nw), K(nw), normal(nw);
  for (size_t v = 0; v < nv; ++v) wp[w[v]] = p[v];
  std::vector<double> area(nw, 0.0);
  std::vector<uint8_t> irregular(nw, 0);

  // Edge use counts: a sorted list of undirected edge keys, counted in runs.
  std::vector<uint64_t> edges;
  edges.reserve(o.triangles.size() * 3);
  for (const auto& t : o.triangles) {
    uint32_t i[3] = {w[t[0]], w[t[1]], w[t[2]]};
    if (i[0] == i[1] || i[1] == i[2] || i[0] == i[2]) {
      for (uint32_t v : i) irregular[v] = 1;  // a collapsed triangle: its vertices' rings are not discs
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      uint32_t a = i[c], b = i[(c + 1) % 3];
      edges.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
    }
    const Vec3 x[3] = {wp[i[0]], wp[i[1]], wp[i[2]]};
    const detail::CotangentTriangle ct = detail::cotangent_triangle(x, kMaxCot);
    if (!ct.valid) continue;  // zero area: no angles, no area
    for (int c = 0; c < 3; ++c) {
      int j = (c + 1) % 3, k = (c + 2) % 3;
      // Edge c-j is opposite corner k, edge c-k opposite corner j.
      K[i[c]] += (x[c] - x[j]) * ct.cot[k] + (x[c] - x[k]) * ct.cot[j];
      normal[i[c]] += ct.twice_normal;
      area[i[c]] += ct.mixed_area[c];
    }
  }
  std::sort(edges.begin(), edges.end());
  for (size_t a = 0; a < edges.size();) {
    size_t b = a;
    while (b < edges.size() && edges[b] == edges[a]) ++b;
    if (b - a != 2) irregular[edges[a] >> 32] = irregular[edges[a] & 0xffffffffu] = 1;
    a = b;
  }

  const double diagonal = box.empty() ? 0.0 : length(box.extent());
  std::vector<double> H(nw, 0.0);
  for (uint32_t v = 0; v < nw; ++v) {
    Vec3 n = normalize(normal[v]);
    double h = area[v] > 0 ? dot(K[v], n) / (4 * area[v]) : 0.0;
    if (irregular[v] || area[v] <= 0 || n == Vec3{} || !std::isfinite(h)) {
      irregular[v] = 1;
      continue;
    }
    H[v] = std::abs(h) * diagonal < kFlat ? 0.0 : h;
  }
  // Irregular vertices: the mean of their regular neighbours (one pass, in the input's order of
  // triangles, so the result does not depend on threads).
  std::vector<double> sum(nw, 0.0);
  std::vector<uint32_t> count(nw, 0);
  for (const auto& t : o.triangles) {
    uint32_t i[3] = {w[t[0]], w[t[1]], w[t[2]]};
    for (int c = 0; c < 3; ++c) {
      if (!irregular[i[c]]) continue;
      for (int d = 0; d < 3; ++d)
        if (i[d] != i[c] && !irregular[i[d]]) sum[i[c]] += H[i[d]], ++count[i[c]];
    }
  }
  for (uint32_t v = 0; v < nw; ++v)
    if (irregular[v]) H[v] = count[v] ? sum[v] / count[v] : 0.0;

  std::vector<double> out(nv);
  for (size_t v = 0; v < nv; ++v) out[v] = H[w[v]];
  return out;
}

}  // namespace

std::vector<std::vector<double>> vertex_mean_curvature(const Model& model) {
  std::vector<std::vector<double>> out(model.objects.size());
  tbb::parallel_for(size_t(0), model.objects.size(), [&](size_t i) { out[i] = object_curvature(model.objects[i]); });
  return out;
}

CurvatureValues curvature_values(const Model& surface, const GBuffer& g, const std::vector<TexelSample>& hits) {
  const std::vector<std::vector<double>> H = vertex_mean_curvature(surface);
  CurvatureValues cm;
  const size_t texels = size_t(g.width) * g.height;
  std::vector<double>& k = cm.k;
  k.assign(texels, 0.0);
  cm.filled.assign(texels, 0);
  std::vector<size_t> row_misses(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      const size_t t = size_t(y) * g.width + x, base = t * g.samples_per_texel;
      bool covered = false;
      int n = 0;
      double sum = 0;
      for (int s = 0; s < g.samples_per_texel; ++s) {
        if (!g.samples[base + s].covered()) continue;
        covered = true;
        const TexelSample& h = hits[base + s];
        if (!h.covered()) continue;
        const auto& tri = surface.objects[h.object].triangles[h.triangle];
        const std::vector<double>& hv = H[h.object];
        sum += hv[tri[0]] * h.b0() + hv[tri[1]] * h.b1 + hv[tri[2]] * h.b2;
        ++n;
      }
      if (n) k[t] = sum / n, cm.filled[t] = 1;
      else if (covered) ++row_misses[y];
    }
  });
  for (size_t m : row_misses) cm.misses += m;
  return cm;
}

CurvatureMap encode_curvature(const CurvatureValues& v, int width, int height, double scale) {
  CurvatureMap cm;
  cm.filled = v.filled;
  cm.misses = v.misses;
  const std::vector<double>& k = v.k;
  const size_t texels = size_t(width) * height;
  if (!(scale > 0)) {
    std::vector<double> mags;
    for (size_t t = 0; t < texels; ++t)
      if (cm.filled[t]) mags.push_back(std::abs(k[t]));
    double p99 = 0;
    if (!mags.empty()) {
      size_t at = size_t(std::ceil(0.99 * double(mags.size())));  // nearest-rank percentile
      at = std::min(mags.size(), std::max<size_t>(at, 1)) - 1;
      std::nth_element(mags.begin(), mags.begin() + at, mags.end());
      p99 = mags[at];
      if (!(p99 > 0)) p99 = *std::max_element(mags.begin(), mags.end());  // fewer than 1% curved texels
    }
    scale = p99 > 0 ? 0.5 / p99 : 1.0;
  }
  cm.scale = scale;
  // Background (never filled, beyond the padding) reads as flat.
  cm.map = {"curvature", Image(width, height, 1, 0.5f), PixelType::UInt16, ".png", true, {}};
  for (size_t t = 0; t < texels; ++t)
    if (cm.filled[t]) cm.map.image.pixels[t] = float(std::clamp(0.5 + k[t] * scale, 0.0, 1.0));
  return cm;
}

CurvatureMap bake_curvature(const Model& surface, const GBuffer& g, const std::vector<TexelSample>& hits,
                            double scale) {
  return encode_curvature(curvature_values(surface, g, hits), g.width, g.height, scale);
}

}  // namespace kiln
