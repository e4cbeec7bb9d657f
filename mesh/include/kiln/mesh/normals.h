// Vertex normals (Thürmer & Wüthrich 1998: each face's normal weighted by its corner angle).
#pragma once

#include "kiln/mesh/model.h"

namespace kiln {

// Replaces object.normals with one angle-weighted normal per position (corner index = position
// index), summed over the welded vertex (kiln/mesh/weld.h): positions equal in all coordinates
// get one normal, so a file split at UV seams shades smoothly across them. Zero-area triangles
// contribute nothing; a position only they touch gets +z... never NaN.
void compute_vertex_normals(Object& object);

}  // namespace kiln
