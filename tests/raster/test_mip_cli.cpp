// kiln mip: the command writes every level, per file or tiled, and reports bad input.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/raster/image.h"
#include "kiln/raster/mip.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

TEST(MipCommand, WritesOneFilePerLevel) {
  auto dir = test::temp_dir("mipcli-files");
  Image img(12, 5, 3, 0.25f);
  write_image(img, dir / "in.png", {PixelType::UInt16});
  test::Run r = test::run_kiln("mip " + (dir / "in.png").string() + " " + (dir / "out.png").string() + " --mip-filter lanczos -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const int sizes[][2] = {{12, 5}, {6, 2}, {3, 1}, {1, 1}};
  for (int k = 0; k < 4; ++k) {
    Image l = read_image(dir / ("out.mip" + std::to_string(k) + ".png"));
    EXPECT_EQ(l.width, sizes[k][0]);
    EXPECT_EQ(l.height, sizes[k][1]);
    for (float v : l.pixels) EXPECT_NEAR(v, 0.25f, 1.0 / 65535);
  }
  EXPECT_FALSE(fs::exists(dir / "out.mip4.png"));
}

TEST(MipCommand, TiledNormalMapHasUnitNormalsAtEveryLevel) {
  auto dir = test::temp_dir("mipcli-tiled");
  Image img(16, 16, 3);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      Vec3 n = normalize(Vec3{std::sin(x * 0.9), std::cos(y * 1.3), 1.0});
      float* p = img.at(x, y);
      p[0] = float(n.x * 0.5 + 0.5), p[1] = float(n.y * 0.5 + 0.5), p[2] = float(n.z * 0.5 + 0.5);
    }
  write_image(img, dir / "n.exr", {PixelType::Float});
  test::Run r = test::run_kiln("mip " + (dir / "n.exr").string() + " " + (dir / "n_mips.exr").string() +
                               " --normal-map --mips tiled --mip-filter kaiser -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<Image> levels = read_image_levels(dir / "n_mips.exr");
  ASSERT_EQ(levels.size(), 5u);
  for (const Image& l : levels)
    for (size_t i = 0; i < l.pixels.size(); i += 3)
      EXPECT_NEAR(length(Vec3{2.0 * l.pixels[i] - 1, 2.0 * l.pixels[i + 1] - 1, 2.0 * l.pixels[i + 2] - 1}), 1.0, 1e-5);
}

TEST(MipCommand, BadInputFailsWithAMessage) {
  auto dir = test::temp_dir("mipcli-bad");
  test::Run r = test::run_kiln("mip " + (dir / "none.png").string() + " " + (dir / "o.png").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("none.png"), std::string::npos) << r.err;
  write_image(Image(4, 4, 1, 0.5f), dir / "g.png", {PixelType::UInt8});
  r = test::run_kiln("mip " + (dir / "g.png").string() + " " + (dir / "o.png").string() + " --normal-map");
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_kiln("mip " + (dir / "g.png").string() + " " + (dir / "o.png").string() + " --mips tiled");
  EXPECT_EQ(r.exit_code, 1);  // PNG holds no MIP levels
  EXPECT_FALSE(fs::exists(dir / "o.png"));
  r = test::run_kiln("mip " + (dir / "g.png").string() + " " + (dir / "o.png").string() + " --mip-filter gauss");
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
}  // namespace kiln
