// weld_positions (kiln/mesh/weld.h) and the mesh-module consumers of topology by position:
// inspect() (boundary, manifold, seam counts) and compute_vertex_normals give a fully split mesh
// the results of its welded original; Blender's own exports read as closed where they are.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>
#include <tuple>

#include "kiln/mesh/io.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/validate.h"
#include "kiln/mesh/weld.h"
#include "test_support.h"

namespace kiln {
namespace {

TEST(WeldPositions, DenseIdsInOrderOfFirstAppearance) {
  const Vec3 a{1, 2, 3}, b{0, 0, 0}, c{1, 2, 4};
  uint32_t count = 99;
  EXPECT_EQ(weld_positions({c, a, c, b, a, a, b}, &count), (std::vector<uint32_t>{0, 1, 0, 2, 1, 1, 2}));
  EXPECT_EQ(count, 3u);
  EXPECT_TRUE(weld_positions({}, &count).empty());
  EXPECT_EQ(count, 0u);
  EXPECT_EQ(weld_positions({a}), (std::vector<uint32_t>{0}));
}

// Exact equality: +0 and -0 are one coordinate, the next double is another vertex.
TEST(WeldPositions, ExactEqualityOnly) {
  const double next = std::nextafter(1.0, 2.0);
  uint32_t count = 0;
  std::vector<uint32_t> id = weld_positions({{0, 1, 1}, {-0.0, 1, 1}, {0, next, 1}, {0, 1, 1 + 1e-12}}, &count);
  EXPECT_EQ(id, (std::vector<uint32_t>{0, 0, 1, 2}));
  EXPECT_EQ(count, 3u);
}

// Loaders refuse NaN, but a NaN position must not break the sort: it equals nothing.
TEST(WeldPositions, NanPositionsKeepOwnVertices) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  uint32_t count = 0;
  std::vector<uint32_t> id = weld_positions({{nan, 0, 0}, {1, 1, 1}, {nan, 0, 0}, {1, 1, 1}, {0, nan, 0}}, &count);
  EXPECT_EQ(id, (std::vector<uint32_t>{0, 1, 2, 1, 3}));
  EXPECT_EQ(count, 4u);
}

// Against a plain std::map weld (what raster's seams used): the same ids on a large random set
// with many repeats, including signed zeros.
TEST(WeldPositions, MatchesAMapWeldOnRandomPositions) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pick(-3, 3);
  std::vector<Vec3> p(20000);
  for (Vec3& v : p) v = {pick(rng) * 0.5, pick(rng) * 0.25, pick(rng) == 0 ? -0.0 : pick(rng) * 0.125};
  std::map<std::tuple<double, double, double>, uint32_t> map;
  std::vector<uint32_t> expected;
  for (const Vec3& v : p) expected.push_back(map.emplace(std::tuple{v.x, v.y, v.z}, uint32_t(map.size())).first->second);
  uint32_t count = 0;
  EXPECT_EQ(weld_positions(p, &count), expected);
  EXPECT_EQ(count, map.size());
}

// A closed sphere with UVs that cut it along the x = 0 meridian, once with shared vertices and
// once split at every corner: every count of inspect() is the same.
TEST(TopologyByPosition, SplitSphereInspectsAsTheWeldedOne) {
  Model welded = test::uv_sphere(12, 24);
  Object& o = welded.objects[0];
  CornerAttribute<Vec2> uv;
  for (size_t t = 0; t < o.triangles.size(); ++t) {
    const bool east = o.corner_position(t, 0).x + o.corner_position(t, 1).x + o.corner_position(t, 2).x > 0;
    for (int c = 0; c < 3; ++c) {
      const Vec3 p = o.corner_position(t, c);
      uv.index.push_back(uint32_t(uv.values.size()));
      uv.values.push_back(Vec2{p.y, p.z} * 0.25 + Vec2{east ? 0.25 : 0.75, 0.5});
    }
  }
  o.uvs.push_back(uv);
  const Model split = test::split_every_corner(welded);
  ASSERT_EQ(split.objects[0].positions.size(), 3 * o.triangles.size());
  const MeshProblems w = inspect(welded), s = inspect(split);
  EXPECT_EQ(s.boundary_edges, 0u);
  EXPECT_EQ(s.nonmanifold_edges, 0u);
  EXPECT_EQ(s.uv_seam_edges, 24u);
  EXPECT_EQ(s.boundary_edges, w.boundary_edges);
  EXPECT_EQ(s.nonmanifold_edges, w.nonmanifold_edges);
  EXPECT_EQ(s.duplicate_triangles, w.duplicate_triangles);
  EXPECT_EQ(s.uv_seam_edges, w.uv_seam_edges);
  EXPECT_EQ(s.zero_area_triangles, w.zero_area_triangles);
  EXPECT_EQ(s.flipped_uv_triangles, w.flipped_uv_triangles);
}

// Computed normals (files without any) are summed over the welded vertex: a split sphere gets, at
// every corner, bit for bit the normal of the welded one, not its own triangle's face normal.
TEST(TopologyByPosition, ComputedNormalsOfASplitMeshAreTheWeldedOnes) {
  Model welded = test::uv_sphere(10, 20);
  welded.objects[0].normals = {};
  Model split = test::split_every_corner(welded);
  compute_vertex_normals(welded.objects[0]);
  compute_vertex_normals(split.objects[0]);
  const Object &w = welded.objects[0], &s = split.objects[0];
  ASSERT_EQ(s.normals.values.size(), s.positions.size());
  for (size_t t = 0; t < w.triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) {
      const Vec3 a = w.normals.at(t, c), b = s.normals.at(t, c);
      ASSERT_TRUE(a.x == b.x && a.y == b.y && a.z == b.z) << "triangle " << t << " corner " << c;
      EXPECT_EQ(s.normals.index[3 * t + c], s.triangles[t][c]);  // still one value per position
    }
  // Smooth, not faceted: at a ring vertex the normal is the radial direction, within a few degrees.
  const Vec3 p = s.corner_position(40, 0), n = s.normals.at(40, 0);
  EXPECT_GT(dot(n, normalize(p)), std::cos(3 * M_PI / 180));
}

// Blender's glTF exporter (tests/data/blender, scripts/blender/make_test_assets.py) splits vertices
// at every UV seam; kiln info's library call counts the welded surface, as the README table of
// those files (bmesh after merging by distance) says.
TEST(TopologyByPosition, BlendersUvSphereIsClosedWithSeams) {
  const std::filesystem::path file = test::data_dir() / "blender" / "uv_sphere.glb";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  Model m = load_mesh(file);
  ASSERT_EQ(m.objects.size(), 1u);
  ASSERT_EQ(m.objects[0].triangles.size(), 960u);
  // Split on export: more vertices than the 32 x 15 + 2 of the sphere.
  EXPECT_GT(m.objects[0].positions.size(), 32u * 15 + 2);
  const MeshProblems p = inspect(m);
  EXPECT_EQ(p.boundary_edges, 0u);
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  EXPECT_EQ(p.uv_seam_edges, 78u);  // the README table's count
  // Welded first: the sphere's own vertex count, and the same counts.
  Model welded = test::weld_every_position(m);
  EXPECT_EQ(welded.objects[0].positions.size(), 32u * 15 + 2);
  const MeshProblems w = inspect(welded);
  EXPECT_EQ(w.boundary_edges, p.boundary_edges);
  EXPECT_EQ(w.uv_seam_edges, p.uv_seam_edges);
}

TEST(TopologyByPosition, BlendersSuzanneHasOnlyItsRealBoundary) {
  const std::filesystem::path file = test::data_dir() / "blender" / "suzanne.glb";
  if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " not present";
  const MeshProblems p = inspect(load_mesh(file));
  EXPECT_EQ(p.boundary_edges, 84u);  // the eyes' rims and the head's openings, as in the README table
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  EXPECT_EQ(p.uv_seam_edges, 830u);
}

}  // namespace
}  // namespace kiln
