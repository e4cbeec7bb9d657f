// Spherical and cylindrical projection with seam unwrapping and pole fix-up (see projection.h).
#include "kiln/param/projection.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// Right-handed orthonormal frame (e1, e2, axis). For axis = +z it is exactly (x, y, z), so
// the default projection is the lecture's formula on raw coordinates.
struct Frame {
  Vec3 e1, e2, a;
};

Frame make_frame(Vec3 axis) {
  Vec3 a = normalize(axis);
  if (a == Vec3{0, 0, 1}) return {{1, 0, 0}, {0, 1, 0}, a};
  // Pick the world axis least aligned with a for a stable cross product.
  Vec3 helper = std::fabs(a.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 e2 = normalize(cross(a, helper));
  Vec3 e1 = cross(e2, a);
  return {e1, e2, a};
}

struct UvKey {
  uint32_t position;
  uint64_t s, t;
  bool operator==(const UvKey&) const = default;
};
struct UvKeyHash {
  size_t operator()(const UvKey& k) const {
    uint64_t h = k.position * 0x9E3779B97F4A7C15ull;
    h ^= k.s + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h ^= k.t + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    return size_t(h);
  }
};

double frac_s(double theta) { return theta / (2 * M_PI) + 0.5; }

}  // namespace

Vec2 spherical_st(Vec3 p, Vec3 center, Vec3 axis) {
  Frame f = make_frame(axis);
  Vec3 d = p - center;
  double x = dot(d, f.e1), y = dot(d, f.e2), z = dot(d, f.a);
  double r = length(d);
  double phi = r > 0 ? std::asin(std::clamp(z / r, -1.0, 1.0)) : 0.0;
  return {frac_s(std::atan2(y, x)), phi / M_PI + 0.5};
}

ProjectionStats project(Model& model, const ProjectionOptions& options) {
  if (!(length(options.axis) > 0) || !isfinite(options.axis)) throw Error("projection axis must be a non-zero vector");
  Bounds3 bounds = model.bounds();
  Vec3 center = options.center.value_or(bounds.center());
  if (!isfinite(center)) throw Error("projection center must be finite");
  if (options.uv_set < 0 || options.uv_set > 7) throw Error("UV set must be in 0..7");
  Frame f = make_frame(options.axis);
  // Distances below this count as "on the axis": s is undefined there.
  double pole_epsilon = 1e-9 * std::max(bounds.diagonal(), 1e-300);

  // Height range along the axis, for cylindrical t.
  double hmin = INFINITY, hmax = -INFINITY;
  for (const Object& o : model.objects)
    for (const Vec3& p : o.positions) {
      double h = dot(p - center, f.a);
      hmin = std::min(hmin, h);
      hmax = std::max(hmax, h);
    }
  double hspan = hmax > hmin ? hmax - hmin : 1.0;

  ProjectionStats stats;
  for (Object& o : model.objects) {
    CornerAttribute<Vec2> uv;
    uv.index.reserve(3 * o.triangles.size());
    // Corners of one position with bit-identical (s, t) share a UV value; seam and pole corners
    // differ and stay split.
    std::unordered_map<UvKey, uint32_t, UvKeyHash> welded;
    auto weld = [&](uint32_t position, Vec2 st) {
      UvKey key{position, 0, 0};
      std::memcpy(&key.s, &st.x, 8);
      std::memcpy(&key.t, &st.y, 8);
      auto [it, inserted] = welded.try_emplace(key, uint32_t(uv.values.size()));
      if (inserted) uv.values.push_back(st);
      return it->second;
    };
    for (const auto& tri : o.triangles) {
      double s_raw[3], s[3], t[3], rxy[3];
      bool pole[3];
      for (int c = 0; c < 3; ++c) {
        Vec3 d = o.positions[tri[c]] - center;
        double x = dot(d, f.e1), y = dot(d, f.e2), z = dot(d, f.a);
        rxy[c] = std::hypot(x, y);
        pole[c] = rxy[c] <= pole_epsilon;
        s_raw[c] = pole[c] ? 0.0 : frac_s(std::atan2(y, x));
        if (options.kind == ProjectionKind::Spherical) {
          double r = length(d);
          t[c] = r > 0 ? std::asin(std::clamp(z / r, -1.0, 1.0)) / M_PI + 0.5 : 0.5;
        } else {
          t[c] = (z - (hmin)) / hspan;
        }
      }
      // Unwrap across the seam: if the non-pole corners spread over more than half a period,
      // the triangle straddles theta = +-pi; raise its low corners by one period. A triangle
      // whose corners still spread over more than a quarter turn lies across the axis (the axis
      // pierces it or passes closer than its size): its corner nearest the axis is treated as a
      // pole, repeatedly, since no linear s is right there.
      double lo = 0, hi = 0;
      bool counted_axis = false;
      for (;;) {
        double raw_lo = INFINITY, raw_hi = -INFINITY;
        for (int c = 0; c < 3; ++c)
          if (!pole[c]) raw_lo = std::min(raw_lo, s_raw[c]), raw_hi = std::max(raw_hi, s_raw[c]);
        bool seam = raw_hi - raw_lo > 0.5;
        lo = INFINITY, hi = -INFINITY;
        for (int c = 0; c < 3; ++c) {
          s[c] = s_raw[c] + (seam && !pole[c] && s_raw[c] < 0.5 ? 1.0 : 0.0);
          if (!pole[c]) lo = std::min(lo, s[c]), hi = std::max(hi, s[c]);
        }
        if (hi - lo <= 0.25) {
          stats.seam_triangles += seam;
          break;
        }
        int nearest = -1;
        for (int c = 0; c < 3; ++c)
          if (!pole[c] && (nearest < 0 || rxy[c] < rxy[nearest])) nearest = c;
        pole[nearest] = true;
        if (!counted_axis) ++stats.axis_triangles, counted_axis = true;
      }
      // Keep the smallest s in [0, 1): a seam position gets s = 0 west of the seam, 1 east.
      if (lo >= 1.0)
        for (int c = 0; c < 3; ++c) s[c] -= 1.0;
      // Poles take the mean s of the other corners (0.5 when the whole triangle is on the axis).
      double sum = 0;
      int n = 0;
      for (int c = 0; c < 3; ++c)
        if (!pole[c]) sum += s[c], ++n;
      for (int c = 0; c < 3; ++c)
        if (pole[c]) {
          s[c] = n > 0 ? sum / n : 0.5;
          stats.pole_corners += rxy[c] <= pole_epsilon;
        }
      for (int c = 0; c < 3; ++c) uv.index.push_back(weld(tri[c], {s[c], t[c]}));
    }
    if (int(o.uvs.size()) <= options.uv_set) o.uvs.resize(options.uv_set + 1);
    o.uvs[options.uv_set] = std::move(uv);
  }
  return stats;
}

}  // namespace kiln
