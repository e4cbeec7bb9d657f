// KHR_texture_transform as Blender writes it: TextureSlot::transform_uv against the Mapping node
// Blender exported (tests/data/blender/textured_transform.glb).
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/io.h"

namespace kiln {
namespace {

TEST(TextureTransform, RotationFollowsBlendersMappingNode) {
  // UV Map -> Mapping (Point: location 0.25, 0.1; rotation Z 30 deg; scale 2) -> Image Texture:
  // Blender reads the image at location + Rz(30 deg) (2 uv) in its UV space (v up), kiln's.
  const Model m = load_mesh(KILN_TEST_DATA "/blender/textured_transform.glb");
  ASSERT_EQ(m.materials.size(), 1u);
  const TextureSlot& slot = m.materials[0].base_color_texture;
  ASSERT_TRUE(slot.has_transform());
  const double r = 30 * M_PI / 180, c = std::cos(r), s = std::sin(r);
  for (Vec2 uv : {Vec2{0, 0}, Vec2{1, 0}, Vec2{0, 1}, Vec2{0.3, 0.8}, Vec2{0.9, 0.45}}) {
    const Vec2 expected{0.25 + 2 * (c * uv.x - s * uv.y), 0.1 + 2 * (s * uv.x + c * uv.y)};
    const Vec2 got = slot.transform_uv(uv);
    EXPECT_NEAR(got.x, expected.x, 1e-6) << uv.x << "," << uv.y;
    EXPECT_NEAR(got.y, expected.y, 1e-6) << uv.x << "," << uv.y;
  }
}

TEST(TextureTransform, TheSpecsExampleReadsTheLowerLeftQuadrant) {
  // KHR_texture_transform's README: offset (0, 1), rotation pi/2, scale 0.5 "utilizes only the
  // lower left quadrant of the source image": glTF u in [0, 0.5], v (down) in [0.5, 1], which is
  // kiln's v (up) in [0, 0.5].
  TextureSlot slot;
  slot.offset = {0, 1};
  slot.rotation = M_PI / 2;
  slot.scale = {0.5, 0.5};
  for (double u = 0; u <= 1; u += 0.25)
    for (double v = 0; v <= 1; v += 0.25) {
      const Vec2 t = slot.transform_uv({u, v});
      EXPECT_GE(t.x, -1e-12) << u << "," << v;
      EXPECT_LE(t.x, 0.5 + 1e-12) << u << "," << v;
      EXPECT_GE(t.y, -1e-12) << u << "," << v;
      EXPECT_LE(t.y, 0.5 + 1e-12) << u << "," << v;
    }
}

// Material flags a real asset carries survive a rewrite: Blender marks its materials double-sided.
TEST(TextureTransform, DoubleSidedAndAlphaModeRoundTrip) {
  Model m = load_mesh(KILN_TEST_DATA "/blender/rock_high.glb");
  ASSERT_EQ(m.materials.size(), 1u);
  EXPECT_TRUE(m.materials[0].double_sided);
  m.materials[0].alpha_mode = AlphaMode::Mask;
  m.materials[0].alpha_cutoff = 0.25;
  const auto path = std::filesystem::temp_directory_path() / "kiln_double_sided_round_trip.glb";
  save_gltf(m, path);
  const Model back = load_mesh(path);
  std::filesystem::remove(path);
  ASSERT_EQ(back.materials.size(), 1u);
  EXPECT_TRUE(back.materials[0].double_sided);
  EXPECT_EQ(back.materials[0].alpha_mode, AlphaMode::Mask);
  EXPECT_EQ(back.materials[0].alpha_cutoff, 0.25);
  EXPECT_EQ(back.images.size(), 1u);  // its embedded image embedded again
}

}  // namespace
}  // namespace kiln
