// Footprint packing: charts rasterized into texel masks and placed first-fit into a bitmap of
// the atlas (the "Tetris"-style packing of Lévy et al. 2002, section 6, on exact masks instead of
// horizons). Orientation from the minimum-area enclosing rectangle (Freeman & Shapira 1975:
// one side lies on a convex hull edge), then the best of its four right-angle turns.
#include "pack.h"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "kiln/mesh/error.h"

namespace kiln::detail {

namespace {

std::vector<Vec2> convex_hull(std::vector<Vec2> p) {  // Andrew's monotone chain
  std::sort(p.begin(), p.end(), [](Vec2 a, Vec2 b) { return a.x != b.x ? a.x < b.x : a.y < b.y; });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Vec2> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && cross(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

Vec2 rotate(Vec2 p, double c, double s) { return {c * p.x - s * p.y, s * p.x + c * p.y}; }

// Texel mask of one chart at one orientation: rows of [begin, end) intervals.
struct Mask {
  int w = 0, h = 0;
  Vec2 origin;  // chart coordinates (rotated, scaled) of the mask's texel (0, 0) corner
  std::vector<uint32_t> row_start;            // h + 1 entries into spans
  std::vector<std::array<int, 2>> spans;      // [a, b] inclusive
  std::vector<int> widest;                    // per row, the longest span (0 if none)
  size_t texels = 0;
  double center_y = 0;                        // mean row of its texels (texel centers)
};

// Rows of 64-bit words, bit x of row y at word y * words + x / 64.
struct BitRows {
  int w = 0, h = 0, words = 0;
  std::vector<uint64_t> bits;
  BitRows(int width, int height)
      : w(width), h(height), words((width + 63) / 64), bits(size_t(words) * size_t(height), 0) {}
  uint64_t* row(int y) { return bits.data() + size_t(y) * words; }
  const uint64_t* row(int y) const { return bits.data() + size_t(y) * words; }
  // Sets bits [a, b] of row y (inclusive, clipped to the row).
  void set(int y, int a, int b) {
    a = std::max(a, 0), b = std::min(b, w - 1);
    if (a > b) return;
    uint64_t* r = row(y);
    int wa = a >> 6, wb = b >> 6;
    uint64_t first = ~uint64_t(0) << (a & 63);
    uint64_t last = (b & 63) == 63 ? ~uint64_t(0) : (uint64_t(1) << ((b & 63) + 1)) - 1;
    if (wa == wb) {
      r[wa] |= first & last;
      return;
    }
    r[wa] |= first;
    for (int i = wa + 1; i < wb; ++i) r[i] = ~uint64_t(0);
    r[wb] |= last;
  }
  // Calls f(a, b) for every maximal run [a, b] of set bits of row y, left to right.
  template <class F>
  void runs(int y, F&& f) const {
    const uint64_t* r = row(y);
    int x = 0;
    while (x < w) {
      // Next set bit at or after x.
      int wi = x >> 6;
      uint64_t word = r[wi] & (~uint64_t(0) << (x & 63));
      while (!word && ++wi < words) word = r[wi];
      if (!word) return;
      int a = wi * 64 + std::countr_zero(word);
      // Next clear bit after a.
      wi = a >> 6;
      word = ~r[wi] & (~uint64_t(0) << (a & 63));
      while (!word && ++wi < words) word = ~r[wi];
      int b = word ? std::min(w, wi * 64 + std::countr_zero(word)) : w;
      f(a, b - 1);
      x = b;
    }
  }
};

// The mask of a bit raster's runs.
Mask mask_of(const BitRows& bits, Vec2 origin) {
  Mask m;
  m.w = bits.w, m.h = bits.h, m.origin = origin;
  m.row_start.assign(m.h + 1, 0);
  m.widest.assign(m.h, 0);
  for (int r = 0; r < m.h; ++r) {
    m.row_start[r] = uint32_t(m.spans.size());
    bits.runs(r, [&](int a, int b) {
      m.spans.push_back({a, b});
      m.texels += size_t(b - a + 1);
      m.widest[r] = std::max(m.widest[r], b - a + 1);
      m.center_y += double(b - a + 1) * (r + 0.5);
    });
  }
  m.row_start[m.h] = uint32_t(m.spans.size());
  if (m.texels) m.center_y /= double(m.texels);
  return m;
}

// Widens [xa, xb] by the x extent of segment pq clipped to the slab r <= y <= r + 1.
void clip_to_slab(Vec2 p, Vec2 q, int r, double& xa, double& xb) {
  if (q.y < p.y) std::swap(p, q);
  double a = std::max(p.y, double(r)), b = std::min(q.y, double(r + 1));
  if (a > b) return;
  double x0 = p.x, x1 = q.x;
  if (q.y > p.y) {
    double slope = (q.x - p.x) / (q.y - p.y);
    x0 = a == p.y ? p.x : p.x + (a - p.y) * slope;
    x1 = b == q.y ? q.x : p.x + (b - p.y) * slope;
  }
  xa = std::min({xa, x0, x1}), xb = std::max({xb, x0, x1});
}

// Conservative rasterization: every texel a triangle touches. Per triangle and texel row, the
// x extent of the triangle within the slab [r, r + 1] is the extent of its edges clipped to
// the slab.
Mask make_mask(const std::vector<Vec2>& pts, const std::vector<std::array<uint32_t, 3>>& tris) {
  double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
  for (Vec2 p : pts) lx = std::min(lx, p.x), ly = std::min(ly, p.y), hx = std::max(hx, p.x), hy = std::max(hy, p.y);
  Vec2 origin{std::floor(lx), std::floor(ly)};
  int w = int(std::floor(hx) - origin.x) + 1, h = int(std::floor(hy) - origin.y) + 1;
  BitRows core(w, h);
  for (const auto& t : tris) {
    Vec2 v[3] = {pts[t[0]] - origin, pts[t[1]] - origin, pts[t[2]] - origin};
    double y0 = std::min({v[0].y, v[1].y, v[2].y}), y1 = std::max({v[0].y, v[1].y, v[2].y});
    int r0 = std::max(0, int(std::floor(y0))), r1 = std::min(h - 1, int(std::floor(y1)));
    for (int r = r0; r <= r1; ++r) {
      double xa = INFINITY, xb = -INFINITY;
      for (int e = 0; e < 3; ++e) clip_to_slab(v[e], v[(e + 1) % 3], r, xa, xb);
      if (!(xa <= xb)) continue;
      core.set(r, std::max(0, int(std::floor(xa))), std::min(w - 1, int(std::floor(xb))));
    }
  }
  return mask_of(core, origin);
}

// The same footprint from the boundary alone: a texel touches the region iff a boundary edge
// touches it or its center lies inside (even-odd crossings of the row through the centers).
Mask make_mask(const std::vector<Vec2>& pts, const std::vector<std::array<uint32_t, 2>>& edges) {
  double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
  for (const auto& e : edges)
    for (uint32_t i : e) {
      Vec2 p = pts[i];
      lx = std::min(lx, p.x), ly = std::min(ly, p.y), hx = std::max(hx, p.x), hy = std::max(hy, p.y);
    }
  Vec2 origin{std::floor(lx), std::floor(ly)};
  int w = int(std::floor(hx) - origin.x) + 1, h = int(std::floor(hy) - origin.y) + 1;
  BitRows core(w, h);
  // Where each row's center line crosses the boundary, bucketed by row (a counting sort: one
  // sort of (row, x) pairs was a third of the masks' time), then sorted along each row.
  std::vector<uint32_t> row_start(size_t(h) + 1, 0);
  std::vector<double> crossings;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<uint32_t> fill;
    if (pass == 1) {
      for (int r = 0; r < h; ++r) row_start[size_t(r) + 1] += row_start[size_t(r)];
      crossings.resize(row_start[size_t(h)]);
      fill.assign(row_start.begin(), row_start.end() - 1);
    }
    for (const auto& e : edges) {
      Vec2 p = pts[e[0]] - origin, q = pts[e[1]] - origin;
      if (q.y < p.y) std::swap(p, q);
      int r0 = std::max(0, int(std::floor(p.y))), r1 = std::min(h - 1, int(std::floor(q.y)));
      for (int r = r0; r <= r1; ++r) {
        double yc = r + 0.5;  // half-open [p.y, q.y): a vertex on the line counts once
        const bool crosses = p.y <= yc && yc < q.y;
        if (pass == 0) {
          double xa = INFINITY, xb = -INFINITY;
          clip_to_slab(p, q, r, xa, xb);
          if (xa <= xb) core.set(r, std::max(0, int(std::floor(xa))), std::min(w - 1, int(std::floor(xb))));
          row_start[size_t(r) + 1] += crosses;
        } else if (crosses) {
          crossings[fill[size_t(r)]++] = p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y);
        }
      }
    }
  }
  for (int r = 0; r < h; ++r) {
    auto first = crossings.begin() + long(row_start[size_t(r)]), last = crossings.begin() + long(row_start[size_t(r) + 1]);
    std::sort(first, last);
    // An odd count on a row (rounding) drops its last crossing.
    for (auto c = first; c + 1 < last; c += 2) {
      // Texel x has its center x + 1/2 in [xa, xb].
      int a = int(std::ceil(*c - 0.5)), b = int(std::floor(*(c + 1) - 0.5));
      if (a <= b) core.set(r, std::max(a, 0), std::min(b, w - 1));
    }
  }
  return mask_of(core, origin);
}

// The mask turned by a half turn: point p maps to -p, texel (x, y) to (w - 1 - x, h - 1 - y).
Mask half_turn(const Mask& m) {
  Mask o;
  o.w = m.w, o.h = m.h, o.texels = m.texels, o.center_y = m.h - m.center_y;
  o.origin = Vec2{-m.origin.x - m.w, -m.origin.y - m.h};
  o.row_start.assign(m.h + 1, 0);
  o.widest.assign(m.h, 0);
  o.spans.reserve(m.spans.size());
  for (int r = 0; r < m.h; ++r) {
    int src = m.h - 1 - r;
    o.row_start[r] = uint32_t(o.spans.size());
    o.widest[r] = m.widest[src];
    for (uint32_t s = m.row_start[src + 1]; s-- > m.row_start[src];)
      o.spans.push_back({m.w - 1 - m.spans[s][1], m.w - 1 - m.spans[s][0]});
  }
  o.row_start[m.h] = uint32_t(o.spans.size());
  return o;
}

// Chebyshev dilation by grow: spans widened by grow, and each row the union of the 2 grow + 1
// rows around it (a sparse table of power-of-two row windows: log(grow) word passes).
Mask grow_mask(const Mask& m, int grow) {
  if (grow <= 0) return m;
  int w = m.w + 2 * grow, h = m.h + 2 * grow;
  BitRows wide(w, h);
  for (int r = 0; r < m.h; ++r)
    for (uint32_t s = m.row_start[r]; s < m.row_start[r + 1]; ++s)
      wide.set(r + grow, m.spans[s][0], m.spans[s][1] + 2 * grow);
  // table row r: the union of rows [r, r + len).
  int n = 2 * grow + 1, len = 1;
  BitRows table = wide;
  while (2 * len <= n) {
    for (int r = 0; r + len < h; ++r) {
      uint64_t* a = table.row(r);
      const uint64_t* b = table.row(r + len);
      for (int i = 0; i < table.words; ++i) a[i] |= b[i];
    }
    len *= 2;
  }
  BitRows out(w, h);
  for (int r = 0; r < h; ++r) {
    int lo = std::max(0, r - grow), hi = std::min(h - 1, r + grow);  // the window [lo, hi]
    uint64_t* o = out.row(r);
    if (hi - lo + 1 >= len) {
      // Two windows of len rows, from lo and ending at hi, overlap and cover [lo, hi].
      const uint64_t *a = table.row(lo), *b = table.row(hi - len + 1);
      for (int i = 0; i < out.words; ++i) o[i] = a[i] | b[i];
    } else {
      // Clipped at the top or bottom (rows there are empty but for few): directly.
      for (int k = lo; k <= hi; ++k) {
        const uint64_t* c = wide.row(k);
        for (int i = 0; i < out.words; ++i) o[i] |= c[i];
      }
    }
  }
  return mask_of(out, m.origin - Vec2{double(grow), double(grow)});
}

// The atlas occupancy as rows of 64-bit words.
struct Atlas {
  int w, h, words;
  std::vector<uint64_t> bits;
  std::vector<int> free_run;  // per row, the longest run of free texels
  int used_height = 0;
  Atlas(int width, int height)
      : w(width), h(height), words((width + 63) / 64), bits(size_t(words) * height, 0), free_run(height, width) {}

  void update_free_run(int y) {
    int best = 0;
    for (int x = 0; x < w;) {
      int q = first_set(y, x, w - 1);
      int end = q < 0 ? w : q;
      best = std::max(best, end - x);
      if (q < 0) break;
      x = first_clear(y, q);
    }
    free_run[y] = best;
  }

  // First set bit in [a, b] of row y, or -1.
  int first_set(int y, int a, int b) const {
    const uint64_t* row = bits.data() + size_t(y) * words;
    for (int wi = a >> 6; wi <= (b >> 6); ++wi) {
      uint64_t word = row[wi];
      if (wi == (a >> 6)) word &= ~uint64_t(0) << (a & 63);
      if (wi == (b >> 6) && (b & 63) != 63) word &= (uint64_t(1) << ((b & 63) + 1)) - 1;
      if (word) return wi * 64 + std::countr_zero(word);
    }
    return -1;
  }
  // First clear bit at or after a in row y (w if none).
  int first_clear(int y, int a) const {
    const uint64_t* row = bits.data() + size_t(y) * words;
    for (int wi = a >> 6; wi < words; ++wi) {
      uint64_t word = ~row[wi];
      if (wi == (a >> 6)) word &= ~uint64_t(0) << (a & 63);
      if (word) return std::min(w, wi * 64 + std::countr_zero(word));
    }
    return w;
  }
  // The first p > q (q set) from which len bits of row y are clear, or w when there is none.
  int next_fit(int y, int q, int len) const {
    int p = first_clear(y, q);
    while (p + len <= w) {
      const int taken = first_set(y, p, p + len - 1);
      if (taken < 0) return p;
      p = first_clear(y, taken);
    }
    return w;
  }
  void set(int y, int a, int b) {
    a = std::max(a, 0), b = std::min(b, w - 1);
    if (y < 0 || y >= h || a > b) return;
    uint64_t* row = bits.data() + size_t(y) * words;
    for (int wi = a >> 6; wi <= (b >> 6); ++wi) {
      uint64_t mask = ~uint64_t(0);
      if (wi == (a >> 6)) mask &= ~uint64_t(0) << (a & 63);
      if (wi == (b >> 6) && (b & 63) != 63) mask &= (uint64_t(1) << ((b & 63) + 1)) - 1;
      row[wi] |= mask;
    }
  }

  // First position in scan order (y, then x) where the mask fits, or false.
  // The search starts at (x_from, y_from) in scan order; rows_searched comes back with the last
  // row it tried.
  bool find(const Mask& m, int& out_x, int& out_y, int y_limit, int x_from, int y_from, int& rows_searched) const {
    int y_end = std::min(h, y_limit) - m.h;
    rows_searched = y_end;
    int fail = 0;  // the mask row that failed the free-run test last is tested first
    for (int y = y_from; y <= y_end; ++y) {
      // Rows without a free run as long as the mask's row cannot take it at any x.
      if (m.widest[fail] > free_run[y + fail]) continue;
      bool possible = true;
      for (int r = 0; r < m.h && possible; ++r)
        if (m.widest[r] > free_run[y + r]) possible = false, fail = r;
      if (!possible) continue;
      int x = y == y_from ? x_from : 0;
      int hint = 0;  // the row that failed last is tried first
      while (x + m.w <= w) {
        int skip = 0;
        for (int k = 0; k < m.h && !skip; ++k) {
          int r = (hint + k) % m.h;
          for (uint32_t s = m.row_start[r]; s < m.row_start[r + 1]; ++s) {
            int a = x + m.spans[s][0], b = x + m.spans[s][1];
            int q = first_set(y + r, a, b);
            if (q >= 0) {
              // Every x' whose span would start before the row's next free run of the span's
              // length fails too.
              skip = next_fit(y + r, q, b - a + 1) - a;
              hint = r;
              break;
            }
          }
        }
        if (!skip) {
          out_x = x, out_y = y;
          return true;
        }
        x += std::max(skip, 1);
      }
    }
    return false;
  }

  // The mask fits with its corner at (x, y).
  bool fits(const Mask& m, int x, int y) const {
    for (int r = 0; r < m.h; ++r)
      for (uint32_t s = m.row_start[r]; s < m.row_start[r + 1]; ++s)
        if (first_set(y + r, x + m.spans[s][0], x + m.spans[s][1]) >= 0) return false;
    return true;
  }

  void place(const Mask& grown, int x, int y) {
    for (int r = 0; r < grown.h; ++r) {
      if (y + r < 0 || y + r >= h) continue;
      for (uint32_t s = grown.row_start[r]; s < grown.row_start[r + 1]; ++s)
        set(y + r, x + grown.spans[s][0], x + grown.spans[s][1]);
      update_free_run(y + r);
    }
  }
};

struct Oriented {
  double angle;
  Mask mask;
};

// The turns tried: n evenly spaced from the chart's base angle, n even so that the second half
// are half turns of the first (exact: the conservative footprint of -p is the mirrored one).
// None keeps the chart as it is. Free is 64 turns: on the reference meshes mean utilization
// went 0.697 / 0.705 / 0.708 / 0.712 / 0.712 at 16 / 32 / 48 / 64 / 96, the packing time
// about linearly (lab note 2026-12-22-atlas.md).
int turns_of(PackRotation rotation) {
  switch (rotation) {
    case PackRotation::None: return 1;
    case PackRotation::Quarter: return 4;
    default: return 64;
  }
}

// Masks of every chart at every turn, made in parallel (they do not depend on the placement);
// the placement itself is sequential.
std::vector<std::vector<Oriented>> make_masks(const std::vector<PackChart>& charts,
                                              const std::vector<double>& base_angle, double scale, int turns) {
  std::vector<std::vector<Oriented>> out(charts.size(), std::vector<Oriented>(turns));
  int rasterized = turns == 1 ? 1 : turns / 2;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, charts.size() * rasterized, 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t n = r.begin(); n != r.end(); ++n) {
      size_t i = n / rasterized;
      int k = int(n % rasterized);
      Oriented& o = out[i][k];
      o.angle = turns == 1 ? 0.0 : base_angle[i] + k * 2 * M_PI / turns;
      double c = std::cos(o.angle), s = std::sin(o.angle);
      std::vector<Vec2> pts(charts[i].uv->size());
      for (size_t v = 0; v < pts.size(); ++v) pts[v] = rotate((*charts[i].uv)[v], c, s) * scale;
      o.mask = charts[i].boundary.empty() ? make_mask(pts, *charts[i].tris) : make_mask(pts, charts[i].boundary);
      if (turns == 1) continue;
      out[i][k + rasterized].angle = o.angle + M_PI;
      out[i][k + rasterized].mask = half_turn(o.mask);
    }
  });
  return out;
}

// Where one chart goes: its turn k (-1: nowhere) and the texel of its mask's corner.
struct Placement {
  double cost = INFINITY;  // the footprint's centre of mass row there
  int x = 0, y = 0, k = -1;
  bool before(const Placement& o) const {  // lower, then further left, then the earlier turn
    return std::tie(cost, x, k) < std::tie(o.cost, o.x, o.k);
  }
};

// Every turn's first fit in scan order, the turns searched in parallel (the atlas is only read),
// and the lowest centre of mass kept. The best cost found so far is shared to cut the others'
// searches short: a turn whose centre could only lie lower than it is skipped, which never
// drops the winner, so the result does not depend on the threads.
//
// `first` (if a turn) is searched alone before the others: the turn that won for this chart in
// the last packing usually wins again at a nearby scale or order, and the bound it sets first
// cuts the other turns' searches shortest.
//
// `resume` (if given: per turn, a texel (x, y)) says where each turn's search may start: the
// first fit of a turn only moves on in scan order as charts are placed, so a later search for
// the same chart starts where the last one found or gave up.
Placement best_placement(const Atlas& atlas, const std::vector<Oriented>& turns, int width, int height, int first,
                         std::vector<std::array<int, 2>>* resume = nullptr) {
  std::atomic<double> bound{INFINITY};
  std::vector<Placement> found(turns.size());
  auto search = [&](size_t k) {
    const Mask& m = turns[k].mask;
    if (m.w > width || m.h > height) return;
    const double b = bound.load(std::memory_order_relaxed);
    if (m.center_y > b) return;
    // Rows from which the centre would lie below the bound cannot win.
    const int limit = std::isinf(b) ? height : std::min(height, int(b - m.center_y) + 1 + m.h);
    std::array<int, 2> from = resume ? (*resume)[k] : std::array<int, 2>{0, 0};
    int x, y, rows;
    const bool fit = atlas.find(m, x, y, limit, from[0], from[1], rows);
    if (resume && (fit || rows >= from[1])) (*resume)[k] = fit ? std::array<int, 2>{x, y} : std::array<int, 2>{0, rows + 1};
    if (!fit) return;
    found[k] = {y + m.center_y, x, y, int(k)};
    double cur = bound.load(std::memory_order_relaxed);
    while (found[k].cost < cur && !bound.compare_exchange_weak(cur, found[k].cost, std::memory_order_relaxed)) {
    }
  };
  const bool hinted = first >= 0 && size_t(first) < turns.size();
  if (hinted) search(size_t(first));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, turns.size(), 1), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t k = r.begin(); k != r.end(); ++k)
      if (!hinted || k != size_t(first)) search(k);
  });
  Placement best;
  for (const Placement& p : found)
    if (p.k >= 0 && (best.k < 0 || p.before(best))) best = p;
  return best;
}

// Which chart goes next. Window 1 takes them in order. A window of k looks at the next k charts
// in order and places the first whose lowest fit (its mask's bottom row) lies within
// `slack_rows` of the lowest any of them reaches: a low hole goes to whichever of the next few
// charts fits it, as in the best-fit heuristic for rectangles (Burke, Kendall & Whitwell 2004,
// "A new placement heuristic for the orthogonal stock-cutting problem"). On its own no rule beats
// the plain order on the reference meshes' mean, but each wins on different meshes (lab note
// 2026-12-25-atlas-session14.md), so efforts above 8 (from 8 without free rotation) try them in
// turn.
struct Lookahead {
  int window = 1;
  int slack_rows = 0;
};

// Places every chart in `order` into width x height at one scale: each at the first position in
// scan order that fits, at the turn whose footprint's center of mass then lies lowest (a
// gravity rule: it settles charts into the hollows the others left, where lowest-top favours
// tall thin turns), the next chart chosen by `look`. Returns false when a chart finds no room;
// else fills result, whose height is the rows used.
// `turn_hint` (one per chart, -1: none) names the turn to search first (best_placement) and
// comes back with the turns this packing chose; `placed` (if given) with each chart's turn and
// mask corner.
bool pack_at(const std::vector<std::vector<Oriented>>& masks, const std::vector<uint32_t>& order, int width,
             int height, int padding, const Lookahead& look, double scale, std::vector<int>& turn_hint,
             PackResult& result, uint32_t* failed = nullptr, std::vector<std::array<int, 3>>* placed = nullptr) {
  Atlas atlas(width, height);
  if (placed) placed->assign(masks.size(), {-1, 0, 0});
  result.angle.assign(masks.size(), 0);
  result.offset.assign(masks.size(), {});
  turn_hint.resize(masks.size(), -1);
  std::vector<uint32_t> rest(order.rbegin(), order.rend());  // next chart at the back
  // A chart's best placement stays its best while it still fits there: placing others only
  // takes positions away, so no other position or turn can have become better.
  std::vector<Placement> known(masks.size());
  std::vector<std::vector<std::array<int, 2>>> resume(look.window > 1 ? masks.size() : 0);
  for (size_t i = 0; i < resume.size(); ++i) resume[i].assign(masks[i].size(), {0, 0});
  while (!rest.empty()) {
    const size_t n = std::min(size_t(std::max(look.window, 1)), rest.size());
    int lowest = std::numeric_limits<int>::max();
    for (size_t j = 0; j < n; ++j) {
      const uint32_t i = rest[rest.size() - 1 - j];
      Placement& p = known[i];
      if (p.k < 0 || !atlas.fits(masks[i][p.k].mask, p.x, p.y))
        p = best_placement(atlas, masks[i], width, height, turn_hint[i], resume.empty() ? nullptr : &resume[i]);
      if (p.k < 0) {
        if (failed) *failed = i;
        return false;
      }
      lowest = std::min(lowest, p.y);
    }
    size_t pick = 0;
    while (known[rest[rest.size() - 1 - pick]].y > lowest + look.slack_rows) ++pick;
    const uint32_t i = rest[rest.size() - 1 - pick];
    rest.erase(rest.end() - 1 - long(pick));
    const Placement at = known[i];
    turn_hint[i] = at.k;
    const Oriented& best = masks[i][at.k];
    // The grown mask starts `padding` texels before the mask.
    atlas.place(grow_mask(best.mask, padding), at.x - padding, at.y - padding);
    atlas.used_height = std::max(atlas.used_height, at.y + best.mask.h);
    result.angle[i] = best.angle;
    result.offset[i] = Vec2{double(at.x), double(at.y)} - best.mask.origin;
    if (placed) (*placed)[i] = {at.k, at.x, at.y};
  }
  result.width = width;
  result.height = std::max(1, atlas.used_height);
  result.scale = result.greedy_scale = scale;
  result.ok = true;
  return true;
}

// Ruin and recreate (Schrimpf et al. 2000, "Record breaking optimization results using the ruin
// and recreate principle"; in nesting, a large-neighbourhood search) on a layout that overflows
// the atlas's bottom: a chart and its nearest neighbours are taken out and placed again by the
// gravity rule among the others, largest first with random swaps, and the layout is kept when
// the texels below the atlas, then the texel-weighted centre rows, are no worse. Moves of one
// chart at a time stall here: the greedy layout is tight at the padding around every chart and
// the free space lies in pockets smaller than any chart (lab note 2026-12-25-atlas-session13.md);
// re-placing a dozen neighbours together merges pockets. Deterministic (its own xorshift).
class Refiner {
 public:
  Refiner(const std::vector<std::vector<Oriented>>& masks, int width, int height, int padding,
          std::vector<std::array<int, 3>> placed)
      : masks_(masks), width_(width), height_(height), padding_(padding), at_(std::move(placed)), grown_(masks.size()) {
    for (size_t i = 0; i < masks.size(); ++i) grown_[i] = grow_mask(mask(i), padding);
  }

  // Runs until nothing lies below the atlas, `steps` are spent or `stall` steps in a row left
  // the overflow where it was; true if it fits.
  bool run(int steps, int stall) {
    int64_t best = overflow();
    for (int it = 0, since = 0; it < steps && best > 0 && since < stall; ++it) {
      step();
      const int64_t o = overflow();
      since = o < best ? 0 : since + 1;
      best = std::min(best, o);
    }
    return best == 0;
  }
  const std::array<int, 3>& at(size_t i) const { return at_[i]; }

 private:
  // 3..16 charts a step: on spot a fixed 8 or 16 did not fit the first 0.4 %, 3..8 and 3..16
  // did (lab note).
  static constexpr size_t kMostRemoved = 16;

  const Mask& mask(size_t i) const { return masks_[i][at_[i][0]].mask; }
  Vec2 center(size_t i) const { return {at_[i][1] + 0.5 * mask(i).w, at_[i][2] + 0.5 * mask(i).h}; }
  uint64_t next() { return rng_ ^= rng_ << 13, rng_ ^= rng_ >> 7, rng_ ^= rng_ << 17; }

  int64_t overflow() const {  // texels on rows at or below the atlas's height
    int64_t sum = 0;
    for (size_t i = 0; i < at_.size(); ++i) {
      const Mask& m = mask(i);
      for (int r = std::max(0, height_ - at_[i][2]); r < m.h; ++r)
        for (uint32_t q = m.row_start[r]; q < m.row_start[r + 1]; ++q) sum += m.spans[q][1] - m.spans[q][0] + 1;
    }
    return sum;
  }
  double gravity() const {
    double g = 0;
    for (size_t i = 0; i < at_.size(); ++i) g += (at_[i][2] + mask(i).center_y) * double(mask(i).texels);
    return g;
  }

  // The charts a step takes out: half the time around one of the four reaching lowest (they
  // must move), else around any chart; the nearest by centre, 3 to kMostRemoved of them.
  std::vector<uint32_t> ruin() {
    const size_t n = at_.size();
    std::vector<uint32_t> order(n);
    std::iota(order.begin(), order.end(), 0u);
    uint32_t seed = uint32_t(next() % n);
    if (next() & 1) {
      std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        int ba = at_[a][2] + mask(a).h, bb = at_[b][2] + mask(b).h;
        return ba != bb ? ba > bb : a < b;
      });
      seed = order[next() % std::min<size_t>(n, 4)];
    }
    const Vec2 c = center(seed);
    std::vector<double> d(n);
    for (uint32_t i = 0; i < n; ++i) d[i] = length(center(i) - c);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return d[a] != d[b] ? d[a] < d[b] : a < b; });
    order.resize(std::min(n, 3 + size_t(next() % (kMostRemoved - 2))));
    return order;
  }

  void step() {
    std::vector<uint32_t> out = ruin();
    std::vector<uint8_t> removed(at_.size(), 0);
    for (uint32_t i : out) removed[i] = 1;
    const int strip = 2 * height_;
    Atlas atlas(width_, strip);
    for (uint32_t j = 0; j < at_.size(); ++j)
      if (!removed[j]) atlas.place(grown_[j], at_[j][1] - padding_, at_[j][2] - padding_);
    std::sort(out.begin(), out.end(), [&](uint32_t a, uint32_t b) {
      return masks_[a][0].mask.texels != masks_[b][0].mask.texels ? masks_[a][0].mask.texels > masks_[b][0].mask.texels
                                                                    : a < b;
    });
    for (size_t q = 0; q + 1 < out.size(); ++q)
      if (next() % 3 == 0) std::swap(out[q], out[q + 1]);
    const int64_t old_overflow = overflow();
    const double old_gravity = gravity();
    std::vector<std::array<int, 3>> saved(out.size());
    std::vector<Mask> saved_grown(out.size());
    for (size_t q = 0; q < out.size(); ++q) saved[q] = at_[out[q]], saved_grown[q] = grown_[out[q]];
    bool placed = true;
    for (uint32_t i : out) {
      const Placement p = best_placement(atlas, masks_[i], width_, strip, at_[i][0]);
      if (p.k < 0) {
        placed = false;
        break;
      }
      at_[i] = {p.k, p.x, p.y};
      grown_[i] = grow_mask(masks_[i][p.k].mask, padding_);
      atlas.place(grown_[i], p.x - padding_, p.y - padding_);
    }
    if (placed) {
      const int64_t o = overflow();
      if (o < old_overflow || (o == old_overflow && gravity() <= old_gravity)) return;
    }
    for (size_t q = 0; q < out.size(); ++q) at_[out[q]] = saved[q], grown_[out[q]] = saved_grown[q];
  }

  const std::vector<std::vector<Oriented>>& masks_;
  int width_, height_, padding_;
  std::vector<std::array<int, 3>> at_;  // per chart: turn, mask corner x, y
  std::vector<Mask> grown_;
  uint64_t rng_ = 0x9E3779B97F4A7C15ull;
};

// A deterministic value in [0, 1) for (trial, chart).
double jitter(uint32_t trial, uint32_t chart) {
  uint64_t x = (uint64_t(trial) << 32 | chart) * 0x9E3779B97F4A7C15ull;
  x ^= x >> 29, x *= 0xBF58476D1CE4E5B9ull, x ^= x >> 32;
  return double(x >> 11) * 0x1p-53;
}

// Placement order `trial`: 0 is largest area first (the classic rule); 1 largest extent first
// (long charts before they can only go where nothing else fits); later ones perturb the areas
// by up to a factor of 1.6 either way, so that charts of similar size trade places.
std::vector<uint32_t> placement_order(const std::vector<double>& area, const std::vector<double>& extent,
                                      uint32_t trial) {
  std::vector<double> key(area.size());
  for (uint32_t i = 0; i < area.size(); ++i)
    key[i] = trial == 0 ? area[i] : trial == 1 ? extent[i] : area[i] * std::exp(0.9 * (jitter(trial, i) - 0.5));
  std::vector<uint32_t> order(area.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] > key[b]; });
  return order;
}

}  // namespace

double best_orientation(const std::vector<Vec2>& points) {
  std::vector<Vec2> hull = convex_hull(points);
  if (hull.size() < 2) return 0;
  double best_area = INFINITY, best = 0;
  for (size_t i = 0; i < hull.size(); ++i) {
    Vec2 e = hull[(i + 1) % hull.size()] - hull[i];
    double len = length(e);
    if (!(len > 0)) continue;
    double angle = -std::atan2(e.y, e.x);
    double c = std::cos(angle), s = std::sin(angle);
    double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
    for (Vec2 p : hull) {
      Vec2 q = rotate(p, c, s);
      lx = std::min(lx, q.x), hx = std::max(hx, q.x), ly = std::min(ly, q.y), hy = std::max(hy, q.y);
    }
    double area = (hx - lx) * (hy - ly);
    if (area < best_area * (1 - 1e-9)) {
      best_area = area;
      best = (hx - lx) >= (hy - ly) ? angle : angle + M_PI / 2;
    }
  }
  return best;
}

namespace {

// The masks of the last scale asked for: the orders after the first all start at the same scale
// (just above the best so far), and a failed promotion retries its scale in another order.
struct MaskCache {
  const std::vector<PackChart>& charts;
  const std::vector<double>& base_angle;
  int turns;
  double scale = 0;
  std::vector<std::vector<Oriented>> masks;
  std::vector<int> turn_hint;  // the turns of the last packing (pack_at)
  const std::vector<std::vector<Oriented>>& at(double s) {
    if (s != scale) masks = make_masks(charts, base_angle, s, turns), scale = s;
    return masks;
  }
};

// One placement order's search for the largest scale at which the charts fit the fixed atlas:
// pack into the atlas width with room to spare in height and correct the scale by the height it
// needed (height grows like scale^2 at a fixed width). `floor` is the best scale of earlier
// orders: an order that does not fit just above it is dropped after one packing.
struct ScaleSearch {
  MaskCache& cache;
  const PackOptions& options;
  double total_area;
  Lookahead look;

  bool try_scale(const std::vector<uint32_t>& order, double s, PackResult& r) const {
    return pack_at(cache.at(s), order, options.width, 2 * options.height, options.padding, look, s, cache.turn_hint, r);
  }

  // Returns the largest fitting scale found (0 if none) and its packing in `good`.
  double run(const std::vector<uint32_t>& order, double s, double floor, PackResult& good) const {
    double good_scale = 0, fail_scale = INFINITY;
    if (floor > 0) s = floor * 1.004;
    for (int it = 0; it < 12; ++it) {
      PackResult r;
      bool placed = try_scale(order, s, r);
      bool fits = placed && r.height <= options.height;
      if (fits && s > good_scale) good = r, good_scale = s;
      if (!fits) fail_scale = std::min(fail_scale, s);
      if (floor > 0 && good_scale == 0) break;  // cannot beat the earlier orders
      double next;
      if (placed)
        next = s * std::sqrt(double(options.height) / r.height) * (fits ? 1.0 : 0.998);
      else
        next = s * 0.8;
      // Stay inside the bracket of known results.
      if (next >= fail_scale) next = std::sqrt(std::max(good_scale, s * 0.5) * fail_scale);
      if (good_scale > 0 && next <= good_scale)
        next = std::sqrt(good_scale * std::min(fail_scale, good_scale * 1.05));
      if (good_scale > 0 && fail_scale / good_scale < 1.002) break;
      if (std::fabs(next / s - 1) < 0.002) break;
      s = next;
      if (s * std::sqrt(total_area) < 1e-6) break;
    }
    return good_scale;
  }
};

// The placement rules, tried in this order (window, slack as a fraction of the atlas height):
// the plain order, then the look-ahead rules efforts above 8 add. On the reference meshes each
// alone reaches a mean utilization of 0.731 / 0.729 / 0.725, the best of the three per mesh
// 0.739; on held-out meshes (Blender exports, subdivided scans) the two look-ahead rules added
// 0 to +0.015 (lab note 2026-12-25-atlas-session14.md).
struct LookaheadRule {
  int window;
  double slack;
};
constexpr LookaheadRule kLookaheads[] = {{1, 0.0}, {3, 0.03}, {5, 0.03}};
constexpr double kScaleStep = 1.004;  // the promotions' and refinement's scale step
// A refinement attempt that has not lowered the overflow in this many steps gives up: on the
// reference meshes at effort 16 none that stalled this long went on to fit (the same layouts as
// without the limit, packing 57 -> 45 s in all), and a 54-chart Blender export spent 84 s in
// one attempt that never fit (45 s with the limit, before the look-ahead rules).
constexpr int kRefineStall = 400;

// One look-ahead rule's greedy search: `effort` placement orders, each searched for its largest
// fitting scale, then promotion on the best of them.
struct Greedy {
  PackResult packed;
  double scale = 0;
  std::vector<uint32_t> order;
  Lookahead look;
  std::vector<double> fill;  // the best fill after each order
};

Greedy greedy_search(MaskCache& cache, const PackOptions& options, const std::vector<double>& area,
                     const std::vector<double>& extent, double total_area, int effort, const Lookahead& look,
                     double s0) {
  ScaleSearch search{cache, options, total_area, look};
  Greedy g;
  g.look = look;
  for (int trial = 0; trial < effort; ++trial) {
    PackResult r;
    std::vector<uint32_t> order = placement_order(area, extent, uint32_t(trial));
    double sc = search.run(order, s0, g.scale, r);
    if (sc > g.scale) g.packed = std::move(r), g.scale = sc, g.order = order;
    g.fill.push_back(total_area * g.scale * g.scale / (double(options.width) * options.height));
  }
  // Then promotion (a failure-driven search over orders): a little above the best scale, the
  // chart that found no room moves halfway to the front of the best order and the packing is
  // tried again; every success raises the scale. 5 tries per unit of effort: on the reference
  // meshes +0.7 % utilization at effort 4 for about 3x the packing time (lab note).
  const int promotions = 5 * effort;
  if (g.packed.ok && !g.order.empty()) {
    std::vector<uint32_t> order = g.order;
    double s = g.scale * kScaleStep;
    for (int it = 0; it < promotions; ++it) {
      const std::vector<std::vector<Oriented>>& masks = cache.at(s);
      PackResult r;
      uint32_t failed = 0;
      if (pack_at(masks, order, options.width, options.height, options.padding, look, s, cache.turn_hint, r, &failed)) {
        g.packed = std::move(r), g.scale = s, g.order = order;
        s *= kScaleStep;
        continue;
      }
      auto at = std::find(order.begin(), order.end(), failed);
      size_t pos = size_t(at - order.begin());
      std::rotate(order.begin() + long(pos / 2), at, at + 1);
    }
  }
  return g;
}

}  // namespace

PackResult pack_charts(const std::vector<PackChart>& charts, const PackOptions& options) {
  PackResult result;
  if (charts.empty()) {
    result.ok = true;
    result.width = options.texels_per_unit > 0 ? 1 : options.width;
    result.height = options.texels_per_unit > 0 ? 1 : options.height;
    result.scale = result.greedy_scale = options.texels_per_unit > 0 ? options.texels_per_unit : 1;
    return result;
  }
  const int turns = turns_of(options.rotation);
  const int effort = std::max(1, options.effort);
  std::vector<double> base_angle(charts.size(), 0.0), area(charts.size(), 0.0), extent(charts.size(), 0.0);
  double total_area = 0;
  for (size_t i = 0; i < charts.size(); ++i) {
    const auto& p = *charts[i].uv;
    if (options.rotation != PackRotation::None) base_angle[i] = best_orientation(p);
    for (const auto& t : *charts[i].tris) area[i] += 0.5 * std::fabs(cross(p[t[1]] - p[t[0]], p[t[2]] - p[t[0]]));
    double c = std::cos(base_angle[i]), sn = std::sin(base_angle[i]), lx = INFINITY, hx = -INFINITY;
    for (Vec2 q : p) lx = std::min(lx, rotate(q, c, sn).x), hx = std::max(hx, rotate(q, c, sn).x);
    extent[i] = p.empty() ? 0 : hx - lx;  // the longer side of the minimum-area rectangle
    total_area += area[i];
  }

  if (options.texels_per_unit > 0) {
    // Fixed density: try a few widths around the square estimate and every order, keep the
    // smallest atlas.
    double s = options.texels_per_unit;
    std::vector<std::vector<Oriented>> masks = make_masks(charts, base_angle, s, turns);
    std::vector<int> turn_hint;
    double estimate = std::sqrt(total_area) * s * 1.25 + 2 * options.padding;
    PackResult best;
    for (int trial = 0; trial < effort; ++trial) {
      std::vector<uint32_t> order = placement_order(area, extent, uint32_t(trial));
      for (double f : {0.9, 1.0, 1.15, 1.35, 1.6, 2.0, 3.0}) {
        int w = std::clamp(int(std::ceil(estimate * f)), 1, options.max_size);
        PackResult r;
        if (pack_at(masks, order, w, options.max_size, options.padding, Lookahead{}, s, turn_hint, r) &&
            (!best.ok || double(r.width) * r.height < double(best.width) * best.height))
          best = r;
      }
    }
    if (!best.ok) throw Error("atlas: charts do not fit into " + std::to_string(options.max_size) + "^2 at " +
                              std::to_string(s) + " texels per unit");
    return best;
  }

  MaskCache cache{charts, base_angle, turns, 0, {}, {}};
  const double s0 = options.initial_scale > 0
                        ? options.initial_scale
                        : std::sqrt(0.7 * double(options.width) * options.height / std::max(total_area, 1e-300));
  // The plain rule's fill after each order, then one entry per further rule: the best so far.
  Greedy best;
  std::vector<double> fill;
  const int runs = std::clamp(options.lookahead_runs, 1, int(std::size(kLookaheads)));
  for (int run = 0; run < runs; ++run) {
    const Lookahead look{kLookaheads[run].window, int(kLookaheads[run].slack * options.height)};
    Greedy g = greedy_search(cache, options, area, extent, total_area, effort, look, s0);
    if (run == 0)
      fill = g.fill;
    else
      fill.push_back(0);
    if (run == 0 || g.scale > best.scale) best = std::move(g);
    fill.back() = total_area * best.scale * best.scale / (double(options.width) * options.height);
  }
  PackResult good = std::move(best.packed);
  double good_scale = best.scale;
  const std::vector<uint32_t> best_order = std::move(best.order);
  const Lookahead best_look = best.look;
  const double greedy_scale = good_scale;
  // Then refinement: 0.4 % above the best scale the best order's layout overflows the atlas by a
  // few rows, and ruin and recreate tries to fit it; each success raises the scale again, the
  // first failure ends it. On the plain rule's layouts, reference meshes' mean utilization 0.731
  // / 0.735 / 0.736 / 0.736 at 0 / 800 / 1600 / 2400 steps, packing 0.4-1.7 / 3.4-17 / 6.2-28 /
  // 11-41 s (lab note 2026-12-25-atlas-session13.md); after the look-ahead rules it gains on
  // fandisk only (2026-12-25-atlas-session14.md).
  for (int attempt = 0; good.ok && options.refine_steps > 0 && attempt < 50; ++attempt) {
    const double s = good_scale * kScaleStep;
    const std::vector<std::vector<Oriented>>& masks = cache.at(s);
    PackResult r;
    std::vector<std::array<int, 3>> placed;
    if (!pack_at(masks, best_order, options.width, 2 * options.height, options.padding, best_look, s, cache.turn_hint, r,
                 nullptr, &placed))
      break;
    Refiner refiner(masks, options.width, options.height, options.padding, std::move(placed));
    if (!refiner.run(options.refine_steps, kRefineStall)) break;
    for (uint32_t i = 0; i < masks.size(); ++i) {
      const auto [k, x, y] = refiner.at(i);
      r.angle[i] = masks[i][k].angle;
      r.offset[i] = Vec2{double(x), double(y)} - masks[i][k].mask.origin;
    }
    r.height = options.height;
    good = std::move(r), good_scale = s;
  }
  if (!good.ok) throw Error("atlas: charts do not fit into the atlas");
  good.greedy_scale = greedy_scale;
  good.width = options.width;
  good.height = options.height;
  fill.back() = total_area * good_scale * good_scale / (double(options.width) * options.height);
  good.fill_by_effort = std::move(fill);
  return good;
}

}  // namespace kiln::detail
