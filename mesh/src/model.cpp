#include "kiln/mesh/model.h"

namespace kiln {

size_t Model::triangle_count() const {
  size_t n = 0;
  for (const Object& o : objects) n += o.triangles.size();
  return n;
}

size_t Model::vertex_count() const {
  size_t n = 0;
  for (const Object& o : objects) n += o.positions.size();
  return n;
}

Bounds3 Model::bounds() const {
  Bounds3 b;
  for (const Object& o : objects)
    for (const Vec3& p : o.positions) b.extend(o.transform.is_identity() ? p : transform_point(o.transform, p));
  return b;
}

}  // namespace kiln
