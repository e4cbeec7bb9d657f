// The high's own normal map (its material's normalTexture) composited into the baked normals:
// a flat high plane with a normal texture, baked onto a coincident low plane, gives back the
// texture's normals in the low's tangent space (both frames are T = +x, B = +y, N = +z).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "bake_fixtures.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"

namespace kiln {
namespace {

using test::angle_deg;
using test::decode;

constexpr int kSize = 64;
constexpr double kDeg = M_PI / 180;

// A normal texture of W x H texels: the unit tangent-space normal texel(x, y) (row y from the
// top) stored 0.5 n + 0.5 in a PNG of `type`, written linear or sRGB-tagged (the file then
// holds the same values: a normal texture is data whatever the file says).
std::filesystem::path write_normal_texture(const std::filesystem::path& path, int w, int h,
                                           const std::function<Vec3(int, int)>& texel,
                                           PixelType type = PixelType::UInt8, bool srgb_tagged = false) {
  Image image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3 n = texel(x, y);
      float* p = image.at(x, y);
      for (int c = 0; c < 3; ++c) {
        double v = 0.5 * n[c] + 0.5;
        // write_image sRGB-encodes an sRGB image's memory values: store the decoded value.
        if (srgb_tagged) v = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
        p[c] = float(v);
      }
    }
  if (srgb_tagged) image.color_space = ColorSpace::sRGB;
  write_image(image, path, {type});
  return path;
}

// What a reader gets back from an 8-bit (or 16-bit) texel: the stored value (of the float that
// write_normal_texture hands the writer), decoded.
Vec3 stored(Vec3 n, double levels = 255) {
  Vec3 c;
  for (int k = 0; k < 3; ++k) c[k] = std::round(double(float(0.5 * n[k] + 0.5)) * levels) / levels * 2 - 1;
  return c;
}

// The unit square (z = 0, UV = xy, normal +z) with one material "detail" whose normalTexture is `slot`.
Model plane_with_normal_texture(const TextureSlot& slot) {
  Model m = test::unit_square(4, 3);
  Material mat;
  mat.name = "detail";
  mat.normal_texture = slot;
  m.materials.push_back(mat);
  m.objects[0].materials.assign(m.objects[0].triangle_count(), 0);
  return m;
}

BakeSettings normal_settings(const Model& high) {
  BakeSettings s;
  s.maps = {MapKind::Normal, MapKind::NormalObject};
  s.width = s.height = kSize;
  s.padding = 0;
  s.high = &high;
  return s;
}

// The largest angle over the low's covered texels between the baked map `map` and expected(x, y).
double worst_angle(const Model& low, const Image& map, const std::function<Vec3(int, int)>& expected,
                   size_t* checked = nullptr) {
  const GBuffer g = test::gbuffer(low, kSize);
  double worst = 0;
  size_t n = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      worst = std::max(worst, angle_deg(decode(map.at(x, y)), expected(x, y)));
      ++n;
    }
  if (checked) *checked = n;
  return worst;
}

TEST(HighNormalMap, ConstantTiltIsBakedWhenOnAndFlatWhenOff) {
  const double a = 20 * kDeg;
  const Vec3 tilt{std::sin(a), 0, std::cos(a)};
  auto dir = test::temp_dir("high_normal_map_tilt");
  for (bool srgb_tagged : {false, true}) {
    TextureSlot slot;
    slot.uri = write_normal_texture(dir / (srgb_tagged ? "tilt_srgb.png" : "tilt.png"), 16, 16,
                                    [&](int, int) { return tilt; }, PixelType::UInt8, srgb_tagged)
                   .string();
    const Model high = plane_with_normal_texture(slot);
    const Model low = test::unit_square(4, 3);
    BakeSettings s = normal_settings(high);
    BakeResult on = bake(low, s);
    ASSERT_EQ(on.maps.size(), 2u);
    size_t checked = 0;
    for (const BakedMap& map : on.maps) {
      // Against the analytic tilt: 8-bit quantization of the texture only.
      const double analytic = worst_angle(low, map.image, [&](int, int) { return tilt; }, &checked);
      // Against the stored texel: the bake itself.
      const double exact = worst_angle(low, map.image, [&](int, int) { return stored(tilt); });
      EXPECT_LT(analytic, 0.5) << map.name;
      EXPECT_LT(exact, 0.01) << map.name;
      std::printf("[ measured ] %s (%s file): max %.4f deg from the analytic 20 deg tilt, %.5f deg from the 8-bit texel\n",
                  map.name.c_str(), srgb_tagged ? "sRGB-tagged" : "linear", analytic, exact);
    }
    EXPECT_GT(checked, size_t(kSize * kSize * 9 / 10));
    for (const MapStats& st : on.stats) {
      ASSERT_TRUE(st.high_normal_materials) << st.name;
      EXPECT_EQ(*st.high_normal_materials, std::vector<std::string>{"detail"}) << st.name;
    }
    const std::string report = report_json(on, s);
    EXPECT_NE(report.find("\"high_normal_map\": true"), std::string::npos) << report;
    EXPECT_NE(report.find("\"detail\""), std::string::npos) << report;

    s.high_normal_map = false;
    BakeResult off = bake(low, s);
    for (const BakedMap& map : off.maps)
      EXPECT_LT(worst_angle(low, map.image, [](int, int) { return Vec3{0, 0, 1}; }), 1e-3) << map.name;
    for (const MapStats& st : off.stats) {
      ASSERT_TRUE(st.high_normal_materials) << st.name;
      EXPECT_TRUE(st.high_normal_materials->empty()) << st.name;
    }
    EXPECT_NE(report_json(off, s).find("\"high_normal_map\": false"), std::string::npos);
  }
}

// An 8 x 8 texture whose every texel leans 25 degrees toward its own azimuth.
Vec3 distinct_texel(int x, int y) {
  const double tilt = 25 * kDeg, azimuth = 2 * M_PI * (x + 8 * y) / 64.0;
  return {std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt)};
}

TEST(HighNormalMap, FollowsTheTexturesTilingScaleAndRotation) {
  auto dir = test::temp_dir("high_normal_map_transform");
  const std::string uri = write_normal_texture(dir / "distinct.png", 8, 8, distinct_texel).string();
  const Model low = test::unit_square(4, 3);
  struct Case {
    const char* name;
    Vec2 offset, scale;
    double rotation;
    // The texture texel that bake texel (x, y) reads, worked out by hand from glTF's
    // uv' = offset + R(rotation) S uv in its v-down UV space, with the bake texel centre at
    // u = (x + 0.5) / 64 and glTF v = (y + 0.5) / 64, and repeat wrapping (index mod 8). The
    // rotations are half turns: R = -I whichever sign convention a reader takes for sin
    // (KHR_texture_transform's GLSL listing and its implementations disagree on it).
    std::function<std::pair<int, int>(int, int)> texel;
  };
  auto wrap = [](double t) { return ((int(std::floor(t)) % 8) + 8) % 8; };
  const Case cases[] = {
      // u' = 4 u, v' = 4 v: column floor(32 u) = floor((x + 0.5) / 2) = x / 2 (mod 8), likewise the row.
      {"tiling scale 4", {0, 0}, {4, 4}, 0, [](int x, int y) { return std::pair{x / 2 % 8, y / 2 % 8}; }},
      // u' = -u, v' = -v: column floor(-8 (x + 0.5) / 64) mod 8 = (63 - x) / 8, likewise the row.
      {"rotation 180 deg", {0, 0}, {1, 1}, M_PI, [](int x, int y) { return std::pair{(63 - x) / 8, (63 - y) / 8}; }},
      // u' = 0.5 - 2 u, v' = 0.25 - 3 v: column floor(4 - (x + 0.5) / 4), row floor(2 - 3 (y + 0.5) / 8).
      {"offset, rotation 180 deg, scale (2, 3)", {0.5, 0.25}, {2, 3}, M_PI,
       [&](int x, int y) { return std::pair{wrap(4 - (x + 0.5) / 4), wrap(2 - 3 * (y + 0.5) / 8)}; }},
  };
  for (const Case& c : cases) {
    TextureSlot slot;
    slot.uri = uri;
    slot.nearest = true;  // magFilter NEAREST: the expected texel is exact
    slot.offset = c.offset;
    slot.scale = c.scale;
    slot.rotation = c.rotation;
    const Model high = plane_with_normal_texture(slot);
    BakeSettings s = normal_settings(high);
    BakeResult r = bake(low, s);
    // The tangent frame is the mesh's, not rotated with the texture transform (as viewers do).
    auto expected = [&](int x, int y) {
      auto [tx, ty] = c.texel(x, y);
      return stored(distinct_texel(tx, ty));
    };
    for (const BakedMap& map : r.maps) {
      const double worst = worst_angle(low, map.image, expected);
      EXPECT_LT(worst, 0.01) << c.name << ", " << map.name;
      std::printf("[ measured ] %s, %s: max %.5f deg from the expected texel\n", c.name, map.name.c_str(), worst);
    }
  }
}

TEST(HighNormalMap, BilinearLookupUnderARotatedTransform) {
  // A 16-bit texture whose stored x is linear in the texture's u: 2c - 1 = 0.6 (2 u_t - 1), z 0.8.
  // Bilinear lookup reproduces it exactly inside the half-texel border; clamped at the edges.
  const int w = 32;
  auto dir = test::temp_dir("high_normal_map_bilinear");
  auto texel = [&](int x, int) { return Vec3{0.6 * (2 * (x + 0.5) / w - 1), 0, 0.8}; };
  TextureSlot slot;
  slot.uri = write_normal_texture(dir / "ramp.png", w, 4, texel, PixelType::UInt16).string();
  slot.wrap_u = slot.wrap_v = TextureWrap::ClampToEdge;
  slot.offset = {1, 1};
  slot.rotation = M_PI;  // u_t = 1 - u
  const Model high = plane_with_normal_texture(slot);
  const Model low = test::unit_square(4, 3);
  BakeResult r = bake(low, normal_settings(high));
  const GBuffer g = test::gbuffer(low, kSize);
  double worst = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      const double ut = 1 - (x + 0.5) / kSize;
      if (ut < 0.5 / w || ut > 1 - 0.5 / w) continue;
      const Vec3 expected{0.6 * (2 * ut - 1), 0, 0.8};
      for (const BakedMap& map : r.maps) worst = std::max(worst, angle_deg(decode(map.image.at(x, y)), expected));
    }
  EXPECT_LT(worst, 0.01);
  std::printf("[ measured ] bilinear ramp under rotation 180 deg: max %.5f deg\n", worst);
}

TEST(HighNormalMap, StrengthScalesTheTangentXy) {
  const double a = 40 * kDeg;
  const Vec3 tilt{std::sin(a), 0, std::cos(a)};
  auto dir = test::temp_dir("high_normal_map_strength");
  TextureSlot slot;
  slot.uri = write_normal_texture(dir / "tilt.png", 4, 4, [&](int, int) { return tilt; }).string();
  slot.strength = 0.5;  // normalTexture.scale
  const Model high = plane_with_normal_texture(slot);
  const Model low = test::unit_square(4, 3);
  BakeResult r = bake(low, normal_settings(high));
  const Vec3 q = stored(tilt);
  const Vec3 half{0.5 * q.x, 0.5 * q.y, q.z};  // glTF: normalize((2c - 1) * (scale, scale, 1))
  const Vec3 analytic{0.5 * std::sin(a), 0, std::cos(a)};
  for (const BakedMap& map : r.maps) {
    const double exact = worst_angle(low, map.image, [&](int, int) { return half; });
    const double vs_analytic = worst_angle(low, map.image, [&](int, int) { return analytic; });
    EXPECT_LT(exact, 0.01) << map.name;
    EXPECT_LT(vs_analytic, 0.5) << map.name;
    std::printf("[ measured ] strength 0.5 of a 40 deg tilt (%.3f deg expected), %s: max %.5f deg from the "
                "half-scaled texel, %.4f deg from analytic\n",
                std::atan2(0.5 * std::sin(a), std::cos(a)) / kDeg, map.name.c_str(), exact, vs_analytic);
  }
}

TEST(HighNormalMap, EmbeddedImageAndFileTangents) {
  // The image's bytes in Model::images (a GLB's), and the high's own TANGENT (here rotated by
  // 90 degrees from MikkTSpace's: T = +y, B = w cross(N, T) = -x with w = +1): the texture's
  // x then leans toward +y in the high, and the low (MikkTSpace, T = +x) bakes (0, s, c).
  const double a = 30 * kDeg;
  auto dir = test::temp_dir("high_normal_map_embedded");
  const auto png = write_normal_texture(dir / "tilt.png", 4, 4, [&](int, int) { return Vec3{std::sin(a), 0, std::cos(a)}; });
  EmbeddedImage e;
  e.name = "tilt";
  e.mime_type = "image/png";
  std::ifstream in(png, std::ios::binary);
  e.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  ASSERT_FALSE(e.bytes.empty());
  std::filesystem::remove(png);  // only the bytes are left
  TextureSlot slot;
  slot.embedded = 0;
  Model high = plane_with_normal_texture(slot);
  high.images.push_back(e);
  Object& o = high.objects[0];
  o.tangents.values = {{0, 1, 0, 1}};
  o.tangents.index.assign(3 * o.triangle_count(), 0);
  const Model low = test::unit_square(4, 3);
  BakeResult r = bake(low, normal_settings(high));
  // T x + B y + N z with T = +y, B = -x: (-y, x, z) of the stored texel (8-bit 0.5 is 128/255).
  const Vec3 q = stored(Vec3{std::sin(a), 0, std::cos(a)});
  for (const BakedMap& map : r.maps)
    EXPECT_LT(worst_angle(low, map.image, [&](int, int) { return Vec3{-q.y, q.x, q.z}; }), 0.01) << map.name;
}

TEST(HighNormalMap, MovedObjectsKeepTheirFrames) {
  // High and low under the same node transform (a quarter turn about z, moved): the tangent-space
  // map is the texture's again; the object-space map is in the low's object space, the same.
  const double a = 20 * kDeg;
  const Vec3 tilt{std::sin(a), 0, std::cos(a)};
  auto dir = test::temp_dir("high_normal_map_moved");
  TextureSlot slot;
  slot.uri = write_normal_texture(dir / "tilt.png", 4, 4, [&](int, int) { return tilt; }).string();
  Model high = plane_with_normal_texture(slot);
  Model low = test::unit_square(4, 3);
  Mat4 m;
  m(0, 0) = 0, m(0, 1) = -1, m(1, 0) = 1, m(1, 1) = 0;  // x -> y, y -> -x
  m(0, 3) = 3, m(1, 3) = -2, m(2, 3) = 0.5;
  high.objects[0].transform = low.objects[0].transform = m;
  BakeResult r = bake(low, normal_settings(high));
  EXPECT_EQ(r.missed_texels, 0u);
  for (const BakedMap& map : r.maps)
    EXPECT_LT(worst_angle(low, map.image, [&](int, int) { return stored(tilt); }), 0.01) << map.name;
}

TEST(HighNormalMap, MaterialsWithoutANormalTextureAreUnchanged) {
  const double a = 20 * kDeg;
  auto dir = test::temp_dir("high_normal_map_mixed");
  TextureSlot slot;
  slot.uri = write_normal_texture(dir / "tilt.png", 4, 4, [&](int, int) { return Vec3{std::sin(a), 0, std::cos(a)}; }).string();
  Model high = plane_with_normal_texture(slot);
  Material plain;
  plain.name = "plain";
  high.materials.push_back(plain);
  // The left half of the square (triangle centroid x < 0.5) is plain.
  Object& o = high.objects[0];
  for (size_t t = 0; t < o.triangle_count(); ++t) {
    const double cx = (o.corner_position(t, 0).x + o.corner_position(t, 1).x + o.corner_position(t, 2).x) / 3;
    o.materials[t] = cx < 0.5 ? 1 : 0;
  }
  const Model low = test::unit_square(4, 3);
  BakeResult r = bake(low, normal_settings(high));
  const GBuffer g = test::gbuffer(low, kSize);
  size_t flat = 0, tilted = 0, other = 0;
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      const Vec3 n = decode(r.maps[0].image.at(x, y));
      if (angle_deg(n, {0, 0, 1}) < 0.01) ++flat;
      else if (angle_deg(n, {std::sin(a), 0, std::cos(a)}) < 0.5) ++tilted;
      else ++other;
    }
  EXPECT_GT(flat, size_t(kSize * kSize / 3));
  EXPECT_GT(tilted, size_t(kSize * kSize / 3));
  EXPECT_EQ(other, 0u);
}

TEST(HighNormalMap, MissingTextureStopsTheBakeNamingIt) {
  TextureSlot slot;
  slot.uri = (test::temp_dir("high_normal_map_missing") / "no_such_normal.png").string();
  const Model high = plane_with_normal_texture(slot);
  const Model low = test::unit_square(4, 3);
  BakeSettings s = normal_settings(high);
  try {
    bake(low, s);
    FAIL() << "expected kiln::Error";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("no_such_normal.png"), std::string::npos) << m;
    EXPECT_NE(m.find("'detail'"), std::string::npos) << m;
    EXPECT_NE(m.find("normal"), std::string::npos) << m;
  }
  // Off: the texture is never read.
  s.high_normal_map = false;
  EXPECT_NO_THROW(bake(low, s));
  // Maps that do not read the high's normals never read it either.
  s.high_normal_map = true;
  s.maps = {MapKind::Position};
  EXPECT_NO_THROW(bake(low, s));
}

}  // namespace
}  // namespace kiln
