// The reaction-diffusion simulation mesh: conforming refinement by edge bisection, and the lookup
// of an input surface point in it.
//
// Why bisection of marked edges (and not 1-to-4 rounds of every triangle, or per-triangle
// segment counts): a global 1-to-4 round refines small triangles with the large ones, so a mesh
// with a few big triangles among many small ones would grow far beyond what the pattern needs;
// per-triangle counts leave T-junctions where neighbours disagree. Here each round marks every
// edge longer than the bound, and every triangle with a marked edge also marks its longest edge
// (repeated until nothing changes: the closure of Rivara's longest-edge bisection). A marked edge
// is split at its midpoint, shared by both its triangles, so the mesh stays conforming; a
// triangle is bisected through its longest edge's midpoint first and its halves then through
// their other marked edges (2, 3 or 4 children), which keeps angles bounded away from 0 (Rivara
// 1984). Only edges longer than the bound, and those the closure needs, are split.
#include <algorithm>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/mesh/weld.h"
#include "rd_refinement.h"

namespace kiln::detail {

namespace {

using Node = SurfaceReactionDiffusion::Node;

uint64_t edge_key(uint32_t a, uint32_t b) { return uint64_t(std::min(a, b)) << 32 | std::max(a, b); }

// The welded objects in world space: one vertex per welded position, a root node per triangle.
void add_roots(const Model& surface, SurfaceReactionDiffusion& out) {
  for (const Object& o : surface.objects) {
    out.object_roots.push_back(uint32_t(out.nodes.size()));
    uint32_t welded = 0;
    const std::vector<uint32_t> w = weld_positions(o.positions, &welded);
    const uint32_t base = uint32_t(out.positions.size());
    out.positions.resize(base + welded);
    for (size_t v = 0; v < o.positions.size(); ++v)
      out.positions[base + w[v]] = o.transform.is_identity() ? o.positions[v] : transform_point(o.transform, o.positions[v]);
    for (const auto& t : o.triangles) {
      Node n;
      n.corners = {base + w[t[0]], base + w[t[1]], base + w[t[2]]};
      n.from = {0, 1, 2};
      out.nodes.push_back(n);
    }
  }
}

// One round over the leaves: mark, close, split. Returns false when no edge is longer than max_edge.
class BisectionRound {
 public:
  BisectionRound(SurfaceReactionDiffusion& m, std::vector<uint32_t>& leaves) : m_(m), leaves_(leaves) {}

  bool run(double max_edge, size_t max_vertices) {
    index_edges();
    bool any = false;
    for (size_t e = 0; e < keys_.size(); ++e)
      if (length2(keys_[e]) > max_edge * max_edge) marked_[e] = 1, any = true;
    if (!any) return false;
    close_marks();
    const size_t added = size_t(std::count(marked_.begin(), marked_.end(), uint8_t(1)));
    if (m_.positions.size() + added > max_vertices)
      throw Error("reaction-diffusion: the simulation mesh would need more than " + std::to_string(max_vertices) +
                  " vertices for edges of at most " + std::to_string(max_edge) +
                  " world units (a larger --rd-scale or a smaller --size needs fewer)");
    midpoint_.assign(keys_.size(), 0);
    for (size_t e = 0; e < keys_.size(); ++e) {  // in key order: the same numbering for any thread count
      if (!marked_[e]) continue;
      midpoint_[e] = uint32_t(m_.positions.size());
      m_.positions.push_back((m_.positions[keys_[e] >> 32] + m_.positions[keys_[e] & 0xffffffffu]) * 0.5);
    }
    std::vector<uint32_t> next;
    next.reserve(leaves_.size() * 2);
    for (size_t l = 0; l < leaves_.size(); ++l) split(l, next);
    leaves_ = std::move(next);
    return true;
  }

 private:
  double length2(uint64_t key) const {
    const Vec3 d = m_.positions[key >> 32] - m_.positions[key & 0xffffffffu];
    return dot(d, d);
  }

  // Every leaf's three edges (c, c+1), as indices into the sorted unique keys.
  void index_edges() {
    keys_.clear();
    keys_.reserve(leaves_.size() * 3);
    for (uint32_t n : leaves_)
      for (int c = 0; c < 3; ++c) keys_.push_back(edge_key(m_.nodes[n].corners[c], m_.nodes[n].corners[(c + 1) % 3]));
    std::sort(keys_.begin(), keys_.end());
    keys_.erase(std::unique(keys_.begin(), keys_.end()), keys_.end());
    leaf_edges_.resize(leaves_.size());
    for (size_t l = 0; l < leaves_.size(); ++l)
      for (int c = 0; c < 3; ++c) {
        const Node& n = m_.nodes[leaves_[l]];
        const uint64_t k = edge_key(n.corners[c], n.corners[(c + 1) % 3]);
        leaf_edges_[l][c] = uint32_t(std::lower_bound(keys_.begin(), keys_.end(), k) - keys_.begin());
      }
    marked_.assign(keys_.size(), 0);
  }

  // The leaf's longest edge (c, c+1); ties go to the smaller key, so both sides of an edge agree.
  int longest(size_t l) const {
    int best = 0;
    for (int c = 1; c < 3; ++c) {
      const uint64_t kb = keys_[leaf_edges_[l][best]], kc = keys_[leaf_edges_[l][c]];
      const double lb = length2(kb), lc = length2(kc);
      if (lc > lb || (lc == lb && kc < kb)) best = c;
    }
    return best;
  }

  void close_marks() {
    for (bool changed = true; changed;) {
      changed = false;
      for (size_t l = 0; l < leaves_.size(); ++l) {
        const auto& e = leaf_edges_[l];
        if (!marked_[e[0]] && !marked_[e[1]] && !marked_[e[2]]) continue;
        uint8_t& m = marked_[e[longest(l)]];
        if (!m) m = 1, changed = true;
      }
    }
  }

  // Children of leaf l, in corner codes of the leaf (0..2 corners, 3 + c the midpoint of edge c).
  void split(size_t l, std::vector<uint32_t>& next) {
    const uint32_t id = leaves_[l];
    const auto& e = leaf_edges_[l];
    if (!marked_[e[0]] && !marked_[e[1]] && !marked_[e[2]]) {
      next.push_back(id);
      return;
    }
    const uint8_t L = uint8_t(longest(l)), a = L, b = (L + 1) % 3, c = (L + 2) % 3;
    const uint8_t mid = 3 + L, q = 3 + c, r = 3 + b;  // q on edge (c, a), r on edge (b, c)
    std::array<std::array<uint8_t, 3>, 4> kids;
    int count = 0;
    if (marked_[e[c]]) {
      kids[count++] = {a, mid, q};
      kids[count++] = {mid, c, q};
    } else {
      kids[count++] = {a, mid, c};
    }
    if (marked_[e[b]]) {
      kids[count++] = {mid, b, r};
      kids[count++] = {mid, r, c};
    } else {
      kids[count++] = {mid, b, c};
    }
    const uint32_t first = uint32_t(m_.nodes.size());
    for (int k = 0; k < count; ++k) {
      Node child;
      for (int i = 0; i < 3; ++i) {
        const uint8_t f = kids[k][i];
        child.corners[i] = f < 3 ? m_.nodes[id].corners[f] : midpoint_[e[f - 3]];
      }
      child.from = kids[k];
      m_.nodes.push_back(child);
      next.push_back(first + k);
    }
    m_.nodes[id].first_child = first;  // after the push_backs: they may move the nodes
    m_.nodes[id].children = uint8_t(count);
  }

  SurfaceReactionDiffusion& m_;
  std::vector<uint32_t>& leaves_;
  std::vector<uint64_t> keys_;
  std::vector<std::array<uint32_t, 3>> leaf_edges_;
  std::vector<uint8_t> marked_;
  std::vector<uint32_t> midpoint_;
};

}  // namespace

void build_rd_mesh(const Model& surface, double max_edge, size_t max_vertices, SurfaceReactionDiffusion& out) {
  add_roots(surface, out);
  if (out.positions.size() > max_vertices)
    throw Error("reaction-diffusion: the surface has " + std::to_string(out.positions.size()) +
                " vertices, more than the simulation's limit of " + std::to_string(max_vertices));
  std::vector<uint32_t> leaves(out.nodes.size());
  for (size_t i = 0; i < leaves.size(); ++i) leaves[i] = uint32_t(i);
  int rounds = 0;
  while (BisectionRound(out, leaves).run(max_edge, max_vertices)) ++rounds;
  out.triangles.reserve(leaves.size());
  for (uint32_t n : leaves) out.triangles.push_back(out.nodes[n].corners);
  out.stats.vertices = out.positions.size();
  out.stats.triangles = out.triangles.size();
  out.stats.refinements = rounds;
  out.stats.edge_length = max_edge;
}

}  // namespace kiln::detail

namespace kiln {

double SurfaceReactionDiffusion::value(uint32_t object, uint32_t triangle, double b1, double b2) const {
  // Descend from the input triangle, with the node's corners in the input triangle's
  // barycentric plane (b1, b2), into the child that holds the point (the largest smallest
  // barycentric, so a point on a shared edge or a rounding hair outside still picks one).
  Vec2 P[3] = {{0, 0}, {1, 0}, {0, 1}};
  const Vec2 p{b1, b2};
  auto local = [&](const Vec2 (&C)[3], double (&w)[3]) {
    const double det = (C[1].x - C[0].x) * (C[2].y - C[0].y) - (C[2].x - C[0].x) * (C[1].y - C[0].y);
    w[1] = ((p.x - C[0].x) * (C[2].y - C[0].y) - (C[2].x - C[0].x) * (p.y - C[0].y)) / det;
    w[2] = ((C[1].x - C[0].x) * (p.y - C[0].y) - (p.x - C[0].x) * (C[1].y - C[0].y)) / det;
    w[0] = 1 - w[1] - w[2];
  };
  uint32_t id = object_roots[object] + triangle;
  while (nodes[id].children) {
    const Node& n = nodes[id];
    const Vec2 mid[3] = {(P[0] + P[1]) * 0.5, (P[1] + P[2]) * 0.5, (P[2] + P[0]) * 0.5};
    uint32_t best = n.first_child;
    double best_min = -1e300;
    Vec2 best_P[3];
    for (uint32_t k = n.first_child; k < n.first_child + n.children; ++k) {
      Vec2 C[3];
      for (int i = 0; i < 3; ++i) C[i] = nodes[k].from[i] < 3 ? P[nodes[k].from[i]] : mid[nodes[k].from[i] - 3];
      double w[3];
      local(C, w);
      const double m = std::min({w[0], w[1], w[2]});
      if (m > best_min) best_min = m, best = k, std::copy(C, C + 3, best_P);
    }
    id = best;
    std::copy(best_P, best_P + 3, P);
  }
  double w[3];
  local(P, w);
  const auto& c = nodes[id].corners;
  return w[0] * v[c[0]] + w[1] * v[c[1]] + w[2] * v[c[2]];
}

double SurfaceReactionDiffusion::normalized(uint32_t object, uint32_t triangle, double b1, double b2) const {
  const double range = stats.v_max - stats.v_min;
  return range > 0 ? std::clamp((value(object, triangle, b1, b2) - stats.v_min) / range, 0.0, 1.0) : 0.0;
}

}  // namespace kiln
