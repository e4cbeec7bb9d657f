// UV layout metrics: Sander et al. 2001 stretch, angle distortion, utilization, seams, and an
// exact texel-center overlap count (see metrics.h).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include "kiln/mesh/error.h"
#include "kiln/mesh/weld.h"
#include "kiln/param/metrics.h"

namespace kiln {

TriangleStretch triangle_stretch(const Vec3 q[3], const Vec2 p[3]) {
  TriangleStretch r;
  r.area3d = 0.5 * length(cross(q[1] - q[0], q[2] - q[0]));
  r.area2d = 0.5 * cross(p[1] - p[0], p[2] - p[0]);
  if (!(r.area2d != 0) || !std::isfinite(r.area2d)) {
    r.area2d = 0;
    return r;
  }
  double s1 = p[0].x, s2 = p[1].x, s3 = p[2].x, t1 = p[0].y, t2 = p[1].y, t3 = p[2].y;
  double inv = 1.0 / (2.0 * r.area2d);
  Vec3 Ss = (q[0] * (t2 - t3) + q[1] * (t3 - t1) + q[2] * (t1 - t2)) * inv;
  Vec3 St = (q[0] * (s3 - s2) + q[1] * (s1 - s3) + q[2] * (s2 - s1)) * inv;
  double a = dot(Ss, Ss), b = dot(Ss, St), c = dot(St, St);
  double root = std::sqrt((a - c) * (a - c) + 4 * b * b);
  r.sigma_max = std::sqrt(std::max(0.0, 0.5 * ((a + c) + root)));
  r.sigma_min = std::sqrt(std::max(0.0, 0.5 * ((a + c) - root)));
  r.l2_squared = 0.5 * (a + c);
  return r;
}

namespace {

// Exact center coverage in fixed point (1/256 texel), v-up texel rows.
struct Coverage {
  int width, height;
  std::vector<uint8_t> count;  // saturates at 2

  void add(const std::array<Vec2, 3>& uv) {
    Vec2 a = uv[0], b = uv[1], c = uv[2];
    double area = cross(b - a, c - a);
    if (!(area != 0) || !std::isfinite(area)) return;
    if (area < 0) std::swap(b, c);  // coverage does not care about orientation
    double umin = std::min({a.x, b.x, c.x}), umax = std::max({a.x, b.x, c.x});
    double vmin = std::min({a.y, b.y, c.y}), vmax = std::max({a.y, b.y, c.y});
    if (umax - umin > 2 || vmax - vmin > 2) return;  // as the rasterizer: too large, skipped
    for (double ku = std::floor(umin); ku <= std::floor(umax); ++ku)
      for (double kv = std::floor(vmin); kv <= std::floor(vmax); ++kv)
        rasterize({a.x - ku, a.y - kv}, {b.x - ku, b.y - kv}, {c.x - ku, c.y - kv});
  }

  void rasterize(Vec2 a, Vec2 b, Vec2 c) {
    auto fx = [&](double u) { return int64_t(std::llround(u * width * 256.0)); };
    auto fy = [&](double v) { return int64_t(std::llround(v * height * 256.0)); };
    int64_t X[3] = {fx(a.x), fx(b.x), fx(c.x)}, Y[3] = {fy(a.y), fy(b.y), fy(c.y)};
    int64_t area = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
    if (area <= 0) return;  // collapsed by snapping
    int64_t xmin = std::min({X[0], X[1], X[2]}), xmax = std::max({X[0], X[1], X[2]});
    int64_t ymin = std::min({Y[0], Y[1], Y[2]}), ymax = std::max({Y[0], Y[1], Y[2]});
    // Texel i has its center at (2i + 1) * 128.
    int x0 = int(std::max<int64_t>(0, (xmin - 128 + 255) / 256 - 1)), x1 = int(std::min<int64_t>(width - 1, xmax / 256 + 1));
    int y0 = int(std::max<int64_t>(0, (ymin - 128 + 255) / 256 - 1)), y1 = int(std::min<int64_t>(height - 1, ymax / 256 + 1));
    bool owns[3];
    for (int e = 0; e < 3; ++e) {
      int64_t dx = X[(e + 1) % 3] - X[e], dy = Y[(e + 1) % 3] - Y[e];
      owns[e] = dy < 0 || (dy == 0 && dx < 0);  // top-left rule for counter-clockwise, y up
    }
    for (int y = y0; y <= y1; ++y) {
      int64_t py = int64_t(2 * y + 1) * 128;
      for (int x = x0; x <= x1; ++x) {
        int64_t px = int64_t(2 * x + 1) * 128;
        bool inside = true;
        for (int e = 0; e < 3 && inside; ++e) {
          int n = (e + 1) % 3;
          int64_t f = (X[n] - X[e]) * (py - Y[e]) - (Y[n] - Y[e]) * (px - X[e]);
          inside = f > 0 || (f == 0 && owns[e]);
        }
        if (inside) {
          // Triangles are rasterized on every core: a saturating count is the same in any order.
          std::atomic_ref<uint8_t> k(count[size_t(y) * width + x]);
          uint8_t seen = k.load(std::memory_order_relaxed);
          while (seen < 2 && !k.compare_exchange_weak(seen, uint8_t(seen + 1), std::memory_order_relaxed)) {
          }
        }
      }
    }
  }

  size_t overlaps() const { return size_t(std::count(count.begin(), count.end(), uint8_t(2))); }
};

// Seams: an undirected edge of the welded surface (kiln/mesh/weld.h: vertices split only because
// an attribute differs are one) is cut when two triangles on it disagree on an endpoint's UV.
// The sides of each edge meet in a parallel sort by (edge, first use); the lengths are summed in
// order of each edge's first use, so the sums do not depend on how the vertices are numbered
// (a hash map of edges did the same in 30 % of a million-triangle atlas's measuring).
struct SeamLengths {
  double total = 0, cut = 0;
};

SeamLengths seam_lengths(const Object& o, const CornerAttribute<Vec2>& uv) {
  const std::vector<uint32_t> welded = weld_positions(o.positions);
  // Side `use` = 3 t + c: corner c to c + 1 of triangle t, oriented from the smaller welded end.
  struct Side {
    uint32_t a, b;
    Vec2 ua, ub;
  };
  auto side = [&](uint32_t use) {
    const uint32_t t = use / 3;
    const int c = int(use % 3), d = (c + 1) % 3;
    Side s{o.triangles[t][c], o.triangles[t][d], uv.at(t, c), uv.at(t, d)};
    if (welded[s.a] > welded[s.b]) std::swap(s.a, s.b), std::swap(s.ua, s.ub);
    return s;
  };
  struct Key {
    uint64_t edge;  // welded ends, ~0 for a side collapsed by the weld (sorted last)
    uint32_t use;
    bool operator<(const Key& o) const { return edge != o.edge ? edge < o.edge : use < o.use; }
  };
  std::vector<Key> keys(3 * o.triangles.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, keys.size(), 1 << 15), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const Side s = side(uint32_t(i));
      keys[i] = {welded[s.a] == welded[s.b] ? ~uint64_t(0) : (uint64_t(welded[s.a]) << 32) | welded[s.b], uint32_t(i)};
    }
  });
  tbb::parallel_sort(keys.begin(), keys.end());  // unique keys: the order does not depend on the threads
  struct Edge {
    uint32_t first_use;
    bool cut;
  };
  std::vector<Edge> edges;
  edges.reserve(keys.size() / 2 + 16);
  for (size_t i = 0; i < keys.size() && keys[i].edge != ~uint64_t(0);) {
    const Side first = side(keys[i].use);
    bool cut = false;
    size_t j = i + 1;
    for (; j < keys.size() && keys[j].edge == keys[i].edge; ++j) {
      const Side other = side(keys[j].use);
      cut |= !(other.ua == first.ua) || !(other.ub == first.ub);
    }
    edges.push_back({keys[i].use, cut});
    i = j;
  }
  tbb::parallel_sort(edges.begin(), edges.end(), [](const Edge& x, const Edge& y) { return x.first_use < y.first_use; });
  SeamLengths out;
  for (const Edge& e : edges) {
    const Side s = side(e.first_use);
    double len = length(transform_point(o.transform, o.positions[s.a]) - transform_point(o.transform, o.positions[s.b]));
    out.total += len;
    if (e.cut) out.cut += len;
  }
  return out;
}

void check_size(int width, int height) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    throw Error("overlap count: texture size " + std::to_string(width) + "x" + std::to_string(height) +
                " outside 1..16384");
}

}  // namespace

size_t count_overlapping_texels(const std::vector<std::array<Vec2, 3>>& triangles, int width, int height) {
  check_size(width, height);
  Coverage cov{width, height, std::vector<uint8_t>(size_t(width) * height, 0)};
  tbb::parallel_for(tbb::blocked_range<size_t>(0, triangles.size(), 1 << 12), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) cov.add(triangles[i]);
  });
  return cov.overlaps();
}

size_t count_overlapping_texels(const Model& model, int uv_set, int width, int height) {
  std::vector<std::array<Vec2, 3>> tris;
  for (const Object& o : model.objects) {
    if (!o.has_uvs(uv_set)) continue;
    for (size_t t = 0; t < o.triangles.size(); ++t)
      tris.push_back({o.uvs[uv_set].at(t, 0), o.uvs[uv_set].at(t, 1), o.uvs[uv_set].at(t, 2)});
  }
  return count_overlapping_texels(tris, width, height);
}

UvMetrics measure_uvs(const Model& model, int uv_set, int width, int height) {
  UvMetrics m;
  double sum_a3 = 0, sum_a2 = 0, sum_l2 = 0, sum_angle = 0, max_sigma = 0;
  double edge_total = 0, edge_cut = 0;
  for (const Object& o : model.objects) {
    if (!o.has_uvs(uv_set)) continue;
    const CornerAttribute<Vec2>& uv = o.uvs[uv_set];
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      ++m.triangles;
      Vec3 q[3];
      Vec2 p[3];
      for (int c = 0; c < 3; ++c) {
        q[c] = transform_point(o.transform, o.corner_position(t, c));
        p[c] = uv.at(t, c);
      }
      TriangleStretch s = triangle_stretch(q, p);
      if (s.area2d < 0) ++m.flipped;
      if (!(s.area3d > 0)) {
        ++m.degenerate_3d;
        continue;
      }
      if (s.area2d == 0) {
        ++m.degenerate_uv;
        continue;
      }
      if (s.area2d < 0) continue;
      sum_a3 += s.area3d;
      sum_a2 += s.area2d;
      sum_l2 += s.l2_squared * s.area3d;
      max_sigma = std::max(max_sigma, s.sigma_max);
      if (s.sigma_min > 0) sum_angle += std::fabs(std::log(s.sigma_max / s.sigma_min)) * s.area3d;
      m.utilization += s.area2d;
    }

    const SeamLengths seams = seam_lengths(o, uv);
    edge_total += seams.total;
    edge_cut += seams.cut;
  }
  if (sum_a3 > 0 && sum_a2 > 0) {
    double norm = std::sqrt(sum_a2 / sum_a3);
    m.stretch_l2 = std::sqrt(sum_l2 / sum_a3) * norm;
    m.stretch_linf = max_sigma * norm;
    m.angle_distortion = sum_angle / sum_a3;
  }
  m.seam_ratio = edge_total > 0 ? edge_cut / edge_total : 0.0;
  m.seam_length = edge_cut;
  if (width > 0 && height > 0) m.overlaps = count_overlapping_texels(model, uv_set, width, height);
  return m;
}

}  // namespace kiln
