// The glTF assets `kiln bake --out-gltf` writes (issue 14, outputs): read back by kiln with the
// maps, UV sets and tangents attached; the tangent-space normal map decoded with the written
// TANGENT reproduces the baked object-space normals; --pack-orm; light bakes with MOZ_lightmap;
// and every file through the Khronos glTF validator (when node and the gltf-validator package
// are installed: scripts/install-deps.sh puts them in /opt/kiln-tools).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>

#include "kiln/mesh/io.h"
#include "kiln/mesh/tangents.h"
#include "kiln/pipeline/pipeline.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"
#include "test_support.h"

namespace kiln {
namespace {

using json = nlohmann::json;

const std::filesystem::path kBlender = test::data_dir() / "blender";
std::string q(const std::filesystem::path& p) { return test::shell_quote(p); }

std::string bytes_of(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// The JSON of a .gltf, or the JSON chunk of a .glb.
json gltf_json(const std::filesystem::path& p) {
  std::string s = bytes_of(p);
  if (p.extension() != ".glb") return json::parse(s);
  uint32_t len = 0;
  std::memcpy(&len, s.data() + 12, 4);
  return json::parse(s.substr(20, len));
}

Vec3 decode(const float* px) { return normalize(Vec3{2.0 * px[0] - 1, 2.0 * px[1] - 1, 2.0 * px[2] - 1}); }
double angle_deg(Vec3 a, Vec3 b) { return std::acos(std::clamp(dot(a, b), -1.0, 1.0)) * 180 / M_PI; }

// --- the Khronos validator ---

struct Validator {
  std::filesystem::path script, modules;
};

// node in PATH and the gltf-validator package in $KILN_GLTF_VALIDATOR (a node_modules
// directory), /opt/kiln-tools/node_modules (scripts/install-deps.sh) or a global node_modules.
std::optional<Validator> find_validator() {
  if (std::system("command -v node >/dev/null 2>&1") != 0) return std::nullopt;
  std::vector<std::filesystem::path> dirs;
  if (const char* env = std::getenv("KILN_GLTF_VALIDATOR")) dirs.push_back(env);
  for (const char* d : {"/opt/kiln-tools/node_modules", "/usr/local/lib/node_modules", "/usr/lib/node_modules"})
    dirs.push_back(d);
  for (const std::filesystem::path& d : dirs) {
    for (const std::filesystem::path& m : {d, d / "node_modules"})
      if (std::filesystem::exists(m / "gltf-validator" / "package.json"))
        return Validator{test::data_dir().parent_path() / "tools" / "validate_gltf.js", m};
    if (d.filename() == "gltf-validator" && std::filesystem::exists(d / "package.json"))
      return Validator{test::data_dir().parent_path() / "tools" / "validate_gltf.js", d.parent_path()};
  }
  return std::nullopt;
}

#define REQUIRE_VALIDATOR(v)                                                                                   \
  const std::optional<Validator> v = find_validator();                                                         \
  if (!v)                                                                                                      \
  GTEST_SKIP() << "the Khronos glTF validator is not installed: run scripts/install-deps.sh (node, npm and "    \
                  "gltf-validator in /opt/kiln-tools), or npm install gltf-validator and set "                  \
                  "KILN_GLTF_VALIDATOR to that node_modules directory"

// The validator's report of `file` (report.issues: numErrors, numWarnings, messages).
json validate(const Validator& v, const std::filesystem::path& file) {
  const std::string cmd = "node " + q(v.script) + " " + q(file) + " " + q(v.modules) + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  EXPECT_TRUE(p);
  if (!p) return {};
  std::string out;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int status = pclose(p);
  EXPECT_EQ(status, 0) << out;
  try {
    return json::parse(out);
  } catch (const std::exception& e) {
    ADD_FAILURE() << "validator output is not JSON: " << out;
    return {};
  }
}

std::string messages(const json& report) {
  std::string out;
  for (const json& m : report["issues"]["messages"])
    out += "  " + m.value("code", std::string()) + " " + m.value("pointer", std::string()) + ": " +
           m.value("message", std::string()) + "\n";
  return out;
}

void expect_valid(const Validator& v, const std::filesystem::path& file, bool no_warnings) {
  SCOPED_TRACE(file.string());
  const json r = validate(v, file);
  ASSERT_TRUE(r.contains("issues")) << r.dump();
  EXPECT_EQ(r["issues"]["numErrors"], 0) << messages(r);
  if (no_warnings) {
    EXPECT_EQ(r["issues"]["numWarnings"], 0) << messages(r);
  }
}

// --- geometry bakes ---

// Blender's rock, flat shaded (face normals, no tangents): against the smooth rock_high its
// normal map is far from flat, so its decode depends on the tangent frame. With
// `own_tangents`, the low carries tangents of its own (MikkTSpace turned 30 degrees about the
// normal, so that no default frame gives them): the bake and the written file must use those.
std::filesystem::path faceted_rock(const std::filesystem::path& dir, bool own_tangents) {
  Model m = load_mesh(kBlender / "rock_low.glb");
  for (Object& o : m.objects) {
    o.normals.values.clear();
    o.normals.index.clear();
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      const Vec3 a = o.corner_position(t, 0);
      o.normals.values.push_back(normalize(cross(o.corner_position(t, 1) - a, o.corner_position(t, 2) - a)));
      for (int c = 0; c < 3; ++c) o.normals.index.push_back(uint32_t(t));
    }
    o.tangents = {};
    if (own_tangents) {
      compute_tangents(o, 0);
      const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
      std::vector<Vec4> turned;
      for (size_t k = 0; k < o.tangents.index.size(); ++k) {
        const Vec4 t = o.tangents.values[o.tangents.index[k]];
        const Vec3 n = o.normals.values[o.normals.index[k]];
        const Vec3 r = normalize(t.xyz() * c + cross(n, t.xyz()) * s);
        turned.push_back({r.x, r.y, r.z, t.w});
        o.tangents.index[k] = uint32_t(k);
      }
      o.tangents.values = std::move(turned);
    }
  }
  const std::filesystem::path p = dir / (own_tangents ? "rock_faceted_tangents.glb" : "rock_faceted.glb");
  save_gltf(m, p);
  return p;
}

// Decodes `normal.png` with the tangent frame of the read-back `asset` at every fully covered
// texel and compares it with `normal-object.png`: the mean and max angle in degrees.
std::pair<double, double> decode_error(const Model& asset, const std::filesystem::path& dir, int size) {
  const Image nt = read_image(dir / "normal.png"), no = read_image(dir / "normal-object.png");
  const Image coverage = read_image(dir / "coverage.exr");
  RasterOptions ro;
  ro.width = ro.height = size;
  const GBuffer g = rasterize(asset, ro);
  double sum = 0, worst = 0;
  size_t n = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered() || coverage.at(x, y)[0] < 1) continue;
      const Object& o = asset.objects[s.object];
      const double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
      auto lerp = [&](Vec3 a, Vec3 b, Vec3 c) { return a * b0 + b * b1 + c * b2; };
      const Vec4 &t0 = o.tangents.at(s.triangle, 0), &t1 = o.tangents.at(s.triangle, 1), &t2 = o.tangents.at(s.triangle, 2);
      const Vec3 T = lerp(t0.xyz(), t1.xyz(), t2.xyz());
      const Vec3 N = lerp(o.normals.at(s.triangle, 0), o.normals.at(s.triangle, 1), o.normals.at(s.triangle, 2));
      const double w = (t0.w * b0 + t1.w * b1 + t2.w * b2) < 0 ? -1.0 : 1.0;
      const Vec3 B = cross(N, T) * w;
      const Vec3 x_t = decode(nt.at(x, y));
      const Vec3 got = normalize(T * x_t.x + B * x_t.y + N * x_t.z);
      const double a = angle_deg(got, decode(no.at(x, y)));
      sum += a, worst = std::max(worst, a), ++n;
    }
  EXPECT_GT(n, size_t(size) * size / 3);
  return {n ? sum / n : 1e9, worst};
}

class GltfRoundTrip : public ::testing::TestWithParam<bool> {};

TEST_P(GltfRoundTrip, TheWrittenTangentsDecodeTheNormalMapToTheBakedObjectNormals) {
  const bool own_tangents = GetParam();
  auto dir = test::temp_dir(own_tangents ? "gltf_round_trip_own" : "gltf_round_trip");
  const std::filesystem::path low = faceted_rock(dir, own_tangents);
  const int size = 128;
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(kBlender / "rock_high.glb") +
                          " --maps normal,normal-object,ao,texture,coverage --size " + std::to_string(size) +
                          " --samples 4 --out " + q(dir / "out") + " --out-gltf " + q(dir / "out" / "rock.glb") +
                          " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Model in = load_mesh(low);
  const Model asset = load_mesh(dir / "out" / "rock.glb");

  // The maps attached: normal, occlusion, and the high's base colour (texture) as base colour.
  ASSERT_EQ(asset.materials.size(), 1u);
  const Material& m = asset.materials[0];
  for (const TextureSlot* s : {&m.normal_texture, &m.occlusion_texture, &m.base_color_texture}) {
    ASSERT_GE(s->embedded, 0);
    EXPECT_EQ(s->uv_set, 0);
  }
  EXPECT_EQ(asset.images[size_t(m.normal_texture.embedded)].bytes.size(),
            bytes_of(dir / "out" / "normal.png").size());
  const std::vector<uint8_t>& color = asset.images[size_t(m.base_color_texture.embedded)].bytes;
  EXPECT_EQ(std::string(color.begin(), color.end()), bytes_of(dir / "out" / "texture.png"));

  // The same triangles, UVs and (with own tangents) the low's tangents, corner by corner.
  ASSERT_EQ(asset.objects.size(), in.objects.size());
  const Object &a = asset.objects[0], &b = in.objects[0];
  ASSERT_EQ(a.triangle_count(), b.triangle_count());
  ASSERT_FALSE(a.tangents.empty());
  for (size_t t = 0; t < a.triangle_count(); ++t)
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(length(a.uvs[0].at(t, c) - b.uvs[0].at(t, c)), 0, 1e-6);
      EXPECT_NEAR(length(a.corner_position(t, c) - b.corner_position(t, c)), 0, 1e-6);
      if (own_tangents) {
        EXPECT_NEAR(length(a.tangents.at(t, c).xyz() - b.tangents.at(t, c).xyz()), 0, 1e-6);
        EXPECT_EQ(a.tangents.at(t, c).w, b.tangents.at(t, c).w);
      }
    }

  const auto [mean, worst] = decode_error(asset, dir / "out", size);
  std::printf("decoded with the written TANGENT: mean %.4f deg, max %.4f deg from normal-object\n", mean, worst);
  EXPECT_LT(mean, 0.1);
  EXPECT_LT(worst, 1.0);
  // The frame matters: the low's own tangents decoded as if they were MikkTSpace's are far off.
  if (own_tangents) {
    Model other = asset;
    for (Object& o : other.objects) {
      o.tangents = {};
      compute_tangents(o, 0);
    }
    EXPECT_GT(decode_error(other, dir / "out", size).first, 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Tangents, GltfRoundTrip, ::testing::Values(false, true),
                         [](const auto& info) { return info.param ? "OwnTangents" : "MikkTSpace"; });

TEST(GltfOutputs, TheSourcesEmbeddedBaseColorIsEmbeddedAgainOrWrittenBesideTheGltf) {
  auto dir = test::temp_dir("gltf_source_base_color");
  // rock_high is the low here: its material has the embedded rock_albedo image.
  for (const char* name : {"rock.glb", "rock.gltf"}) {
    SCOPED_TRACE(name);
    auto r = test::run_kiln("bake --low " + q(kBlender / "rock_high.glb") + " --high " + q(kBlender / "rock_low.glb") +
                            " --maps normal,ao --size 64 --samples 4 --out " + q(dir / "out") + " --out-gltf " +
                            q(dir / "out" / name) + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const Model asset = load_mesh(dir / "out" / name);
    ASSERT_EQ(asset.materials.size(), 1u);
    const Material& m = asset.materials[0];
    EXPECT_NEAR(m.roughness, 0.8, 1e-6);  // the source's factors, not kiln's
    EXPECT_EQ(m.metallic, 0.0);
    std::string albedo;
    if (m.base_color_texture.embedded >= 0) {
      const auto& bytes = asset.images[size_t(m.base_color_texture.embedded)].bytes;
      albedo.assign(bytes.begin(), bytes.end());
    } else {
      EXPECT_EQ(m.base_color_texture.uri, "rock_albedo.png");
      albedo = bytes_of(dir / "out" / m.base_color_texture.uri);
    }
    EXPECT_EQ(albedo, bytes_of(kBlender / "rock_albedo.png"));
    EXPECT_FALSE(m.normal_texture.empty());
    EXPECT_FALSE(m.occlusion_texture.empty());
  }
}

TEST(GltfOutputs, PackOrmHoldsAoAndTheLowsRoughnessAndMetallic) {
  auto dir = test::temp_dir("gltf_pack_orm");
  Model low = load_mesh(kBlender / "rock_low.glb");
  ASSERT_EQ(low.materials.size(), 1u);
  low.materials[0].roughness = 0.5;
  low.materials[0].metallic = 0.75;
  // A metallicRoughness texture of the map's size in the baked UV set: G and B times the factors.
  const int size = 64;
  Image mr(size, size, 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) mr.at(x, y)[1] = float(x) / (size - 1), mr.at(x, y)[2] = float(y) / (size - 1);
  ImageWriteOptions wo;
  wo.type = PixelType::UInt16;
  write_image(mr, dir / "mr.png", wo);
  low.materials[0].metallic_roughness_texture.uri = (dir / "mr.png").string();
  save_gltf(low, dir / "low.glb");

  auto r = test::run_kiln("bake --low " + q(dir / "low.glb") + " --maps ao,coverage --size " + std::to_string(size) +
                          " --samples 4 --pack-orm --out " + q(dir / "out") + " --out-gltf " +
                          q(dir / "out" / "orm.glb") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image orm = read_image(dir / "out" / "orm.png"), ao = read_image(dir / "out" / "ao.png");
  const Image coverage = read_image(dir / "out" / "coverage.exr");
  ASSERT_EQ(orm.channels, 3);
  size_t n = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      if (coverage.at(x, y)[0] < 1) continue;
      ++n;
      EXPECT_NEAR(orm.at(x, y)[0], ao.at(x, y)[0], 1e-4);
      EXPECT_NEAR(orm.at(x, y)[1], 0.5 * mr.at(x, y)[1], 1e-4);
      EXPECT_NEAR(orm.at(x, y)[2], 0.75 * mr.at(x, y)[2], 1e-4);
    }
  EXPECT_GT(n, 500u);
  // One image, both slots, factors 1.
  const json doc = gltf_json(dir / "out" / "orm.glb");
  const json& mat = doc["materials"][0];
  EXPECT_EQ(mat["occlusionTexture"]["index"], mat["pbrMetallicRoughness"]["metallicRoughnessTexture"]["index"]);
  EXPECT_EQ(mat["pbrMetallicRoughness"]["metallicFactor"], 1.0);
  EXPECT_EQ(mat["pbrMetallicRoughness"]["roughnessFactor"], 1.0);

  // Without the texture: the factors.
  low.materials[0].metallic_roughness_texture = {};
  save_gltf(low, dir / "plain.glb");
  r = test::run_kiln("bake --low " + q(dir / "plain.glb") + " --maps ao,coverage --size 32 --samples 4 --pack-orm --out " +
                     q(dir / "plain") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image plain = read_image(dir / "plain" / "orm.png"), plain_coverage = read_image(dir / "plain" / "coverage.exr");
  n = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x)
      if (plain_coverage.at(x, y)[0] > 0) {
        ++n;
        EXPECT_NEAR(plain.at(x, y)[1], 0.5, 1e-4);
        EXPECT_NEAR(plain.at(x, y)[2], 0.75, 1e-4);
      }
  EXPECT_GT(n, 100u);
}

TEST(GltfOutputs, PackOrmWithoutAoOrOnALightBakeIsAUsageError) {
  auto dir = test::temp_dir("gltf_pack_orm_usage");
  auto r = test::run_kiln("bake --low " + q(kBlender / "rock_low.glb") + " --maps normal-object --pack-orm --out " +
                          q(dir / "a"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--pack-orm"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "a"));
  r = test::run_kiln("bake --scene " + q(kBlender / "crate_scene.glb") + " --maps irradiance --pack-orm --out " +
                     q(dir / "b"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--pack-orm"), std::string::npos) << r.err;
}

// --- light bakes ---

TEST(GltfOutputs, LightBakeWritesTheReceiversWithMozLightmap) {
  auto dir = test::temp_dir("gltf_light");
  auto r = test::run_kiln("bake --scene " + q(kBlender / "crate_scene.glb") +
                          " --maps irradiance,lightmap --size 64 --samples 8 --out " + q(dir / "out") + " --out-gltf " +
                          q(dir / "out" / "lit.glb") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json doc = gltf_json(dir / "out" / "lit.glb");
  EXPECT_NE(std::find(doc["extensionsUsed"].begin(), doc["extensionsUsed"].end(), "MOZ_lightmap"),
            doc["extensionsUsed"].end());
  EXPECT_FALSE(doc.contains("extensionsRequired"));
  ASSERT_EQ(doc["materials"].size(), 2u);  // ground_grey, crate (with its embedded texture)
  double intensity = 0;
  for (const json& m : doc["materials"]) {
    const json& l = m["extensions"]["MOZ_lightmap"];
    EXPECT_EQ(l["texCoord"], 1);
    intensity = l["intensity"].get<double>();
    EXPECT_GT(intensity, 0);
  }
  for (const json& mesh : doc["meshes"]) EXPECT_TRUE(mesh["primitives"][0]["attributes"].contains("TEXCOORD_1"));

  // The PNG times the intensity is irradiance / pi (8-bit sRGB: within a few percent of the peak).
  const Image png = read_image(dir / "out" / "irradiance.gltf.png");
  const Image e = read_image(dir / "out" / "irradiance.exr");
  float peak = 0;
  double worst = 0;
  for (size_t i = 0; i < png.pixels.size(); ++i) {
    peak = std::max(peak, png.pixels[i]);
    worst = std::max(worst, std::abs(png.pixels[i] * intensity - e.pixels[i / 3 * size_t(e.channels) + i % 3] / M_PI));
  }
  EXPECT_NEAR(peak, 1.0, 1e-6);
  EXPECT_LT(worst, 0.01 * intensity);

  // Read back: the receivers, their UV set 1, the crate's texture still embedded.
  const Model asset = load_mesh(dir / "out" / "lit.glb");
  ASSERT_EQ(asset.objects.size(), 2u);
  for (const Object& o : asset.objects) EXPECT_TRUE(o.has_uvs(1)) << o.name;
  size_t textured = 0;
  for (const Material& m : asset.materials) textured += m.base_color_texture.embedded >= 0;
  EXPECT_EQ(textured, 1u);
}

// --- the Khronos validator on every kind of file ---

TEST(GltfOutputs, EveryWrittenAssetPassesTheKhronosValidator) {
  REQUIRE_VALIDATOR(v);
  auto dir = test::temp_dir("gltf_validator");
  const std::string geometry = "bake --low " + q(kBlender / "rock_high.glb") + " --high " + q(kBlender / "rock_low.glb") +
                               " --maps normal,ao --size 64 --samples 4 --quiet";
  // normal + ao + the source's embedded base colour, as .glb and as .gltf with its images beside.
  for (const char* name : {"rock.glb", "rock.gltf"}) {
    auto r = test::run_kiln(geometry + " --out " + q(dir / "g") + " --out-gltf " + q(dir / "g" / name));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    expect_valid(*v, dir / "g" / name, true);
  }
  // --pack-orm, and the low from an .obj (no materials: kiln's own) with a baked base colour.
  auto r = test::run_kiln(geometry + " --pack-orm --out " + q(dir / "orm") + " --out-gltf " + q(dir / "orm" / "orm.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_valid(*v, dir / "orm" / "orm.glb", true);
  r = test::run_kiln("bake --low " + q(kBlender / "rock_low.glb") + " --high " + q(kBlender / "rock_high.glb") +
                     " --maps normal,ao,base-color,roughness,metallic --size 64 --samples 4 --pack-orm --out " +
                     q(dir / "transfer") + " --out-gltf " + q(dir / "transfer" / "t.gltf") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_valid(*v, dir / "transfer" / "t.gltf", true);
  // The source's sampler and KHR_texture_transform carried over.
  r = test::run_kiln("bake --low " + q(kBlender / "textured_transform.glb") + " --maps ao --size 32 --samples 4 --out " +
                     q(dir / "tt") + " --out-gltf " + q(dir / "tt" / "tt.glb") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_valid(*v, dir / "tt" / "tt.glb", true);
  EXPECT_EQ(gltf_json(dir / "tt" / "tt.glb")["extensionsUsed"], json({"KHR_texture_transform"}));
  // A light bake with MOZ_lightmap (the validator does not know the extension: an info, not a warning).
  r = test::run_kiln("bake --scene " + q(kBlender / "crate_scene.glb") + " --maps irradiance --size 64 --samples 4 --out " +
                     q(dir / "light") + " --out-gltf " + q(dir / "light" / "lit.glb") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_valid(*v, dir / "light" / "lit.glb", false);
  r = test::run_kiln("bake --scene " + q(kBlender / "crate_scene.glb") +
                     " --maps irradiance --per-object --size 32 --samples 4 --out " + q(dir / "light2") +
                     " --out-gltf " + q(dir / "light2" / "lit.gltf") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_valid(*v, dir / "light2" / "lit.gltf", false);
}

}  // namespace
}  // namespace kiln
