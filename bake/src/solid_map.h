// The solid map (kiln/bake/solid.h) over the G-buffer.
#pragma once

#include <vector>

#include "ray_maps.h"

namespace kiln::detail {

// hits[i]: where sample i lands on `surface` (the high's hit, or the low's own sample when the
// surface is the low); texel footprints from the low's UV set `uv_set`.
RayMap bake_solid(const Model& surface, const Model& low, const GBuffer& g, const std::vector<TexelSample>& hits,
                  const SolidSettings& settings, int uv_set);

}  // namespace kiln::detail
