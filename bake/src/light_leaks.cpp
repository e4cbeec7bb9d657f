// Leak probes (kiln/bake/plan.h LeakMode, light_leaks.h).
//
// A surface point of a receiver that lies under or inside another object (floor texels under
// a wall, a box sunk into the ground) sees that object from the inside: the rays leaving it
// meet back faces within a short distance. Its light is meaningless (whatever the inside
// encloses), and through bilinear filtering it shows on the visible texels around the base of
// the object. Production lightmappers treat such texels the same way, by "backface" tests: the
// fraction of a texel's rays that hit back faces marks it invalid, and invalid texels are either
// pushed out of the geometry or dropped and refilled from their neighbours (dilation).
//
// Probe directions: a spherical Fibonacci set over the hemisphere (Keinert, Innmann, Sänger &
// Stamminger 2015, "Spherical Fibonacci Mapping"), uniform in solid angle: z = 1 - (i + 1/2)/K,
// φ = i × the golden angle. Fixed directions keep the verdict deterministic.
#include "light_leaks.h"

#include <cmath>

#include "primary_rays.h"
#include "sampling.h"
#include "scene_geometry.h"

namespace kiln::detail {

namespace {

struct Probe {
  size_t back = 0, front = 0;
  double nearest = INFINITY;  // distance to the nearest back face
  Vec3 face_normal, face_point;
  bool inside() const { return back > front; }
};

Probe probe(const EmbreeScene& rays, const Scene& scene, Vec3 p, Vec3 ng, double distance, int k, size_t& traced) {
  Vec3 t, b;
  orthonormal_basis(ng, t, b);
  const double golden = M_PI * (3 - std::sqrt(5.0));
  const Vec3 origin = p + ng * rays.epsilon();
  Probe out;
  for (int i = 0; i < k; ++i) {
    double z = 1 - (i + 0.5) / k, r = std::sqrt(std::max(0.0, 1 - z * z)), phi = golden * i;
    Vec3 dir = t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + ng * z;
    ++traced;
    Hit h = rays.intersect(Ray{origin, dir, 0.0, distance});
    if (!h.hit()) continue;
    Vec3 a = rays.corner(h.object, h.triangle, 0);
    Vec3 m = normalize(cross(rays.corner(h.object, h.triangle, 1) - a, rays.corner(h.object, h.triangle, 2) - a));
    if (dot(m, dir) > 0 && !triangle_double_sided(scene, h.object, h.triangle)) {
      ++out.back;
      if (h.t < out.nearest) out.nearest = h.t, out.face_normal = m, out.face_point = origin + dir * h.t;
    } else {
      ++out.front;
    }
  }
  return out;
}

// Whether p lies inside a closed volume: the ray along the receiver's normal, unbounded, first
// meets a single-sided back face. The short probes alone cannot tell a floor point under a solid
// wall from one just behind a single-sided, zero-thickness wall plane (both see the back of a
// face nearby), and moving the latter through the plane leaked the lit side's light into the
// dark side (found by bench/light_bench against Blender).
bool enclosed(const EmbreeScene& rays, const Scene& scene, Vec3 p, Vec3 ng, size_t& traced) {
  ++traced;
  Hit h = rays.intersect(Ray{p + ng * rays.epsilon(), ng, 0.0, INFINITY});
  if (!h.hit() || triangle_double_sided(scene, h.object, h.triangle)) return false;
  Vec3 a = rays.corner(h.object, h.triangle, 0);
  Vec3 m = cross(rays.corner(h.object, h.triangle, 1) - a, rays.corner(h.object, h.triangle, 2) - a);
  return dot(m, ng) > 0;
}

}  // namespace

LeakVerdict fix_leak(const EmbreeScene& rays, const Scene& scene, Vec3& p, Vec3 ng, double distance, LeakMode mode,
                     int k, size_t& traced) {
  if (mode == LeakMode::Off || !(distance > 0)) return LeakVerdict::Valid;
  Probe pr = probe(rays, scene, p, ng, distance, k, traced);
  if (!pr.inside()) {
    // Deeper inside than the probes reach (a floor point under the middle of a box sunk into
    // it): its light is as meaningless as a shallow one's but no move gets it out, so it is
    // invalid whatever the mode and its texel is filled from valid neighbours. Inside: the
    // ray along the normal and most of the probes, unbounded, meet single-sided back faces.
    if (!enclosed(rays, scene, p, ng, traced)) return LeakVerdict::Valid;
    return probe(rays, scene, p, ng, INFINITY, k, traced).inside() ? LeakVerdict::Discarded : LeakVerdict::Valid;
  }
  if (!enclosed(rays, scene, p, ng, traced)) return LeakVerdict::Valid;
  if (mode == LeakMode::Discard) return LeakVerdict::Discarded;
  // Out through the nearest back face, staying in the receiver's tangent plane (a point moved
  // off its surface would be lit as if it floated or sank).
  const double margin = std::max(1e-3 * distance, 16 * rays.epsilon());
  Vec3 q = p;
  for (int step = 0; step < 3; ++step) {
    Vec3 m = pr.face_normal;
    Vec3 u = m - ng * dot(m, ng);
    double along = length(u);
    if (!(along > 0.2)) return LeakVerdict::Discarded;  // the face is (nearly) parallel to the receiver
    u = u / along;
    double s = dot(q - pr.face_point, m);           // < 0: behind the face
    double move = (margin - s) / along;
    if (!(move > 0) || length(q + u * move - p) > 2 * distance) return LeakVerdict::Discarded;
    q = q + u * move;
    pr = probe(rays, scene, q, ng, distance, k, traced);
    if (!pr.inside()) {
      p = q;
      return LeakVerdict::Moved;
    }
  }
  return LeakVerdict::Discarded;
}

}  // namespace kiln::detail
