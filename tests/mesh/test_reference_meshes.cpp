// Every reference mesh in tests/data/meshes loads with the counts its README lists.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

#include "kiln/mesh/io.h"
#include "kiln/mesh/validate.h"
#include "test_support.h"

namespace kiln {
namespace {

struct Reference {
  const char* file;
  size_t vertices, faces;
};

// From tests/data/meshes/README.md ("Counts are lines of v and f in each file").
const Reference kReferences[] = {
    {"stanford-bunny.obj", 35947, 69451}, {"spot.obj", 2930, 5856},      {"suzanne.obj", 507, 500},
    {"teapot.obj", 3644, 6320},           {"fandisk.obj", 6475, 12946},  {"rocker-arm.obj", 10044, 20088},
    {"cheburashka.obj", 6669, 13334},     {"woody.obj", 694, 1267},
};

std::filesystem::path mesh_path(const char* name) { return test::data_dir() / "meshes" / name; }

TEST(ReferenceMeshes, LoadWithReadmeCounts) {
  for (const Reference& r : kReferences) {
    SCOPED_TRACE(r.file);
    Model m = load_mesh(mesh_path(r.file));
    ASSERT_EQ(m.objects.size(), 1u);
    EXPECT_EQ(m.vertex_count(), r.vertices);
    EXPECT_EQ(m.objects[0].source_faces, r.faces);
    if (std::string(r.file) != "suzanne.obj") {
      EXPECT_EQ(m.triangle_count(), r.faces);  // all-triangle files
    }
    EXPECT_EQ(inspect(m).nonmanifold_edges, 0u);
  }
}

TEST(ReferenceMeshes, SuzanneQuadsTriangulateToSumOfCornersMinusTwo) {
  std::ifstream in(mesh_path("suzanne.obj"));
  std::string line;
  size_t expected = 0, faces = 0;
  while (std::getline(in, line)) {
    if (line.rfind("f ", 0) != 0) continue;
    std::istringstream tokens(line.substr(2));
    std::string t;
    size_t n = 0;
    while (tokens >> t) ++n;
    expected += n - 2;
    ++faces;
  }
  ASSERT_EQ(faces, 500u);
  ASSERT_GT(expected, faces);  // the file does have quads
  Model m = load_mesh(mesh_path("suzanne.obj"));
  EXPECT_EQ(m.triangle_count(), expected);
  EXPECT_FALSE(m.objects[0].normals.empty());
  EXPECT_EQ(m.objects_with_computed_normals, 0u);  // the file has vn
  EXPECT_GT(inspect(m).boundary_edges, 0u);        // open eyes
}

TEST(ReferenceMeshes, SpotHasUvSeams) {
  Model m = load_mesh(mesh_path("spot.obj"));
  const Object& o = m.objects[0];
  ASSERT_TRUE(o.has_uvs(0));
  EXPECT_EQ(o.uvs[0].values.size(), 3225u);  // vt lines
  EXPECT_GT(o.uvs[0].values.size(), o.positions.size());
  EXPECT_EQ(m.objects_with_computed_normals, 1u);
  EXPECT_EQ(inspect(m).boundary_edges, 0u);  // genus 0, closed
}

TEST(ReferenceMeshes, BunnyKeepsItsUnreferencedVerticesAndHoles) {
  Model m = load_mesh(mesh_path("stanford-bunny.obj"));
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.unreferenced_vertices, 1113u);  // 35,947 v lines, 34,834 used by faces
  EXPECT_GT(p.boundary_edges, 0u);            // holes in the base
  EXPECT_EQ(m.objects[0].name, "stanford-bunny");
}

TEST(ReferenceMeshes, RockerArmIsClosed) {
  Model m = load_mesh(mesh_path("rocker-arm.obj"));
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.boundary_edges, 0u);
  // Euler characteristic V - E + F = 2 - 2g with genus 1; E = 3F/2 for a closed triangle mesh.
  const long v = long(m.vertex_count()), f = long(m.triangle_count());
  EXPECT_EQ(v - 3 * f / 2 + f, 0);
}

}  // namespace
}  // namespace kiln
