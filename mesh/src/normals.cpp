// Angle-weighted vertex normals (Thürmer & Wüthrich 1998, "Computing vertex normals from
// polygonal facets"): each triangle adds its unit normal times its interior angle at the vertex.
// Unlike area weighting, the result does not depend on how a surface is triangulated.
#include "kiln/mesh/normals.h"

#include <algorithm>
#include <cmath>

#include "kiln/mesh/weld.h"

namespace kiln {

namespace {

// Interior angle between unit vectors; the clamp keeps acos defined under rounding.
double angle_between(Vec3 a, Vec3 b) { return std::acos(std::clamp(dot(a, b), -1.0, 1.0)); }

}  // namespace

void compute_vertex_normals(Object& object) {
  // Summed per welded vertex (kiln/mesh/weld.h): copies of a position split by the file only
  // because their UVs differ get the normal of the whole one-ring, not of their own side.
  uint32_t count = 0;
  const std::vector<uint32_t> welded = weld_positions(object.positions, &count);
  std::vector<Vec3> sum(count, Vec3{});
  for (const auto& t : object.triangles) {
    const std::array<uint32_t, 3> tri{welded[t[0]], welded[t[1]], welded[t[2]]};
    const Vec3 p0 = object.positions[t[0]], p1 = object.positions[t[1]], p2 = object.positions[t[2]];
    const Vec3 e01 = normalize(p1 - p0), e12 = normalize(p2 - p1), e20 = normalize(p0 - p2);
    const Vec3 n = normalize(cross(p1 - p0, p2 - p0));
    // Zero-area (or repeated-vertex) triangles have no normal; they add nothing.
    if (n == Vec3{} || e01 == Vec3{} || e12 == Vec3{} || e20 == Vec3{}) continue;
    sum[tri[0]] += n * angle_between(e01, -e20);
    sum[tri[1]] += n * angle_between(e12, -e01);
    sum[tri[2]] += n * angle_between(e20, -e12);
  }
  object.normals.values.resize(object.positions.size());
  for (size_t v = 0; v < object.positions.size(); ++v) {
    Vec3 n = normalize(sum[welded[v]]);
    // Isolated positions, or ones whose normals cancel out, still get a unit normal.
    object.normals.values[v] = n == Vec3{} ? Vec3{0, 0, 1} : n;
  }
  object.normals.index.resize(3 * object.triangles.size());
  for (size_t t = 0; t < object.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) object.normals.index[3 * t + c] = object.triangles[t][c];
}

}  // namespace kiln
