// PLY, OFF and STL through OpenMesh's readers into kiln's model: exact contents of small files
// written here, faces OpenMesh's kernel would drop, and malformed files refused.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/validate.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

// Little-endian binary builder.
struct Bytes {
  std::string data;
  Bytes& text(const std::string& s) { data += s; return *this; }
  template <class T>
  Bytes& put(T v) {
    char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));  // the test machine is little-endian (x86-64)
    data.append(b, sizeof(T));
    return *this;
  }
};

fs::path write_binary(const std::string& dir, const std::string& name, const std::string& bytes) {
  fs::path p = test::temp_dir(dir) / name;
  std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  return p;
}

void expect_refused(const fs::path& path, const std::string& fragment) {
  try {
    load_mesh(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_NE(what.find(path.filename().string()), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

const char* kTetraPlyHeader =
    "ply\nformat ascii 1.0\ncomment a unit tetrahedron\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
    "element face 4\nproperty list uchar int vertex_indices\nend_header\n";

TEST(PlyRead, AsciiWithColorsLoadsExactly) {
  std::string ply = std::string(kTetraPlyHeader) +
                    "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n0 0 1 255 255 255\n"
                    "3 0 2 1\n3 0 1 3\n3 1 2 3\n3 0 3 2\n";
  Model m = load_mesh(test::write_file(test::temp_dir("ply-ascii") / "tetra.ply", ply));
  ASSERT_EQ(m.objects.size(), 1u);
  const Object& o = m.objects[0];
  EXPECT_EQ(o.name, "tetra");
  ASSERT_EQ(o.positions.size(), 4u);
  EXPECT_EQ(o.positions[3], (Vec3{0, 0, 1}));
  ASSERT_EQ(o.triangle_count(), 4u);
  EXPECT_EQ(o.source_faces, 4u);
  EXPECT_EQ(o.triangles[1], (std::array<uint32_t, 3>{0, 1, 3}));
  ASSERT_FALSE(o.colors.empty());
  EXPECT_EQ(o.colors.at(0, 0).x, 1.0);  // vertex 0: sRGB 255 -> linear 1
  EXPECT_EQ(o.colors.at(0, 0).y, 0.0);
  EXPECT_EQ(o.colors.at(0, 1).z, 1.0);  // corner 1 of face 0 is vertex 2: blue
  EXPECT_EQ(m.objects_with_computed_normals, 1u);
}

TEST(PlyRead, BinaryLittleEndianLoadsExactly) {
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
         "property float z\nproperty float nx\nproperty float ny\nproperty float nz\n"
         "element face 2\nproperty list uchar int vertex_indices\nend_header\n");
  const float v[4][3] = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0.5f}};
  for (auto& p : v) b.put(p[0]).put(p[1]).put(p[2]).put(0.0f).put(0.0f).put(1.0f);
  b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  b.put<uint8_t>(4).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2).put<int32_t>(3);  // a quad
  Model m = load_mesh(write_binary("ply-binary", "quad.ply", b.data));
  const Object& o = m.objects[0];
  ASSERT_EQ(o.positions.size(), 4u);
  EXPECT_EQ(o.positions[3], (Vec3{0, 2, 0.5}));
  EXPECT_EQ(o.source_faces, 2u);
  EXPECT_EQ(o.triangle_count(), 3u);
  ASSERT_FALSE(o.normals.empty());
  EXPECT_EQ(o.normals.at(2, 1), (Vec3{0, 0, 1}));  // file normals kept, not recomputed
  EXPECT_EQ(m.objects_with_computed_normals, 0u);
}

TEST(PlyRead, TexcoordsNormalsAndAlphaAreKept) {
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "property float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty uchar alpha\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 0 0 1 0.25 0.5 255 0 0 51\n1 0 0 0 0 1 1 0 0 0 0 255\n0 1 0 0 0 1 0 1 10 20 30 255\n3 0 1 2\n";
  Model m = load_mesh(test::write_file(test::temp_dir("ply-attrs") / "attrs.ply", ply));
  const Object& o = m.objects[0];
  ASSERT_TRUE(o.has_uvs(0));
  EXPECT_EQ(o.uvs[0].at(0, 0), (Vec2{0.25, 0.5}));
  EXPECT_EQ(o.uvs[0].at(0, 2), (Vec2{0, 1}));
  EXPECT_EQ(m.objects_with_computed_normals, 0u);
  EXPECT_EQ(o.normals.at(0, 1), (Vec3{0, 0, 1}));
  ASSERT_FALSE(o.colors.empty());
  EXPECT_EQ(o.colors.at(0, 0).x, 1.0);
  EXPECT_DOUBLE_EQ(o.colors.at(0, 0).w, 0.2);  // alpha is linear: 51/255
}

TEST(PlyRead, NonManifoldAndDuplicateFacesAreKeptAndCounted) {
  // Three triangles on edge 0-1 (OpenMesh's kernel would refuse the third), plus a copy of the first.
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 4\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n"
      "3 0 1 2\n3 1 0 3\n3 0 1 4\n3 2 0 1\n";
  Model m = load_mesh(test::write_file(test::temp_dir("ply-nonmanifold") / "fan.ply", ply));
  ASSERT_EQ(m.triangle_count(), 4u);
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.nonmanifold_edges, 1u);
  EXPECT_EQ(p.duplicate_triangles, 1u);
}

TEST(PlyRead, RefusesTruncatedBinary) {
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
  for (int i = 0; i < 9; ++i) b.put(float(i));
  b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1);  // third index missing
  expect_refused(write_binary("ply-truncated", "cut.ply", b.data), "truncated");
  // Cut inside the vertices.
  expect_refused(write_binary("ply-truncated2", "cutv.ply", b.data.substr(0, b.data.size() - 20)), "truncated");
}

TEST(PlyRead, RefusesFaceIndexOutOfRange) {
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n";
  expect_refused(test::write_file(test::temp_dir("ply-range") / "range.ply", ply), "vertex 7 out of range (3 vertices)");
}

TEST(PlyRead, RefusesAsciiWithMissingLines) {
  std::string ply = std::string(kTetraPlyHeader) + "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 0 0 255\n0 0 1 255 255 255\n3 0 2 1\n";
  expect_refused(test::write_file(test::temp_dir("ply-short") / "short.ply", ply), "truncated");
}

TEST(PlyRead, RefusesNanCoordinate) {
  std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n";
  expect_refused(test::write_file(test::temp_dir("ply-nan") / "nan.ply", ply), "vertex 1 has a NaN");
  // Binary NaN reaches the shared model check, which names file, object and vertex.
  Bytes b;
  b.text("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
         "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n");
  b.put(0.0f).put(0.0f).put(0.0f).put(1.0f).put(0.0f).put(std::numeric_limits<float>::quiet_NaN());
  b.put(0.0f).put(1.0f).put(0.0f);
  b.put<uint8_t>(3).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2);
  expect_refused(write_binary("ply-nan-binary", "nanb.ply", b.data), "nanb.ply: object 'nanb': vertex 1 has a NaN coordinate");
}

const char* kCubeOff =
    "OFF\n# unit cube\n8 6 12\n"
    "0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n1 0 1\n1 1 1\n0 1 1\n"
    "4 0 3 2 1\n4 4 5 6 7\n4 0 1 5 4\n4 1 2 6 5\n4 2 3 7 6\n4 3 0 4 7\n";

TEST(OffRead, CubeOfQuadsLoadsAsTwelveTriangles) {
  Model m = load_mesh(test::write_file(test::temp_dir("off-cube") / "cube.off", kCubeOff));
  const Object& o = m.objects[0];
  EXPECT_EQ(o.positions.size(), 8u);
  EXPECT_EQ(o.positions[6], (Vec3{1, 1, 1}));
  EXPECT_EQ(o.source_faces, 6u);
  EXPECT_EQ(o.triangle_count(), 12u);
  MeshProblems p = inspect(m);
  EXPECT_EQ(p.boundary_edges, 0u);
  EXPECT_EQ(p.nonmanifold_edges, 0u);
  // Closed cube, outward faces: the computed normal at (1,1,1) points along (1,1,1).
  Vec3 n = o.normals.values[6];
  EXPECT_NEAR(n.x, 1 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(n.y, 1 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(n.z, 1 / std::sqrt(3.0), 1e-12);
}

TEST(OffRead, FloatVertexColorsAreDecodedFromSrgb) {
  Model m = load_mesh(test::write_file(test::temp_dir("off-color") / "color.off",
                                       "COFF\n# colored triangle\n3 1 0\n0 0 0 1.0 0.5 0.0 1.0\n1 0 0 0.0 1.0 0.0 1.0\n"
                                       "0 1 0 0.0 0.0 1.0 1.0\n3 0 1 2\n"));
  const Object& o = m.objects[0];
  ASSERT_FALSE(o.colors.empty());
  EXPECT_DOUBLE_EQ(o.colors.at(0, 0).x, 1.0);
  EXPECT_NEAR(o.colors.at(0, 0).y, 0.214041, 1e-6);
  EXPECT_DOUBLE_EQ(o.colors.at(0, 2).z, 1.0);
}

TEST(OffRead, RefusesWrongCounts) {
  std::string off = kCubeOff;
  off.replace(off.find("8 6 12"), 6, "8 9 12");
  expect_refused(test::write_file(test::temp_dir("off-counts") / "counts.off", off), "declares 8 vertices and 9 faces");
  std::string fewer = kCubeOff;
  fewer.replace(fewer.find("8 6 12"), 6, "8 5 12");
  expect_refused(test::write_file(test::temp_dir("off-counts2") / "fewer.off", fewer), "declares 8 vertices and 5 faces");
}

TEST(OffRead, RefusesFaceIndexOutOfRange) {
  expect_refused(test::write_file(test::temp_dir("off-range") / "range.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                 "out of range");
}

// Two triangles sharing an edge, corners stored separately as STL does.
const float kStlTris[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {{0, 0, 0}, {1, 1, 0}, {0, 1, 0}}};

TEST(StlRead, AsciiIsWeldedIntoSharedVertices) {
  std::string stl = "solid square\n";
  for (auto& t : kStlTris) {
    stl += "facet normal 0 0 1\n outer loop\n";
    for (auto& v : t) stl += "  vertex " + std::to_string(v[0]) + " " + std::to_string(v[1]) + " " + std::to_string(v[2]) + "\n";
    stl += " endloop\nendfacet\n";
  }
  stl += "endsolid square\n";
  Model m = load_mesh(test::write_file(test::temp_dir("stl-ascii") / "square.stl", stl));
  const Object& o = m.objects[0];
  EXPECT_EQ(o.positions.size(), 4u);
  EXPECT_EQ(o.triangle_count(), 2u);
  EXPECT_EQ(inspect(m).boundary_edges, 4u);  // shared diagonal is interior once welded
}

Bytes binary_stl() {
  Bytes b;
  b.text(std::string(80, ' ')).put<uint32_t>(2);
  for (auto& t : kStlTris) {
    b.put(0.0f).put(0.0f).put(1.0f);
    for (auto& v : t) b.put(v[0]).put(v[1]).put(v[2]);
    b.put<uint16_t>(0);
  }
  return b;
}

TEST(StlRead, BinaryIsWeldedIntoSharedVertices) {
  Model m = load_mesh(write_binary("stl-binary", "square.stl", binary_stl().data));
  const Object& o = m.objects[0];
  EXPECT_EQ(o.positions.size(), 4u);
  ASSERT_EQ(o.triangle_count(), 2u);
  EXPECT_EQ(o.corner_position(1, 2), (Vec3{0, 1, 0}));
  EXPECT_EQ(o.source_faces, 2u);
  // Flat square: computed normals are exactly +z.
  for (const Vec3& n : o.normals.values) EXPECT_EQ(n, (Vec3{0, 0, 1}));
}

TEST(StlRead, RefusesTruncatedBinary) {
  std::string bytes = binary_stl().data;
  expect_refused(write_binary("stl-truncated", "cut.stl", bytes.substr(0, bytes.size() - 7)), "truncated");
}

TEST(OpenMeshRead, UpperCaseExtensionWorks) {
  Model m = load_mesh(test::write_file(test::temp_dir("off-upper") / "CUBE.OFF", kCubeOff));
  EXPECT_EQ(m.triangle_count(), 12u);
}

}  // namespace
}  // namespace kiln
