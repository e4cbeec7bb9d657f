// Planar projection along an axis: every position is projected onto the plane through the
// bounding-box center perpendicular to the axis, in the frame (e1, e2) with e1 x e2 = axis, so
// triangles facing +axis keep their orientation (those facing -axis mirror and overlap them:
// that is what a planar projection is). The projection is scaled uniformly to fit [0,1]^2 and
// centered in the other direction.
#pragma once

#include "kiln/mesh/model.h"

namespace kiln {

// Replaces UV set uv_set of every object (lower sets are created empty if absent). Throws
// kiln::Error for a zero or non-finite axis.
void project_planar(Model& model, Vec3 axis, int uv_set = 0);

}  // namespace kiln
