// Angle-weighted vertex normals (Thürmer & Wüthrich 1998, "Computing vertex normals from
// polygonal facets"): each triangle adds its unit normal times its interior angle at the vertex.
// Unlike area weighting, the result does not depend on how a surface is triangulated.
#include "kiln/mesh/normals.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "kiln/mesh/memory.h"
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
  // Each corner's weighted normal is computed on every core (three acos per triangle are most
  // of the time: 18 ms of a 69k-triangle scan's load in one thread), then summed in triangle
  // order in one, so the sums are the same, bit for bit, whatever the thread count.
  const size_t tris = object.triangles.size();
  std::vector<Vec3> corner;
  std::vector<uint8_t> adds;
  assign_large(corner, 3 * tris);
  assign_large(adds, tris, uint8_t(1));
  tbb::parallel_for(tbb::blocked_range<size_t>(0, tris, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const auto& t = object.triangles[i];
      const Vec3 p0 = object.positions[t[0]], p1 = object.positions[t[1]], p2 = object.positions[t[2]];
      const Vec3 e01 = normalize(p1 - p0), e12 = normalize(p2 - p1), e20 = normalize(p0 - p2);
      const Vec3 n = normalize(cross(p1 - p0, p2 - p0));
      // Zero-area (or repeated-vertex) triangles have no normal; they add nothing.
      if (n == Vec3{} || e01 == Vec3{} || e12 == Vec3{} || e20 == Vec3{}) {
        adds[i] = 0;
        continue;
      }
      corner[3 * i] = n * angle_between(e01, -e20);
      corner[3 * i + 1] = n * angle_between(e12, -e01);
      corner[3 * i + 2] = n * angle_between(e20, -e12);
    }
  });
  std::vector<Vec3> sum;
  assign_large(sum, count);
  for (size_t i = 0; i < tris; ++i)
    if (adds[i])
      for (int c = 0; c < 3; ++c) sum[welded[object.triangles[i][c]]] += corner[3 * i + c];
  assign_large(object.normals.values, object.positions.size());
  for (size_t v = 0; v < object.positions.size(); ++v) {
    Vec3 n = normalize(sum[welded[v]]);
    // Isolated positions, or ones whose normals cancel out, still get a unit normal.
    object.normals.values[v] = n == Vec3{} ? Vec3{0, 0, 1} : n;
  }
  assign_large(object.normals.index, 3 * object.triangles.size());
  for (size_t t = 0; t < object.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) object.normals.index[3 * t + c] = object.triangles[t][c];
}

}  // namespace kiln
