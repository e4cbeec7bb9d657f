// World-space facts about a scene's objects that the plan and the light baker share (private to
// kiln_bake): positions, face normals, bounds, convexity, which way triangles face, and the
// albedo and emission of a surface point.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "kiln/bake/scene.h"

namespace kiln::detail {

struct ObjectGeometry {
  std::vector<Vec3> world;         // positions after the object's transform
  std::vector<Vec3> face_normal;   // unit geometric normals (CCW), world; zero for degenerate triangles
  Bounds3 bounds;
  // No vertex lies in front of any of the object's own triangle planes (beyond a tolerance):
  // a ray leaving the front of one of its triangles can never hit it again.
  bool convex = false;
};

std::vector<ObjectGeometry> object_geometry(const Scene& scene);

// Every non-degenerate triangle has `p` on or behind its plane.
bool faces_away_from_point(const ObjectGeometry& g, const Object& o, Vec3 p);
// Every triangle's normal has a non-positive dot with `to_light` (unit).
bool faces_away_from_direction(const ObjectGeometry& g, Vec3 to_light);
// Every triangle has all 8 corners of `b` on or behind its plane.
bool faces_away_from_box(const ObjectGeometry& g, const Object& o, const Bounds3& b);

// UV area of triangle t of `o` in UV set `set` (which it must have).
inline double uv_triangle_area(const Object& o, int set, size_t t) {
  const CornerAttribute<Vec2>& uv = o.uvs[set];
  return std::abs(cross(uv.at(t, 1) - uv.at(t, 0), uv.at(t, 2) - uv.at(t, 0))) / 2;
}
// The world size of one texel of a width x height map on triangle t of `o` (UV set `set`, which
// it must have): sqrt(3D area / texel area); 0 where the triangle has no UV area or the size is
// not finite. Leak probe lengths are given in these texels.
double texel_world_size(const Object& o, const ObjectGeometry& g, int set, size_t t, int width, int height);
// The same with the triangle's corners taken from `positions` (e.g. the object's own, unmoved).
double texel_world_size(const Object& o, const std::vector<Vec3>& positions, int set, size_t t, int width, int height);

// Diffuse albedo (linear RGB) at a point of triangle t with barycentrics (b1, b2): the JSON
// override, else baseColorFactor × baseColorTexture (UV set 0) × COLOR_0; white without material.
Vec3 surface_albedo(const Scene& scene, uint32_t object, uint32_t t, double b1, double b2);
// Emitted radiance (cd/m²): the override, else emissiveFactor × emissiveTexture × strength.
Vec3 surface_emission(const Scene& scene, uint32_t object, uint32_t t, double b1, double b2);
// Per material of the scene: the largest emission any of its points can have (factor ×
// strength × texture maximum).
std::vector<Vec3> material_emission_bounds(const Scene& scene);
// The largest emission of triangle t, given material_emission_bounds.
Vec3 triangle_emission_bound(const Scene& scene, const std::vector<Vec3>& bounds, uint32_t object, uint32_t t);
// Light is emitted (and received) on both sides of triangle t.
bool triangle_double_sided(const Scene& scene, uint32_t object, uint32_t t);
// Some triangle of the object can have a non-zero albedo.
bool object_reflects(const Scene& scene, uint32_t object);

inline double luminance(Vec3 c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }
inline Vec3 mul(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline double max_component(Vec3 a) { return std::fmax(a.x, std::fmax(a.y, a.z)); }

}  // namespace kiln::detail
