// Gathering and face adjacency for the atlas builder (see atlas_mesh.h).
#include "atlas_mesh.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "kiln/mesh/weld.h"

namespace kiln::detail {

namespace {
bool same(Vec3 a, Vec3 b) { return length(a - b) <= 1e-6; }
}  // namespace

AtlasMesh build_atlas_mesh(const Model& model, const std::vector<uint32_t>& objects) {
  AtlasMesh m;
  for (uint32_t oi : objects) {
    const Object& o = model.objects[oi];
    uint32_t base = uint32_t(m.positions.size());
    for (const Vec3& p : o.positions) m.positions.push_back(transform_point(o.transform, p));
    // Welded in the object's own coordinates, as the file gave them (the transform could round
    // two distinct positions onto one).
    uint32_t count = 0;
    for (uint32_t w : weld_positions(o.positions, &count)) m.welded.push_back(m.welded_count + w);
    m.welded_count += count;
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      const auto& tri = o.triangles[t];
      m.triangles.push_back({base + tri[0], base + tri[1], base + tri[2]});
      m.object.push_back(oi);
      m.source_triangle.push_back(uint32_t(t));
    }
  }
  size_t n = m.triangles.size();
  m.normal.resize(n);
  m.centroid.resize(n);
  m.area.resize(n);
  m.degenerate.assign(n, 0);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 1 << 14), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t f = r.begin(); f != r.end(); ++f) {
      Vec3 a = m.positions[m.triangles[f][0]], b = m.positions[m.triangles[f][1]], c = m.positions[m.triangles[f][2]];
      Vec3 cr = cross(b - a, c - a);
      double area = 0.5 * length(cr);
      double longest = std::max({length(b - a), length(c - b), length(a - c)});
      m.centroid[f] = (a + b + c) / 3.0;
      bool degenerate = !(area > 1e-10 * longest * longest) || !std::isfinite(area);
      m.degenerate[f] = degenerate;
      m.area[f] = degenerate ? 0.0 : area;
      m.normal[f] = degenerate ? Vec3{} : cr / (2 * area);
    }
  });
  m.degenerate_faces = size_t(std::count(m.degenerate.begin(), m.degenerate.end(), uint8_t(1)));

  // Half-edges sorted by undirected key of welded ends, so each edge's sides are adjacent in the
  // list and the result does not depend on hash order. split_key: the same edge by position index.
  struct Half {
    uint64_t key, split_key;
    uint32_t face;
    uint8_t corner;
    bool forward;  // from the smaller welded vertex to the larger
  };
  auto undirected = [](uint32_t a, uint32_t b) { return (uint64_t(std::min(a, b)) << 32) | std::max(a, b); };
  std::vector<Half> halves;
  halves.reserve(3 * n);
  for (uint32_t f = 0; f < n; ++f)
    for (uint8_t c = 0; c < 3; ++c) {
      uint32_t a = m.triangles[f][c], b = m.triangles[f][(c + 1) % 3];
      uint32_t wa = m.welded[a], wb = m.welded[b];
      if (wa == wb) continue;
      halves.push_back({undirected(wa, wb), undirected(a, b), f, c, wa < wb});
    }
  // (key, face, corner) is unique: the parallel sort's order does not depend on the threads.
  tbb::parallel_sort(halves.begin(), halves.end(), [](const Half& x, const Half& y) {
    return x.key != y.key ? x.key < y.key : x.face != y.face ? x.face < y.face : x.corner < y.corner;
  });
  m.neighbor.assign(n, {kNone, kNone, kNone});
  m.neighbor_edge.assign(n, {0, 0, 0});
  m.forced_cut_edges.assign(n, 0);
  auto corner_normal = [&](uint32_t f, int c) -> const Vec3* {
    const Object& o = model.objects[m.object[f]];
    if (o.normals.index.size() != 3 * o.triangles.size()) return nullptr;  // absent (or inconsistent)
    return &o.normals.at(m.source_triangle[f], c);
  };
  auto material = [&](uint32_t f) {
    const Object& o = model.objects[m.object[f]];
    return o.materials.size() != o.triangles.size() ? kNoMaterial : o.materials[m.source_triangle[f]];
  };
  // Joins the two sides x, y of one edge unless the segmentation must cut there.
  auto join = [&](const Half& x, const Half& y) {
    if (x.forward == y.forward) return;  // inconsistently oriented
    uint32_t f = x.face, g = y.face;
    // f's edge c runs a -> b; g's edge runs b -> a, so g's corner e is b and e+1 is a.
    bool cut = m.degenerate[f] || m.degenerate[g] || f == g;
    bool forced = false;
    if (!cut && material(f) != material(g)) forced = true;
    const Vec3 *fa = corner_normal(f, x.corner), *fb = corner_normal(f, (x.corner + 1) % 3);
    const Vec3 *ga = corner_normal(g, (y.corner + 1) % 3), *gb = corner_normal(g, y.corner);
    if (!cut && fa && ga && (!same(*fa, *ga) || !same(*fb, *gb))) forced = true;
    if (forced) {
      m.forced_cut_edges[f] |= uint8_t(1u << x.corner);
      m.forced_cut_edges[g] |= uint8_t(1u << y.corner);
    }
    if (!cut && !forced) {
      m.neighbor[f][x.corner] = g;
      m.neighbor_edge[f][x.corner] = y.corner;
      m.neighbor[g][y.corner] = f;
      m.neighbor_edge[g][y.corner] = x.corner;
    }
  };
  for (size_t i = 0; i < halves.size();) {
    size_t j = i;
    while (j < halves.size() && halves[j].key == halves[i].key) ++j;
    if (j - i == 2) join(halves[i], halves[i + 1]);
    if (j - i > 2) {
      // Non-manifold once welded: only sides that share the edge by position index join (each
      // copy of a surface stored twice keeps its own adjacency, as before welding).
      m.nonmanifold_edges++;
      std::stable_sort(halves.begin() + long(i), halves.begin() + long(j),
                       [](const Half& x, const Half& y) { return x.split_key < y.split_key; });
      for (size_t a = i; a < j;) {
        size_t b = a;
        while (b < j && halves[b].split_key == halves[a].split_key) ++b;
        if (b - a == 2) join(halves[a], halves[a + 1]);
        a = b;
      }
    }
    i = j;
  }
  return m;
}

std::vector<Vec3> mean_normals(const AtlasMesh& mesh, const std::vector<uint32_t>& label, size_t charts) {
  std::vector<Vec3> mean(charts, Vec3{0, 0, 0});
  for (uint32_t f = 0; f < mesh.face_count(); ++f)
    if (label[f] != kNone) mean[label[f]] = mean[label[f]] + mesh.normal[f] * mesh.area[f];
  for (Vec3& m : mean) m = length(m) > 0 ? normalize(m) : m;
  return mean;
}

}  // namespace kiln::detail
