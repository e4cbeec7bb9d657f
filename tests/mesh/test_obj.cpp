// OBJ reader and writer: syntax coverage, objects/materials, triangulation, errors, round trip.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

Model load_text(const std::string& name, const std::string& text, LoadOptions options = {}) {
  return load_mesh(test::write_file(test::temp_dir("obj-" + name) / name, text), options);
}

// Expects load to throw kiln::Error whose message names the file and contains `fragment`.
void expect_refused(const std::string& name, const std::string& text, const std::string& fragment) {
  fs::path path = test::write_file(test::temp_dir("obj-bad-" + name) / name, text);
  try {
    load_mesh(path);
    ADD_FAILURE() << name << " was accepted";
  } catch (const Error& e) {
    std::string what = e.what();
    EXPECT_NE(what.find(name), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

double triangle_area(const Object& o, size_t t) {
  return 0.5 * length(cross(o.corner_position(t, 1) - o.corner_position(t, 0),
                            o.corner_position(t, 2) - o.corner_position(t, 0)));
}

TEST(ObjRead, AllCornerFormsParse) {
  Model m = load_text("forms.obj",
                      "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                      "vt 0 0\nvt 1 0\nvt 1 1\n"
                      "vn 0 0 1\n"
                      "f 1 2 3\n"
                      "f 1/1 2/2 3/3\n"
                      "f 1//1 3//1 4//1\n"
                      "f 1/1/1 3/3/1 4/2/1\n",
                      {.compute_missing_normals = false});
  ASSERT_EQ(m.objects.size(), 1u);
  const Object& o = m.objects[0];
  EXPECT_EQ(o.name, "forms");
  EXPECT_EQ(o.triangle_count(), 4u);
  EXPECT_EQ(o.source_faces, 4u);
  ASSERT_TRUE(o.has_uvs(0));
  EXPECT_EQ(o.uvs[0].at(1, 2), (Vec2{1, 1}));
  EXPECT_EQ(o.uvs[0].at(3, 2), (Vec2{1, 0}));
  ASSERT_FALSE(o.normals.empty());
  EXPECT_EQ(o.normals.at(2, 0), (Vec3{0, 0, 1}));
  EXPECT_EQ(o.corner_position(3, 2), (Vec3{0, 1, 0}));
}

TEST(ObjRead, NegativeIndicesCountBackFromLastDefined) {
  Model m = load_text("neg.obj",
                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                      "v 5 5 5\nv 6 5 5\nv 5 6 5\nf -3 -2 -1\n");
  const Object& o = m.objects[0];
  ASSERT_EQ(o.triangle_count(), 2u);
  EXPECT_EQ(o.corner_position(0, 1), (Vec3{1, 0, 0}));
  EXPECT_EQ(o.corner_position(1, 0), (Vec3{5, 5, 5}));
  EXPECT_EQ(o.corner_position(1, 2), (Vec3{5, 6, 5}));
}

TEST(ObjRead, GroupsAndMaterialsMakeObjectsWithMaterialIndices) {
  fs::path dir = test::temp_dir("obj-groups");
  test::write_file(dir / "two.mtl", "newmtl red\nKd 1 0 0\nmap_Kd red.png\nnewmtl blue\nKd 0 0 1\nPm 0.75\nPr 0.25\n");
  Model m = load_mesh(test::write_file(dir / "two.obj",
                                       "mtllib two.mtl\n"
                                       "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 2 1 0\n"
                                       "g first\nusemtl red\nf 1 2 3\n"
                                       "g second\nusemtl blue\nf 4 5 6\nusemtl red\nf 4 6 5\n"));
  ASSERT_EQ(m.objects.size(), 2u);
  EXPECT_EQ(m.objects[0].name, "first");
  EXPECT_EQ(m.objects[1].name, "second");
  ASSERT_EQ(m.materials.size(), 2u);
  EXPECT_EQ(m.materials[0].name, "red");
  EXPECT_EQ(m.materials[0].base_color.x, 1.0);
  EXPECT_EQ(m.materials[0].base_color.z, 0.0);
  EXPECT_EQ(m.materials[0].base_color_texture.uri, "red.png");
  EXPECT_EQ(m.materials[1].base_color.z, 1.0);
  // Phong materials are dielectric; MTL's PBR extension says otherwise where given.
  EXPECT_EQ(m.materials[0].metallic, 0.0);
  EXPECT_EQ(m.materials[0].roughness, 1.0);
  EXPECT_EQ(m.materials[1].metallic, 0.75);
  EXPECT_EQ(m.materials[1].roughness, 0.25);
  EXPECT_EQ(m.objects[0].materials, (std::vector<int32_t>{0}));
  EXPECT_EQ(m.objects[1].materials, (std::vector<int32_t>{1, 0}));
  // Each object holds only its own positions, re-indexed.
  EXPECT_EQ(m.objects[0].positions.size(), 3u);
  EXPECT_EQ(m.objects[1].positions.size(), 3u);
  EXPECT_EQ(m.objects[1].corner_position(0, 0), (Vec3{2, 0, 0}));
  EXPECT_TRUE(m.warnings.empty());
}

TEST(ObjRead, MissingMtlIsAWarningNotAnError) {
  Model m = load_text("nomtl.obj", "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl paint\nf 1 2 3\n");
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_EQ(m.materials[0].name, "paint");
  EXPECT_EQ(m.objects[0].materials, (std::vector<int32_t>{0}));
  ASSERT_EQ(m.warnings.size(), 1u);
  EXPECT_NE(m.warnings[0].find("gone.mtl"), std::string::npos);
}

TEST(ObjRead, FacesBeforeAnyGroupGoToObjectNamedAfterFile) {
  Model m = load_text("stem.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\no later\nf 3 2 1\n");
  ASSERT_EQ(m.objects.size(), 2u);
  EXPECT_EQ(m.objects[0].name, "stem");
  EXPECT_EQ(m.objects[1].name, "later");
}

TEST(ObjRead, ConcaveNgonTriangulationPreservesArea) {
  // A rectangle with a V notch cut into its top edge.
  const std::vector<Vec2> poly = {{0, 0}, {4, 0}, {4, 3}, {2, 1}, {0, 3}};
  double shoelace = 0;
  for (size_t i = 0; i < poly.size(); ++i) shoelace += cross(poly[i], poly[(i + 1) % poly.size()]);
  shoelace *= 0.5;
  ASSERT_DOUBLE_EQ(shoelace, 8.0);  // 4x3 rectangle minus the 4x2/2 notch
  // The face starts at (4,3): a fan from there would cover the notch, which is outside.
  Model m = load_text("ngon.obj", "v 4 3 0\nv 2 1 0\nv 0 3 0\nv 0 0 0\nv 4 0 0\nf 1 2 3 4 5\n");
  const Object& o = m.objects[0];
  EXPECT_EQ(o.source_faces, 1u);
  ASSERT_EQ(o.triangle_count(), 3u);
  double area = 0;
  for (size_t t = 0; t < o.triangle_count(); ++t) {
    area += triangle_area(o, t);
    // Every triangle keeps the polygon's counter-clockwise winding (+z normal).
    Vec3 n = cross(o.corner_position(t, 1) - o.corner_position(t, 0), o.corner_position(t, 2) - o.corner_position(t, 0));
    EXPECT_GT(n.z, 0) << "triangle " << t;
  }
  EXPECT_NEAR(area, 8.0, 1e-12);
}

TEST(ObjRead, QuadsBecomeTwoTrianglesAndCountAsOneFace) {
  Model m = load_text("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  EXPECT_EQ(m.objects[0].source_faces, 1u);
  EXPECT_EQ(m.objects[0].triangle_count(), 2u);
}

TEST(ObjRead, LineContinuationJoinsLines) {
  Model m = load_text("cont.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\\n 4 3\n");
  EXPECT_EQ(m.objects[0].source_faces, 1u);
  EXPECT_EQ(m.objects[0].triangle_count(), 2u);
}

TEST(ObjRead, VertexColorsAreDecodedFromSrgb) {
  Model m = load_text("colors.obj", "v 0 0 0 1 0.5 0\nv 1 0 0 1 1 1\nv 0 1 0 0 0 0\nf 1 2 3\n");
  const Object& o = m.objects[0];
  ASSERT_FALSE(o.colors.empty());
  Vec4 c = o.colors.at(0, 0);
  EXPECT_DOUBLE_EQ(c.x, 1.0);
  EXPECT_NEAR(c.y, 0.214041, 1e-6);  // sRGB 0.5 in linear
  EXPECT_DOUBLE_EQ(c.z, 0.0);
  EXPECT_DOUBLE_EQ(c.w, 1.0);
}

TEST(ObjRead, UnreferencedVerticesAreKept) {
  Model m = load_text("unref.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nf 1 2 3\n");
  EXPECT_EQ(m.objects[0].positions.size(), 4u);
}

TEST(ObjRead, RefusesEmptyFile) { expect_refused("empty.obj", "", "empty"); }
TEST(ObjRead, RefusesFileWithoutFaces) { expect_refused("nofaces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n", "no faces"); }
TEST(ObjRead, RefusesNanVertex) { expect_refused("nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", "line 2"); }
TEST(ObjRead, RefusesInfiniteVertex) { expect_refused("inf.obj", "v 0 0 0\nv 1 0 1e999\nv 0 1 0\nf 1 2 3\n", "infinite"); }
TEST(ObjRead, RefusesIndexOutOfRange) {
  expect_refused("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 900\n", "line 4: face vertex index 900 out of range (3 vertices)");
}
TEST(ObjRead, RefusesIndexZero) { expect_refused("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "index 0"); }
TEST(ObjRead, RefusesNegativeIndexBeforeStart) {
  expect_refused("negrange.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n", "out of range");
}
TEST(ObjRead, RefusesMalformedNumber) { expect_refused("num.obj", "v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", "line 2: malformed number 'x'"); }
TEST(ObjRead, RefusesFaceWithTwoVertices) { expect_refused("two.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n", "line 3"); }
TEST(ObjRead, RefusesTruncatedFaceToken) {
  expect_refused("trunc1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/ 2/1/", "truncated");
}
TEST(ObjRead, RefusesTruncatedVertexLine) {
  expect_refused("trunc2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nv 1.0 2.", "line 5");
}

TEST(ObjRead, RefusesMissingFileAndDirectory) {
  fs::path dir = test::temp_dir("obj-missing");
  try {
    load_mesh(dir / "nothere.obj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nothere.obj"), std::string::npos) << e.what();
  }
  fs::create_directories(dir / "folder.obj");
  try {
    load_mesh(dir / "folder.obj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("folder.obj: is a directory"), std::string::npos) << e.what();
  }
}

TEST(ObjRead, UnknownExtensionIsRefused) {
  fs::path p = test::write_file(test::temp_dir("obj-ext") / "mesh.xyz", "v 0 0 0\n");
  EXPECT_THROW(load_mesh(p), Error);
}

void expect_same(const Model& a, const Model& b) {
  ASSERT_EQ(a.objects.size(), b.objects.size());
  for (size_t i = 0; i < a.objects.size(); ++i) {
    const Object& x = a.objects[i];
    const Object& y = b.objects[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.triangles, y.triangles);
    ASSERT_EQ(x.positions.size(), y.positions.size());
    for (size_t v = 0; v < x.positions.size(); ++v) ASSERT_EQ(x.positions[v], y.positions[v]) << "vertex " << v;
    ASSERT_EQ(x.has_uvs(0), y.has_uvs(0));
    if (x.has_uvs(0)) {
      EXPECT_EQ(x.uvs[0].index, y.uvs[0].index);
      ASSERT_EQ(x.uvs[0].values.size(), y.uvs[0].values.size());
      for (size_t v = 0; v < x.uvs[0].values.size(); ++v) ASSERT_EQ(x.uvs[0].values[v], y.uvs[0].values[v]);
    }
    EXPECT_EQ(x.normals.index, y.normals.index);
    ASSERT_EQ(x.normals.values.size(), y.normals.values.size());
    for (size_t v = 0; v < x.normals.values.size(); ++v) ASSERT_EQ(x.normals.values[v], y.normals.values[v]);
    EXPECT_EQ(x.materials, y.materials);
  }
}

TEST(ObjWrite, SaveLoadRoundTripIsExact) {
  // Spot has UV seams; the computed normals are full-precision doubles that must survive too.
  Model spot = load_mesh(test::data_dir() / "meshes" / "spot.obj");
  fs::path out = test::temp_dir("obj-roundtrip") / "spot.obj";
  save_obj(spot, out);
  Model again = load_mesh(out);
  expect_same(spot, again);
}

TEST(ObjWrite, RoundTripKeepsObjectsAndMaterials) {
  Model m;
  m.materials.resize(2);
  m.materials[0].name = "a";
  m.materials[1].name = "b";
  for (int k = 0; k < 2; ++k) {
    Object o;
    o.name = k == 0 ? "left" : "right";
    o.positions = {{0.1 + k, 1.0 / 3.0, 0}, {1e-300, 2, 0}, {0, 1e17, 7.25}};
    o.triangles = {{0, 1, 2}, {2, 1, 0}};
    o.materials = {0, 1};
    o.uvs.emplace_back();
    o.uvs[0].values = {{0.1, 0.2}, {1.0 / 7.0, 0.3}, {0.5, 2.0 / 3.0}};
    o.uvs[0].index = {0, 1, 2, 2, 1, 0};
    o.normals.values = {normalize(Vec3{1, 2, 3}), {0, 0, 1}};
    o.normals.index = {0, 0, 1, 1, 1, 0};
    m.objects.push_back(o);
  }
  fs::path out = test::temp_dir("obj-roundtrip2") / "two.obj";
  save_obj(m, out);
  Model again = load_mesh(out);
  expect_same(m, again);
  ASSERT_EQ(again.materials.size(), 2u);
  EXPECT_EQ(again.materials[1].name, "b");
}

TEST(SaveMesh, DispatchesByExtensionAndLeavesNoTemporaries) {
  Model woody = load_mesh(test::data_dir() / "meshes" / "woody.obj");
  fs::path dir = test::temp_dir("save-mesh");
  for (const char* name : {"w.obj", "w.gltf", "w.glb"}) {
    SCOPED_TRACE(name);
    save_mesh(woody, dir / name);
    Model again = load_mesh(dir / name);
    EXPECT_EQ(again.triangle_count(), woody.triangle_count());
  }
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"w.bin", "w.glb", "w.gltf", "w.obj"}));
}

TEST(SaveMesh, RefusesMissingDirectory) {
  Model m = test::unit_square(1, 1);
  try {
    save_obj(m, test::temp_dir("save-missing") / "nodir" / "x.obj");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.obj"), std::string::npos) << e.what();
  }
}

TEST(ObjWrite, SaveMeshRefusesUnknownExtension) {
  Model m = test::unit_square(1, 1);
  EXPECT_THROW(save_mesh(m, test::temp_dir("obj-save-ext") / "x.ply"), Error);
}

}  // namespace
}  // namespace kiln
