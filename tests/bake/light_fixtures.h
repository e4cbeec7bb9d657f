// Small analytic scenes for the lighting-bake tests.
#pragma once

#include <cmath>
#include <vector>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"
#include "test_support.h"

namespace kiln::test {

// A closed or open polyhedron from planar convex faces (CCW seen from outside), each face in its
// own cell of a grid atlas (UV set 0), flat shaded (no normals: the face normal is used).
struct FaceList {
  std::vector<std::vector<Vec3>> faces;
};

inline Object polyhedron(const FaceList& fl, const std::string& name, int grid) {
  Object o;
  o.name = name;
  CornerAttribute<Vec2> uv;
  for (size_t f = 0; f < fl.faces.size(); ++f) {
    const auto& poly = fl.faces[f];
    Vec3 n = normalize(cross(poly[1] - poly[0], poly[2] - poly[0]));
    Vec3 t = normalize(poly[1] - poly[0]), b = cross(n, t);
    double lo_s = INFINITY, lo_t = INFINITY, hi_s = -INFINITY, hi_t = -INFINITY;
    for (const Vec3& p : poly) {
      double s = dot(p - poly[0], t), q = dot(p - poly[0], b);
      lo_s = std::min(lo_s, s), hi_s = std::max(hi_s, s), lo_t = std::min(lo_t, q), hi_t = std::max(hi_t, q);
    }
    double scale = 0.8 / grid / std::max(hi_s - lo_s, hi_t - lo_t);
    double cx = double(f % grid) / grid + 0.1 / grid, cy = double(f / grid) / grid + 0.1 / grid;
    uint32_t base = uint32_t(o.positions.size());
    for (const Vec3& p : poly) {
      o.positions.push_back(p);
      uv.values.push_back({cx + (dot(p - poly[0], t) - lo_s) * scale, cy + (dot(p - poly[0], b) - lo_t) * scale});
    }
    for (size_t k = 1; k + 1 < poly.size(); ++k) o.triangles.push_back({base, base + uint32_t(k), base + uint32_t(k + 1)});
  }
  for (auto& tri : o.triangles)
    for (uint32_t v : tri) uv.index.push_back(v);
  o.uvs.push_back(uv);
  o.source_faces = o.triangles.size();
  return o;
}

// Axis-aligned box faces, outward.
inline FaceList box_faces(Vec3 lo, Vec3 hi) {
  auto P = [&](int x, int y, int z) { return Vec3{x ? hi.x : lo.x, y ? hi.y : lo.y, z ? hi.z : lo.z}; };
  return {{{P(0, 0, 0), P(0, 1, 0), P(1, 1, 0), P(1, 0, 0)},   // -z
           {P(0, 0, 1), P(1, 0, 1), P(1, 1, 1), P(0, 1, 1)},   // +z
           {P(0, 0, 0), P(1, 0, 0), P(1, 0, 1), P(0, 0, 1)},   // -y
           {P(0, 1, 0), P(0, 1, 1), P(1, 1, 1), P(1, 1, 0)},   // +y
           {P(0, 0, 0), P(0, 0, 1), P(0, 1, 1), P(0, 1, 0)},   // -x
           {P(1, 0, 0), P(1, 1, 0), P(1, 1, 1), P(1, 0, 1)}}};  // +x
}

// A closed L-shaped prism (non-convex): the L is [0,2]x[0,1] ∪ [0,1]x[1,2], extruded over z in [0,1].
inline FaceList l_prism_faces() {
  auto V = [](double x, double y, double z) { return Vec3{x, y, z}; };
  FaceList f;
  // Caps, each L split into two rectangles.
  f.faces.push_back({V(0, 0, 0), V(0, 1, 0), V(2, 1, 0), V(2, 0, 0)});
  f.faces.push_back({V(0, 1, 0), V(0, 2, 0), V(1, 2, 0), V(1, 1, 0)});
  f.faces.push_back({V(0, 0, 1), V(2, 0, 1), V(2, 1, 1), V(0, 1, 1)});
  f.faces.push_back({V(0, 1, 1), V(1, 1, 1), V(1, 2, 1), V(0, 2, 1)});
  // Sides along the outline (0,0) (2,0) (2,1) (1,1) (1,2) (0,2), outward.
  const Vec2 outline[6] = {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}};
  for (int i = 0; i < 6; ++i) {
    Vec2 a = outline[i], b = outline[(i + 1) % 6];
    f.faces.push_back({V(a.x, a.y, 0), V(b.x, b.y, 0), V(b.x, b.y, 1), V(a.x, a.y, 1)});
  }
  return f;
}

// A quad as two triangles, UVs (0,0)..(1,1), flat.
inline Object quad(Vec3 origin, Vec3 edge_u, Vec3 edge_v, const std::string& name) {
  return polyhedron({{{origin, origin + edge_u, origin + edge_u + edge_v, origin + edge_v}}}, name, 1);
}

inline Light point_light(Vec3 p, double candela) {
  Light l;
  l.type = LightType::Point;
  l.name = "point";
  l.position = p;
  l.intensity = candela;
  return l;
}

// Irradiance at x (normal n) from a uniformly emitting polygon of radiance L: Lambert's formula
// E = L/2 Σ_i angle(r_i, r_{i+1}) n·normalize(r_i × r_{i+1}) (Baum, Rushmeier & Winget 1989 form
// factor), the polygon fully above the plane of x.
inline double polygon_irradiance(const std::vector<Vec3>& poly, Vec3 x, Vec3 n, double L) {
  double sum = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    Vec3 a = normalize(poly[i] - x), b = normalize(poly[(i + 1) % poly.size()] - x);
    double angle = std::acos(std::clamp(dot(a, b), -1.0, 1.0));
    sum += angle * dot(n, normalize(cross(a, b)));
  }
  return L / 2 * std::abs(sum);
}

// The world point of texel (x, y)'s centre on the unit square (UV = xy).
inline Vec3 texel_center(int x, int y, int w, int h) { return {(x + 0.5) / w, 1 - (y + 0.5) / h, 0}; }

inline const BakedMap& map_named(const LightBakeResult& r, const std::string& name) {
  for (const BakedMap& m : r.maps)
    if (m.name == name) return m;
  throw std::runtime_error("no map " + name);
}

// Texel i's luminance in an RGB map.
inline double luminance_at(const Image& im, size_t i) {
  const float* p = im.pixels.data() + 3 * i;
  return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
}

// RMS luminance error over the reference's mean, over the texels the reference lights (light
// bench's rel_rmse; LightBakeResult::normalized_rmse estimates it).
inline double normalized_rmse(const Image& a, const Image& ref) {
  double sum = 0, mean = 0;
  size_t n = 0;
  for (size_t i = 0; i < size_t(ref.width) * ref.height; ++i) {
    if (!(luminance_at(ref, i) > 0)) continue;
    const double d = luminance_at(a, i) - luminance_at(ref, i);
    sum += d * d, mean += luminance_at(ref, i), ++n;
  }
  return std::sqrt(sum / double(n)) / (mean / double(n));
}

}  // namespace kiln::test
