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

// The order of a footprint's points; ray j of a texel leaves from point j mod m.
enum class GridOrder {
  // Row by row. The Sobol index's low bits then pick both a point's column and the coarse part
  // of its directions, so neighbouring points look in distant directions. For bakes whose every
  // pass gives each point its rays: on the character pair at 512 rays, border RMSE against
  // Cycles 0.0063 in this order, 0.0064 in Prefixes order (4 seeds each).
  Rows,
  // Bit-reversed Morton order: every prefix of 4^k points is a subgrid over the whole
  // footprint. For bakes with passes of fewer rays than points (a pilot, a target's first
  // rounds), which in row order would see only the texel's first rows.
  Prefixes,
};

// Barycentrics (b1, b2) of grid x grid points (grid a power of two) spread `width` texels over
// the footprint (dx, dy) around (b1, b2) on the triangle with corners v, in `order`: the
// footprint carried onto its plane along `ray` (Igehy 1999's transfer of ray differentials;
// null: dx, dy lie in the plane already), then mirrored into the triangle. Only points [lo, hi)
// are computed (out has min(hi, grid^2) points, those below lo unset). False (and `out` left as
// it is) for a degenerate triangle.
bool footprint_barycentrics(const std::array<Vec3, 3>& v, double b1, double b2, Vec3 dx, Vec3 dy, const Vec3* ray,
                            double width, int grid, GridOrder order, std::vector<std::array<float, 2>>& out,
                            uint32_t lo = 0, uint32_t hi = UINT32_MAX);

// The grid's side for a texel of at most max_rays rays: 2, 4 or 8, about 8 rays per point.
int footprint_grid(int max_rays);

}  // namespace kiln::detail
