// The Embree 3 scene of a mesh that rays are traced against (private to kiln_bake: Embree types
// never reach a public header).
//
// Precision: kiln keeps positions in double; Embree works in float. The scene is built in world
// space (each object's transform applied) translated by the centre of its bounding box, and that
// offset stays in double: rays are converted at this boundary, so a mesh at 1e6 is traced with
// the same float coordinates as the one at the origin. The scene uses RTC_SCENE_FLAG_ROBUST
// (watertight traversal: rays through shared edges and vertices never slip between triangles).
//
// Occlusion queries may trace a second BVH over the same geometry buffers, built without the
// robust flag: on the golden bunny's AO bake it traced 12-19 % faster, and 3 of 377k texels of
// the map changed (with packets of 8 as well), by at most 0.0024 (a hemisphere ray that slips through an edge costs a texel
// one ray of hundreds; a primary ray that does costs the texel).
//
// Errors reported by Embree (through its device error callback) become kiln::Error.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/rasterize.h"

namespace kiln::detail {

// A ray in world space (double): points origin + t * dir for t in [tnear, tfar]. dir need not be
// unit; t is measured in units of |dir|.
struct Ray {
  Vec3 origin, dir;
  double tnear = 0, tfar = INFINITY;
  unsigned mask = ~0u;  // Embree ray mask: the ray sees objects whose mask shares a bit
};

// Where a ray met the traced model, in float as Embree computes it: the primary trace keeps one
// per G-buffer sample, 16 bytes each. Interpolate with b0() (in double): 1 - b1 - b2 in float
// does not sum to 1 closely enough for corners at 1e6.
struct HitPoint {
  uint32_t object = kNoTriangle, triangle = kNoTriangle;
  float b1 = 0, b2 = 0;  // barycentrics of corners 1 and 2 (Embree's u, v)
  bool hit() const { return triangle != kNoTriangle; }
  double b0() const { return 1.0 - double(b1) - double(b2); }
};

// A hit with the ray parameter it was found at.
struct Hit : HitPoint {
  float t = INFINITY;
};

// Up to kPacket rays in Embree's float layout and in the scene's local frame
// (EmbreeScene::local): ray generators that fill it directly skip the double-precision Ray and
// its conversion. The generator sets origin, direction, tnear, tfar and mask of the lanes it
// uses; the scene sets the rest. Same layout as RTCRay16 (checked in embree_scene.cpp). Where
// Embree traces 16 rays natively (AVX-512) the scene passes the packet whole; elsewhere as two
// packets of 8, each half of it. On the golden bunny's rays (bench/embree_throughput), on this
// project's AVX2 CPU one core traced rtcOccluded8 18 % faster than rtcOccluded16 and
// rtcIntersect8 10 % faster than rtcIntersect16 (2026-12-17); on its AVX-512 CPU since then
// rtcOccluded16 was 18-21 % faster than rtcOccluded8 and rtcIntersect16 as fast as
// rtcIntersect8, and the golden AO bake (96 denoised rays) took 3.07 s in packets of 16 against
// 3.375 s in packets of 8 (medians of six interleaved runs, 2026-12-24), with the same bytes.
inline constexpr int kPacket = 16;
struct alignas(64) RayPacket {
  float org_x[kPacket], org_y[kPacket], org_z[kPacket], tnear[kPacket];
  float dir_x[kPacket], dir_y[kPacket], dir_z[kPacket], time[kPacket];
  float tfar[kPacket];
  unsigned mask[kPacket], id[kPacket], flags[kPacket];
};

class EmbreeScene {
 public:
  // `what` names the mesh in error messages (its file). Throws kiln::Error when Embree fails.
  // `masks`: per object, its Embree geometry mask (empty: all bits). `fast_occlusion`: build the
  // second, non-robust BVH for occluded().
  EmbreeScene(const Model& model, const std::string& what, const std::vector<unsigned>& masks = {},
              bool fast_occlusion = false);
  ~EmbreeScene();
  EmbreeScene(const EmbreeScene&) = delete;
  EmbreeScene& operator=(const EmbreeScene&) = delete;

  // Closest hits of n rays. Rays are traced in packets (see RayPacket) when n allows;
  // `coherent` tells Embree that neighbouring rays are alike (texel rows).
  void intersect(const Ray* rays, Hit* hits, size_t n, bool coherent) const;
  Hit intersect(const Ray& ray) const;
  // The same for the first n (<= kPacket) lanes of a packet. occluded: whether anything lies in
  // [tnear, tfar], as bits (lane k blocked: bit k).
  void intersect(RayPacket& rays, int n, Hit* hits, bool coherent) const;
  uint32_t occluded(RayPacket& rays, int n) const;
  // World point p in the float frame Embree traces in (p minus the scene's centre).
  void local(Vec3 p, float out[3]) const {
    const Vec3 q = p - offset_;
    out[0] = float(q.x), out[1] = float(q.y), out[2] = float(q.z);
  }

  // World-space geometry of the traced model, in double.
  const std::vector<std::vector<Vec3>>& world_positions() const { return world_; }
  Vec3 corner(uint32_t object, uint32_t triangle, int c) const;
  Vec3 point(const HitPoint& hit) const;  // the hit point on the double-precision triangle
  const Bounds3& bounds() const { return bounds_; }
  // A length well above float rounding of the scene's coordinates (1e-5 of its diagonal plus a
  // few float ulps of the largest offset coordinate): the offset that keeps a ray leaving a
  // surface from hitting that surface again.
  double epsilon() const { return epsilon_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  const Model& model_;
  std::vector<std::vector<Vec3>> world_;
  Bounds3 bounds_;
  Vec3 offset_;
  double epsilon_ = 0;
};

}  // namespace kiln::detail
