// MikkTSpace tangent frames (Mikkelsen 2008, "Simulation of Wrinkled Surfaces Revisited").
// Written here because no Debian package ships MikkTSpace; the construction follows the thesis
// so maps decode as in Blender, Unity, Unreal and glTF viewers.
#pragma once

#include "kiln/mesh/model.h"

namespace kiln {

// Fills object.tangents (per corner: xyz unit tangent, w = bitangent sign) from positions,
// normals and UV set `uv_set`. Requires normals and that UV set; throws kiln::Error otherwise.
// Degenerate UV or position triangles get a tangent orthogonal to the normal, never NaN.
void compute_tangents(Object& object, int uv_set = 0);

}  // namespace kiln
