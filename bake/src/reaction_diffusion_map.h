// The reaction-diffusion map (kiln/bake/reaction_diffusion.h) over the G-buffer.
#pragma once

#include <vector>

#include "ray_maps.h"

namespace kiln::detail {

// The pattern simulated on `surface` (the high, or the low itself), read at hits[i], where sample
// i lands on it; the simulation's edge bound follows the low's mean texel footprint in UV set
// `uv_set`.
RayMap bake_reaction_diffusion(const Model& surface, const Model& low, const GBuffer& g,
                               const std::vector<TexelSample>& hits, const SurfaceRdSettings& settings, int uv_set,
                               const ProgressFn& progress);

}  // namespace kiln::detail
