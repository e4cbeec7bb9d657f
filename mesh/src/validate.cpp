// Counting what is wrong with a mesh without refusing it. Edges and triangles are keyed into
// 64-bit / sorted-triple keys and sorted (O(n log n)), which is cache friendly and handles a
// million triangles in well under a second.
#include "kiln/mesh/validate.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>

#include "kiln/mesh/weld.h"

namespace kiln {

namespace {

struct TripleHash {
  size_t operator()(const std::array<uint32_t, 3>& k) const {
    uint64_t h = k[0];
    h = h * 0x9E3779B97F4A7C15ull ^ k[1];
    h = h * 0x9E3779B97F4A7C15ull ^ k[2];
    return size_t(h ^ (h >> 29));
  }
};

double bounds_diagonal_sq(const std::vector<Vec2>& values) {
  if (values.empty()) return 0;
  Vec2 lo = values[0], hi = values[0];
  for (const Vec2& v : values) {
    lo = {std::fmin(lo.x, v.x), std::fmin(lo.y, v.y)};
    hi = {std::fmax(hi.x, v.x), std::fmax(hi.y, v.y)};
  }
  Vec2 d = hi - lo;
  return d.x * d.x + d.y * d.y;
}

std::string count_line(size_t n, const char* singular, const char* plural) {
  return std::to_string(n) + " " + (n == 1 ? singular : plural);
}

// One side of an edge of the welded surface: its key (welded ends, low first) and the UV set 0
// values at those ends (NaN without UVs).
struct EdgeSide {
  uint64_t key;
  Vec2 uv_lo, uv_hi;
  bool operator<(const EdgeSide& o) const { return key < o.key; }
};

}  // namespace

MeshProblems inspect(const Object& object) {
  MeshProblems p;
  const auto& tris = object.triangles;

  Bounds3 box;
  for (const Vec3& v : object.positions) box.extend(v);
  const double diag = box.diagonal();
  const double area_eps = 1e-12 * diag * diag;

  std::vector<uint8_t> used(object.positions.size(), 0);
  // Vertices split only because their attributes differ (glTF, UV seams) are one vertex.
  const std::vector<uint32_t> weld = weld_positions(object.positions);
  const bool uvs = object.has_uvs(0);
  const Vec2 none{NAN, NAN};
  std::vector<EdgeSide> edges;
  edges.reserve(3 * tris.size());
  std::unordered_set<std::array<uint32_t, 3>, TripleHash> seen;
  seen.reserve(tris.size());
  for (size_t ti = 0; ti < tris.size(); ++ti) {
    const auto& t = tris[ti];
    for (int c = 0; c < 3; ++c) used[t[c]] = 1;
    const Vec3 a = object.positions[t[0]], b = object.positions[t[1]], c = object.positions[t[2]];
    if (0.5 * length(cross(b - a, c - a)) <= area_eps) ++p.zero_area_triangles;
    std::array<uint32_t, 3> key{weld[t[0]], weld[t[1]], weld[t[2]]};
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) ++p.duplicate_triangles;
    for (int e = 0; e < 3; ++e) {
      uint32_t u = weld[t[e]], v = weld[t[(e + 1) % 3]];
      if (u == v) continue;  // a repeated vertex makes no edge
      Vec2 uu = uvs ? object.uvs[0].at(ti, e) : none, uv = uvs ? object.uvs[0].at(ti, (e + 1) % 3) : none;
      if (u > v) std::swap(u, v), std::swap(uu, uv);
      edges.push_back({uint64_t(u) << 32 | v, uu, uv});
    }
  }
  std::sort(edges.begin(), edges.end());
  auto same_uv = [](Vec2 a, Vec2 b) { return a.x == b.x && a.y == b.y; };
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    if (j - i == 1) ++p.boundary_edges;
    else if (j - i > 2) ++p.nonmanifold_edges;
    else if (uvs && !(same_uv(edges[i].uv_lo, edges[i + 1].uv_lo) && same_uv(edges[i].uv_hi, edges[i + 1].uv_hi)))
      ++p.uv_seam_edges;  // one edge of the surface, two edges in UV space
    i = j;
  }
  p.unreferenced_vertices = size_t(std::count(used.begin(), used.end(), uint8_t(0)));

  if (object.has_uvs(0)) {
    const auto& uv = object.uvs[0];
    const double uv_eps = 1e-12 * bounds_diagonal_sq(uv.values);
    for (size_t t = 0; t < tris.size(); ++t) {
      Vec2 a = uv.at(t, 0), b = uv.at(t, 1), c = uv.at(t, 2);
      double area = 0.5 * cross(b - a, c - a);
      if (std::fabs(area) <= uv_eps) ++p.zero_area_uv_triangles;
      else if (area < 0) ++p.flipped_uv_triangles;
    }
  }
  return p;
}

MeshProblems inspect(const Model& model) {
  MeshProblems total;
  for (const Object& o : model.objects) {
    MeshProblems p = inspect(o);
    total.zero_area_triangles += p.zero_area_triangles;
    total.duplicate_triangles += p.duplicate_triangles;
    total.nonmanifold_edges += p.nonmanifold_edges;
    total.boundary_edges += p.boundary_edges;
    total.uv_seam_edges += p.uv_seam_edges;
    total.unreferenced_vertices += p.unreferenced_vertices;
    total.zero_area_uv_triangles += p.zero_area_uv_triangles;
    total.flipped_uv_triangles += p.flipped_uv_triangles;
  }
  total.objects_with_computed_normals = model.objects_with_computed_normals;
  return total;
}

std::vector<std::string> describe(const MeshProblems& p) {
  std::vector<std::string> lines;
  auto add = [&](size_t n, const char* singular, const char* plural) {
    if (n) lines.push_back(count_line(n, singular, plural));
  };
  add(p.zero_area_triangles, "zero-area triangle", "zero-area triangles");
  add(p.duplicate_triangles, "duplicate triangle", "duplicate triangles");
  add(p.nonmanifold_edges, "non-manifold edge", "non-manifold edges");
  add(p.boundary_edges, "boundary edge", "boundary edges");
  add(p.unreferenced_vertices, "unreferenced vertex", "unreferenced vertices");
  add(p.zero_area_uv_triangles, "zero-area UV triangle", "zero-area UV triangles");
  add(p.flipped_uv_triangles, "flipped (mirrored) UV triangle", "flipped (mirrored) UV triangles");
  if (p.objects_with_computed_normals)
    lines.push_back(count_line(p.objects_with_computed_normals, "object", "objects") + " with computed normals");
  return lines;
}

}  // namespace kiln
