// Maps transferred from the high's materials at each primary ray's hit: texture, base-color,
// roughness, metallic, emissive (what Substance and Marmoset call material transfer).
#pragma once

#include "kiln/bake/bake.h"
#include "primary_rays.h"
#include "ray_maps.h"

namespace kiln::detail {

// texture: settings.high_texture read in UV set 0 with settings.texture_filter for every hit;
// without it, each hit reads its material's baseColor texture (the image alone, with the
// texture's UV set, sampler and transform). Hits on materials without one are left for padding.
RayMap transfer_high_texture(const GBuffer& g, const PrimaryTrace& trace, const Model& high, const BakeSettings& settings);

// base-color (RGBA factor x texture, sRGB), roughness (factor x texture G), metallic (factor x
// texture B), emissive (factor x strength x texture, sRGB; clamped to 1 in 8-bit files).
RayMap transfer_high_material(MapKind kind, const GBuffer& g, const PrimaryTrace& trace, const Model& high,
                              const BakeSettings& settings);

}  // namespace kiln::detail
