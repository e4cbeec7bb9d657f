// Material transfer from assets another tool wrote: Blender 3.4's glTF exporter embeds every
// image in the .glb (tests/data/blender, rebuilt by scripts/blender/make_test_assets.py).
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/bake.h"
#include "kiln/bake/scene.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "kiln/raster/sample.h"
#include "kiln/raster/texture.h"
#include "test_support.h"

namespace kiln {
namespace {

std::filesystem::path blender(const char* name) { return test::data_dir() / "blender" / name; }

const BakedMap& map_named(const BakeResult& r, const std::string& name) {
  for (const BakedMap& m : r.maps)
    if (m.name == name) return m;
  throw Error("no map " + name);
}

BakeSettings transfer_settings(const Model& high, std::vector<MapKind> maps, int size) {
  BakeSettings s;
  s.maps = std::move(maps);
  s.width = s.height = size;
  s.padding = 0;
  s.high = &high;
  return s;
}

// The pair is one surface with one UV layout, so every covered texel centre hits the high where
// its own UV is the texel centre: bilinear lookup there returns the embedded texel exactly.
TEST(MaterialTransfer, BlenderRockPairReproducesTheEmbeddedImageTexelForTexel) {
  const Model low = load_mesh(blender("rock_low.glb")), high = load_mesh(blender("rock_high.glb"));
  ASSERT_EQ(high.images.size(), 1u);
  const Image albedo = read_image(blender("rock_albedo.png"));
  const BakeResult r =
      bake(low, transfer_settings(high, {MapKind::Coverage, MapKind::Texture, MapKind::BaseColor}, albedo.width));
  const Image& cov = map_named(r, "coverage").image;
  const Image& tex = map_named(r, "texture").image;
  const Image& base = map_named(r, "base-color").image;
  ASSERT_EQ(tex.channels, 3);
  ASSERT_EQ(base.channels, 4);
  size_t covered = 0;
  double worst = 0;
  for (int y = 0; y < albedo.height; ++y)
    for (int x = 0; x < albedo.width; ++x) {
      if (cov.at(x, y)[0] <= 0) continue;
      ++covered;
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, double(std::fabs(tex.at(x, y)[c] - albedo.at(x, y)[c])));
        worst = std::max(worst, double(std::fabs(base.at(x, y)[c] - albedo.at(x, y)[c])));  // factor 1
      }
      EXPECT_EQ(base.at(x, y)[3], 1.0f);
    }
  EXPECT_GT(covered, size_t(albedo.width * albedo.height / 3));
  EXPECT_LT(worst, 1e-5);  // float rounding of the hit's barycentrics; one 8-bit step is >= 3e-4
}

TEST(MaterialTransfer, RoughnessAndMetallicAreTheHighsFactorsWithoutATexture) {
  const Model low = load_mesh(blender("rock_low.glb")), high = load_mesh(blender("rock_high.glb"));
  const BakeResult r =
      bake(low, transfer_settings(high, {MapKind::Coverage, MapKind::Roughness, MapKind::Metallic, MapKind::Emissive}, 32));
  const Image& cov = map_named(r, "coverage").image;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      if (cov.at(x, y)[0] <= 0) continue;
      ASSERT_NEAR(map_named(r, "roughness").image.at(x, y)[0], 0.8, 1e-6);  // Blender's 0.8, as exported
      ASSERT_EQ(map_named(r, "metallic").image.at(x, y)[0], 0.0f);
      ASSERT_EQ(map_named(r, "emissive").image.at(x, y)[0], 0.0f);
    }
}

// Blender's Mapping node became KHR_texture_transform (rotation 30°, scale 2, an offset) with a
// clamping sampler: a self-bake of the plane reads the image where the spec's matrix says.
TEST(MaterialTransfer, TextureTransformAndClampSamplerOfABlenderExportAreApplied) {
  const Model plane = load_mesh(blender("textured_transform.glb"));
  const Material& m = plane.materials.at(0);
  ASSERT_TRUE(m.base_color_texture.has_transform());
  ASSERT_EQ(m.base_color_texture.wrap_u, TextureWrap::ClampToEdge);
  const Image img = read_texture(plane, m, m.base_color_texture, "baseColor");
  const int n = 32;
  const BakeResult r = bake(plane, transfer_settings(plane, {MapKind::Coverage, MapKind::BaseColor}, n));
  const Image& cov = map_named(r, "coverage").image;
  const Image& base = map_named(r, "base-color").image;
  const TextureSlot& t = m.base_color_texture;
  size_t checked = 0, differs_untransformed = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      if (cov.at(x, y)[0] <= 0) continue;
      // The texel centre in kiln's UV, then the extension's T R S written out in glTF's v-down space.
      const double u = (x + 0.5) / n, v = 1 - (1 - (y + 0.5) / n);
      const double su = t.scale.x * u, sv = t.scale.y * v;
      const double c = std::cos(t.rotation), s = std::sin(t.rotation);
      const Vec2 at{t.offset.x + c * su + s * sv, 1 - (t.offset.y - s * su + c * sv)};
      float expected[4], plain[4];
      sample_bilinear(img, at, Wrap::Clamp, Wrap::Clamp, expected);
      sample_bilinear(img, {u, 1 - v}, Wrap::Clamp, Wrap::Clamp, plain);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(base.at(x, y)[k], expected[k], 1e-5) << x << "," << y;
      differs_untransformed += std::fabs(plain[0] - expected[0]) > 0.1f;
      ++checked;
    }
  EXPECT_EQ(checked, size_t(n * n));
  EXPECT_GT(differs_untransformed, size_t(n * n / 4));  // the transform matters on this image
}

TEST(MaterialTransfer, AMissingTextureStopsTheBakeNamingMaterialAndImage) {
  Model low = test::unit_square(2, 1), high = low;
  high.source = test::temp_dir("missing_texture") / "high.gltf";
  Material m;
  m.name = "painted";
  m.base_color_texture.uri = "gone.png";
  high.materials.push_back(m);
  high.objects[0].materials.assign(high.objects[0].triangle_count(), 0);
  for (MapKind k : {MapKind::Texture, MapKind::BaseColor}) {
    try {
      bake(low, transfer_settings(high, {k}, 8));
      FAIL() << "baked without its texture";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("material 'painted': baseColor image 'gone.png'"), std::string::npos)
          << e.what();
    }
  }
}

// A light bake reads the crate's embedded albedo: no "factor used alone" warning, and the texture
// is in the scene.
TEST(MaterialTransfer, LightingReadsEmbeddedAlbedoOfABlenderScene) {
  const Scene scene = load_scene(blender("crate_scene.glb"));
  for (const std::string& w : scene.warnings) ADD_FAILURE() << w;
  ASSERT_EQ(scene.textures.size(), 1u);
  const Image& crate = scene.textures.begin()->second;
  EXPECT_EQ(crate.width, 64);
  EXPECT_EQ(crate.height, 64);
}

// The same scene with the embedded PNG's header damaged in the file: lighting goes on with the
// factor and says which image of which material it could not read.
TEST(MaterialTransfer, AnUndecodableEmbeddedTextureWarnsForLightingNamingTheImage) {
  std::string glb = read_file(blender("crate_scene.glb"));
  const size_t ihdr = glb.find("IHDR");
  ASSERT_NE(ihdr, std::string::npos);
  for (size_t i = ihdr + 4; i < ihdr + 17; ++i) glb[i] = '\0';  // width, height, depth: 0 (and a bad CRC)
  const auto path = test::write_file(test::temp_dir("broken_texture_scene") / "crate.glb", glb);
  const Scene scene = load_scene(path);
  EXPECT_TRUE(scene.textures.empty());
  ASSERT_EQ(scene.warnings.size(), 1u);
  const std::string& w = scene.warnings[0];
  EXPECT_NE(w.find("crate.glb: material 'crate': baseColor embedded image 'crate_albedo'"), std::string::npos) << w;
  EXPECT_NE(w.find("its factor is used alone"), std::string::npos) << w;
}

}  // namespace
}  // namespace kiln
