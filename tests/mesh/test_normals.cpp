// Angle-weighted vertex normals against analytic answers.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/normals.h"
#include "test_support.h"

namespace kiln {
namespace {

// Unit cube with 8 shared corners and outward counter-clockwise triangles.
Object cube() {
  Object o;
  for (int i = 0; i < 8; ++i) o.positions.push_back({double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)});
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (auto& q : quads) {
    o.triangles.push_back({uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])});
    o.triangles.push_back({uint32_t(q[0]), uint32_t(q[2]), uint32_t(q[3])});
  }
  return o;
}

TEST(VertexNormals, CubeCornersPointAlongTheDiagonal) {
  Object o = cube();
  compute_vertex_normals(o);
  ASSERT_EQ(o.normals.values.size(), 8u);
  ASSERT_EQ(o.normals.index.size(), 36u);
  const double s = 1 / std::sqrt(3.0);
  for (size_t v = 0; v < 8; ++v) {
    Vec3 expected = (o.positions[v] - Vec3{0.5, 0.5, 0.5}) * (2 * s);
    Vec3 n = o.normals.values[v];
    EXPECT_NEAR(n.x, expected.x, 1e-12) << v;
    EXPECT_NEAR(n.y, expected.y, 1e-12) << v;
    EXPECT_NEAR(n.z, expected.z, 1e-12) << v;
  }
  EXPECT_EQ(o.normals.at(5, 2), o.normals.values[o.triangles[5][2]]);
}

TEST(VertexNormals, FlatGridIsExactlyPlusZ) {
  // Irregular spacing and alternating diagonals, all triangles counter-clockwise in z = 0.
  Object o;
  const double xs[] = {0, 0.1, 0.35, 0.4, 0.9, 1.7};
  for (double y : xs)
    for (double x : xs) o.positions.push_back({x, y * 1.3, 0});
  for (uint32_t j = 0; j < 5; ++j)
    for (uint32_t i = 0; i < 5; ++i) {
      uint32_t a = j * 6 + i, b = a + 1, c = a + 7, d = a + 6;
      if ((i + j) % 2) {
        o.triangles.push_back({a, b, c});
        o.triangles.push_back({a, c, d});
      } else {
        o.triangles.push_back({a, b, d});
        o.triangles.push_back({b, c, d});
      }
    }
  compute_vertex_normals(o);
  ASSERT_EQ(o.normals.values.size(), 36u);
  for (const Vec3& n : o.normals.values) EXPECT_EQ(n, (Vec3{0, 0, 1}));
}

TEST(VertexNormals, DegenerateAndIsolatedGetUnitNormalsNotNan) {
  Object o;
  o.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 0, 0}, {5, 5, 5}};
  o.triangles = {{0, 1, 2}, {0, 3, 1}};  // collinear, repeated position
  compute_vertex_normals(o);
  for (const Vec3& n : o.normals.values) EXPECT_EQ(n, (Vec3{0, 0, 1}));
}

TEST(VertexNormals, WeightingIsByAngleNotTriangleCount) {
  // A vertex on a fold: a 90-degree corner of one +z triangle, and a 90-degree corner of the
  // x=0 side split into two 45-degree triangles. Area or count weighting would tilt towards +x;
  // angle weighting gives the bisector (1,0,1)/sqrt2 whatever the split.
  Object o;
  o.positions = {{0, 0, 0}, {0, 1, 0}, {1, 0, 0}, {0, 0, 1}, {0, 1, 1}};
  o.triangles = {{0, 2, 1}, {0, 1, 4}, {0, 4, 3}};
  compute_vertex_normals(o);
  Vec3 n = o.normals.values[0];
  EXPECT_NEAR(n.x, 1 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(n.y, 0, 1e-12);
  EXPECT_NEAR(n.z, 1 / std::sqrt(2.0), 1e-12);
}

}  // namespace
}  // namespace kiln
