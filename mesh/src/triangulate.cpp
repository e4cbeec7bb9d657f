// Polygon triangulation by ear clipping (Meisters 1975, "Polygons have ears"), done in the
// polygon's best-fit plane. The plane normal is Newell's (Sutherland, Sproull & Schumacker 1974):
// the sum of edge cross products, which is the area-weighted normal of a non-planar polygon and
// is robust to collinear and slightly non-planar corners, unlike the normal of any one corner.
#include <cstddef>

#include "formats.h"

namespace kiln::detail {

namespace {

// Fan from corner 0: exact for convex polygons, the fallback when clipping finds no ear.
void fan(const std::vector<uint32_t>& ring, std::vector<std::array<uint32_t, 3>>& out) {
  for (size_t i = 1; i + 1 < ring.size(); ++i) out.push_back({ring[0], ring[i], ring[i + 1]});
}

// Strictly inside or on the triangle (a, b, c), which is counter-clockwise.
bool in_triangle(Vec2 p, Vec2 a, Vec2 b, Vec2 c) {
  return cross(b - a, p - a) >= 0 && cross(c - b, p - b) >= 0 && cross(a - c, p - c) >= 0;
}

}  // namespace

void triangulate_polygon(const std::vector<Vec3>& polygon, std::vector<std::array<uint32_t, 3>>& out) {
  const size_t n = polygon.size();
  if (n < 3) return;
  if (n == 3) {
    out.push_back({0, 1, 2});
    return;
  }
  std::vector<uint32_t> ring(n);
  for (size_t i = 0; i < n; ++i) ring[i] = uint32_t(i);

  Vec3 normal{};
  for (size_t i = 0; i < n; ++i) {
    const Vec3& a = polygon[i];
    const Vec3& b = polygon[(i + 1) % n];
    normal += Vec3{(a.y - b.y) * (a.z + b.z), (a.z - b.z) * (a.x + b.x), (a.x - b.x) * (a.y + b.y)};
  }
  normal = normalize(normal);
  // Clipping is quadratic per ear; huge n-gons (never seen in practice) get the linear fan.
  if (normal == Vec3{} || n > 4096) {
    fan(ring, out);
    return;
  }
  // Orthonormal basis (u, v) of the plane with u x v = normal, so the projected polygon is
  // counter-clockwise and ears are its convex corners.
  Vec3 helper = std::fabs(normal.x) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
  Vec3 u = normalize(cross(helper, normal));
  Vec3 v = cross(normal, u);
  std::vector<Vec2> p(n);
  for (size_t i = 0; i < n; ++i) p[i] = {dot(polygon[i], u), dot(polygon[i], v)};

  while (ring.size() > 3) {
    const size_t m = ring.size();
    bool clipped = false;
    for (size_t i = 0; i < m && !clipped; ++i) {
      uint32_t ia = ring[(i + m - 1) % m], ib = ring[i], ic = ring[(i + 1) % m];
      Vec2 a = p[ia], b = p[ib], c = p[ic];
      if (cross(b - a, c - b) <= 0) continue;  // reflex or collinear corner: not an ear
      bool empty = true;
      for (size_t j = 0; j < m && empty; ++j) {
        uint32_t k = ring[j];
        if (k == ia || k == ib || k == ic) continue;
        // Points coinciding with a corner (duplicated vertices) do not block the ear.
        if (p[k] == a || p[k] == b || p[k] == c) continue;
        if (in_triangle(p[k], a, b, c)) empty = false;
      }
      if (!empty) continue;
      out.push_back({ia, ib, ic});
      ring.erase(ring.begin() + std::ptrdiff_t(i));
      clipped = true;
    }
    if (!clipped) break;  // self-intersecting or degenerate remainder
  }
  fan(ring, out);
}

}  // namespace kiln::detail
