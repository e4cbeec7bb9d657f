// Shortest-path chart boundaries. Region growing and its majority filters leave boundaries that
// wander by several faces (saw teeth, bays): they lengthen the seams and, in the atlas, keep
// charts apart by their teeth, since each chart's padding follows every one of them. Here each
// boundary between two charts is cut again along the shortest edge path between its two end
// junctions, inside a band around it, as D-Charts (Julius et al. 2005, section 4.3) and
// multi-chart geometry images (Sander et al. 2003, "boundary straightening") do. Written here:
// no library in the dependency set computes constrained shortest paths on a labelled mesh.
#include "boundary_paths.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <unordered_set>
#include <vector>

namespace kiln::detail {

namespace {

// One boundary between charts a and b: its half-edges (face on either side, edge index) from
// junction s to junction t, and its length.
struct Chain {
  uint32_t a, b, s, t;
  std::vector<std::pair<uint32_t, int>> edges;
  double length = 0;
};

// Scratch marks over faces or vertices, reset after each use so that a chain costs what its band
// touches.
template <class T>
struct Marks {
  std::vector<T> value;
  std::vector<uint32_t> touched;
  T empty;
  Marks(size_t n, T e) : value(n, e), empty(e) {}
  void set(uint32_t i, T v) {
    if (value[i] == empty) touched.push_back(i);
    value[i] = v;
  }
  void clear() {
    for (uint32_t i : touched) value[i] = empty;
    touched.clear();
  }
};

struct Cutter {
  const AtlasMesh& mesh;
  std::vector<uint32_t>& label;
  double cos_limit;
  int rings;
  std::vector<Vec3> mean;
  std::vector<uint32_t> count;  // faces per chart
  // Welded vertex -> incident faces.
  std::vector<uint32_t> vf_start, vf;
  // Vertices on a cut, the mesh boundary or a face in no chart: fixed junctions.
  std::vector<uint8_t> fixed;
  // Faces in the band of a chain re-cut this pass (1) or the last one (2): a chain is tried
  // again only where the last pass changed its band, since its result depends on nothing else
  // (but the charts' mean normals, which one pass moves little).
  std::vector<uint8_t> used;
  std::vector<uint32_t> used_faces, last_used;
  int pass = 0;
  Marks<uint8_t> in_band;     // faces
  Marks<double> dist;         // vertices
  Marks<uint32_t> prev;       // vertices
  Marks<uint32_t> component;  // faces
  std::vector<uint32_t> stamp;  // faces: the connectivity search that last reached them
  uint32_t epoch = 0;

  Cutter(const AtlasMesh& m, std::vector<uint32_t>& l, size_t charts, double limit, int r)
      : mesh(m), label(l), cos_limit(std::cos(limit)), rings(r), count(charts, 0), used(m.face_count(), 0),
        in_band(m.face_count(), 0), dist(m.welded_count, INFINITY), prev(m.welded_count, kNone),
        component(m.face_count(), kNone), stamp(m.face_count(), 0) {
    const size_t n = mesh.face_count(), nv = mesh.welded_count;
    vf_start.assign(nv + 1, 0);
    fixed.assign(nv, 0);
    for (uint32_t f = 0; f < n; ++f)
      for (int c = 0; c < 3; ++c) {
        ++vf_start[vertex(f, c) + 1];
        if (mesh.neighbor[f][c] == kNone || label[f] == kNone) fixed[vertex(f, c)] = fixed[vertex(f, c + 1)] = 1;
      }
    for (size_t v = 0; v < nv; ++v) vf_start[v + 1] += vf_start[v];
    vf.resize(vf_start[nv]);
    std::vector<uint32_t> fill(vf_start.begin(), vf_start.end() - 1);
    for (uint32_t f = 0; f < n; ++f)
      for (int c = 0; c < 3; ++c) vf[fill[vertex(f, c)]++] = f;
  }

  // Before each pass: the charts' mean normals and sizes, and no face used yet. (Labels move
  // between charts, never to or from no chart, so `fixed` holds for every pass.)
  void start_pass(size_t charts) {  // pass 1 is the first
    mean = mean_normals(mesh, label, charts);
    std::fill(count.begin(), count.end(), 0);
    for (uint32_t l : label)
      if (l != kNone) ++count[l];
    for (uint32_t f : last_used) used[f] = 0;
    for (uint32_t f : used_faces) used[f] = 2;
    last_used.swap(used_faces);
    used_faces.clear();
    ++pass;
  }

  uint32_t vertex(uint32_t f, int c) const { return mesh.welded[mesh.triangles[f][c % 3]]; }
  Vec3 position(uint32_t f, int c) const { return mesh.positions[mesh.triangles[f][c % 3]]; }
  template <class F>
  void faces_at(uint32_t v, F&& f) const {
    for (uint32_t i = vf_start[v]; i < vf_start[v + 1]; ++i) f(vf[i]);
  }

  // Whether v is a junction: fixed, or met by more than two charts or other than two of their
  // boundary edges (`degree`).
  bool junction(uint32_t v, int degree) const {
    if (fixed[v] || degree != 2) return true;
    uint32_t first = kNone, second = kNone;
    bool third = false;
    faces_at(v, [&](uint32_t g) {
      uint32_t l = label[g];
      if (l == first || l == second) return;
      if (first == kNone) first = l;
      else if (second == kNone) second = l;
      else third = true;
    });
    return third;
  }

  std::vector<Chain> chains() const;
  // Re-cuts one chain along its shortest path, if that is kept (geodesic_boundaries).
  bool recut(const Chain& chain);
  bool pinned(uint32_t f, uint32_t a, uint32_t b) const;
  std::vector<uint32_t> band_of(const Chain& chain);
  bool shortest_path(const Chain& chain);
  bool sides(const Chain& chain, const std::vector<uint32_t>& band, std::vector<std::pair<uint32_t, uint32_t>>& moves);
  bool apply(const Chain& chain, std::vector<std::pair<uint32_t, uint32_t>>& moves);
  // Whether chart is one piece over edges (a search from its face start).
  bool connected(uint32_t chart, uint32_t start);
};

std::vector<Chain> Cutter::chains() const {
  // Boundary edges between charts, once each (from the side of the lower label).
  struct Edge {
    uint32_t f;
    int c;
    uint32_t u, w;
  };
  std::vector<Edge> edges;
  for (uint32_t f = 0; f < mesh.face_count(); ++f)
    for (int c = 0; c < 3; ++c) {
      uint32_t g = mesh.neighbor[f][c];
      if (g == kNone || label[f] == kNone || label[g] == kNone || label[f] >= label[g]) continue;
      edges.push_back({f, c, vertex(f, c), vertex(f, c + 1)});
    }
  // Per vertex, its boundary edges (the first two) and how many there are.
  std::vector<std::array<uint32_t, 2>> at(mesh.welded_count, {kNone, kNone});
  std::vector<int> degree(mesh.welded_count, 0);
  for (uint32_t e = 0; e < edges.size(); ++e)
    for (uint32_t v : {edges[e].u, edges[e].w}) {
      if (degree[v] < 2) at[v][size_t(degree[v])] = e;
      ++degree[v];
    }
  std::vector<uint8_t> seen(edges.size(), 0);
  std::vector<Chain> out;
  for (uint32_t e0 = 0; e0 < edges.size(); ++e0) {
    if (seen[e0]) continue;
    seen[e0] = 1;
    // Walk both ways from e0 through vertices that are not junctions.
    std::vector<uint32_t> run{e0};
    uint32_t ends[2] = {edges[e0].u, edges[e0].w};
    bool loop = false;
    for (int side = 0; side < 2 && !loop; ++side) {
      std::vector<uint32_t> part;
      uint32_t v = ends[side], e = e0;
      while (!junction(v, degree[v])) {
        uint32_t next = at[v][0] == e ? at[v][1] : at[v][0];
        if (seen[next]) {
          loop = true;
          break;
        }
        seen[next] = 1;
        part.push_back(next);
        v = edges[next].u == v ? edges[next].w : edges[next].u;
        e = next;
      }
      ends[side] = v;
      if (side == 0) run.insert(run.begin(), part.rbegin(), part.rend());
      else run.insert(run.end(), part.begin(), part.end());
    }
    if (loop || ends[0] == ends[1]) continue;
    Chain chain{label[edges[e0].f], label[mesh.neighbor[edges[e0].f][edges[e0].c]], ends[0], ends[1], {}, 0};
    for (uint32_t e : run) {
      chain.edges.push_back({edges[e].f, edges[e].c});
      chain.length += length(position(edges[e].f, edges[e].c + 1) - position(edges[e].f, edges[e].c));
    }
    out.push_back(std::move(chain));
  }
  return out;
}

bool Cutter::connected(uint32_t chart, uint32_t start) {
  ++epoch;
  std::vector<uint32_t> stack{start};
  stamp[start] = epoch;
  size_t reached = 1;
  while (!stack.empty()) {
    uint32_t f = stack.back();
    stack.pop_back();
    for (int c = 0; c < 3; ++c) {
      uint32_t g = mesh.neighbor[f][c];
      if (g != kNone && label[g] == chart && stamp[g] != epoch) stamp[g] = epoch, ++reached, stack.push_back(g);
    }
  }
  return reached == count[chart];
}

// Pinned faces have an edge on a third chart, a cut or the mesh boundary: they stay where they
// are, so that no other boundary moves (a face may still touch a third chart at a vertex, which
// only moves where the three meet).
bool Cutter::pinned(uint32_t f, uint32_t a, uint32_t b) const {
  for (int c = 0; c < 3; ++c) {
    uint32_t g = mesh.neighbor[f][c];
    if (g == kNone || (label[g] != a && label[g] != b)) return true;
  }
  return false;
}

// The band: `rings` face rings of the two charts around the chain, marked 1 in in_band and
// returned; the ring beyond them is marked 2, its border.
std::vector<uint32_t> Cutter::band_of(const Chain& chain) {
  auto in_pair = [&](uint32_t f) { return (label[f] == chain.a || label[f] == chain.b) && used[f] != 1; };
  std::vector<uint32_t> band, frontier;
  for (auto [f, c] : chain.edges)
    for (uint32_t g : {f, mesh.neighbor[f][c]})
      if (!in_band.value[g]) in_band.set(g, 1), frontier.push_back(g);
  for (int ring = 0; ring < rings && !frontier.empty(); ++ring) {
    band.insert(band.end(), frontier.begin(), frontier.end());
    std::vector<uint32_t> next;
    for (uint32_t f : frontier)
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        if (g != kNone && !in_band.value[g] && in_pair(g)) in_band.set(g, 1), next.push_back(g);
      }
    frontier = std::move(next);
  }
  for (uint32_t f : frontier) in_band.set(f, 2);
  return band;
}

// Dijkstra from s to t over edges with band faces on both sides that keep every pinned face on
// its own chart's side (dist, prev). True if it found a path shorter than the chain.
bool Cutter::shortest_path(const Chain& chain) {
  // A path may use s, t and vertices off cuts all of whose faces are in the band proper.
  auto on_path = [&](uint32_t v) {
    if (v == chain.s || v == chain.t) return true;
    if (fixed[v]) return false;
    bool inside = true;
    faces_at(v, [&](uint32_t g) { inside &= in_band.value[g] == 1; });
    return inside;
  };
  // The chart left of the chain walked from s (faces lie left of their own edges).
  const auto [f0, c0] = chain.edges.front();
  const uint32_t left = vertex(f0, c0) == chain.s ? chain.a : chain.b, right = left == chain.a ? chain.b : chain.a;
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  dist.set(chain.s, 0);
  queue.push({0.0, chain.s});
  while (!queue.empty()) {
    auto [d, v] = queue.top();
    queue.pop();
    if (d > dist.value[v]) continue;
    if (v == chain.t || d >= chain.length) break;  // t is reached, or only by no shorter path
    faces_at(v, [&](uint32_t f) {
      if (in_band.value[f] != 1) return;
      for (int c = 0; c < 3; ++c) {
        const uint32_t u = vertex(f, c), w = vertex(f, c + 1);
        if (u != v) continue;  // each edge out of v from the face on its left
        const uint32_t g = mesh.neighbor[f][c];
        if (g == kNone || in_band.value[g] != 1 || !on_path(w)) continue;
        if ((pinned(f, chain.a, chain.b) && label[f] != left) || (pinned(g, chain.a, chain.b) && label[g] != right))
          continue;
        double nd = d + length(position(f, c + 1) - position(f, c));
        if (nd < dist.value[w]) dist.set(w, nd), prev.set(w, v), queue.push({nd, w});
      }
    });
  }
  return dist.value[chain.t] < chain.length * (1 - 1e-6);  // none found is infinite
}

// Sides of the new path (prev, from t back to s): the band's pieces between its edges, each named
// by the chart outside the band it touches or of the pinned faces it holds. Fills `moves` with
// the faces that change chart; false if a piece touches both charts (the path does not
// separate) or neither, or a face would move out of its new chart's cone.
bool Cutter::sides(const Chain& chain, const std::vector<uint32_t>& band,
                   std::vector<std::pair<uint32_t, uint32_t>>& moves) {
  const uint32_t a = chain.a, b = chain.b;
  std::unordered_set<uint64_t> cut;
  for (uint32_t v = chain.t; v != chain.s; v = prev.value[v]) {
    uint32_t p = prev.value[v];
    cut.insert(uint64_t(std::min(p, v)) << 32 | std::max(p, v));
  }
  auto crosses_cut = [&](uint32_t f, int c) {
    uint32_t u = vertex(f, c), w = vertex(f, c + 1);
    return cut.count(uint64_t(std::min(u, w)) << 32 | std::max(u, w)) > 0;
  };
  for (uint32_t f0 : band) {
    if (component.value[f0] != kNone) continue;
    std::vector<uint32_t> piece{f0}, stack{f0};
    component.set(f0, f0);
    bool touches_a = false, touches_b = false;
    while (!stack.empty()) {
      uint32_t f = stack.back();
      stack.pop_back();
      if (pinned(f, a, b)) touches_a |= label[f] == a, touches_b |= label[f] == b;
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        if (g == kNone) continue;
        if (in_band.value[g] != 1) {
          touches_a |= label[g] == a;
          touches_b |= label[g] == b;
        } else if (component.value[g] == kNone && !crosses_cut(f, c)) {
          component.set(g, f0), stack.push_back(g), piece.push_back(g);
        }
      }
    }
    if (touches_a == touches_b) return false;
    const uint32_t side = touches_a ? a : b;
    for (uint32_t f : piece)
      if (label[f] != side && !pinned(f, a, b)) {
        // Within the merge cone of its new chart, and not clearly nearer its old chart's mean
        // normal: a shorter path that crosses a crease would flatten worse.
        const double to = dot(mesh.normal[f], mean[side]), from = dot(mesh.normal[f], mean[label[f]]);
        if (to < cos_limit || to < from - 0.05) return false;
        moves.push_back({f, side});
      }
  }
  return true;
}

// Moves the faces, unless either chart would fall apart (a band may span a narrow neck of
// either); then it moves them back.
bool Cutter::apply(const Chain& chain, std::vector<std::pair<uint32_t, uint32_t>>& moves) {
  for (auto& [f, to] : moves) std::swap(label[f], to), --count[to], ++count[label[f]];
  auto any_of = [&](uint32_t chart) {
    for (auto [f, c] : chain.edges)
      for (uint32_t g : {f, mesh.neighbor[f][c]})
        if (label[g] == chart) return g;
    for (const auto& [f, from] : moves)
      if (label[f] == chart) return f;
    return kNone;
  };
  uint32_t fa = any_of(chain.a), fb = any_of(chain.b);
  if (fa == kNone || fb == kNone || !connected(chain.a, fa) || !connected(chain.b, fb)) {
    for (auto& [f, from] : moves) std::swap(label[f], from), --count[from], ++count[label[f]];
    return false;
  }
  return true;
}

bool Cutter::recut(const Chain& chain) {
  for (auto [f, c] : chain.edges) {  // an earlier re-cut this pass may have moved it
    uint32_t g = mesh.neighbor[f][c];
    if (label[f] != chain.a || label[g] != chain.b || used[f] == 1 || used[g] == 1) return false;
  }
  const std::vector<uint32_t> band = band_of(chain);
  std::vector<std::pair<uint32_t, uint32_t>> moves;  // (face, new chart)
  const bool changed_here = pass == 1 || std::any_of(band.begin(), band.end(), [&](uint32_t f) { return used[f] == 2; });
  const bool found = changed_here && shortest_path(chain) && sides(chain, band, moves);
  in_band.clear(), dist.clear(), prev.clear(), component.clear();
  if (!found || moves.empty() || !apply(chain, moves)) return false;
  for (uint32_t f : band) used[f] = 1, used_faces.push_back(f);
  return true;
}

}  // namespace

void geodesic_boundaries(const AtlasMesh& mesh, std::vector<uint32_t>& label, size_t charts, double limit,
                         int rings) {
  Cutter cutter(mesh, label, charts, limit, rings);
  for (int pass = 0; pass < 4; ++pass) {
    cutter.start_pass(charts);
    size_t changed = 0;
    for (const Chain& chain : cutter.chains()) changed += cutter.recut(chain);
    if (!changed) break;
  }
}

}  // namespace kiln::detail
