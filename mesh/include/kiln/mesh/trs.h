// Node transforms given as translation, rotation and scale (glTF's TRS properties).
#pragma once

#include "kiln/mesh/math.h"

namespace kiln {

// M = T * R * S (glTF 2.0 section 3.5.3): translation t, rotation quaternion r = (x, y, z, w)
// (normalized here, so any non-zero length will do), scale s. Returns false, and leaves m as
// it was, when r is the zero quaternion. The identity values (0; 0, 0, 0, 1; 1) give exactly
// the identity matrix.
bool trs_matrix(const double t[3], const double r[4], const double s[3], Mat4& m);

}  // namespace kiln
