// Exact UV-space rasterization into the texel G-buffer.
//
// Algorithm: half-space (edge function) rasterization, Pineda, "A Parallel Algorithm for Polygon
// Rasterization", SIGGRAPH 1988, with the top-left fill convention of Direct3D 10 / OpenGL.
// Coordinates are snapped to a fixed-point grid (1/4096 texel) so that the edge functions are
// exact integers: two triangles sharing an edge evaluate the very same integer (with opposite
// sign) at every sample, and the fill rule decides ties without any epsilon.
//
// Fill rule, made orientation-independent: each triangle is first brought to positive
// orientation (edge functions positive inside), so the two triangles of a shared edge traverse it
// in opposite directions. A sample exactly on an edge with direction d belongs to the triangle
// iff d.y < 0 || (d.y == 0 && d.x > 0). This equals "the sample moved by (eps, eps^2) is strictly
// inside", so a sample on a shared edge or a shared vertex of a partition lands in exactly one
// triangle.
//
// Parallelism: the image is cut into tiles; triangles are binned per tile in (object, triangle)
// order and each tile is rasterized by one task, so "first triangle wins" on overlapping UVs and
// the result is the same for any thread count.
#include "kiln/raster/rasterize.h"

#include "kiln/mesh/memory.h"

#include <unistd.h>

#include <sys/mman.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <mutex>
#include <numeric>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/raster/sample_pattern.h"

namespace kiln {

namespace {

constexpr int64_t kSubTexel = 4096;  // fixed-point steps per texel
constexpr int kTile = 64;            // tile edge in texels
constexpr int kMaxSize = 16384;
constexpr int kMaxSupersample = 256;

// floor division for possibly negative numerators, positive denominators.
int64_t floor_div(int64_t a, int64_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// A triangle ready for rasterization: corners in local fixed point (translated by whole periods
// so the minimum UV lies in [0,1)), in raster orientation (x right, y down), oriented positive.
struct Setup {
  std::array<int32_t, 3> x{}, y{};  // fixed point, |value| < 3 * 2^26
  uint32_t object = 0, triangle = 0;
  double period_u = 0, period_v = 0;  // the whole periods subtracted: local = original - period
};

// One translate of one setup overlapping one tile.
struct BinEntry {
  uint32_t setup;
  uint8_t shift_u, shift_v;  // the translate, in whole periods subtracted in u and v
};

enum class SetupResult { Ok, Degenerate, TooLarge };

SetupResult make_setup(const CornerAttribute<Vec2>& uv, size_t t, int64_t pu, int64_t pv,
                       Setup& s) {
  std::array<Vec2, 3> c;
  for (int k = 0; k < 3; ++k) {
    uint32_t i = uv.index[3 * t + k];
    if (i >= uv.values.size()) return SetupResult::Degenerate;
    c[k] = uv.values[i];
    if (!isfinite(c[k])) return SetupResult::Degenerate;
  }
  double umin = std::min({c[0].x, c[1].x, c[2].x}), umax = std::max({c[0].x, c[1].x, c[2].x});
  double vmin = std::min({c[0].y, c[1].y, c[2].y}), vmax = std::max({c[0].y, c[1].y, c[2].y});
  if (!(umax - umin <= 2.0) || !(vmax - vmin <= 2.0)) return SetupResult::TooLarge;
  double area = cross(c[1] - c[0], c[2] - c[0]);
  if (!(area != 0.0) || !std::isfinite(area)) return SetupResult::Degenerate;

  s.period_u = std::floor(umin);
  s.period_v = std::floor(vmin);
  for (int k = 0; k < 3; ++k) {
    // Snap whole periods and the fraction separately: the fixed-point value depends only on
    // the corner's own double, so corners shared by two triangles snap identically, and the
    // fraction (exact: u - floor(u)) stays small however large u is.
    double fu = std::floor(c[k].x), fv = std::floor(c[k].y);
    int64_t xu = int64_t(fu - s.period_u) * pu + std::llround((c[k].x - fu) * double(pu));
    int64_t xv = int64_t(fv - s.period_v) * pv + std::llround((c[k].y - fv) * double(pv));
    s.x[k] = int32_t(xu);
    s.y[k] = int32_t(pv - xv);  // v up -> y down
  }
  int64_t a2 = int64_t(s.x[1] - s.x[0]) * (s.y[2] - s.y[0]) - int64_t(s.y[1] - s.y[0]) * (s.x[2] - s.x[0]);
  if (a2 == 0) return SetupResult::Degenerate;
  if (a2 < 0) {
    std::swap(s.x[1], s.x[2]);
    std::swap(s.y[1], s.y[2]);
  }
  s.triangle = uint32_t(t);
  return SetupResult::Ok;
}

// Texel rectangle (inclusive) of a translate of `s` clipped to the image; false when empty.
struct Rect {
  int x0, y0, x1, y1;
};
bool texel_rect(const Setup& s, int shift_u, int shift_v, int64_t pu, int64_t pv, int w, int h, Rect& r) {
  int64_t dx = -int64_t(shift_u) * pu, dy = int64_t(shift_v) * pv;
  int64_t xmin = std::min({s.x[0], s.x[1], s.x[2]}) + dx, xmax = std::max({s.x[0], s.x[1], s.x[2]}) + dx;
  int64_t ymin = std::min({s.y[0], s.y[1], s.y[2]}) + dy, ymax = std::max({s.y[0], s.y[1], s.y[2]}) + dy;
  // Samples lie strictly inside the image (offsets in (0,1)), so merely touching its border is no overlap.
  if (xmax <= 0 || ymax <= 0 || xmin >= pu || ymin >= pv) return false;
  r.x0 = int(std::max<int64_t>(0, floor_div(xmin, kSubTexel)));
  r.y0 = int(std::max<int64_t>(0, floor_div(ymin, kSubTexel)));
  r.x1 = int(std::min<int64_t>(w - 1, floor_div(xmax, kSubTexel)));
  r.y1 = int(std::min<int64_t>(h - 1, floor_div(ymax, kSubTexel)));
  return r.x0 <= r.x1 && r.y0 <= r.y1;
}

// Calls f(shift_u, shift_v, rect) for each integer translate of `s` that reaches the image.
template <class F>
int for_each_translate(const Setup& s, int64_t pu, int64_t pv, int w, int h, F&& f) {
  int n = 0;
  // Local UVs lie in [0, 3) periods, so translates by 0..2 whole periods (3 for rounding) suffice.
  for (int b = 0; b <= 3; ++b)
    for (int a = 0; a <= 3; ++a) {
      Rect r;
      if (texel_rect(s, a, b, pu, pv, w, h, r)) {
        f(a, b, r);
        ++n;
      }
    }
  return n;
}

// The sample array is by far the largest allocation (16 bytes per sample: 268 MB at 4096^2) and
// is first touched right here, faulted in on every core (kiln/mesh/memory.h).
void allocate_samples(std::vector<TexelSample>& samples, size_t count) { assign_large(samples, count, TexelSample{}); }

struct TileStats {
  size_t covered_texels = 0, overlapping_samples = 0, conservative_samples = 0;
};

// Edge functions of one translate of a setup: edge k runs from corner k to corner k+1,
// E_k(p) = dx * (p.y - ay) - dy * (p.x - ax), positive inside; a sample is inside iff
// E_k + bias_k >= 0 for all k (bias -1 on edges that are not top-left).
struct Edges {
  int64_t ax[3], ay[3], dx[3], dy[3], bias[3];
};

Edges make_edges(const Setup& s, const BinEntry& be, int64_t pu, int64_t pv) {
  Edges ed;
  const int64_t sx = -int64_t(be.shift_u) * pu, sy = int64_t(be.shift_v) * pv;
  for (int k = 0; k < 3; ++k) {
    ed.ax[k] = s.x[k] + sx;
    ed.ay[k] = s.y[k] + sy;
  }
  for (int k = 0; k < 3; ++k) {
    int k1 = (k + 1) % 3;
    ed.dx[k] = ed.ax[k1] - ed.ax[k];
    ed.dy[k] = ed.ay[k1] - ed.ay[k];
    bool top_left = ed.dy[k] < 0 || (ed.dy[k] == 0 && ed.dx[k] > 0);
    ed.bias[k] = top_left ? 0 : -1;
  }
  return ed;
}

// Whether the triangle's interior overlaps the open square of texel (x, y): separating axis
// test with the two box axes and the three edge normals (Akenine-Moller & Aila, "Conservative
// and Tiled Rasterization Using a Modified Triangle Setup", JGT 2005), exact in fixed point.
// For each edge the square's corner with the largest edge function decides.
bool overlaps_texel(const Edges& ed, const Setup& s, const BinEntry& be, int64_t pu, int64_t pv, int x, int y) {
  const int64_t x0 = int64_t(x) * kSubTexel, y0 = int64_t(y) * kSubTexel;
  const int64_t sx = -int64_t(be.shift_u) * pu, sy = int64_t(be.shift_v) * pv;
  const int64_t xmin = std::min({s.x[0], s.x[1], s.x[2]}) + sx, xmax = std::max({s.x[0], s.x[1], s.x[2]}) + sx;
  const int64_t ymin = std::min({s.y[0], s.y[1], s.y[2]}) + sy, ymax = std::max({s.y[0], s.y[1], s.y[2]}) + sy;
  if (xmax <= x0 || xmin >= x0 + kSubTexel || ymax <= y0 || ymin >= y0 + kSubTexel) return false;
  for (int k = 0; k < 3; ++k) {
    const int64_t px = x0 + (ed.dy[k] < 0 ? kSubTexel : 0), py = y0 + (ed.dx[k] > 0 ? kSubTexel : 0);
    if (ed.dx[k] * (py - ed.ay[k]) - ed.dy[k] * (px - ed.ax[k]) <= 0) return false;
  }
  return true;
}

// Replaces (b1, b2) by the barycentrics of the point of triangle (0, e1, e2) nearest q, with
// distances in texels (u scaled by w, v by h), so conservative samples outside the triangle
// read attributes from its nearest border instead of extrapolating.
void nearest_barycentrics(Vec2 q, Vec2 e1, Vec2 e2, double w, double h, double& b1, double& b2) {
  if (b1 >= 0 && b2 >= 0 && b1 + b2 <= 1) return;
  auto scaled = [&](Vec2 a) { return Vec2{a.x * w, a.y * h}; };
  const Vec2 Q = scaled(q), A{0, 0}, B = scaled(e1), C = scaled(e2);
  double best = INFINITY;
  // Segment from p0 to p1; the nearest point's barycentrics are lerps of those of the ends.
  auto segment = [&](Vec2 p0, Vec2 p1, Vec2 bary0, Vec2 bary1) {
    const Vec2 d = p1 - p0;
    const double len2 = d.x * d.x + d.y * d.y;
    double t = len2 > 0 ? ((Q.x - p0.x) * d.x + (Q.y - p0.y) * d.y) / len2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    const Vec2 p = p0 + d * t, r = Q - p;
    const double dist = r.x * r.x + r.y * r.y;
    if (dist < best) {
      best = dist;
      b1 = bary0.x + (bary1.x - bary0.x) * t;
      b2 = bary0.y + (bary1.y - bary0.y) * t;
    }
  };
  segment(A, B, {0, 0}, {1, 0});
  segment(A, C, {0, 0}, {0, 1});
  segment(B, C, {1, 0}, {0, 1});
}

void check_size(int w, int h, int n) {
  if (w < 1 || w > kMaxSize || h < 1 || h > kMaxSize)
    throw Error("rasterize: image size " + std::to_string(w) + "x" + std::to_string(h) + " outside [1, " +
                std::to_string(kMaxSize) + "]");
  if (n < 1 || n > kMaxSupersample)
    throw Error("rasterize: supersample " + std::to_string(n) + " outside [1, " + std::to_string(kMaxSupersample) +
                "]");

  // Refuse, with the estimate, a G-buffer this machine cannot hold, rather than attempt it.
  const double bytes = double(w) * h * n * sizeof(TexelSample);
  const double physical = double(sysconf(_SC_PHYS_PAGES)) * double(sysconf(_SC_PAGESIZE));
  if (physical > 0 && bytes > 0.75 * physical)
    throw Error("rasterize: a " + std::to_string(w) + "x" + std::to_string(h) + " G-buffer with " + std::to_string(n) +
                " samples per texel needs " + std::to_string(int(bytes / (1 << 30) + 0.5)) + " GiB; this machine has " +
                std::to_string(int(physical / (1 << 30) + 0.5)) + " GiB (lower the size or the supersampling)");
}

bool usable(const Object& o, int uv_set) {
  return o.has_uvs(uv_set) && o.uvs[uv_set].index.size() >= 3 * o.triangles.size();
}

// Every triangle's setup, in (object, triangle) order (objects without the UV set have none).
struct Setups {
  std::vector<Setup> setup;
  std::vector<uint8_t> status;  // SetupResult
};

Setups setup_triangles(const Model& model, int uv_set, int64_t pu, int64_t pv) {
  std::vector<size_t> first;  // first setup slot of each object
  size_t total = 0;
  for (const Object& o : model.objects) {
    first.push_back(total);
    if (usable(o, uv_set)) total += o.triangles.size();
  }
  Setups out{std::vector<Setup>(total), std::vector<uint8_t>(total)};
  for (size_t oi = 0; oi < model.objects.size(); ++oi) {
    const Object& o = model.objects[oi];
    if (!usable(o, uv_set)) continue;
    const CornerAttribute<Vec2>& uv = o.uvs[uv_set];
    tbb::parallel_for(tbb::blocked_range<size_t>(0, o.triangles.size(), 4096), [&](const auto& range) {
      for (size_t t = range.begin(); t != range.end(); ++t) {
        Setup& s = out.setup[first[oi] + t];
        out.status[first[oi] + t] = uint8_t(make_setup(uv, t, pu, pv, s));
        s.object = uint32_t(oi);
      }
    });
  }
  return out;
}

// The translates of the setups overlapping each tile: bins[start[tile] .. start[tile + 1]).
struct Bins {
  int tiles_x = 0, tiles_y = 0;
  std::vector<size_t> start;
  std::vector<BinEntry> entries;
};

// Binning (serial, so every bin lists triangles in (object, triangle) order): count, then fill.
// Counts the degenerate, too large and wrapped triangles in `stats`.
Bins bin_setups(const Setups& setups, int64_t pu, int64_t pv, int w, int h, RasterStats& stats) {
  Bins b;
  b.tiles_x = (w + kTile - 1) / kTile, b.tiles_y = (h + kTile - 1) / kTile;
  const int tiles_x = b.tiles_x;
  const size_t total = setups.setup.size();
  b.start.assign(size_t(tiles_x) * b.tiles_y + 1, 0);
  for (size_t i = 0; i < total; ++i) {
    if (setups.status[i] == uint8_t(SetupResult::Degenerate)) {
      ++stats.degenerate_uv;
      continue;
    }
    if (setups.status[i] == uint8_t(SetupResult::TooLarge)) {
      ++stats.too_large;
      continue;
    }
    int translates = for_each_translate(setups.setup[i], pu, pv, w, h, [&](int, int, const Rect& r) {
      for (int ty = r.y0 / kTile; ty <= r.y1 / kTile; ++ty)
        for (int tx = r.x0 / kTile; tx <= r.x1 / kTile; ++tx) ++b.start[size_t(ty) * tiles_x + tx + 1];
    });
    if (translates > 1) ++stats.wrapped;
  }
  std::partial_sum(b.start.begin(), b.start.end(), b.start.begin());
  b.entries.resize(b.start.back());
  std::vector<size_t> fill(b.start.begin(), b.start.end() - 1);
  for (size_t i = 0; i < total; ++i) {
    if (setups.status[i] != uint8_t(SetupResult::Ok)) continue;
    for_each_translate(setups.setup[i], pu, pv, w, h, [&](int a, int bb, const Rect& r) {
      for (int ty = r.y0 / kTile; ty <= r.y1 / kTile; ++ty)
        for (int tx = r.x0 / kTile; tx <= r.x1 / kTile; ++tx)
          b.entries[fill[size_t(ty) * tiles_x + tx]++] = {uint32_t(i), uint8_t(a), uint8_t(bb)};
    });
  }
  return b;
}

// Rasterizes the bins' tiles into one G-buffer.
class TileRasterizer {
 public:
  TileRasterizer(const Model& model, const RasterOptions& options, const Setups& setups, const Bins& bins,
                 const std::vector<int64_t>& off_x, const std::vector<int64_t>& off_y, GBuffer& g)
      : model_(model), options_(options), setups_(setups), bins_(bins), off_x_(off_x), off_y_(off_y), g_(g),
        w_(g.width), h_(g.image_height), n_(g.samples_per_texel), y0_(g.first_row), y1_(g.first_row + g.height - 1),
        pu_(int64_t(w_) * kSubTexel), pv_(int64_t(h_) * kSubTexel) {}

  // Whether tile row ty holds any stored row.
  bool stores_tile_row(int ty) const { return ty * kTile <= y1_ && (ty + 1) * kTile > y0_; }

  // Pass 0: exact coverage. Pass 1 (conservative mode): every still uncovered sample of a
  // texel whose open square the triangle's interior overlaps. Running it after the exact pass
  // of the whole tile keeps every exact claim, whatever the triangle order.
  void raster(int tile, TileStats& st) const {
    const int tx = tile % bins_.tiles_x, ty = tile / bins_.tiles_x;
    // Only the stored rows (image rows; samples are stored at y - y0_).
    const Rect tile_rect{tx * kTile, std::max(ty * kTile, y0_), std::min(w_, (tx + 1) * kTile) - 1,
                         std::min({h_, (ty + 1) * kTile, y1_ + 1}) - 1};
    if (tile_rect.y0 > tile_rect.y1) return;
    TileBits bits(tile_rect, n_);
    for (int pass = 0; pass < (options_.conservative ? 2 : 1); ++pass)
      for (size_t e = bins_.start[tile]; e < bins_.start[tile + 1]; ++e) {
        const BinEntry& be = bins_.entries[e];
        const Setup& s = setups_.setup[be.setup];
        Rect r;
        texel_rect(s, be.shift_u, be.shift_v, pu_, pv_, w_, h_, r);
        r.x0 = std::max(r.x0, tile_rect.x0), r.x1 = std::min(r.x1, tile_rect.x1);
        r.y0 = std::max(r.y0, tile_rect.y0), r.y1 = std::min(r.y1, tile_rect.y1);
        if (r.x0 > r.x1 || r.y0 > r.y1) continue;
        const Edges ed = make_edges(s, be, pu_, pv_);
        const Interpolant ip = interpolant(s, be);
        if (pass == 1) conservative(ed, s, be, ip, r, bits, st);
        else exact(ed, ip, r, bits, st);
      }
    mark_covered(tile_rect, bits, st);
  }

 private:
  // The samples of one tile the passes wrote, a bit each, row by row. The G-buffer is all
  // uncovered before and each tile writes only its own samples, so these are its covered
  // samples: the passes test them instead of loading the sample (a cache miss the first time,
  // 35 % of the rasterizer's time at 2048²), and the covered bits and counts come from them.
  struct TileBits {
    int x0, y0, words;
    std::vector<uint64_t> bits;
    TileBits(const Rect& tile, int n)
        : x0(tile.x0), y0(tile.y0), words(((tile.x1 - tile.x0 + 1) * n + 63) / 64),
          bits(size_t(words) * (tile.y1 - tile.y0 + 1), 0) {}
    void set(int x, int y, int si, int n) {
      const size_t j = size_t(x - x0) * n + si;
      bits[size_t(y - y0) * words + j / 64] |= uint64_t(1) << (j % 64);
    }
    bool test(int x, int y, int si, int n) const {
      const size_t j = size_t(x - x0) * n + si;
      return bits[size_t(y - y0) * words + j / 64] >> (j % 64) & 1;
    }
    const uint64_t* row(int y) const { return bits.data() + size_t(y - y0) * words; }
  };

  // Barycentrics in double from the original UVs, in the frame of one translate.
  struct Interpolant {
    const Setup* s;
    Vec2 c0, e1, e2;
    double inv_area;
  };

  Interpolant interpolant(const Setup& s, const BinEntry& be) const {
    const CornerAttribute<Vec2>& uv = model_.objects[s.object].uvs[options_.uv_set];
    const Vec2 shift{s.period_u + be.shift_u, s.period_v + be.shift_v};
    const Vec2 c0 = uv.at(s.triangle, 0) - shift, e1 = uv.at(s.triangle, 1) - uv.at(s.triangle, 0),
               e2 = uv.at(s.triangle, 2) - uv.at(s.triangle, 0);
    return {&s, c0, e1, e2, 1.0 / cross(e1, e2)};
  }

  TexelSample sample_at(const Interpolant& ip, int x, int y, int si, bool clamp) const {
    const Vec2 q = Vec2{double(int64_t(x) * kSubTexel + off_x_[si]) / double(pu_),
                        1.0 - double(int64_t(y) * kSubTexel + off_y_[si]) / double(pv_)} - ip.c0;
    double b1 = cross(q, ip.e2) * ip.inv_area, b2 = cross(ip.e1, q) * ip.inv_area;
    if (clamp) nearest_barycentrics(q, ip.e1, ip.e2, w_, h_, b1, b2);
    // A sliver with a tiny double area can overflow; never store non-finite values.
    if (!std::isfinite(b1) || !std::isfinite(b2)) b1 = b2 = 1.0 / 3.0;
    return TexelSample{ip.s->object, ip.s->triangle, float(b1), float(b2)};
  }

  // The samples inside the triangle (edge functions stepped along each row); the first
  // triangle to claim a sample keeps it.
  void exact(const Edges& ed, const Interpolant& ip, const Rect& r, TileBits& bits, TileStats& st) const {
    for (int y = r.y0; y <= r.y1; ++y) {
      for (int si = 0; si < n_; ++si) {
        const int64_t py = y * kSubTexel + off_y_[si], px0 = r.x0 * kSubTexel + off_x_[si];
        int64_t ev[3], step[3];
        for (int k = 0; k < 3; ++k) {
          ev[k] = ed.dx[k] * (py - ed.ay[k]) - ed.dy[k] * (px0 - ed.ax[k]) + ed.bias[k];
          step[k] = -ed.dy[k] * kSubTexel;
        }
        TexelSample* out = &g_.samples[(size_t(y - y0_) * w_ + r.x0) * n_ + si];
        for (int x = r.x0; x <= r.x1; ++x, out += n_) {
          if ((ev[0] | ev[1] | ev[2]) >= 0) {
            if (bits.test(x, y, si, n_))
              ++st.overlapping_samples;
            else
              *out = sample_at(ip, x, y, si, false), bits.set(x, y, si, n_);
          }
          ev[0] += step[0], ev[1] += step[1], ev[2] += step[2];
        }
      }
    }
  }

  void conservative(const Edges& ed, const Setup& s, const BinEntry& be, const Interpolant& ip, const Rect& r,
                    TileBits& bits, TileStats& st) const {
    for (int y = r.y0; y <= r.y1; ++y)
      for (int x = r.x0; x <= r.x1; ++x) {
        // Texels the exact pass covered whole (most of them) need no overlap test.
        bool full = true;
        for (int si = 0; si < n_ && full; ++si) full = bits.test(x, y, si, n_);
        if (full || !overlaps_texel(ed, s, be, pu_, pv_, x, y)) continue;
        TexelSample* out = &g_.samples[(size_t(y - y0_) * w_ + x) * n_];
        for (int si = 0; si < n_; ++si)
          if (!bits.test(x, y, si, n_)) {
            out[si] = sample_at(ip, x, y, si, true);
            bits.set(x, y, si, n_);
            ++st.conservative_samples;
          }
      }
  }

  // The tile's covered bits, from `bits`, into the G-buffer's (a word at a tile's edge is
  // shared with its neighbour), and its covered texels.
  void mark_covered(const Rect& tile_rect, const TileBits& bits, TileStats& st) const {
    const int samples = (tile_rect.x1 - tile_rect.x0 + 1) * n_;
    for (int y = tile_rect.y0; y <= tile_rect.y1; ++y) {
      const uint64_t* local = bits.row(y);
      const size_t first = (size_t(y - y0_) * w_ + tile_rect.x0) * n_;
      for (int k = 0; k < bits.words; ++k) {
        const uint64_t v = local[k];
        if (!v) continue;
        const size_t at = first + size_t(k) * 64, word = at / 64;
        const int shift = int(at % 64);
        std::atomic_ref<uint64_t>(g_.covered_bits[word]).fetch_or(v << shift, std::memory_order_relaxed);
        const uint64_t spill = shift ? v >> (64 - shift) : 0;  // nonzero only where word + 1 holds samples
        if (spill) std::atomic_ref<uint64_t>(g_.covered_bits[word + 1]).fetch_or(spill, std::memory_order_relaxed);
      }
      if (n_ == 1) {
        for (int k = 0; k < bits.words; ++k) st.covered_texels += size_t(std::popcount(local[k]));
        continue;
      }
      for (int j = 0; j < samples; j += n_) {
        bool any = false;
        for (int si = j; si < j + n_ && !any; ++si) any = local[si / 64] >> (si % 64) & 1;
        st.covered_texels += any;
      }
    }
  }

  const Model& model_;
  const RasterOptions& options_;
  const Setups& setups_;
  const Bins& bins_;
  const std::vector<int64_t>& off_x_;
  const std::vector<int64_t>& off_y_;
  GBuffer& g_;
  const int w_, h_, n_;  // h_: the image's height (the UV scale), not the rows stored
  const int y0_, y1_;    // the image rows stored
  const int64_t pu_, pv_;
};

}  // namespace

float GBuffer::coverage(int x, int y) const {
  int n = 0;
  for (int s = 0; s < samples_per_texel; ++s) n += sample(x, y, s).covered() ? 1 : 0;
  return float(n) / float(samples_per_texel);
}

Vec2 GBuffer::sample_uv(int x, int y, int s) const {
  const Vec2& o = sample_offsets[s];
  return {(x + o.x) / width, 1.0 - (first_row + y + o.y) / image_height};
}

GBuffer rasterize(const Model& model, const RasterOptions& options, const ProgressFn& progress) {
  const int w = options.width, h = options.height, n = options.supersample;
  check_size(w, h, n);
  if (options.row_end > options.row_begin && (options.row_begin < 0 || options.row_end > h))
    throw Error("rasterize: rows " + std::to_string(options.row_begin) + ".." + std::to_string(options.row_end) +
                " are outside the image's " + std::to_string(h));
  GBuffer g;
  g.width = w;
  g.image_height = h;
  g.first_row = options.row_end > options.row_begin ? options.row_begin : 0;
  g.height = options.row_end > options.row_begin ? options.row_end - options.row_begin : h;
  g.samples_per_texel = n;

  // Sample positions (sample_pattern.h), already on the fixed-point grid, so coverage is
  // decided exactly where sample_offsets says. N = 1 is the center (2048/4096 exactly).
  g.sample_offsets = texel_sample_pattern(n);
  std::vector<int64_t> off_x(n), off_y(n);
  for (int i = 0; i < n; ++i) {
    off_x[i] = std::llround(g.sample_offsets[i].x * kSubTexel);
    off_y[i] = std::llround(g.sample_offsets[i].y * kSubTexel);
  }

  const int64_t pu = int64_t(w) * kSubTexel, pv = int64_t(h) * kSubTexel;
  const Setups setups = setup_triangles(model, options.uv_set, pu, pv);
  g.stats.triangles = setups.setup.size();
  const Bins bins = bin_setups(setups, pu, pv, w, h, g.stats);

  allocate_samples(g.samples, size_t(w) * g.height * n);
  g.covered_bits.assign((size_t(w) * g.height * n + 63) / 64, 0);
  const int tiles = bins.tiles_x * bins.tiles_y;
  std::vector<TileStats> tile_stats(static_cast<size_t>(tiles));
  std::vector<std::atomic<int>> row_left(bins.tiles_y);
  for (auto& r : row_left) r.store(bins.tiles_x);
  std::mutex progress_mutex;
  int rows_done = 0;
  const TileRasterizer rasterizer(model, options, setups, bins, off_x, off_y, g);
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles, 1), [&](const auto& range) {
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      rasterizer.raster(tile, tile_stats[tile]);
      if (progress && row_left[tile / bins.tiles_x].fetch_sub(1) == 1) {
        std::lock_guard lock(progress_mutex);
        progress("rasterize", double(++rows_done) / bins.tiles_y);
      }
    }
  });

  for (const TileStats& st : tile_stats) {
    g.stats.covered_texels += st.covered_texels;
    g.stats.overlapping_samples += st.overlapping_samples;
    g.stats.conservative_samples += st.conservative_samples;
  }
  return g;
}

}  // namespace kiln
