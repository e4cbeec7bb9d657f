// Planar projection (see planar.h).
#include "kiln/param/planar.h"

#include <algorithm>
#include <cmath>

#include "kiln/mesh/error.h"

namespace kiln {

void project_planar(Model& model, Vec3 axis, int uv_set) {
  if (!isfinite(axis) || !(length(axis) > 0)) throw Error("planar projection: axis must be a non-zero vector");
  if (uv_set < 0 || uv_set > 7) throw Error("planar projection: UV set must be in 0..7");
  Vec3 a = normalize(axis);
  Vec3 helper = std::fabs(a.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 e2 = normalize(cross(a, helper));
  Vec3 e1 = cross(e2, a);  // e1 x e2 = a
  double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
  for (const Object& o : model.objects)
    for (const Vec3& p : o.positions) {
      double x = dot(p, e1), y = dot(p, e2);
      lx = std::min(lx, x), hx = std::max(hx, x), ly = std::min(ly, y), hy = std::max(hy, y);
    }
  double span = std::max(hx - lx, hy - ly);
  if (!(span > 0)) span = 1;
  double ox = lx - 0.5 * (span - (hx - lx)), oy = ly - 0.5 * (span - (hy - ly));
  for (Object& o : model.objects) {
    CornerAttribute<Vec2> uv;
    for (const Vec3& p : o.positions) uv.values.push_back({(dot(p, e1) - ox) / span, (dot(p, e2) - oy) / span});
    for (const auto& t : o.triangles) uv.index.insert(uv.index.end(), t.begin(), t.end());
    if (int(o.uvs.size()) <= uv_set) o.uvs.resize(uv_set + 1);
    o.uvs[uv_set] = std::move(uv);
  }
}

}  // namespace kiln
