// A texel's footprint on the surface, as Cycles bakes it (private to kiln_bake): the point of a
// texel is spread into a grid over the texel, carried onto the triangle the bake lands on and
// folded back into that triangle at its edges. Used by AO (occlusion_maps.cpp) and the light
// baker (light_baker.cpp); why, and what it changes, is in occlusion_maps.cpp's header.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::detail {

// World displacement of object o's surface per texel step in x and in y on triangle t, for UV set
// uv_set of a width x height image; false where the triangle has no UVs or they are degenerate.
bool texel_steps(const Object& o, int uv_set, uint32_t t, int width, int height, Vec3& dx, Vec3& dy);

// Barycentrics (b1, b2) of grid x grid points spread `width` texels over the footprint (dx, dy)
// around (b1, b2) on the triangle with corners v: the footprint carried onto its plane along
// `ray` (Igehy 1999's transfer of ray differentials; null: dx, dy lie in the plane already),
// then mirrored into the triangle. False (and `out` left as it is) for a degenerate triangle.
bool footprint_barycentrics(const std::array<Vec3, 3>& v, double b1, double b2, Vec3 dx, Vec3 dy, const Vec3* ray,
                            double width, int grid, std::vector<std::array<float, 2>>& out);

// The grid's side for a texel of at most max_rays rays: 2, 4 or 8, about 8 rays per point.
int footprint_grid(int max_rays);

}  // namespace kiln::detail
