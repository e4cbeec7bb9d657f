// Maps read off the high mesh at the primary rays' hit points, and the hemisphere-sampled maps
// (private to kiln_bake).
#pragma once

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "embree_scene.h"
#include "kiln/bake/bake.h"
#include "primary_rays.h"

namespace kiln::detail {

// A map plus the texels that hold a baked value (padding grows from them). Covered texels whose
// rays all missed are not in `filled`: the padding pass fills them from their neighbours, and
// those it cannot reach (isolated slivers) stay 0, as uncovered texels and Blender's misses do.
struct RayMap {
  BakedMap map;
  std::vector<uint8_t> filled;
  MapStats stats;
};

class HighNormalMap;

// Tangent-space normal: Blender's decode, n_t = [T B N]^-1 n_high (low object space), T and N the
// linearly interpolated, unnormalised per-corner tangent and normal of the low, B = sign cross(N, T),
// n_t normalised; stored 0.5 n_t + 0.5. `low` must have tangents. y_down: DirectX green.
// normal_map (may be null): the high's own normal textures, composited into n_high at hits on
// their materials (high_normal_map.h).
RayMap bake_tangent_normal(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                           const EmbreeScene& scene, bool y_down, const HighNormalMap* normal_map = nullptr);
// The high's interpolated normal at the hit (with its normal textures as above), in the low's
// object space, 0.5 n + 0.5.
RayMap bake_high_normal_object(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                               const EmbreeScene& scene, const HighNormalMap* normal_map = nullptr);
// Signed distance along the ray (outward +): each filled texel's mean distance in `raw` (the
// image holds it as float until encode_height), the least and largest sample distance in `sample_range` (+inf, -inf without
// a hit). encode_height maps them to [0,1] once the whole image's range is known.
RayMap bake_height(const GBuffer& g, const PrimaryTrace& tr, std::vector<double>& raw,
                   std::pair<double, double>& sample_range);
// The range the height map is mapped from when none is given: the samples' min..max, widened
// to 2e-6 about a flat result.
std::pair<double, double> height_range(std::pair<double, double> sample_range);
// map's filled texels = clamp((raw - lo) / (hi - lo), 0, 1).
void encode_height(BakedMap& map, const std::vector<double>& raw, const std::vector<uint8_t>& filled,
                   std::pair<double, double> range);
// The hit point (world space, float EXR).
RayMap bake_high_position(const GBuffer& g, const PrimaryTrace& tr, const EmbreeScene& scene);
// The high's interpolated vertex color at the hit (white where it has none).
RayMap bake_high_color(const GBuffer& g, const PrimaryTrace& tr, const Model& high);
// Fraction of a covered texel's samples whose rays missed (float EXR, never padded).
BakedMap bake_miss(const GBuffer& g, const PrimaryTrace& tr);

// Ambient occlusion (1 = open) about the surface's interpolated normal at each sample's surface
// point, occluded by `scene`; bent normal (mean unoccluded direction, low object space, 0.5 n + 0.5);
// per-texel standard error (float EXR).
struct OcclusionMaps {
  RayMap ao, bent;
  BakedMap error;
};
// progress: reported per row of each pass (and where a cancel stops it).
// uv_set: the low's UV set the G-buffer was rasterized from (the texel footprint's scale).
OcclusionMaps bake_occlusion(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                             const PrimaryTrace& tr, const OcclusionSettings& settings, const ProgressFn& progress = {},
                             int uv_set = 0);
// Thickness: mean distance to the surface's other side along cosine-weighted rays into the
// surface, divided by the ray length (distance, or the bbox diagonal): 0 = thin, 1 = thick.
RayMap bake_thickness(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr,
                      const OcclusionSettings& settings);

}  // namespace kiln::detail
