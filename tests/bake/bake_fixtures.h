// Analytic low/high pairs for the ray-baking tests.
#pragma once

#include <cmath>
#include <functional>

#include "kiln/bake/bake.h"
#include "kiln/raster/rasterize.h"
#include "test_support.h"

namespace kiln::test {

// A height field z = h(x, y) over [lo, hi]^2 on an n x n grid, with the analytic normals
// normalize(-dh/dx, -dh/dy, 1) as vertex normals and UVs = (x, y).
inline Model height_field(int n, double lo, double hi, const std::function<double(double, double)>& h,
                          const std::function<Vec3(double, double)>& normal) {
  Object o;
  o.name = "field";
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = lo + (hi - lo) * i / n, y = lo + (hi - lo) * j / n;
      o.positions.push_back({x, y, h(x, y)});
      o.normals.values.push_back(normal(x, y));
    }
  CornerAttribute<Vec2> uv;
  for (const Vec3& p : o.positions) uv.values.push_back({p.x, p.y});
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = j * (n + 1) + i, b = a + 1, c = a + n + 2, d = a + n + 1;
      o.triangles.push_back({a, b, c});
      o.triangles.push_back({a, c, d});
    }
  for (auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v), o.normals.index.push_back(v);
  o.uvs.push_back(uv);
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

// A Gaussian bump of amplitude a and width s centred at (0.5, 0.5).
struct Bump {
  double a = 0.05, s = 0.15;
  double h(double x, double y) const {
    double dx = x - 0.5, dy = y - 0.5;
    return a * std::exp(-(dx * dx + dy * dy) / (s * s));
  }
  Vec3 normal(double x, double y) const {
    double e = h(x, y), dx = x - 0.5, dy = y - 0.5;
    return normalize(Vec3{2 * dx / (s * s) * e, 2 * dy / (s * s) * e, 1});
  }
  Model mesh(int n) const {
    return height_field(n, -0.25, 1.25, [this](double x, double y) { return h(x, y); },
                        [this](double x, double y) { return normal(x, y); });
  }
};

inline void translate(Model& m, Vec3 d) {
  for (Object& o : m.objects)
    for (Vec3& p : o.positions) p += d;
}

// Decoded unit vector of an encoded (0.5 n + 0.5) texel.
inline Vec3 decode(const float* c) { return normalize(Vec3{2.0 * c[0] - 1, 2.0 * c[1] - 1, 2.0 * c[2] - 1}); }

inline double angle_deg(Vec3 a, Vec3 b) {
  return std::acos(std::fmin(1.0, std::fmax(-1.0, dot(normalize(a), normalize(b))))) * 180.0 / M_PI;
}

inline GBuffer gbuffer(const Model& m, int size) {
  RasterOptions o;
  o.width = o.height = size;
  return rasterize(m, o);
}

}  // namespace kiln::test
