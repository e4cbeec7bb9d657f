// The warnings of a finished geometry bake (geometry_bake.cpp), shared with the tile merge so a
// merged bake warns as the untiled one does.
#pragma once

#include <string>
#include <vector>

#include "kiln/pipeline/geometry_bake.h"

namespace kiln::detail {

// Appends what `b`'s bake and maps warn about (not the meshes' load warnings), each line once.
void add_geometry_bake_warnings(const GeometryBake& b, std::vector<std::string>& out);

}  // namespace kiln::detail
