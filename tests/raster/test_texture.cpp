// Material textures: embedded image bytes decoded, KHR_texture_transform and glTF samplers.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/raster/texture.h"
#include "test_support.h"

namespace kiln {
namespace {

std::vector<uint8_t> bytes_of(const std::filesystem::path& p) {
  std::string s;
  EXPECT_EQ(read_file(p, s), ReadStatus::Ok) << p;
  return {s.begin(), s.end()};
}

Image gradient(int w, int h) {
  Image img(w, h, 3);
  img.color_space = ColorSpace::sRGB;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      float* p = img.at(x, y);
      p[0] = float(x) / (w - 1), p[1] = float(y) / (h - 1), p[2] = 0.25f;
    }
  return img;
}

TEST(Texture, PngAndJpegBytesDecodeAsTheirFilesDo) {
  auto dir = test::temp_dir("texture_decode");
  const Image img = gradient(16, 8);
  for (const char* name : {"g.png", "g.jpg"}) {
    write_image(img, dir / name, {PixelType::UInt8});
    const Image file = read_image(dir / name);
    const bool jpeg = std::string(name) == "g.jpg";
    const Image mem = decode_image(bytes_of(dir / name), name, jpeg ? "image/jpeg" : "");
    ASSERT_EQ(mem.width, file.width);
    ASSERT_EQ(mem.height, file.height);
    ASSERT_EQ(mem.channels, file.channels);
    EXPECT_EQ(mem.pixels, file.pixels) << name;  // the same decoder, byte for byte
  }
  // JPEG is recognized by its signature when no type is given.
  EXPECT_EQ(decode_image(bytes_of(dir / "g.jpg"), "g", "").width, 16);
}

// glTF: only baseColor and emissive are sRGB; an untagged PNG (decoded as sRGB, PNG's default)
// read as metallicRoughness gives its stored values back.
TEST(Texture, DataTexturesKeepTheFilesValuesColourTexturesAreDecoded) {
  Image stored(4, 1, 3);
  for (int x = 0; x < 4; ++x)
    for (int c = 0; c < 3; ++c) stored.at(x, 0)[c] = float((x * 3 + c) * 20 / 255.0);
  stored.color_space = ColorSpace::Linear;  // written as is: 8-bit values (x * 3 + c) * 20
  auto dir = test::temp_dir("texture_roles");
  write_image(stored, dir / "mr.png", {PixelType::UInt8});
  Model model;
  model.source = dir / "m.gltf";
  Material m;
  m.metallic_roughness_texture.uri = "mr.png";
  // Tag it sRGB as most exporters' files are read: an sRGB-tagged copy of the same bytes.
  Image tagged = stored;
  tagged.color_space = ColorSpace::sRGB;  // linear values that encode to the same bytes
  for (float& v : tagged.pixels) v = float(v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4));
  write_image(tagged, dir / "mr_srgb.png", {PixelType::UInt8});
  for (const char* file : {"mr.png", "mr_srgb.png"}) {
    m.metallic_roughness_texture.uri = file;
    const Image data = read_texture(model, m, m.metallic_roughness_texture, "metallicRoughness");
    EXPECT_EQ(data.color_space, ColorSpace::Linear);
    for (int x = 0; x < 4; ++x)
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(data.at(x, 0)[c] * 255.0, (x * 3 + c) * 20, 1e-3) << file;  // the byte, not its decode
  }
  m.base_color_texture.uri = "mr_srgb.png";
  const Image colour = read_texture(model, m, m.base_color_texture, "baseColor");
  EXPECT_EQ(colour.color_space, ColorSpace::sRGB);
  EXPECT_LT(colour.at(3, 0)[2], stored.at(3, 0)[2] - 0.1f);  // decoded: darker than the stored 0.86
}

TEST(Texture, UndecodableBytesNameTheMaterialAndImage) {
  Model model;
  model.source = "/assets/crate.glb";
  model.images.push_back({"crate albedo", "image/png", {0x89, 'P', 'N', 'G', 1, 2, 3}});
  Material m;
  m.name = "wood";
  m.base_color_texture.embedded = 0;
  try {
    read_texture(model, m, m.base_color_texture, "baseColor");
    FAIL() << "decoded garbage";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("/assets/crate.glb: material 'wood': baseColor embedded image 'crate albedo'"), std::string::npos)
        << what;
  }
  m.base_color_texture = {};
  m.base_color_texture.uri = "missing.png";
  try {
    read_texture(model, m, m.base_color_texture, "baseColor");
    FAIL() << "read a missing file";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("baseColor image 'missing.png': /assets/missing.png: no such file"),
              std::string::npos)
        << e.what();
  }
}

// KHR_texture_transform: scale, then rotation, then offset, in glTF's v-down space, the rotation
// as Blender and three.js read it (tests/mesh/test_texture_transform.cpp checks Blender's).
TEST(Texture, TransformFollowsTheExtensionsMatrix) {
  TextureSlot slot;
  slot.offset = {0.25, 0.5};
  slot.rotation = std::acos(-1.0) / 2;  // 90 degrees
  slot.scale = {2, 3};
  for (Vec2 uv : {Vec2{0, 0}, Vec2{0.3, 0.7}, Vec2{1, 0.2}}) {
    // glTF coordinates of the kiln UV, then T R S by hand.
    const double u = uv.x, v = 1 - uv.y;
    const double su = 2 * u, sv = 3 * v;
    const double ru = sv, rv = -su;  // cos 90 = 0, sin 90 = 1: (c u + s v, -s u + c v), see model.cpp
    const Vec2 expected{0.25 + ru, 1 - (0.5 + rv)};
    const Vec2 got = slot.transform_uv(uv);
    EXPECT_NEAR(got.x, expected.x, 1e-12);
    EXPECT_NEAR(got.y, expected.y, 1e-12);
    const Vec2 affine = uv_transform(slot).apply(uv);
    EXPECT_NEAR(affine.x, expected.x, 1e-12);
    EXPECT_NEAR(affine.y, expected.y, 1e-12);
  }
  EXPECT_TRUE(uv_transform(TextureSlot{}).identity());
}

TEST(Texture, SamplerWrapAndNearestReachTheLookup) {
  TextureSlot slot;
  slot.wrap_u = TextureWrap::ClampToEdge;
  slot.wrap_v = TextureWrap::MirroredRepeat;
  slot.nearest = true;
  const SampleOptions o = sample_options(slot, Filter::Trilinear);
  EXPECT_EQ(o.wrap_u, Wrap::Clamp);
  EXPECT_EQ(o.wrap_v, Wrap::Mirror);
  EXPECT_EQ(o.filter, Filter::Nearest);
  // Clamped: far right of the texture reads its last column.
  const Image img = gradient(4, 4);
  float a[3], b[3];
  sample({img}, {7.3, 0.9}, {}, {}, o, a);
  sample_nearest(img, {0.99, 0.9}, Wrap::Clamp, Wrap::Mirror, b);
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[0], img.at(3, 0)[0]);
}

}  // namespace
}  // namespace kiln
