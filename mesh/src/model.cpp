#include "kiln/mesh/model.h"

#include <cmath>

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

namespace kiln {

// KHR_texture_transform's matrix translate * rotate * scale, applied in glTF's UV space: kiln's v
// is flipped before and after. The rotation is u' = cos u + sin v, v' = -sin u + cos v (v down),
// counter-clockwise in a v-up UV map, as Blender's importer and exporter, Babylon.js, three.js and
// the spec's own example read it; the spec's GLSL listing has the transpose (KhronosGroup/glTF
// issue 1563). Checked against Blender's export of a Mapping node (tests/data/blender).
Vec2 TextureSlot::transform_uv(Vec2 uv) const {
  if (!has_transform()) return uv;
  const double u = uv.x * scale.x, v = (1.0 - uv.y) * scale.y;
  const double c = std::cos(rotation), s = std::sin(rotation);
  return {offset.x + c * u + s * v, 1.0 - (offset.y - s * u + c * v)};
}

}  // namespace kiln
