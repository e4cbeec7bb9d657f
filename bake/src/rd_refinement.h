// The simulation mesh of the reaction-diffusion map (kiln/bake/reaction_diffusion.h): the
// surface's objects welded, in world space, refined by conforming edge bisection until no edge
// is longer than a bound, with the refinement tree that maps input points to simulation
// triangles. Private to kiln_bake.
#pragma once

#include <cstddef>

#include "kiln/bake/reaction_diffusion.h"

namespace kiln::detail {

// Fills positions, triangles, nodes, object_roots and stats.{vertices, triangles, refinements,
// edge_length} of `out`. Throws kiln::Error when the mesh would exceed max_vertices.
void build_rd_mesh(const Model& surface, double max_edge, size_t max_vertices, SurfaceReactionDiffusion& out);

}  // namespace kiln::detail
