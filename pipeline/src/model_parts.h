// Pieces of models the pipeline copies between models.
#pragma once

#include "kiln/mesh/model.h"

namespace kiln::detail {

// An object's geometry (name, positions, triangles, normals, transform), without its attributes.
inline Object geometry_of(const Object& src) {
  Object c;
  c.name = src.name;
  c.positions = src.positions;
  c.triangles = src.triangles;
  c.normals = src.normals;
  c.transform = src.transform;
  return c;
}

}  // namespace kiln::detail
