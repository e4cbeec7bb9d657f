// Chart boundaries re-cut along shortest edge paths. Private to kiln_param.
#pragma once

#include <cstdint>
#include <vector>

#include "atlas_mesh.h"

namespace kiln::detail {

// Every boundary between two charts that runs from one junction to another (a vertex where a
// third chart, a cut or the mesh boundary meets it) is replaced by the shortest edge path
// between the same two junctions through a band of `rings` face rings of either chart around
// it, when that path is shorter, separates the two charts, keeps both connected, and every face
// it moves lies within `limit` (radians) of the receiving chart's mean normal. Junctions and
// boundaries with third charts never move. Deterministic.
void geodesic_boundaries(const AtlasMesh& mesh, std::vector<uint32_t>& label, size_t charts, double limit,
                         int rings);

}  // namespace kiln::detail
