// glTF reader and writer: round trips through .glb and .gltf, the Blender-made golden bunny, and
// malformed files that must be refused with kiln::Error naming the file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "../../mesh/src/formats.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "test_support.h"

namespace kiln {
namespace {

using json = nlohmann::json;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Everything a corner carries, for comparisons that do not depend on vertex numbering.
struct Corner {
  Vec3 p, n;
  Vec2 uv0, uv1;
  Vec4 color, tangent;
};

Corner corner(const Object& o, size_t t, int c) {
  Corner k;
  k.p = o.corner_position(t, c);
  if (!o.normals.empty()) k.n = o.normals.at(t, c);
  if (o.has_uvs(0)) k.uv0 = o.uvs[0].at(t, c);
  if (o.has_uvs(1)) k.uv1 = o.uvs[1].at(t, c);
  if (!o.colors.empty()) k.color = o.colors.at(t, c);
  if (!o.tangents.empty()) k.tangent = o.tangents.at(t, c);
  return k;
}

constexpr double kFloatTol = 1e-6;

void expect_same_corner(const Corner& a, const Corner& b, const std::string& where) {
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.p[i], b.p[i], kFloatTol) << where;
    EXPECT_NEAR(a.n[i], b.n[i], kFloatTol) << where;
  }
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(a.uv0[i], b.uv0[i], kFloatTol) << where;
    EXPECT_NEAR(a.uv1[i], b.uv1[i], kFloatTol) << where;
  }
  for (auto [x, y] : {std::pair{a.color.x, b.color.x}, {a.color.y, b.color.y}, {a.color.z, b.color.z},
                      {a.color.w, b.color.w}, {a.tangent.x, b.tangent.x}, {a.tangent.y, b.tangent.y},
                      {a.tangent.z, b.tangent.z}, {a.tangent.w, b.tangent.w}})
    EXPECT_NEAR(x, y, kFloatTol) << where;
}

// A unit cube with one UV island per face (so every position has three UVs), per-face normals
// and tangents (sign alternating), per-position colors, a second UV set shared by all faces,
// materials alternating per face, and a rotate/scale/translate node transform.
Object textured_cube() {
  Object o;
  o.name = "cube";
  for (int i = 0; i < 8; ++i) o.positions.push_back({(i & 4) ? 0.5 : -0.5, (i & 2) ? 0.5 : -0.5, (i & 1) ? 0.5 : -0.5});
  for (int i = 0; i < 8; ++i) o.colors.values.push_back({(i & 4) ? 1.0 : 0.25, (i & 2) ? 1.0 : 0.5, (i & 1) ? 1.0 : 0.0, 0.5});
  o.uvs.resize(2);
  o.uvs[1].values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  auto position_index = [](Vec3 p) { return uint32_t((p.x > 0) * 4 + (p.y > 0) * 2 + (p.z > 0)); };
  for (int f = 0; f < 6; ++f) {
    int axis = f / 2;
    double sign = (f % 2) ? -1.0 : 1.0;
    Vec3 n{}, u{}, v{};
    n[axis] = sign;
    u[(axis + 1) % 3] = 1;
    v = cross(n, u);  // (u, v, n) right-handed: quads below are CCW seen from outside
    o.normals.values.push_back(n);
    o.tangents.values.push_back({u.x, u.y, u.z, sign});
    uint32_t quad[4];
    const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
    for (int k = 0; k < 4; ++k) {
      quad[k] = position_index(n * 0.5 + u * (0.5 * su[k]) + v * (0.5 * sv[k]));
      o.uvs[0].values.push_back({0.05 + 0.15 * f + 0.1 * (su[k] > 0), 0.25 + 0.5 * (sv[k] > 0)});
    }
    for (auto [a, b, c] : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
      o.triangles.push_back({quad[a], quad[b], quad[c]});
      for (int k : {a, b, c}) {
        o.normals.index.push_back(uint32_t(f));
        o.tangents.index.push_back(uint32_t(f));
        o.uvs[0].index.push_back(uint32_t(4 * f + k));
        o.uvs[1].index.push_back(uint32_t(k));
        o.colors.index.push_back(quad[k]);
      }
      o.materials.push_back(f % 2);
    }
  }
  // Rotation by 90 degrees about z, scale 2, translation (1, 2, 3).
  o.transform(0, 1) = -2, o.transform(1, 0) = 2, o.transform(0, 0) = 0, o.transform(1, 1) = 0;
  o.transform(2, 2) = 2;
  o.transform(0, 3) = 1, o.transform(1, 3) = 2, o.transform(2, 3) = 3;
  return o;
}

// A second object with positions and one UV set only, no materials.
Object plain_quad() {
  Object o;
  o.name = "quad";
  o.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  o.triangles = {{0, 1, 2}, {0, 2, 3}};
  o.uvs.resize(1);
  o.uvs[0].values = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  o.uvs[0].index = {0, 1, 2, 0, 2, 3};
  return o;
}

Model two_objects() {
  Model m;
  m.objects = {textured_cube(), plain_quad()};
  Material red;
  red.name = "red";
  red.base_color = {0.8, 0.1, 0.125, 1};
  red.emissive = {0.1, 0.2, 0.3};
  red.emissive_strength = 2.5;
  Material blue;
  blue.name = "blue";
  blue.base_color = {0.0, 0.25, 0.9, 0.5};
  m.materials = {red, blue};
  return m;
}

const Object* find_object(const Model& m, const std::string& name) {
  for (const Object& o : m.objects)
    if (o.name == name) return &o;
  return nullptr;
}

// The triangles of `o` with material `mat`, in order: one glTF primitive.
std::vector<size_t> triangles_with(const Object& o, int32_t mat) {
  std::vector<size_t> out;
  for (size_t t = 0; t < o.triangles.size(); ++t)
    if ((o.materials.empty() ? kNoMaterial : o.materials[t]) == mat) out.push_back(t);
  return out;
}

void expect_same_triangles(const Object& original, const std::vector<size_t>& tris, const Object& read) {
  ASSERT_EQ(read.triangle_count(), tris.size()) << read.name;
  for (size_t i = 0; i < tris.size(); ++i)
    for (int c = 0; c < 3; ++c)
      expect_same_corner(corner(original, tris[i], c), corner(read, i, c),
                         read.name + " triangle " + std::to_string(i) + " corner " + std::to_string(c));
}

struct TextureFiles {
  std::filesystem::path dir;
  GltfTextures paths;
};

// Image files are never decoded by mesh/, so any bytes will do; distinct bytes per file let the
// GLB test tell which image was embedded where.
TextureFiles make_textures(const std::filesystem::path& dir) {
  TextureFiles t;
  t.dir = dir;
  t.paths.base_color = test::write_file(dir / "tex" / "base color.png", "\x89PNG base");
  t.paths.normal = test::write_file(dir / "tex" / "normal.png", "\x89PNG normal");
  t.paths.occlusion = test::write_file(dir / "tex" / "ao.jpg", "\xff\xd8 ao");
  t.paths.emissive = test::write_file(dir / "tex" / "emit.png", "\x89PNG emit");
  return t;
}

// `normal_mapped`: the written textures include a normal map, so the quad (no normals, no
// tangents of its own) is written with vertex normals and MikkTSpace tangents.
void expect_round_trip_geometry(const Model& original, const Model& read, bool normal_mapped = true) {
  ASSERT_EQ(read.objects.size(), 3u);  // the cube splits into one object per material
  EXPECT_EQ(read.triangle_count(), original.triangle_count());
  const Object& cube = original.objects[0];
  const Object* cube0 = find_object(read, "cube.0");
  const Object* cube1 = find_object(read, "cube.1");
  const Object* quad = find_object(read, "quad");
  ASSERT_TRUE(cube0 && cube1 && quad);
  expect_same_triangles(cube, triangles_with(cube, 0), *cube0);
  expect_same_triangles(cube, triangles_with(cube, 1), *cube1);
  Object expected_quad = original.objects[1];
  if (normal_mapped) {
    compute_vertex_normals(expected_quad);
    compute_tangents(expected_quad, 0);
  }
  expect_same_triangles(expected_quad, triangles_with(expected_quad, kNoMaterial), *quad);
  // Corners that agree in every attribute share a vertex: 3 faces x 4 corners per primitive.
  EXPECT_EQ(cube0->positions.size(), 12u);
  EXPECT_EQ(quad->positions.size(), 4u);
  EXPECT_EQ(cube0->transform, cube.transform);
  EXPECT_EQ(cube1->transform, cube.transform);
  EXPECT_TRUE(quad->transform.is_identity());
  EXPECT_FALSE(quad->has_uvs(1));
  EXPECT_EQ(quad->normals.empty(), !normal_mapped);
  EXPECT_EQ(quad->tangents.empty(), !normal_mapped);
  // Material indices survive; the quad had none and gets the written default material.
  ASSERT_EQ(read.materials.size(), 3u);
  EXPECT_EQ(cube0->materials, std::vector<int32_t>(6, 0));
  EXPECT_EQ(cube1->materials, std::vector<int32_t>(6, 1));
  EXPECT_EQ(quad->materials, std::vector<int32_t>(2, 2));
  EXPECT_EQ(read.materials[0].name, "red");
  EXPECT_EQ(read.materials[1].name, "blue");
  // Given base colour and emissive maps replace the factors (see the factor test below).
  EXPECT_EQ(read.materials[1].base_color.y, 1.0);
  EXPECT_DOUBLE_EQ(read.materials[0].emissive_strength, 1.0);
}

TEST(Gltf, GlbRoundTripKeepsCornersTransformsMaterialsAndEmbedsImages) {
  auto dir = test::temp_dir("gltf_glb_round_trip");
  TextureFiles tex = make_textures(dir);
  Model original = two_objects();
  auto path = dir / "out.glb";
  detail::write_gltf(original, path, tex.paths);
  Model read = detail::load_gltf(path);
  expect_round_trip_geometry(original, read);
  for (const Material& m : read.materials) {
    // Embedded images keep their bytes in the model, referenced by index.
    for (const TextureSlot* t : {&m.base_color_texture, &m.normal_texture, &m.occlusion_texture, &m.emissive_texture}) {
      EXPECT_TRUE(t->uri.empty());
      ASSERT_GE(t->embedded, 0);
      ASSERT_LT(size_t(t->embedded), read.images.size());
    }
    EXPECT_EQ(read.images[size_t(m.base_color_texture.embedded)].mime_type, "image/png");
    const std::vector<uint8_t>& base = read.images[size_t(m.base_color_texture.embedded)].bytes;
    EXPECT_EQ(std::string(base.begin(), base.end()), "\x89PNG base");
    EXPECT_EQ(m.emissive.x, 1.0);  // an emissive texture comes with factor 1
    EXPECT_EQ(m.emissive.z, 1.0);
  }
  EXPECT_DOUBLE_EQ(read.materials[0].base_color.x, 1.0);  // a given base colour map holds the colour

  // The images' bytes are in the BIN chunk with a mimeType from the file extension.
  std::string glb = slurp(path);
  ASSERT_GE(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  uint32_t json_len = 0;
  std::memcpy(&json_len, glb.data() + 12, 4);
  json doc = json::parse(glb.substr(20, json_len));
  size_t bin_start = 20 + json_len + 8;
  std::map<std::string, std::string> embedded;  // mimeType + bytes per image name
  for (const json& image : doc["images"]) {
    const json& view = doc["bufferViews"][image["bufferView"].get<size_t>()];
    embedded[image["name"].get<std::string>()] =
        image["mimeType"].get<std::string>() + " " +
        glb.substr(bin_start + view["byteOffset"].get<size_t>(), view["byteLength"].get<size_t>());
  }
  EXPECT_EQ(embedded["base color.png"], "image/png \x89PNG base");
  EXPECT_EQ(embedded["normal.png"], "image/png \x89PNG normal");
  EXPECT_EQ(embedded["ao.jpg"], "image/jpeg \xff\xd8 ao");
  EXPECT_EQ(embedded["emit.png"], "image/png \x89PNG emit");
  EXPECT_EQ(doc["images"].size(), 4u);  // shared by the three materials, embedded once
}

TEST(Gltf, GltfRoundTripWritesBinNextToItAndRelativeImageUris) {
  auto dir = test::temp_dir("gltf_text_round_trip");
  TextureFiles tex = make_textures(dir);
  Model original = two_objects();
  auto path = dir / "scene.gltf";
  detail::write_gltf(original, path, tex.paths);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "scene.bin"));
  json doc = json::parse(slurp(path));
  EXPECT_EQ(doc["buffers"][0]["uri"], "scene.bin");
  EXPECT_EQ(doc["images"][0]["uri"], "tex/base%20color.png");  // URIs are percent-encoded
  // POSITION min/max are required by the spec and bound the written floats.
  const json& pos = doc["accessors"][doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"].get<size_t>()];
  EXPECT_EQ(pos["min"], json({-0.5, -0.5, -0.5}));
  EXPECT_EQ(pos["max"], json({0.5, 0.5, 0.5}));
  // No temporary files are left behind.
  size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);

  Model read = detail::load_gltf(path);
  expect_round_trip_geometry(original, read);
  for (const Material& m : read.materials) {
    EXPECT_EQ(m.base_color_texture.uri, "tex/base color.png");
    EXPECT_EQ(m.normal_texture.uri, "tex/normal.png");
    EXPECT_EQ(m.occlusion_texture.uri, "tex/ao.jpg");
    EXPECT_EQ(m.emissive_texture.uri, "tex/emit.png");
  }
}

TEST(Gltf, MaterialFactorsAndOwnTexturesRoundTripWithoutGltfTextures) {
  auto dir = test::temp_dir("gltf_factors");
  Model original = two_objects();
  original.source = dir / "source.obj";
  original.materials[1].base_color_texture.uri = "maps/blue.png";
  original.materials[1].normal_texture.embedded = 3;  // the model holds no such image: dropped
  original.materials[1].metallic = 0.3;
  original.materials[1].roughness = 0.6;
  auto path = dir / "sub" / "factors.gltf";
  std::filesystem::create_directories(path.parent_path());
  detail::write_gltf(original, path, {});
  Model read = detail::load_gltf(path);
  ASSERT_EQ(read.materials.size(), 3u);
  const Material& red = read.materials[0];
  EXPECT_NEAR(red.base_color.x, 0.8, 1e-12);
  EXPECT_NEAR(red.base_color.z, 0.125, 1e-12);
  EXPECT_NEAR(red.emissive.x, 0.1, 1e-12);
  EXPECT_NEAR(red.emissive.y, 0.2, 1e-12);
  EXPECT_NEAR(red.emissive.z, 0.3, 1e-12);
  EXPECT_DOUBLE_EQ(red.emissive_strength, 2.5);
  EXPECT_TRUE(red.base_color_texture.empty());
  EXPECT_EQ(read.materials[1].base_color.y, 0.25);
  EXPECT_EQ(read.materials[1].base_color.w, 0.5);
  EXPECT_DOUBLE_EQ(read.materials[1].metallic, 0.3);  // the factors as the model holds them
  EXPECT_DOUBLE_EQ(read.materials[1].roughness, 0.6);
  EXPECT_DOUBLE_EQ(read.materials[2].metallic, 0.0);  // kiln's default material is dielectric
  EXPECT_EQ(read.materials[1].base_color_texture.uri, "../maps/blue.png");  // relative to the new file
  EXPECT_TRUE(read.materials[1].normal_texture.empty());
  EXPECT_EQ(read.materials[2].name, "default");
  EXPECT_DOUBLE_EQ(read.materials[2].emissive_strength, 1.0);
}

TEST(Gltf, ModelWithoutMaterialsGetsOneDefaultMaterialWithTheTextures) {
  auto dir = test::temp_dir("gltf_default_material");
  TextureFiles tex = make_textures(dir);
  Model m;
  m.objects = {plain_quad()};
  detail::write_gltf(m, dir / "q.gltf", tex.paths);
  Model read = detail::load_gltf(dir / "q.gltf");
  ASSERT_EQ(read.materials.size(), 1u);
  EXPECT_EQ(read.materials[0].base_color_texture.uri, "tex/base color.png");
  EXPECT_EQ(read.objects[0].materials, std::vector<int32_t>(2, 0));
}

TEST(Gltf, UsesUint32IndicesOnlyBeyond65535Vertices) {
  auto dir = test::temp_dir("gltf_index_width");
  auto index_type = [&](int quads) {
    Model m;
    Object o;
    o.name = "strip";
    for (int i = 0; i <= quads; ++i) {
      o.positions.push_back({double(i), 0, 0});
      o.positions.push_back({double(i), 1, 0});
    }
    for (int i = 0; i < quads; ++i) {
      uint32_t a = uint32_t(2 * i);
      o.triangles.push_back({a, a + 2, a + 3});
      o.triangles.push_back({a, a + 3, a + 1});
    }
    m.objects = {o};
    auto path = dir / ("strip" + std::to_string(quads) + ".glb");
    detail::write_gltf(m, path, {});
    Model read = detail::load_gltf(path);
    EXPECT_EQ(read.triangle_count(), size_t(2 * quads));
    EXPECT_EQ(read.objects[0].corner_position(read.triangle_count() - 1, 1).x, double(quads));
    std::string glb = slurp(path);
    uint32_t len = 0;
    std::memcpy(&len, glb.data() + 12, 4);
    json doc = json::parse(glb.substr(20, len));
    return doc["accessors"][doc["meshes"][0]["primitives"][0]["indices"].get<size_t>()]["componentType"].get<int>();
  };
  EXPECT_EQ(index_type(32766), 5123);  // 65534 vertices: unsigned short
  EXPECT_EQ(index_type(32767), 5125);  // 65536 vertices: unsigned int
}

TEST(Gltf, FarFromOriginKeepsPrecisionThroughTheNodeMatrix) {
  auto dir = test::temp_dir("gltf_far");
  Model m;
  m.objects = {plain_quad()};
  for (Vec3& p : m.objects[0].positions) p += Vec3{1e6 + 0.001, 0, 0};
  detail::write_gltf(m, dir / "far.glb", {});
  Model read = detail::load_gltf(dir / "far.glb");
  const Object& o = read.objects[0];
  for (size_t t = 0; t < o.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      Vec3 world = transform_point(o.transform, o.corner_position(t, c));
      Vec3 expected = m.objects[0].corner_position(t, c);
      EXPECT_NEAR(world.x, expected.x, 1e-6);
      EXPECT_NEAR(world.y, expected.y, 1e-6);
    }
}

// glTF JSON of a .glb (the JSON chunk).
json glb_json(const std::filesystem::path& path) {
  std::string glb = slurp(path);
  uint32_t len = 0;
  std::memcpy(&len, glb.data() + 12, 4);
  return json::parse(glb.substr(20, len));
}

TEST(Gltf, PerMaterialTexturesAttachEachSetToItsMaterial) {
  auto dir = test::temp_dir("gltf_per_material");
  TextureFiles tex = make_textures(dir);
  Model original = two_objects();
  GltfTextures t = tex.paths;  // the default material (index 2) keeps these
  GltfTextures red, blue;
  red.normal = test::write_file(dir / "red" / "normal.png", "\x89PNG red normal");
  red.occlusion = test::write_file(dir / "red" / "ao.png", "\x89PNG red ao");
  blue.base_color = test::write_file(dir / "blue" / "color.png", "\x89PNG blue color");
  blue.uv_set = 1;
  t.per_material = {red, blue};
  detail::write_gltf(original, dir / "sets.gltf", t);
  Model read = detail::load_gltf(dir / "sets.gltf");
  ASSERT_EQ(read.materials.size(), 3u);
  const Material &r = read.materials[0], &b = read.materials[1], &d = read.materials[2];
  EXPECT_EQ(r.normal_texture.uri, "red/normal.png");
  EXPECT_EQ(r.occlusion_texture.uri, "red/ao.png");
  EXPECT_TRUE(r.base_color_texture.empty());  // an entry replaces the whole top-level set
  EXPECT_NEAR(r.base_color.x, 0.8, 1e-12);    // and the factor stays without a base colour map
  EXPECT_EQ(b.base_color_texture.uri, "blue/color.png");
  EXPECT_EQ(b.base_color_texture.uv_set, 1);
  EXPECT_TRUE(b.normal_texture.empty());
  EXPECT_EQ(d.base_color_texture.uri, "tex/base color.png");
  EXPECT_EQ(d.normal_texture.uri, "tex/normal.png");
  EXPECT_DOUBLE_EQ(d.metallic, 0.0);  // the writer's own material is dielectric
  // The cube has its own tangents: written as they are.
  const Object* cube0 = find_object(read, "cube.0");
  ASSERT_TRUE(cube0);
  expect_same_triangles(original.objects[0], triangles_with(original.objects[0], 0), *cube0);
}

TEST(Gltf, OwnEmbeddedImagesSamplersAndTextureTransformsAreCarriedOver) {
  const std::filesystem::path src = test::data_dir() / "blender" / "textured_transform.glb";
  Model m = load_mesh(src);
  ASSERT_EQ(m.images.size(), 1u);
  const TextureSlot& slot = m.materials[0].base_color_texture;
  ASSERT_TRUE(slot.has_transform());
  auto dir = test::temp_dir("gltf_own_textures");
  for (const char* name : {"t.glb", "t.gltf"}) {
    SCOPED_TRACE(name);
    detail::write_gltf(m, dir / name, {});
    Model read = detail::load_gltf(dir / name);
    ASSERT_EQ(read.materials.size(), 1u);
    const TextureSlot& got = read.materials[0].base_color_texture;
    EXPECT_NEAR(got.offset.x, slot.offset.x, 1e-12);
    EXPECT_NEAR(got.offset.y, slot.offset.y, 1e-12);
    EXPECT_NEAR(got.rotation, slot.rotation, 1e-12);
    EXPECT_NEAR(got.scale.x, slot.scale.x, 1e-12);
    EXPECT_EQ(got.wrap_u, TextureWrap::ClampToEdge);
    EXPECT_EQ(got.wrap_v, TextureWrap::ClampToEdge);
    EXPECT_EQ(got.nearest, slot.nearest);
    EXPECT_NEAR(read.materials[0].metallic, m.materials[0].metallic, 1e-12);  // the source's factors
    EXPECT_NEAR(read.materials[0].roughness, m.materials[0].roughness, 1e-12);
    std::vector<uint8_t> bytes;
    if (got.embedded >= 0) {
      bytes = read.images[size_t(got.embedded)].bytes;
    } else {
      // Beside the .gltf, named after the image.
      EXPECT_EQ(got.uri, m.images[0].name + ".png");
      std::string file = slurp(dir / got.uri);
      bytes.assign(file.begin(), file.end());
    }
    EXPECT_EQ(bytes, m.images[0].bytes);
  }
  json doc = json::parse(slurp(dir / "t.gltf"));
  EXPECT_EQ(doc["extensionsUsed"], json({"KHR_texture_transform"}));
  EXPECT_FALSE(doc.contains("extensionsRequired"));
  EXPECT_EQ(doc["samplers"][0]["wrapS"], 33071);
}

TEST(Gltf, EmbeddedImageNamesDoNotTakeTheNamesOfOtherImagesBesideTheGltf) {
  auto dir = test::temp_dir("gltf_image_names");
  Model m;
  m.objects = {plain_quad()};
  m.images.push_back({"normal", "image/png", {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 1}});
  Material mat;
  mat.name = "m";
  mat.base_color_texture.embedded = 0;
  m.materials = {mat};
  m.objects[0].materials.assign(2, 0);
  GltfTextures t;
  t.normal = test::write_file(dir / "normal.png", "\x89PNG baked");
  detail::write_gltf(m, dir / "a.gltf", t);
  Model read = detail::load_gltf(dir / "a.gltf");
  EXPECT_EQ(read.materials[0].base_color_texture.uri, "normal_2.png");
  EXPECT_EQ(read.materials[0].normal_texture.uri, "normal.png");
  EXPECT_EQ(slurp(dir / "normal.png"), "\x89PNG baked");
}

TEST(Gltf, NormalMappedObjectsWithoutTangentsGetMikkTSpaceTangents) {
  auto dir = test::temp_dir("gltf_tangents");
  Model m;
  m.objects = {plain_quad()};  // no normals, no tangents
  GltfTextures t;
  t.normal = test::write_file(dir / "n.png", "\x89PNG n");
  detail::write_gltf(m, dir / "q.glb", t);
  Model read = detail::load_gltf(dir / "q.glb");
  const Object& o = read.objects[0];
  ASSERT_FALSE(o.normals.empty());
  ASSERT_FALSE(o.tangents.empty());
  Object expected = m.objects[0];
  compute_vertex_normals(expected);
  compute_tangents(expected, 0);
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(o.tangents.at(0, c).x, expected.tangents.at(0, c).x, 1e-6);
    EXPECT_NEAR(o.tangents.at(0, c).y, expected.tangents.at(0, c).y, 1e-6);
    EXPECT_EQ(o.tangents.at(0, c).w, expected.tangents.at(0, c).w);
  }
  // Without a normal map, no tangents are made up.
  detail::write_gltf(m, dir / "plain.glb", {});
  EXPECT_TRUE(detail::load_gltf(dir / "plain.glb").objects[0].tangents.empty());
}

TEST(Gltf, LightmapIsWrittenAsMozLightmapOnEveryMaterial) {
  auto dir = test::temp_dir("gltf_lightmap");
  Model m = two_objects();
  GltfTextures t;
  t.lightmap = test::write_file(dir / "lightmap.png", "\x89PNG light");
  t.lightmap_intensity = 2.5;
  detail::write_gltf(m, dir / "lit.glb", t);
  json doc = glb_json(dir / "lit.glb");
  EXPECT_EQ(doc["extensionsUsed"], json({"KHR_materials_emissive_strength", "MOZ_lightmap"}));
  EXPECT_FALSE(doc.contains("extensionsRequired"));
  ASSERT_EQ(doc["materials"].size(), 3u);
  for (const json& mat : doc["materials"]) {
    const json& l = mat["extensions"]["MOZ_lightmap"];
    EXPECT_EQ(l["texCoord"], 1);
    EXPECT_EQ(l["intensity"], 2.5);
    EXPECT_EQ(doc["textures"][l["index"].get<size_t>()]["source"], 0);
  }
  EXPECT_EQ(doc["images"].size(), 1u);
}

// --- the Blender-exported golden bunny ---

TEST(Gltf, ReadsBlenderBunnyWithTangentsAndUvs) {
  Model m = detail::load_gltf(test::data_dir() / "golden" / "bunny_low.glb");
  EXPECT_EQ(m.triangle_count(), 1999u);
  ASSERT_EQ(m.objects.size(), 1u);
  const Object& o = m.objects[0];
  ASSERT_FALSE(o.tangents.empty());
  ASSERT_TRUE(o.has_uvs(0));
  ASSERT_FALSE(o.normals.empty());
  for (const Vec2& uv : o.uvs[0].values) {
    EXPECT_GE(uv.x, 0.0);
    EXPECT_LE(uv.x, 1.0);
    EXPECT_GE(uv.y, 0.0);
    EXPECT_LE(uv.y, 1.0);
  }
  // MikkTSpace gives unit tangents, or zero where a triangle's UVs are degenerate (one vertex).
  size_t zero = 0;
  for (const Vec4& t : o.tangents.values) {
    if (t.xyz() == Vec3{}) ++zero;
    else EXPECT_NEAR(length(t.xyz()), 1.0, 1e-5);
    EXPECT_EQ(std::fabs(t.w), 1.0);
  }
  EXPECT_EQ(zero, 1u);
}

// The OBJ export of the same mesh has v-up UVs; the glb's v-down UVs must match them once
// flipped, corner by corner (triangles matched through their positions: the orders differ).
TEST(Gltf, BunnyUvsMatchTheObjExportPerCorner) {
  Model glb = detail::load_gltf(test::data_dir() / "golden" / "bunny_low.glb");
  Model obj = detail::load_obj(test::data_dir() / "golden" / "bunny_low.obj");
  ASSERT_EQ(glb.objects.size(), 1u);
  ASSERT_EQ(obj.objects.size(), 1u);
  const Object& g = glb.objects[0];
  const Object& o = obj.objects[0];
  ASSERT_EQ(g.triangle_count(), o.triangle_count());
  ASSERT_TRUE(o.has_uvs(0));
  // glb vertex -> OBJ position (the OBJ prints 6 decimals).
  std::vector<uint32_t> to_obj(g.positions.size());
  for (size_t i = 0; i < g.positions.size(); ++i) {
    size_t best = 0;
    double best_d = INFINITY;
    for (size_t j = 0; j < o.positions.size(); ++j) {
      double d = length(g.positions[i] - o.positions[j]);
      if (d < best_d) best_d = d, best = j;
    }
    ASSERT_LT(best_d, 1e-6) << "glb vertex " << i;
    to_obj[i] = uint32_t(best);
  }
  auto key = [](std::array<uint32_t, 3> t) {
    std::sort(t.begin(), t.end());
    return t;
  };
  std::map<std::array<uint32_t, 3>, size_t> obj_triangle;
  for (size_t t = 0; t < o.triangle_count(); ++t) obj_triangle[key(o.triangles[t])] = t;
  size_t compared = 0;
  for (size_t t = 0; t < g.triangle_count(); ++t) {
    std::array<uint32_t, 3> v{to_obj[g.triangles[t][0]], to_obj[g.triangles[t][1]], to_obj[g.triangles[t][2]]};
    auto it = obj_triangle.find(key(v));
    ASSERT_NE(it, obj_triangle.end()) << "glb triangle " << t;
    for (int c = 0; c < 3; ++c)
      for (int oc = 0; oc < 3; ++oc)
        if (o.triangles[it->second][size_t(oc)] == v[size_t(c)]) {
          Vec2 a = g.uvs[0].at(t, c), b = o.uvs[0].at(it->second, oc);
          EXPECT_NEAR(a.x, b.x, 1e-6) << "triangle " << t << " corner " << c;
          EXPECT_NEAR(a.y, b.y, 1e-6) << "triangle " << t << " corner " << c;
          ++compared;
        }
  }
  EXPECT_EQ(compared, 3 * g.triangle_count());
}

// --- malformed input: kiln::Error naming the file, never a crash ---

std::string base64(const std::string& bytes) {
  static const char* kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8 | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

template <class T>
std::string bytes_of(std::initializer_list<T> values) {
  std::string out;
  for (T v : values) out.append(reinterpret_cast<const char*>(&v), sizeof(T));
  return out;
}

// A one-triangle glTF with its buffer inline: 3 float positions then 3 ushort indices.
json triangle_doc() {
  std::string bin = bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0}) + bytes_of<uint16_t>({0, 1, 2, 0});
  return json::parse(R"({
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"name": "tri", "mesh": 0}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [
      {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
      {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                    {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "buffers": [{"byteLength": 44, "uri": "data:application/octet-stream;base64,)" +
                     base64(bin) + R"("}]})");
}

std::filesystem::path write_doc(const std::string& test, const json& doc) {
  return test::write_file(test::temp_dir(test) / (test + ".gltf"), doc.dump());
}

// Loads `path`, expecting kiln::Error whose message names the file and contains `needle`.
void expect_refused(const std::filesystem::path& path, const std::string& needle) {
  try {
    detail::load_gltf(path);
    ADD_FAILURE() << path << " was accepted";
  } catch (const Error& e) {
    std::string msg = e.what();
    EXPECT_NE(msg.find(path.filename().string()), std::string::npos) << msg;
    EXPECT_NE(msg.find(needle), std::string::npos) << "expected '" << needle << "' in: " << msg;
  }
}

TEST(Gltf, HandWrittenTriangleLoads) {
  Model m = detail::load_gltf(write_doc("gltf_ok", triangle_doc()));
  ASSERT_EQ(m.triangle_count(), 1u);
  EXPECT_EQ(m.objects[0].name, "tri");
  EXPECT_EQ(m.objects[0].corner_position(0, 1).x, 1.0);
  EXPECT_EQ(m.objects[0].corner_position(0, 2).y, 1.0);
}

TEST(Gltf, AccessorPastItsBufferViewIsRefused) {
  json doc = triangle_doc();
  doc["accessors"][0]["count"] = 4;  // 48 bytes from a 36-byte view
  expect_refused(write_doc("gltf_past_view", doc), "POSITION accessor 0");
}

TEST(Gltf, BufferViewPastItsBufferIsRefused) {
  json doc = triangle_doc();
  doc["bufferViews"][0]["byteLength"] = 400;
  doc["accessors"][0]["count"] = 30;
  expect_refused(write_doc("gltf_past_buffer", doc), "runs past buffer 0 (44 bytes)");
}

TEST(Gltf, ShortDataUriBufferIsRefused) {
  json doc = triangle_doc();
  doc["buffers"][0]["byteLength"] = 4400;  // the base64 data holds only 44 bytes
  expect_refused(write_doc("gltf_short_buffer", doc), "Failed to decode");
}

TEST(Gltf, IndexOutOfRangeIsRefused) {
  json doc = triangle_doc();
  std::string bin = bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0}) + bytes_of<uint16_t>({0, 1, 7, 0});
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
  expect_refused(write_doc("gltf_bad_index", doc), "index 7 at position 2 out of range (3 vertices)");
}

TEST(Gltf, PositionOfWrongTypeIsRefused) {
  json doc = triangle_doc();
  doc["accessors"][0]["type"] = "VEC2";
  expect_refused(write_doc("gltf_vec2_position", doc), "POSITION accessor 0 is VEC2 of float, expected VEC3 of float");
  doc = triangle_doc();
  doc["accessors"][0]["componentType"] = 5123;  // unsigned short, not normalized
  expect_refused(write_doc("gltf_ushort_position", doc), "is VEC3 of unsigned short");
}

TEST(Gltf, MissingBinFileIsRefused) {
  json doc = triangle_doc();
  doc["buffers"][0]["uri"] = "missing.bin";
  expect_refused(write_doc("gltf_missing_bin", doc), "missing.bin");
}

TEST(Gltf, NanPositionIsRefused) {
  json doc = triangle_doc();
  std::string bin = bytes_of<float>({0, 0, 0, NAN, 0, 0, 0, 1, 0}) + bytes_of<uint16_t>({0, 1, 2, 0});
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);
  expect_refused(write_doc("gltf_nan", doc), "element 1 is not finite");
}

TEST(Gltf, BadReferencesAreRefused) {
  json doc = triangle_doc();
  doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = 9;
  expect_refused(write_doc("gltf_bad_accessor", doc), "POSITION accessor 9 out of range");
  doc = triangle_doc();
  doc["nodes"][0]["children"] = {0};  // a cycle
  expect_refused(write_doc("gltf_cycle", doc), "node 0 appears twice");
  doc = triangle_doc();
  doc["meshes"][0]["primitives"][0]["material"] = 3;
  expect_refused(write_doc("gltf_bad_material", doc), "material 3 out of range");
}

TEST(Gltf, TruncatedGlbIsRefused) {
  auto dir = test::temp_dir("gltf_truncated");
  detail::write_gltf(two_objects(), dir / "whole.glb", {});
  std::string glb = slurp(dir / "whole.glb");
  for (size_t keep : {glb.size() - 8, glb.size() / 2, size_t(30), size_t(10)}) {
    auto path = test::write_file(dir / ("cut" + std::to_string(keep) + ".glb"), glb.substr(0, keep));
    expect_refused(path, "invalid glTF binary");
  }
}

TEST(Gltf, NotJsonIsRefused) {
  auto dir = test::temp_dir("gltf_not_json");
  expect_refused(test::write_file(dir / "text.gltf", "hello, this is not JSON"), "invalid glTF");
  expect_refused(test::write_file(dir / "empty.gltf", ""), "empty file");
  expect_refused(test::write_file(dir / "array.gltf", "[1, 2, 3]"), "invalid glTF");
}

// --- the less common encodings a reader must accept ---

TEST(Gltf, ReadsStripsFansUbyteIndicesNormalizedAttributesAndSparse) {
  // 4 float positions, ubyte indices, normalized ushort UVs, normalized ubyte VEC3 colors, and a
  // sparse accessor moving vertex 3 of a zero-based copy of the positions.
  std::string pos = bytes_of<float>({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0});
  std::string idx = bytes_of<uint8_t>({0, 1, 2, 3});
  std::string uv = bytes_of<uint16_t>({0, 0, 65535, 0, 0, 65535, 65535, 65535});
  std::string col = bytes_of<uint8_t>({255, 0, 0, 0, 0, 255, 0, 0, 0, 0, 255, 0, 255, 255, 255, 0});
  std::string sparse_idx = bytes_of<uint16_t>({3, 0});
  std::string sparse_val = bytes_of<float>({2, 2, 0});
  std::string bin = pos + idx + uv + col + sparse_idx + sparse_val;
  size_t o_idx = 48, o_uv = 52, o_col = 68, o_si = 84, o_sv = 88;
  json doc = {
      {"asset", {{"version", "2.0"}}},
      {"nodes", {{{"mesh", 0}, {"translation", {0, 0, 5}}}}},  // no scene: the root nodes
      {"meshes",
       {{{"name", "m"},
         {"primitives",
          {{{"attributes", {{"POSITION", 0}, {"TEXCOORD_0", 2}, {"COLOR_0", 3}}}, {"indices", 1}, {"mode", 5}},
           {{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 6}},
           {{"attributes", {{"POSITION", 4}}}, {"mode", 4}},
           {{"attributes", {{"POSITION", 0}}}, {"mode", 1}},
           {{"attributes", {{"POSITION", 0}}}, {"indices", 5}, {"mode", 5}}}}}}},  // 2 indices: no triangle
      {"accessors",
       {{{"bufferView", 0}, {"componentType", 5126}, {"count", 4}, {"type", "VEC3"}},
        {{"bufferView", 1}, {"componentType", 5121}, {"count", 4}, {"type", "SCALAR"}},
        {{"bufferView", 2}, {"componentType", 5123}, {"normalized", true}, {"count", 4}, {"type", "VEC2"}},
        {{"bufferView", 3}, {"componentType", 5121}, {"normalized", true}, {"count", 4}, {"type", "VEC3"}},
        {{"componentType", 5126},
         {"count", 3},
         {"type", "VEC3"},
         {"sparse",
          {{"count", 1},
           {"indices", {{"bufferView", 4}, {"componentType", 5123}}},
           {"values", {{"bufferView", 5}}}}}},
        {{"bufferView", 1}, {"componentType", 5121}, {"count", 2}, {"type", "SCALAR"}}}},
      {"bufferViews",
       {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
        {{"buffer", 0}, {"byteOffset", o_idx}, {"byteLength", 4}},
        {{"buffer", 0}, {"byteOffset", o_uv}, {"byteLength", 16}},
        {{"buffer", 0}, {"byteOffset", o_col}, {"byteLength", 16}, {"byteStride", 4}},
        {{"buffer", 0}, {"byteOffset", o_si}, {"byteLength", 2}},
        {{"buffer", 0}, {"byteOffset", o_sv}, {"byteLength", 12}}}},
      {"buffers", {{{"byteLength", bin.size()}, {"uri", "data:application/octet-stream;base64," + base64(bin)}}}}};
  // Sparse indices must address the accessor's 3 elements: fix the index to 2.
  sparse_idx = bytes_of<uint16_t>({2, 0});
  bin = pos + idx + uv + col + sparse_idx + sparse_val;
  doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64(bin);

  Model m = detail::load_gltf(write_doc("gltf_encodings", doc));
  ASSERT_EQ(m.objects.size(), 3u);  // the LINES and the empty strip are skipped, with warnings
  ASSERT_EQ(m.warnings.size(), 2u);
  EXPECT_NE(m.warnings[0].find("1 primitives without triangles skipped"), std::string::npos) << m.warnings[0];
  EXPECT_NE(m.warnings[1].find("1 point/line primitives skipped"), std::string::npos) << m.warnings[1];
  const Object& strip = m.objects[0];
  EXPECT_EQ(strip.name, "m.0");
  ASSERT_EQ(strip.triangle_count(), 2u);
  // Strip 0 1 2 3 -> (0 1 2), (1 3 2): the second keeps the winding of the first.
  EXPECT_EQ(strip.triangles[0], (std::array<uint32_t, 3>{0, 1, 2}));
  EXPECT_EQ(strip.triangles[1], (std::array<uint32_t, 3>{1, 3, 2}));
  EXPECT_EQ(strip.transform(2, 3), 5.0);
  // Normalized ushort UVs, v flipped: glTF (1, 1) (vertex 3) is kiln (1, 0).
  EXPECT_EQ(strip.uvs[0].at(1, 1).x, 1.0);
  EXPECT_EQ(strip.uvs[0].at(1, 1).y, 0.0);
  EXPECT_EQ(strip.uvs[0].at(0, 0).y, 1.0);
  // Strided VEC3 ubyte colors get alpha 1.
  EXPECT_EQ(strip.colors.at(0, 1).y, 1.0);
  EXPECT_EQ(strip.colors.at(0, 1).x, 0.0);
  EXPECT_EQ(strip.colors.at(0, 1).w, 1.0);
  const Object& fan = m.objects[1];
  ASSERT_EQ(fan.triangle_count(), 2u);  // fan 0 1 2 3 -> (1 2 0), (2 3 0)
  EXPECT_EQ(fan.triangles[1], (std::array<uint32_t, 3>{2, 3, 0}));
  const Object& sparse = m.objects[2];
  ASSERT_EQ(sparse.triangle_count(), 1u);
  EXPECT_EQ(sparse.positions[0].x, 0.0);  // no bufferView: zeros ...
  EXPECT_EQ(sparse.positions[2].x, 2.0);  // ... except the sparse substitution
  EXPECT_EQ(sparse.positions[2].y, 2.0);
}

}  // namespace
}  // namespace kiln
