// inspect() and describe(): each problem counted exactly on small hand-built objects.
#include <gtest/gtest.h>

#include <algorithm>

#include "kiln/mesh/io.h"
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

namespace kiln {
namespace {

// As glTF exporters write a closed mesh: every vertex split where its UVs differ. The surface is
// still closed; the splits are UV seams.
TEST(Inspect, SplitSeamVerticesAreNoHoles) {
  Object sphere = test::uv_sphere(12, 24).objects[0];
  const size_t shared = sphere.positions.size();
  // Split every corner into a vertex of its own (the worst an exporter can do), and give the
  // triangles of one half other UVs than the other: the cut between them is a seam.
  Object split;
  split.name = "split";
  CornerAttribute<Vec2> uv;
  for (size_t t = 0; t < sphere.triangles.size(); ++t) {
    std::array<uint32_t, 3> tri;
    const bool east = sphere.corner_position(t, 0).x + sphere.corner_position(t, 1).x + sphere.corner_position(t, 2).x > 0;
    for (int c = 0; c < 3; ++c) {
      const Vec3 p = sphere.corner_position(t, c);
      tri[c] = uint32_t(split.positions.size());
      split.positions.push_back(p);
      uv.index.push_back(uint32_t(uv.values.size()));
      uv.values.push_back(Vec2{p.y, p.z} * 0.25 + Vec2{east ? 0.25 : 0.75, 0.5});
    }
    split.triangles.push_back(tri);
  }
  split.uvs.push_back(uv);
  ASSERT_GT(split.positions.size(), shared);
  MeshProblems p = inspect(split);
  EXPECT_EQ(p.boundary_edges, 0u);
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  EXPECT_EQ(p.duplicate_triangles, 0u);
  // The seam runs along the x = 0 meridian circle: 2 * 12 edges of the 24-segment sphere's rings.
  EXPECT_EQ(p.uv_seam_edges, 24u);
  // Without the split the same UVs give the same seam, and an open square keeps its 4 edges.
  Object square = test::unit_square(1, 1).objects[0];
  EXPECT_EQ(inspect(square).boundary_edges, 4u);
  EXPECT_EQ(inspect(square).uv_seam_edges, 0u);
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// The golden low bunny as Blender's glTF exporter wrote it (vertices split along every UV seam)
// has the boundary of the same mesh written as OBJ (shared positions): its real holes only.
TEST(Inspect, BlendersSplitGlbHasTheObjsBoundary) {
  Model glb = load_mesh(test::data_dir() / "golden" / "bunny_low.glb");
  Model obj = load_mesh(test::data_dir() / "golden" / "bunny_low.obj");
  ASSERT_GT(glb.objects[0].positions.size(), obj.objects[0].positions.size());  // split on export
  const MeshProblems g = inspect(glb), o = inspect(obj);
  EXPECT_EQ(g.boundary_edges, o.boundary_edges);
  EXPECT_EQ(g.nonmanifold_edges, o.nonmanifold_edges);
  EXPECT_EQ(g.uv_seam_edges, o.uv_seam_edges);
  EXPECT_GT(g.uv_seam_edges, 100u);
}

}  // namespace
}  // namespace kiln
