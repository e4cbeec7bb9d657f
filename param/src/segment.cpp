// Chart segmentation by normal-cone region growing with Lloyd relaxation and merging.
//
// Growth follows the idea of Sander et al. 2002 ("Signal-specialized parametrization") and
// Lévy et al. 2002 (LSCM, section 5): charts grow from seeds in order of geodesic distance, so
// they come out round, and only over faces that keep the chart's bounding normal cone within a
// half-angle, so each chart flattens with little distortion. Seeds are then moved to the chart
// centers and the charts regrown together (Lloyd iterations, as in Cohen-Steiner et al. 2004,
// "Variational shape approximation"), and neighbouring charts merge while the union's cone
// stays within a wider limit, longest shared boundary first: fewer charts, fewer seams.
#include "segment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "boundary_paths.h"

namespace kiln::detail {

namespace {

struct Cone {
  Vec3 axis;
  double angle = 0;
  double cos_angle = 1;  // cos(angle), for the quick test below
};

double angle_between(Vec3 a, Vec3 b) { return std::atan2(length(cross(a, b)), dot(a, b)); }

// a rotated toward b by phi (a, b unit, not antipodal).
Vec3 rotate_toward(Vec3 a, Vec3 b, double phi) {
  double beta = angle_between(a, b);
  if (beta < 1e-12) return a;
  double s = std::sin(beta);
  return normalize(a * (std::sin(beta - phi) / s) + b * (std::sin(phi) / s));
}

// Smallest cone holding both.
Cone merge(const Cone& a, const Cone& b) {
  double beta = angle_between(a.axis, b.axis);
  if (beta + b.angle <= a.angle) return a;
  if (beta + a.angle <= b.angle) return b;
  double half = 0.5 * (a.angle + b.angle + beta);
  if (half >= M_PI / 2 || beta > M_PI - 1e-6) return {a.axis, M_PI, -1};
  return {rotate_toward(a.axis, b.axis, half - a.angle), half, std::cos(half)};
}

// The smallest cone holding a and unit normal n: merge(a, {n, 0}), but a normal clearly inside
// (by a margin far above the rounding of either test) skips merge's arc tangent, which the
// growth would otherwise pay for every face it takes.
Cone with_normal(const Cone& a, Vec3 n) {
  if (dot(a.axis, n) >= a.cos_angle + 1e-12) return a;
  return merge(a, {n, 0, 1});
}

using Item = std::pair<double, uint32_t>;  // (distance, face)
using Queue = std::priority_queue<Item, std::vector<Item>, std::greater<Item>>;

struct Grower {
  const AtlasMesh& mesh;
  double limit;
  std::vector<uint32_t>& owner;
  std::vector<Cone> cones;
  std::vector<double> area;

  // Grows one new chart from seed over unowned faces. `dist` is all infinite between calls
  // (the faces a growth reached are reset after it), so each costs what it reaches.
  std::vector<double> dist;
  std::vector<uint32_t> reached;
  void grow_one(uint32_t seed) {
    if (dist.empty()) dist.assign(mesh.face_count(), INFINITY);
    uint32_t id = uint32_t(cones.size());
    cones.push_back({mesh.normal[seed], 0, 1});
    area.push_back(0);
    Queue queue;
    queue.push({0.0, seed});
    dist[seed] = 0;
    reached.push_back(seed);
    while (!queue.empty()) {
      auto [d, f] = queue.top();
      queue.pop();
      if (owner[f] != kNone || d > dist[f]) continue;
      Cone next = with_normal(cones[id], mesh.normal[f]);
      if (f != seed && next.angle > limit) continue;
      cones[id] = next;
      owner[f] = id;
      area[id] += mesh.area[f];
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        if (g == kNone || owner[g] != kNone) continue;
        double nd = d + length(mesh.centroid[g] - mesh.centroid[f]);
        if (nd < dist[g]) {
          if (std::isinf(dist[g])) reached.push_back(g);
          dist[g] = nd;
          queue.push({nd, g});
        }
      }
    }
    for (uint32_t f : reached) dist[f] = INFINITY;
    reached.clear();
  }

  // Grows all charts at once from their seeds; faces go to the chart that reaches them first
  // while its cone allows.
  void grow_together(const std::vector<uint32_t>& seeds) {
    size_t k = seeds.size();
    cones.assign(k, {});
    area.assign(k, 0);
    using Item3 = std::tuple<double, uint32_t, uint32_t>;  // distance, chart, face
    std::priority_queue<Item3, std::vector<Item3>, std::greater<Item3>> queue;
    for (uint32_t i = 0; i < k; ++i) {
      cones[i] = {mesh.normal[seeds[i]], 0, 1};
      queue.push({0.0, i, seeds[i]});
    }
    while (!queue.empty()) {
      auto [d, id, f] = queue.top();
      queue.pop();
      if (owner[f] != kNone) continue;
      Cone next = with_normal(cones[id], mesh.normal[f]);
      if (next.angle > limit && d > 0) continue;
      cones[id] = next;
      owner[f] = id;
      area[id] += mesh.area[f];
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        if (g == kNone || owner[g] != kNone) continue;
        queue.push({d + length(mesh.centroid[g] - mesh.centroid[f]), id, g});
      }
    }
  }

  void grow_rest() {
    for (uint32_t f = 0; f < mesh.face_count(); ++f)
      if (owner[f] == kNone && !mesh.degenerate[f]) grow_one(f);
  }
};

// The face of each chart farthest (geodesically) from the chart's boundary: its center.
std::vector<uint32_t> chart_centers(const AtlasMesh& mesh, const std::vector<uint32_t>& owner, size_t charts) {
  // Each chart's faces in index order (a counting sort), then each chart's distances from its
  // boundary by its own Dijkstra, on every core: the fronts never leave their chart, so this is
  // the one multi-source search over the whole mesh it replaces, distance for distance.
  const size_t n = mesh.face_count();
  std::vector<uint32_t> start(charts + 1, 0), faces;
  for (uint32_t f = 0; f < n; ++f)
    if (owner[f] != kNone) ++start[owner[f] + 1];
  for (size_t c = 0; c < charts; ++c) start[c + 1] += start[c];
  faces.resize(start[charts]);
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (uint32_t f = 0; f < n; ++f)
      if (owner[f] != kNone) faces[fill[owner[f]]++] = f;
  }
  std::vector<double> dist(n, INFINITY);
  std::vector<uint32_t> center(charts, kNone);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, charts, 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t chart = r.begin(); chart != r.end(); ++chart) {
      Queue queue;
      for (uint32_t i = start[chart]; i < start[chart + 1]; ++i) {
        const uint32_t f = faces[i];
        bool boundary = false;
        for (int c = 0; c < 3; ++c) {
          uint32_t g = mesh.neighbor[f][c];
          boundary |= g == kNone || owner[g] != owner[f];
        }
        if (boundary) dist[f] = 0, queue.push({0.0, f});
      }
      while (!queue.empty()) {
        auto [d, f] = queue.top();
        queue.pop();
        if (d > dist[f]) continue;
        for (int c = 0; c < 3; ++c) {
          uint32_t g = mesh.neighbor[f][c];
          if (g == kNone || owner[g] != owner[f]) continue;
          double nd = d + length(mesh.centroid[g] - mesh.centroid[f]);
          if (nd < dist[g]) dist[g] = nd, queue.push({nd, g});
        }
      }
      for (uint32_t i = start[chart]; i < start[chart + 1]; ++i) {
        const uint32_t f = faces[i];
        if (center[chart] == kNone || dist[f] > dist[center[chart]]) center[chart] = f;
      }
    }
  });
  return center;
}

// Whether the faces around welded vertex v from g1 to g2, not through f, all lie in chart b
// (then giving f to b fills a notch; otherwise it would close a loop of b around something).
bool fan_in_chart(const AtlasMesh& mesh, const std::vector<uint32_t>& label, uint32_t f, int c1, uint32_t g2,
                  uint32_t v, uint32_t b) {
  uint32_t g = mesh.neighbor[f][c1];
  int e = mesh.neighbor_edge[f][c1];
  for (int step = 0; step < 64; ++step) {
    if (g == kNone || label[g] != b) return false;
    if (g == g2) return true;
    // The other edge of g at v.
    const auto& t = mesh.triangles[g];
    int next = mesh.welded[t[e]] == v ? (e + 2) % 3 : (e + 1) % 3;
    uint32_t h = mesh.neighbor[g][next];
    if (h == f) return false;
    e = h == kNone ? 0 : mesh.neighbor_edge[g][next];
    g = h;
  }
  return false;
}

// Boundary smoothing: region growing leaves saw-tooth boundaries (a face joins the chart whose
// front reaches it first), which lengthen the seams and keep packed charts apart by their
// teeth. A face with two or three sides on one other chart moves to it when its normal is
// within the merge cone of that chart's mean normal and the move neither disconnects its chart
// nor closes a loop; passes repeat until nothing moves. Each move shortens the boundary.
void smooth_boundaries(const AtlasMesh& mesh, std::vector<uint32_t>& label, size_t charts, double limit) {
  const std::vector<Vec3> mean = mean_normals(mesh, label, charts);
  const double cos_limit = std::cos(limit);
  for (int pass = 0; pass < 16; ++pass) {
    size_t moved = 0;
    for (uint32_t f = 0; f < mesh.face_count(); ++f) {
      uint32_t a = label[f];
      if (a == kNone) continue;
      uint32_t n[3];
      int own = 0;
      for (int c = 0; c < 3; ++c) {
        n[c] = mesh.neighbor[f][c] == kNone ? kNone : label[mesh.neighbor[f][c]];
        own += n[c] == a;
      }
      if (own > 1) continue;  // a face with one side on its own chart is a leaf of it
      for (int c = 0; c < 3; ++c) {
        uint32_t b = n[c];
        if (b == kNone || b == a || n[(c + 1) % 3] != b) continue;
        // Sides c and c + 1 lie on b; they meet at corner c + 1.
        if (dot(mesh.normal[f], mean[b]) < cos_limit) break;
        uint32_t v = mesh.welded[mesh.triangles[f][(c + 1) % 3]];
        if (n[(c + 2) % 3] != b && !fan_in_chart(mesh, label, f, c, mesh.neighbor[f][(c + 1) % 3], v, b)) break;
        label[f] = b;
        ++moved;
        break;
      }
    }
    if (!moved) break;
  }
}

// The faces sharing a vertex with f, in cyclic order: each edge neighbour, then the fan around
// the vertex it shares with the next one. False where the ring is open (a cut, the mesh
// boundary) or longer than a valence of 64 allows; such faces are left where they are.
bool vertex_ring(const AtlasMesh& mesh, uint32_t f, std::vector<uint32_t>& ring) {
  ring.clear();
  for (int c = 0; c < 3; ++c) {
    uint32_t g = mesh.neighbor[f][c], target = mesh.neighbor[f][(c + 1) % 3];
    if (g == kNone || target == kNone) return false;
    const uint32_t v = mesh.welded[mesh.triangles[f][(c + 1) % 3]];
    int e = mesh.neighbor_edge[f][c];
    ring.push_back(g);
    for (int step = 0;; ++step) {
      if (step == 64) return false;
      const auto& t = mesh.triangles[g];
      int next = mesh.welded[t[e]] == v ? (e + 2) % 3 : (e + 1) % 3;  // g's other edge at v
      uint32_t h = mesh.neighbor[g][next];
      if (h == kNone || h == f) return false;
      if (h == target) break;
      ring.push_back(h);
      e = mesh.neighbor_edge[g][next];
      g = h;
    }
  }
  return true;
}

// Runs of label l in the cyclic sequence (0 if absent; 1 if it is everything).
int runs_of(const std::vector<uint32_t>& labels, uint32_t l) {
  int runs = 0;
  for (size_t i = 0; i < labels.size(); ++i)
    runs += labels[i] == l && labels[(i + labels.size() - 1) % labels.size()] != l;
  return std::max(runs, int(!labels.empty() && labels[0] == l && runs == 0));
}

// Boundary straightening: a majority filter over each boundary face's vertex ring. A face goes
// to the chart that holds more of the faces around it than its own does, if it shares an edge
// with that chart, its normal lies within the merge cone of that chart's mean normal, and the
// move keeps both charts' topology (each is one run around the face: the digital-topology test
// of a simple point), so no chart is split and none closes around a hole. Each move lowers the
// count of vertex-sharing face pairs with different charts, so the passes end; unlike the
// two-sides rule below it also erodes teeth several faces deep, which is what keeps charts
// apart in the packing (their padding follows every tooth).
void straighten_boundaries(const AtlasMesh& mesh, std::vector<uint32_t>& label, size_t charts, double limit) {
  const std::vector<Vec3> mean = mean_normals(mesh, label, charts);
  const double cos_limit = std::cos(limit);
  std::vector<uint32_t> ring, labels;
  for (int pass = 0; pass < 32; ++pass) {
    size_t moved = 0;
    for (uint32_t f = 0; f < mesh.face_count(); ++f) {
      const uint32_t a = label[f];
      if (a == kNone) continue;
      bool edge_on_other = false;
      for (int c = 0; c < 3; ++c) {
        uint32_t g = mesh.neighbor[f][c];
        edge_on_other |= g != kNone && label[g] != a;
      }
      if (!edge_on_other || !vertex_ring(mesh, f, ring)) continue;
      labels.resize(ring.size());
      for (size_t i = 0; i < ring.size(); ++i) labels[i] = label[ring[i]];
      auto count = [&](uint32_t l) { return std::count(labels.begin(), labels.end(), l); };
      const long own = count(a);
      uint32_t best = kNone;
      long best_count = own;
      for (int c = 0; c < 3; ++c) {
        uint32_t b = label[mesh.neighbor[f][c]];
        if (b == a || b == kNone) continue;
        long n = count(b);
        if (n > best_count || (n == best_count && best != kNone && b < best)) best = b, best_count = n;
      }
      if (best == kNone || best_count <= own) continue;
      if (dot(mesh.normal[f], mean[best]) < cos_limit) continue;
      if (runs_of(labels, a) != 1 || runs_of(labels, best) != 1) continue;
      label[f] = best;
      ++moved;
    }
    if (!moved) break;
  }
}

}  // namespace

std::vector<std::vector<uint32_t>> segment(const AtlasMesh& mesh, const SegmentOptions& options) {
  size_t n = mesh.face_count();
  std::vector<uint32_t> owner(n, kNone);
  Grower grower{mesh, options.cone_degrees * M_PI / 180, owner, {}, {}, {}, {}};
  grower.grow_rest();
  for (int it = 0; it < options.relax_iterations; ++it) {
    std::vector<uint32_t> seeds = chart_centers(mesh, owner, grower.cones.size());
    seeds.erase(std::remove(seeds.begin(), seeds.end(), kNone), seeds.end());
    std::fill(owner.begin(), owner.end(), kNone);
    grower.grow_together(seeds);
    grower.grow_rest();
  }

  // Merging: union-find over charts, passes over adjacent pairs by shared boundary length.
  size_t k = grower.cones.size();
  std::vector<uint32_t> parent(k);
  for (uint32_t i = 0; i < k; ++i) parent[i] = i;
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  std::vector<Cone> cone = grower.cones;
  std::vector<double> area = grower.area;
  double total_area = 0;
  for (double a : area) total_area += a;
  double merge_limit = options.merge_cone_degrees * M_PI / 180;
  for (int pass = 0; pass < 8; ++pass) {
    auto chart_of = [&](uint32_t f) { return owner[f] == kNone ? kNone : find(owner[f]); };
    std::vector<ChartPair> pairs = neighbouring_chart_pairs(mesh, k, chart_of, [](uint32_t) { return true; });
    std::vector<uint8_t> busy(k, 0);
    size_t merged = 0;
    for (const ChartPair& p : pairs) {
      if (busy[p.a] || busy[p.b]) continue;
      Cone u = merge(cone[p.a], cone[p.b]);
      bool small = std::min(area[p.a], area[p.b]) < options.small_chart_fraction * total_area;
      double limit = small ? std::max(merge_limit, 1.3 * merge_limit) : merge_limit;
      if (u.angle > limit) continue;
      busy[p.a] = busy[p.b] = 1;
      parent[p.b] = p.a;
      cone[p.a] = u;
      area[p.a] += area[p.b];
      ++merged;
    }
    if (!merged) break;
  }

  std::vector<uint32_t> label(n, kNone);
  for (uint32_t f = 0; f < n; ++f)
    if (owner[f] != kNone) label[f] = find(owner[f]);
  if (options.straighten_boundaries) straighten_boundaries(mesh, label, k, merge_limit);
  if (options.boundary_rings > 0) geodesic_boundaries(mesh, label, k, merge_limit, options.boundary_rings);
  if (options.smooth_boundaries) smooth_boundaries(mesh, label, k, merge_limit);

  // Charts in order of their first face.
  std::vector<uint32_t> index(k, kNone);
  std::vector<std::vector<uint32_t>> charts;
  for (uint32_t f = 0; f < n; ++f) {
    if (label[f] == kNone) continue;
    uint32_t r = label[f];
    if (index[r] == kNone) index[r] = uint32_t(charts.size()), charts.emplace_back();
    charts[index[r]].push_back(f);
  }
  return charts;
}

}  // namespace kiln::detail
