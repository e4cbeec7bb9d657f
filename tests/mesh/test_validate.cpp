// inspect() and describe(): each problem counted exactly on small hand-built objects.
#include <gtest/gtest.h>

#include <algorithm>

#include "kiln/mesh/validate.h"
#include "test_support.h"

namespace kiln {
namespace {

Object square() {
  Object o;
  o.name = "square";
  o.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  o.triangles = {{0, 1, 2}, {0, 2, 3}};
  return o;
}

TEST(Inspect, CleanSquareHasOnlyItsFourBoundaryEdges) {
  MeshProblems p = inspect(square());
  EXPECT_EQ(p.boundary_edges, 4u);
  EXPECT_EQ(p.total(), 0u);
  EXPECT_EQ(describe(p), (std::vector<std::string>{"4 boundary edges"}));
}

TEST(Inspect, ThreeTrianglesOnOneEdgeIsOneNonManifoldEdge) {
  Object o = square();
  o.positions.push_back({0.5, 0.5, 1});
  o.triangles.push_back({0, 2, 4});  // third triangle on the diagonal 0-2
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.nonmanifold_edges, 1u);
  EXPECT_EQ(p.boundary_edges, 6u);  // 4 square sides + 0-4 and 2-4
}

TEST(Inspect, DuplicateInAnyRotationOrWindingIsCounted) {
  Object o = square();
  o.triangles.push_back({2, 0, 1});  // rotation of the first
  o.triangles.push_back({2, 1, 0});  // reversed winding
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.duplicate_triangles, 2u);
  EXPECT_EQ(p.nonmanifold_edges, 3u);  // 0-1 and 1-2 on three triangles, 0-2 on four
}

TEST(Inspect, ZeroAreaAndUnreferencedAndUvProblems) {
  Object o = square();
  o.positions.push_back({2, 0, 0});  // collinear with 0 and 1
  o.positions.push_back({9, 9, 9});  // used by nothing
  o.triangles.push_back({0, 1, 4});
  o.triangles.push_back({3, 3, 2});  // repeated vertex
  o.uvs.emplace_back();
  o.uvs[0].values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  o.uvs[0].index = {0, 1, 2, 0, 2, 3, 0, 1, 2, 0, 0, 0};
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.zero_area_triangles, 2u);
  EXPECT_EQ(p.unreferenced_vertices, 1u);
  EXPECT_EQ(p.zero_area_uv_triangles, 1u);
  auto lines = describe(p);
  EXPECT_NE(std::find(lines.begin(), lines.end(), "2 zero-area triangles"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "1 unreferenced vertex"), lines.end());
  EXPECT_NE(std::find(lines.begin(), lines.end(), "1 zero-area UV triangle"), lines.end());
}

TEST(Inspect, ModelSumsObjectsAndReportsComputedNormals) {
  Model m;
  m.objects = {square(), square()};
  m.objects_with_computed_normals = 2;
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.boundary_edges, 8u);
  EXPECT_EQ(p.objects_with_computed_normals, 2u);
  auto lines = describe(p);
  EXPECT_EQ(lines.back(), "2 objects with computed normals");
}

TEST(Inspect, ClosedSphereHasNoBoundaryOrNonManifoldEdges) {
  Model m = test::uv_sphere(40, 80);
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.boundary_edges, 0u);
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  EXPECT_EQ(p.duplicate_triangles, 0u);
  EXPECT_EQ(p.total(), 0u);
}

TEST(Inspect, MillionTriangleGridCountsItsBoundary) {
  const int n = 708;  // 2 * 707^2 = 999,698 triangles
  Object o;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) o.positions.push_back({double(x), double(y), 0});
  for (int y = 0; y + 1 < n; ++y)
    for (int x = 0; x + 1 < n; ++x) {
      uint32_t a = uint32_t(y * n + x), b = a + 1, c = a + uint32_t(n), d = c + 1;
      o.triangles.push_back({a, b, d});
      o.triangles.push_back({a, d, c});
    }
  MeshProblems p = inspect(o);
  EXPECT_EQ(p.boundary_edges, size_t(4 * (n - 1)));
  EXPECT_EQ(p.total(), 0u);
}

}  // namespace
}  // namespace kiln
