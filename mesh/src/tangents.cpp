// MikkTSpace tangent frames: M. S. Mikkelsen, "Simulation of Wrinkled Surfaces Revisited",
// MSc thesis, University of Copenhagen, 2008 (chapter on the tangent space standard), following
// the contract documented in the public mikktspace.h interface. Implemented from that
// description; no code taken from an implementation.
//
// The construction, step by step:
// 1. Vertices are identified by value: two corners are the same vertex when position, normal and
//    UV are bit-for-bit equal (index layout does not matter, seams and hard edges split).
// 2. Per triangle: the tangent is dP/du (from the position and UV edge differences), normalized;
//    its orientation is the sign of the UV area. Triangles with zero UV area have no
//    orientation and no tangent ("group with any").
// 3. Triangles sharing an edge whose two end vertices are the same (by value) are neighbours.
//    Around each vertex the corners are split into groups: fans of neighbouring triangles of one
//    orientation. Opposite orientations are never averaged; an unoriented triangle adopts the
//    orientation of the first group that reaches it.
// 4. A group's tangent is the sum over its corners of (corner angle) * normalize(face tangent
//    projected orthogonal to the vertex normal), normalized. The corner angle is measured
//    between the two triangle edges projected into the vertex's tangent plane.
// 5. w = +1 for orientation-preserving groups (positive UV area), -1 otherwise, so that
//    bitangent = w * cross(N, T).
// 6. Corners left without a tangent (index-degenerate triangles, groups of zero-UV-area faces,
//    face tangents parallel to the normal) take one from the same vertex elsewhere, else from
//    the other corners of their triangle, else any unit vector orthogonal to the normal.
#include "kiln/mesh/tangents.h"

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "kiln/mesh/error.h"

namespace kiln {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

std::string object_label(const Object& o) { return "object '" + o.name + "'"; }

// Corner attribute checks: compute_tangents is public and may get a hand-built object, so bad
// indices or non-finite values become kiln::Error instead of UB (NaN would also break sorting).
template <class T>
void check_attribute(const Object& o, const CornerAttribute<T>& a, const char* what) {
  size_t corners = 3 * o.triangles.size();
  if (a.index.size() != corners)
    throw Error("compute_tangents: " + object_label(o) + ": " + what + " has " + std::to_string(a.index.size()) +
                " corner indices, expected " + std::to_string(corners));
  for (size_t k = 0; k < corners; ++k) {
    if (a.index[k] >= a.values.size())
      throw Error("compute_tangents: " + object_label(o) + ": triangle " + std::to_string(k / 3) + " corner " +
                  std::to_string(k % 3) + ": " + what + " index " + std::to_string(a.index[k]) + " out of range (" +
                  std::to_string(a.values.size()) + " values)");
    if (!isfinite(a.values[a.index[k]]))
      throw Error("compute_tangents: " + object_label(o) + ": triangle " + std::to_string(k / 3) + " corner " +
                  std::to_string(k % 3) + ": non-finite " + what);
  }
}

void check_input(const Object& o, int uv_set) {
  // Corner indices are 32-bit with the top bit reserved (edge direction in edge_neighbours).
  if (o.triangles.size() > (kNone >> 1) / 3)
    throw Error("compute_tangents: " + object_label(o) + ": too many triangles (" + std::to_string(o.triangles.size()) + ")");
  if (o.normals.empty()) throw Error("compute_tangents: " + object_label(o) + " has no normals");
  if (!o.has_uvs(uv_set))
    throw Error("compute_tangents: " + object_label(o) + " has no UV set " + std::to_string(uv_set) + " (" +
                std::to_string(o.uvs.size()) + " sets)");
  for (size_t t = 0; t < o.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      uint32_t p = o.triangles[t][c];
      if (p >= o.positions.size())
        throw Error("compute_tangents: " + object_label(o) + ": triangle " + std::to_string(t) + " corner " +
                    std::to_string(c) + ": position index " + std::to_string(p) + " out of range (" +
                    std::to_string(o.positions.size()) + " positions)");
      if (!isfinite(o.positions[p]))
        throw Error("compute_tangents: " + object_label(o) + ": triangle " + std::to_string(t) + " corner " +
                    std::to_string(c) + ": non-finite position");
    }
  check_attribute(o, o.normals, "normal");
  check_attribute(o, o.uvs[uv_set], "UV");
}

// Read access to the per-corner values that identify a vertex; k = 3 * triangle + corner.
struct Corners {
  const Object& o;
  const CornerAttribute<Vec2>& uvs;
  Vec3 p(uint32_t k) const { return o.positions[o.triangles[k / 3][k % 3]]; }
  Vec3 n(uint32_t k) const { return o.normals.values[o.normals.index[k]]; }
  Vec2 uv(uint32_t k) const { return uvs.values[uvs.index[k]]; }
  bool same(uint32_t a, uint32_t b) const { return p(a) == p(b) && n(a) == n(b) && uv(a) == uv(b); }
  // Consistent with `same`: -0.0 and 0.0 compare equal, so both hash as +0.0.
  uint64_t hash(uint32_t k) const {
    Vec3 pk = p(k), nk = n(k);
    Vec2 tk = uv(k);
    const double v[8] = {pk.x, pk.y, pk.z, nk.x, nk.y, nk.z, tk.x, tk.y};
    uint64_t h = 0x9e3779b97f4a7c15ull;
    for (double x : v) {
      h ^= std::bit_cast<uint64_t>(x + 0.0) + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
      h *= 0xff51afd7ed558ccdull;
      h ^= h >> 33;
    }
    return h;
  }
};

// Step 1: vertex id per corner, equal ids for equal (position, normal, uv). Corners are sorted
// by hash; within a run of equal hashes values are compared exactly (collisions get own ids).
std::vector<uint32_t> weld(const Corners& corners, uint32_t count) {
  std::vector<std::pair<uint64_t, uint32_t>> order(count);
  for (uint32_t k = 0; k < count; ++k) order[k] = {corners.hash(k), k};
  std::sort(order.begin(), order.end());
  std::vector<uint32_t> id(count);
  uint32_t next = 0;
  for (size_t i = 0; i < order.size();) {
    size_t run = i;
    while (run < order.size() && order[run].first == order[i].first) ++run;
    for (size_t j = i; j < run; ++j) {
      uint32_t k = order[j].second;
      size_t r = i;
      while (r < j && !corners.same(order[r].second, k)) ++r;
      id[k] = r < j ? id[order[r].second] : next++;
    }
    i = run;
  }
  return id;
}

// Step 3: neighbour triangle across each edge (kNone if none). Edge e of triangle t runs from
// corner e to corner e+1. An edge a->b pairs with an opposite edge b->a of another triangle;
// on non-manifold edges pairs are formed in corner order, each half-edge used once.
std::vector<uint32_t> edge_neighbours(const std::vector<uint32_t>& vid, const std::vector<char>& usable) {
  // (undirected key lo:hi, corner k with the top bit set for an edge running hi -> lo)
  constexpr uint32_t kBackward = 1u << 31;
  std::vector<std::pair<uint64_t, uint32_t>> edges;
  edges.reserve(vid.size());
  for (uint32_t k = 0; k < vid.size(); ++k) {
    if (!usable[k / 3]) continue;
    uint32_t a = vid[k], b = vid[3 * (k / 3) + (k % 3 + 1) % 3];
    uint64_t key = a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a);
    edges.push_back({key, a < b ? k : (k | kBackward)});
  }
  std::sort(edges.begin(), edges.end());
  std::vector<uint32_t> neighbour(vid.size(), kNone);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i, b = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    while (b < j && !(edges[b].second & kBackward)) ++b;
    // Forward edges are edges[i, b), backward ones edges[b, j), each in corner order.
    for (size_t f = i, r = b; f < b && r < j; ++f, ++r) {
      uint32_t kf = edges[f].second, kb = edges[r].second & ~kBackward;
      neighbour[kf] = kb / 3;
      neighbour[kb] = kf / 3;
    }
    i = j;
  }
  return neighbour;
}

// Any unit vector orthogonal to n (n unit or zero): cross with the axis least aligned with n.
Vec3 any_orthogonal(Vec3 n) {
  Vec3 a = std::fabs(n.x) <= std::fabs(n.y) && std::fabs(n.x) <= std::fabs(n.z) ? Vec3{1, 0, 0}
           : std::fabs(n.y) <= std::fabs(n.z)                              ? Vec3{0, 1, 0}
                                                                           : Vec3{0, 0, 1};
  Vec3 t = normalize(cross(n, a));
  return t == Vec3{} ? Vec3{1, 0, 0} : t;
}

Vec3 project_unit(Vec3 v, Vec3 n) { return normalize(v - n * dot(n, v)); }

}  // namespace

void compute_tangents(Object& object, int uv_set) {
  check_input(object, uv_set);
  const size_t tris = object.triangles.size();

  const Corners corner{object, object.uvs[uv_set]};
  const uint32_t count = uint32_t(3 * tris);
  const std::vector<uint32_t> vid = weld(corner, count);

  // Step 2: per-triangle unit tangent and orientation. Index-degenerate triangles (two corners
  // the same vertex) take no part in grouping; their corners are filled in step 6.
  std::vector<Vec3> face_tangent(tris);
  std::vector<int> orientation(tris, 0);
  std::vector<char> usable(tris, 0);
  for (uint32_t t = 0; t < tris; ++t) {
    const uint32_t* v = &vid[3 * t];
    usable[t] = v[0] != v[1] && v[1] != v[2] && v[0] != v[2];
    Vec3 p0 = corner.p(3 * t), d1 = corner.p(3 * t + 1) - p0, d2 = corner.p(3 * t + 2) - p0;
    Vec2 uv0 = corner.uv(3 * t), t1 = corner.uv(3 * t + 1) - uv0, t2 = corner.uv(3 * t + 2) - uv0;
    double area2 = cross(t1, t2);
    if (area2 == 0 || !std::isfinite(area2)) continue;
    orientation[t] = area2 > 0 ? 1 : -1;
    // dP/du = (t2.y d1 - t1.y d2) / area2; only the direction is kept.
    face_tangent[t] = normalize((d1 * t2.y - d2 * t1.y) * double(orientation[t]));
  }
  const std::vector<uint32_t> neighbour = edge_neighbours(vid, usable);

  // Step 3: groups. Pass 1 seeds groups only at oriented triangles so every group has an
  // orientation that unoriented triangles can adopt; pass 2 groups what is left.
  std::vector<uint32_t> group(count, kNone);
  std::vector<int> group_orientation;
  std::vector<uint32_t> stack;
  auto grow = [&](uint32_t seed, bool adopt) {
    uint32_t g = uint32_t(group_orientation.size());
    int og = orientation[seed / 3];
    group_orientation.push_back(og);
    group[seed] = g;
    stack.assign(1, seed);
    while (!stack.empty()) {
      uint32_t k = stack.back();
      stack.pop_back();
      uint32_t t = k / 3, c = k % 3, v = vid[k];
      // The two edges of t that touch corner c: edge c (c -> c+1) and edge c+2 (c+2 -> c).
      for (uint32_t e : {c, (c + 2) % 3}) {
        uint32_t u = neighbour[3 * t + e];
        if (u == kNone) continue;
        uint32_t cu = 0;
        while (cu < 3 && vid[3 * u + cu] != v) ++cu;
        if (cu == 3 || group[3 * u + cu] != kNone) continue;
        if (orientation[u] != og) {
          if (!(adopt && orientation[u] == 0)) continue;
          orientation[u] = og;  // an unoriented triangle joins the first group reaching it
        }
        group[3 * u + cu] = g;
        stack.push_back(3 * u + cu);
      }
    }
  };
  std::vector<char> oriented(tris);
  for (size_t t = 0; t < tris; ++t) oriented[t] = orientation[t] != 0;
  for (uint32_t k = 0; k < count; ++k)
    if (usable[k / 3] && oriented[k / 3] && group[k] == kNone) grow(k, true);
  for (uint32_t k = 0; k < count; ++k)
    if (usable[k / 3] && group[k] == kNone) grow(k, false);

  // Step 4: angle-weighted sum of projected unit face tangents per group.
  std::vector<Vec3> sum(group_orientation.size());
  for (uint32_t k = 0; k < count; ++k) {
    if (group[k] == kNone) continue;
    uint32_t t = k / 3, c = k % 3;
    Vec3 n = normalize(corner.n(k));
    Vec3 ft = project_unit(face_tangent[t], n);
    if (ft == Vec3{}) continue;
    Vec3 e1 = project_unit(corner.p(3 * t + (c + 1) % 3) - corner.p(k), n);
    Vec3 e2 = project_unit(corner.p(3 * t + (c + 2) % 3) - corner.p(k), n);
    // A zero projected edge gives cos 0 (a right angle), as in the reference interface.
    double angle = std::acos(std::clamp(dot(e1, e2), -1.0, 1.0));
    sum[group[k]] += ft * angle;
  }

  // Step 5: one stored value per group with a tangent, shared by its corners.
  CornerAttribute<Vec4> tangents;
  tangents.index.assign(count, kNone);
  std::vector<uint32_t> slot(group_orientation.size(), kNone);
  for (size_t g = 0; g < slot.size(); ++g) {
    Vec3 t = normalize(sum[g]);
    if (t == Vec3{}) continue;
    slot[g] = uint32_t(tangents.values.size());
    tangents.values.push_back({t.x, t.y, t.z, group_orientation[g] < 0 ? -1.0 : 1.0});
  }
  auto group_slot = [&](uint32_t k) { return group[k] == kNone ? kNone : slot[group[k]]; };
  for (uint32_t k = 0; k < count; ++k) tangents.index[k] = group_slot(k);

  // Step 6a: a corner without a tangent shares the first tangent of the same vertex.
  std::vector<uint32_t> first_of_vertex(count, kNone);
  for (uint32_t k = 0; k < count; ++k)
    if (tangents.index[k] != kNone && first_of_vertex[vid[k]] == kNone) first_of_vertex[vid[k]] = k;
  for (uint32_t k = 0; k < count; ++k)
    if (tangents.index[k] == kNone && first_of_vertex[vid[k]] != kNone)
      tangents.index[k] = tangents.index[first_of_vertex[vid[k]]];
  // Step 6b/c: else the projection of a triangle neighbour corner's group tangent, else any
  // orthogonal vector; w follows the donor or the triangle's orientation.
  for (uint32_t k = 0; k < count; ++k) {
    if (tangents.index[k] != kNone) continue;
    uint32_t t = k / 3;
    Vec3 n = normalize(corner.n(k));
    Vec4 r{0, 0, 0, orientation[t] < 0 ? -1.0 : 1.0};
    for (uint32_t j = 3 * t; j < 3 * t + 3; ++j) {
      if (group_slot(j) == kNone) continue;
      Vec4 d = tangents.values[group_slot(j)];
      Vec3 p = project_unit(d.xyz(), n);
      if (p != Vec3{}) {
        r = {p.x, p.y, p.z, d.w};
        break;
      }
    }
    if (r.xyz() == Vec3{}) {
      Vec3 p = n == Vec3{} ? Vec3{1, 0, 0} : any_orthogonal(n);
      r = {p.x, p.y, p.z, r.w};
    }
    tangents.index[k] = uint32_t(tangents.values.size());
    tangents.values.push_back(r);
  }
  object.tangents = std::move(tangents);
}

}  // namespace kiln
