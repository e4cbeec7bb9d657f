// Rays from the low mesh to the high mesh, one per G-buffer sample (private to kiln_bake).
//
// Three ways to bound a ray, as other bakers name them:
// - Extrusion (Blender's selected-to-active without a cage): the ray starts at the low point
//   pushed out by `extrusion` along the interpolated low normal and travels inward (-n) at most
//   `max_distance` (0 = unbounded); the first hit wins.
// - FrontBack: from the low point, one ray outward (+n) up to `front` and one inward up to
//   `back`; the nearest hit wins.
// - Cage: from the corresponding point of the cage (same topology as the low) toward the low
//   point, at most `max_distance` from the cage point (0 = twice the cage-to-low distance).
// Every ray origin is moved off the low surface by the scene's epsilon (relative to coordinate
// magnitude, see embree_scene.h) and the search range extended by the same amount, so a high
// surface coincident with the low is found (exactly at height 0) and never missed or doubled.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "embree_scene.h"
#include "kiln/mesh/memory.h"
#include "kiln/bake/bake.h"
#include "kiln/raster/rasterize.h"

namespace kiln::detail {

// Per G-buffer sample, the primary ray's hit and (when kept) its height: the signed distance from
// the low point along the ray, + = outward. Only covered samples have storage (on the golden
// bunny's atlas a third of them): a bit per sample says which, and a count per 64 samples of
// the covered ones before finds a covered sample's slot. The fresh memory the trace first
// touches is that much smaller, and touching it is slow on this project's machine.
class SampleHits {
 public:
  void reset(const GBuffer& g, bool heights);
  // Gives the hits' pages back to the kernel in steps (release_pages), before a free.
  void release_pages() {
    kiln::release_pages(hits_.data(), hits_.size() * sizeof(HitPoint));
    kiln::release_pages(heights_.data(), heights_.size() * sizeof(float));
  }
  size_t size() const { return samples_; }
  size_t covered() const { return hits_.size(); }
  // !hit() where the sample is uncovered or its ray missed.
  HitPoint operator[](size_t i) const {
    const size_t k = slot(i);
    return k == kNone ? HitPoint{} : hits_[k];
  }
  float height(size_t i) const {
    const size_t k = slot(i);
    return k == kNone || heights_.empty() ? 0.0f : heights_[k];
  }
  // In-order walks count slots instead of looking each sample up: slot_from(i) is the slot of
  // the first covered sample at or after i, and each covered sample after it takes the next.
  bool is_covered(size_t i) const { return covered_[i >> 6] >> (i & 63) & 1; }
  size_t slot_from(size_t i) const {
    if (i >= samples_) return hits_.size();
    const uint64_t below = (uint64_t(1) << (i & 63)) - 1;
    return size_t(before_[i >> 6]) + bits_set(covered_[i >> 6] & below);
  }
  const HitPoint& hit_at(size_t slot) const { return hits_[slot]; }
  // The first covered sample in [i, end), or end.
  size_t next_covered(size_t i, size_t end) const {
    while (i < end) {
      const uint64_t rest = covered_[i >> 6] & (~uint64_t(0) << (i & 63));
      if (rest) return std::min(end, (i & ~size_t(63)) + size_t(__builtin_ctzll(rest)));
      i = (i | 63) + 1;
    }
    return end;
  }
  void set_at(size_t slot, const HitPoint& h, float height) {
    hits_[slot] = h;
    if (!heights_.empty()) heights_[slot] = height;
  }
  // Every sample's hit as a TexelSample (raster's SurfaceHit), uncovered where it has none.
  std::vector<TexelSample> as_samples() const;
  // Sample i must be covered; every covered sample is set once.
  void set(size_t i, const HitPoint& h, float height) { set_at(slot_from(i), h, height); }

 private:
  static constexpr size_t kNone = ~size_t(0);
  // std::popcount without a POPCNT target is a libgcc call; this is a few instructions.
  static size_t bits_set(uint64_t x) {
    x -= (x >> 1) & 0x5555555555555555ULL;
    x = (x & 0x3333333333333333ULL) + ((x >> 2) & 0x3333333333333333ULL);
    x = (x + (x >> 4)) & 0x0F0F0F0F0F0F0F0FULL;
    return size_t((x * 0x0101010101010101ULL) >> 56);
  }
  size_t slot(size_t i) const { return is_covered(i) ? slot_from(i) : kNone; }
  std::vector<uint64_t> covered_, before_;
  UninitializedVector<HitPoint> hits_;
  UninitializedVector<float> heights_;
  size_t samples_ = 0;
};

struct PrimaryTrace {
  SampleHits hits;
  size_t rays = 0, covered_samples = 0, missed_samples = 0;
  // trace_primary's: per texel, 1 where the rays of all its covered samples missed, and their
  // count (marked row by row as the row's last packet comes back, while its hits are in cache).
  std::vector<uint8_t> missed_texels;
  size_t missed_texel_count = 0;
  double seconds = 0;
  std::vector<unsigned> object_mask;  // per low object: the ray mask of its rays (empty: all)
  unsigned mask_of(uint32_t low_object) const { return low_object < object_mask.size() ? object_mask[low_object] : ~0u; }
};

// The low surface at a covered sample, in world space: position and unit interpolated normal.
struct LowPoint {
  Vec3 p, n;
};
LowPoint low_point(const Model& low, const TexelSample& s);

// Settings with relative distances resolved to world units (by the high's bbox diagonal).
// object_mask: per low object, the Embree ray mask selecting its high objects (name_match.h).
// keep_heights: keep SampleHits::height (only the height map reads it).
PrimaryTrace trace_primary(const Model& low, const GBuffer& g, const EmbreeScene& high, const RaySettings& rays,
                           const Model* cage, const std::vector<unsigned>& object_mask = {}, bool keep_heights = true);

// The low as its own surface (no --high): each covered sample "hits" the low where it lies.
PrimaryTrace self_trace(const GBuffer& g);

// A point of a traced model with its unit shading normal (interpolated, world space) and its unit
// geometric normal turned to the shading normal's side.
struct Surface {
  Vec3 p, n, ng;
};
Surface surface_at(const Model& model, const EmbreeScene& scene, const HitPoint& h);
// Surface::n alone, for maps that need no more (cheaper: no hit point, no geometric normal
// unless the model has no vertex normals).
Vec3 shading_normal(const Model& model, const EmbreeScene& scene, const HitPoint& h);

// Point p of the hit's triangle lifted to the smooth surface its vertex normals describe
// (Hanika 2021); p itself for a model without normals.
Vec3 smooth_point(const Model& model, const EmbreeScene& scene, const HitPoint& h, Vec3 p);
// surface_at, and smooth_point of its p, reading the triangle once.
Surface surface_at(const Model& model, const EmbreeScene& scene, const HitPoint& h, Vec3& p_smooth);

// The hit's triangle as the surface functions read it (primary_rays.cpp).
struct HitTriangle {
  const Object* object;
  bool moved;  // the object has a transform other than the identity
  Vec3 v[3], n[3];
  double w[3];
};

// surface_at with its smooth point for many points of one triangle (a texel's footprint): the
// triangle read and its face normal and unit corner normals computed once, by the functions
// surface_at uses, so each point is exactly what surface_at(model, scene, h, p_smooth) gives.
class TriangleSurface {
 public:
  TriangleSurface(const Model& model, const EmbreeScene& scene, uint32_t object, uint32_t triangle);
  Surface at(float b1, float b2, Vec3& p_smooth) const;  // barycentrics as HitPoint holds them
  // The triangle's winding normal, (v1 - v0) x (v2 - v0), unnormalized.
  Vec3 wound() const { return wound_; }

 private:
  HitTriangle t_;
  Vec3 unit_n_[3]{}, ng_, wound_;
};

// World-space normal -> the object space of `object` (n_obj ∝ M^T n_world), unit.
Vec3 world_to_object_normal(const Object& object, Vec3 n_world);

}  // namespace kiln::detail
