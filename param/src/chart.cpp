// Chart topology, splitting, flattening and validation (see chart.h).
//
// Validity of a flattened disk: a piecewise-linear map of a disk whose triangles all keep their
// orientation, whose boundary is a simple closed curve and which winds once around every
// interior vertex is injective (a local homeomorphism that is one-to-one on the boundary is a
// global embedding; see e.g. Lipman 2014, "Bijective mappings of meshes with boundary"). So the
// overlap test inside a chart is exact: orientations, angle sums and boundary self-intersection.
#include "chart.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "kiln/param/metrics.h"
#include "lscm.h"

namespace kiln::detail {

namespace {

struct UnionFind {
  std::vector<uint32_t> parent;
  explicit UnionFind(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
  uint32_t find(uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(uint32_t a, uint32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

// Local index of an atlas face inside a sorted face list.
uint32_t local_index(const std::vector<uint32_t>& faces, uint32_t f) {
  auto it = std::lower_bound(faces.begin(), faces.end(), f);
  return it != faces.end() && *it == f ? uint32_t(it - faces.begin()) : kNone;
}

// The same in constant time: a per-thread table face -> position in `faces`, filled for one
// list (a binary search per neighbour was a tenth of a million-triangle atlas). Entries of
// faces outside the list are stale, so every lookup is checked against the list.
class LocalIndex {
 public:
  LocalIndex(const AtlasMesh& mesh, const std::vector<uint32_t>& faces) : faces_(faces) {
    thread_local std::vector<uint32_t> table;
    if (table.size() < mesh.face_count()) table.resize(mesh.face_count());
    for (uint32_t i = 0; i < faces.size(); ++i) table[faces[i]] = i;
    table_ = table.data();
  }
  uint32_t operator()(uint32_t f) const {
    uint32_t i = table_[f];
    return i < faces_.size() && faces_[i] == f ? i : kNone;
  }

 private:
  const std::vector<uint32_t>& faces_;
  const uint32_t* table_;
};

// Dijkstra over the chart's face adjacency by centroid distance from `sources`; returns per
// local face the distance and the source index that reached it first.
void geodesic(const AtlasMesh& mesh, const std::vector<uint32_t>& faces, const std::vector<uint32_t>& owner,
              uint32_t id, const std::vector<uint32_t>& sources, std::vector<double>& dist,
              std::vector<uint32_t>& label) {
  dist.assign(faces.size(), INFINITY);
  label.assign(faces.size(), kNone);
  using Item = std::pair<double, uint32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  const LocalIndex local(mesh, faces);
  for (uint32_t s = 0; s < sources.size(); ++s) {
    dist[sources[s]] = 0;
    label[sources[s]] = s;
    queue.push({0.0, sources[s]});
  }
  while (!queue.empty()) {
    auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[i]) continue;
    uint32_t f = faces[i];
    for (int c = 0; c < 3; ++c) {
      uint32_t g = mesh.neighbor[f][c];
      if (g == kNone || owner[g] != id) continue;
      uint32_t j = local(g);
      if (j == kNone) continue;
      double nd = d + length(mesh.centroid[g] - mesh.centroid[f]);
      if (nd < dist[j]) {
        dist[j] = nd;
        label[j] = label[i];
        queue.push({nd, j});
      }
    }
  }
}

double corner_angle(Vec2 a, Vec2 b, Vec2 c) {  // at a, between b and c
  Vec2 u = b - a, v = c - a;
  return std::atan2(std::fabs(cross(u, v)), u.x * v.x + u.y * v.y);
}

int orient(Vec2 a, Vec2 b, Vec2 c) {
  double d = cross(b - a, c - a);
  return d > 0 ? 1 : d < 0 ? -1 : 0;
}

bool on_segment(Vec2 a, Vec2 b, Vec2 p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

bool segments_touch(Vec2 a, Vec2 b, Vec2 c, Vec2 d) {
  int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4 && o1 * o2 <= 0 && o3 * o4 <= 0 && (o1 != 0 || o2 != 0)) return true;
  if (o1 == 0 && on_segment(a, b, c)) return true;
  if (o2 == 0 && on_segment(a, b, d)) return true;
  if (o3 == 0 && on_segment(c, d, a)) return true;
  if (o4 == 0 && on_segment(c, d, b)) return true;
  return false;
}

// Any two boundary edges that do not share a vertex and touch: grid hashing over the boundary.
bool boundary_self_intersects(const Chart& chart, const std::vector<std::array<uint32_t, 2>>& edges) {
  if (edges.size() < 4) return false;
  double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY, total = 0;
  for (const auto& e : edges) {
    Vec2 a = chart.uv[e[0]], b = chart.uv[e[1]];
    lo_x = std::min({lo_x, a.x, b.x}), hi_x = std::max({hi_x, a.x, b.x});
    lo_y = std::min({lo_y, a.y, b.y}), hi_y = std::max({hi_y, a.y, b.y});
    total += length(b - a);
  }
  double cell = std::max(total / double(edges.size()), 1e-300) * 2;
  int nx = int(std::min(4096.0, std::floor((hi_x - lo_x) / cell) + 1));
  int ny = int(std::min(4096.0, std::floor((hi_y - lo_y) / cell) + 1));
  double sx = nx / std::max(hi_x - lo_x, 1e-300), sy = ny / std::max(hi_y - lo_y, 1e-300);
  auto cx = [&](double x) { return std::clamp(int((x - lo_x) * sx), 0, nx - 1); };
  auto cy = [&](double y) { return std::clamp(int((y - lo_y) * sy), 0, ny - 1); };
  std::unordered_map<uint64_t, std::vector<uint32_t>> grid;
  for (uint32_t i = 0; i < edges.size(); ++i) {
    Vec2 a = chart.uv[edges[i][0]], b = chart.uv[edges[i][1]];
    int x0 = cx(std::min(a.x, b.x)), x1 = cx(std::max(a.x, b.x));
    int y0 = cy(std::min(a.y, b.y)), y1 = cy(std::max(a.y, b.y));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        auto& bucket = grid[(uint64_t(y) << 32) | uint32_t(x)];
        for (uint32_t j : bucket) {
          const auto &e = edges[i], &f = edges[j];
          if (e[0] == f[0] || e[0] == f[1] || e[1] == f[0] || e[1] == f[1]) {
            // Sharing a vertex: only a collinear fold back overlaps.
            uint32_t shared = (e[0] == f[0] || e[0] == f[1]) ? e[0] : e[1];
            uint32_t p = e[0] == shared ? e[1] : e[0], q = f[0] == shared ? f[1] : f[0];
            Vec2 s = chart.uv[shared], u = chart.uv[p] - s, v = chart.uv[q] - s;
            if (p != q && cross(u, v) == 0 && u.x * v.x + u.y * v.y > 0) return true;
            if (p == q) return true;  // two boundary edges between the same vertices
            continue;
          }
          if (segments_touch(chart.uv[e[0]], chart.uv[e[1]], chart.uv[f[0]], chart.uv[f[1]])) return true;
        }
        bucket.push_back(i);
      }
  }
  return false;
}

}  // namespace

Chart make_chart(const AtlasMesh& mesh, std::vector<uint32_t> faces, const std::vector<uint32_t>& owner, uint32_t id) {
  Chart chart;
  std::sort(faces.begin(), faces.end());
  chart.faces = std::move(faces);
  size_t n = chart.faces.size();
  UnionFind uf(3 * n);
  const LocalIndex local(mesh, chart.faces);
  chart.linked.assign(n, {0, 0, 0});
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t f = chart.faces[i];
    for (int c = 0; c < 3; ++c) {
      uint32_t g = mesh.neighbor[f][c];
      if (g == kNone || owner[g] != id) continue;
      uint32_t j = local(g);
      if (j == kNone) continue;
      int e = mesh.neighbor_edge[f][c];
      uf.join(3 * i + c, 3 * j + (e + 1) % 3);
      uf.join(3 * i + (c + 1) % 3, 3 * j + e);
      chart.linked[i][c] = 1;
    }
  }
  std::vector<uint32_t> vertex_of_root(3 * n, kNone);
  chart.tris.resize(n);
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      uint32_t r = uf.find(3 * i + c);
      if (vertex_of_root[r] == kNone) {
        vertex_of_root[r] = uint32_t(chart.vertex.size());
        chart.vertex.push_back(mesh.triangles[chart.faces[i]][c]);
      }
      chart.tris[i][c] = vertex_of_root[r];
    }

  // Boundary loops: each chart vertex on the boundary has one outgoing boundary edge.
  size_t boundary = 0, internal = 0;
  std::vector<uint32_t> next(chart.vertex.size(), kNone);
  bool manifold = true;
  for (uint32_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      if (chart.linked[i][c]) {
        ++internal;
        continue;
      }
      ++boundary;
      uint32_t a = chart.tris[i][c], b = chart.tris[i][(c + 1) % 3];
      if (next[a] != kNone) manifold = false;
      next[a] = b;
    }
  std::vector<uint8_t> seen(chart.vertex.size(), 0);
  for (uint32_t v = 0; v < next.size(); ++v) {
    if (next[v] == kNone || seen[v]) continue;
    ++chart.boundary_loops;
    for (uint32_t w = v; w != kNone && !seen[w]; w = next[w]) seen[w] = 1;
  }
  if (!manifold) chart.boundary_loops += 1000;  // never a disk
  chart.euler = int(chart.vertex.size()) - int(internal / 2 + boundary) + int(n);

  // Connectivity over joined edges.
  std::vector<uint8_t> reached(n, 0);
  std::vector<uint32_t> stack = {0};
  size_t count = 0;
  if (n) reached[0] = 1;
  while (n && !stack.empty()) {
    uint32_t i = stack.back();
    stack.pop_back();
    ++count;
    for (int c = 0; c < 3; ++c) {
      if (!chart.linked[i][c]) continue;
      uint32_t j = local(mesh.neighbor[chart.faces[i]][c]);
      if (!reached[j]) reached[j] = 1, stack.push_back(j);
    }
  }
  chart.connected = n > 0 && count == n;
  return chart;
}

std::vector<std::vector<uint32_t>> split_faces(const AtlasMesh& mesh, const std::vector<uint32_t>& faces_in,
                                               const std::vector<uint32_t>& owner, uint32_t id) {
  std::vector<uint32_t> faces = faces_in;
  std::sort(faces.begin(), faces.end());
  if (faces.size() < 2) return {faces};
  std::vector<double> dist;
  std::vector<uint32_t> label;
  geodesic(mesh, faces, owner, id, {0}, dist, label);
  // Several components: return them (each is connected).
  if (std::any_of(dist.begin(), dist.end(), [](double d) { return std::isinf(d); })) {
    std::vector<std::vector<uint32_t>> parts;
    std::vector<uint32_t> done(faces.size(), 0);
    std::vector<double> d2;
    std::vector<uint32_t> l2;
    for (uint32_t s = 0; s < faces.size(); ++s) {
      if (done[s]) continue;
      geodesic(mesh, faces, owner, id, {s}, d2, l2);
      std::vector<uint32_t> part;
      for (uint32_t i = 0; i < faces.size(); ++i)
        if (std::isfinite(d2[i])) part.push_back(faces[i]), done[i] = 1;
      parts.push_back(std::move(part));
    }
    return parts;
  }
  auto farthest = [&] { return uint32_t(std::max_element(dist.begin(), dist.end()) - dist.begin()); };
  uint32_t a = farthest();
  geodesic(mesh, faces, owner, id, {a}, dist, label);
  uint32_t b = farthest();
  if (a == b) b = a == 0 ? 1 : 0;
  geodesic(mesh, faces, owner, id, {a, b}, dist, label);
  std::vector<std::vector<uint32_t>> parts(2);
  for (uint32_t i = 0; i < faces.size(); ++i) parts[label[i] == 0 ? 0 : 1].push_back(faces[i]);
  if (parts[1].empty()) parts.pop_back();
  return parts;
}

ChartCheck check_chart(const AtlasMesh& mesh, const Chart& chart, double max_stretch) {
  ChartCheck r;
  double a2 = 0, a3 = 0, worst = 0;
  std::vector<double> angle_sum(chart.vertex.size(), 0.0);
  std::vector<uint8_t> on_boundary(chart.vertex.size(), 0);
  std::vector<std::array<uint32_t, 2>> boundary;
  for (size_t i = 0; i < chart.faces.size(); ++i) {
    Vec3 q[3];
    Vec2 p[3];
    for (int c = 0; c < 3; ++c) {
      q[c] = mesh.positions[chart.vertex[chart.tris[i][c]]];
      p[c] = chart.uv[chart.tris[i][c]];
    }
    TriangleStretch s = triangle_stretch(q, p);
    if (!(s.area2d > 0)) {
      r.why = s.area2d < 0 ? "flipped triangle" : "collapsed triangle";
      return r;
    }
    a2 += s.area2d;
    a3 += s.area3d;
    worst = std::max(worst, s.sigma_max);
    for (int c = 0; c < 3; ++c) {
      angle_sum[chart.tris[i][c]] += corner_angle(p[c], p[(c + 1) % 3], p[(c + 2) % 3]);
      if (!chart.linked[i][c]) {
        boundary.push_back({chart.tris[i][c], chart.tris[i][(c + 1) % 3]});
        on_boundary[chart.tris[i][c]] = on_boundary[chart.tris[i][(c + 1) % 3]] = 1;
      }
    }
  }
  // A triangle too thin for its chart's scale would be a rounding error away from flipping.
  for (size_t i = 0; i < chart.faces.size(); ++i) {
    Vec2 p0 = chart.uv[chart.tris[i][0]], p1 = chart.uv[chart.tris[i][1]], p2 = chart.uv[chart.tris[i][2]];
    if (0.5 * cross(p1 - p0, p2 - p0) <= 1e-12 * a2) {
      r.why = "collapsed triangle";
      return r;
    }
  }
  if (worst * std::sqrt(a2 / a3) > max_stretch) {
    r.why = "stretch above the limit";
    return r;
  }
  for (size_t v = 0; v < chart.vertex.size(); ++v) {
    double target = 2 * M_PI;
    if (on_boundary[v] ? angle_sum[v] > target + 1e-9 : std::fabs(angle_sum[v] - target) > 1e-6) {
      r.why = "chart folds over a vertex";
      return r;
    }
  }
  if (boundary_self_intersects(chart, boundary)) {
    r.why = "chart boundary overlaps itself";
    return r;
  }
  r.ok = true;
  return r;
}

ChartCheck parametrize_chart(const AtlasMesh& mesh, Chart& chart, SolverMethod method, double max_stretch) {
  // Chart-local coordinates: positions relative to the chart's first vertex keep precision for
  // meshes far from the origin.
  Vec3 origin = mesh.positions[chart.vertex[0]];
  if (chart.faces.size() == 1) {
    // One triangle: laid out isometrically, counter-clockwise.
    Vec3 a = mesh.positions[chart.vertex[chart.tris[0][0]]], b = mesh.positions[chart.vertex[chart.tris[0][1]]],
         c = mesh.positions[chart.vertex[chart.tris[0][2]]];
    Vec3 e1 = b - a, e2 = c - a;
    double l = length(e1);
    Vec3 x = e1 / l;
    chart.uv.assign(3, {});
    chart.uv[chart.tris[0][0]] = {0, 0};
    chart.uv[chart.tris[0][1]] = {l, 0};
    chart.uv[chart.tris[0][2]] = {dot(e2, x), length(cross(x, e2))};
    return check_chart(mesh, chart, max_stretch);
  }
  std::vector<Vec3> positions;
  positions.reserve(chart.vertex.size());
  for (uint32_t v : chart.vertex) positions.push_back(mesh.positions[v] - origin);
  std::string why;
  bool solved = method == SolverMethod::LSCM ? lscm(positions, chart.tris, chart.uv, why)
                                             : cgal_parametrize(positions, chart.tris, method, chart.uv, why);
  if (!solved) return {false, why};
  double signed_area = 0;
  for (const auto& t : chart.tris) signed_area += cross(chart.uv[t[1]] - chart.uv[t[0]], chart.uv[t[2]] - chart.uv[t[0]]);
  if (signed_area < 0)
    for (Vec2& p : chart.uv) p.x = -p.x;
  return check_chart(mesh, chart, max_stretch);
}

}  // namespace kiln::detail

namespace kiln::detail {

ChartCheck parametrize_chart_from(const AtlasMesh& mesh, Chart& chart, const std::vector<Vec2>& guess, int iterations,
                                  double max_stretch) {
  Vec3 origin = mesh.positions[chart.vertex[0]];
  std::vector<Vec3> positions;
  positions.reserve(chart.vertex.size());
  for (uint32_t v : chart.vertex) positions.push_back(mesh.positions[v] - origin);
  std::string why;
  if (!lscm(positions, chart.tris, chart.uv, why, &guess, iterations)) return {false, why};
  return check_chart(mesh, chart, max_stretch);
}

bool union_guess(const Chart& a, const Chart& b, const Chart& merged, std::vector<Vec2>& guess) {
  const size_t n = merged.vertex.size();
  std::vector<Vec2> from_a(n), from_b(n);
  std::vector<uint8_t> has(n, 0);  // bit 0: a gave a value, bit 1: b did
  for (size_t i = 0; i < merged.faces.size(); ++i) {
    uint32_t f = merged.faces[i];
    uint32_t j = local_index(a.faces, f);
    const Chart& part = j != kNone ? a : b;
    if (j == kNone) j = local_index(b.faces, f);
    if (j == kNone) return false;
    for (int k = 0; k < 3; ++k) {
      uint32_t v = merged.tris[i][k];
      if (&part == &a)
        from_a[v] = a.uv[a.tris[j][k]], has[v] |= 1;
      else
        from_b[v] = b.uv[b.tris[j][k]], has[v] |= 2;
    }
  }
  // Complex least squares: alpha z_b + beta ~ z_a over the shared vertices.
  Vec2 ma{0, 0}, mb{0, 0};
  size_t shared = 0;
  for (size_t v = 0; v < n; ++v)
    if (has[v] == 3) ma = ma + from_a[v], mb = mb + from_b[v], ++shared;
  if (shared < 2) return false;
  ma = ma * (1.0 / double(shared)), mb = mb * (1.0 / double(shared));
  double re = 0, im = 0, norm = 0;
  for (size_t v = 0; v < n; ++v) {
    if (has[v] != 3) continue;
    Vec2 za = from_a[v] - ma, zb = from_b[v] - mb;
    re += za.x * zb.x + za.y * zb.y;  // za conj(zb)
    im += za.y * zb.x - za.x * zb.y;
    norm += zb.x * zb.x + zb.y * zb.y;
  }
  if (!(norm > 0)) return false;
  double ar = re / norm, ai = im / norm;
  guess.resize(n);
  for (size_t v = 0; v < n; ++v) {
    if (has[v] & 1) {
      guess[v] = from_a[v];
    } else {
      Vec2 z = from_b[v] - mb;
      guess[v] = Vec2{ar * z.x - ai * z.y, ai * z.x + ar * z.y} + ma;
    }
  }
  return true;
}

}  // namespace kiln::detail
