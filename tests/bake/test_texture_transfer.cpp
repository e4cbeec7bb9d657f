// The texture map: the high's texture re-laid onto the low's UVs through the rays.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/bake.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

// H's UV layout: an affine map of L's, rotated and scaled inside the unit square.
Vec2 high_uv(Vec2 uv) { return {0.2 + 0.6 * uv.y, 0.1 + 0.8 * uv.x}; }

TEST(TextureTransfer, LinearGradientIsReproducedBetweenTwoUvLayouts) {
  Model low = test::unit_square(6, 2);
  Model high = low;
  for (Vec2& uv : high.objects[0].uvs[0].values) uv = high_uv(uv);
  // The source texture: R = u, G = v of H's layout (16-bit, linear), so bilinear lookup is exact.
  const int n = 256;
  Image tex(n, n, 3);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      float* p = tex.at(x, y);
      p[0] = float((x + 0.5) / n), p[1] = float(1.0 - (y + 0.5) / n), p[2] = 0.5f;
    }
  auto dir = test::temp_dir("transfer");
  write_image(tex, dir / "gradient.png", {PixelType::UInt16});

  for (Filter filter : {Filter::Bilinear, Filter::Trilinear}) {
    BakeSettings s;
    s.maps = {MapKind::Texture};
    s.width = s.height = 64;
    s.padding = 0;
    s.high = &high;
    s.high_texture = dir / "gradient.png";
    s.texture_filter = filter;
    BakeResult r = bake(low, s);
    ASSERT_EQ(r.maps.size(), 1u);
    const Image& out = r.maps[0].image;
    double worst = 0;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 64; ++x) {
        Vec2 expected = high_uv({(x + 0.5) / 64, 1.0 - (y + 0.5) / 64});
        worst = std::max({worst, std::fabs(out.at(x, y)[0] - expected.x), std::fabs(out.at(x, y)[1] - expected.y)});
      }
    EXPECT_LT(worst, 1.0 / 255) << "filter " << int(filter);
  }
}

TEST(TextureTransfer, HighWithoutTextureIsRefused) {
  Model low = test::unit_square(2, 1), high = low;
  BakeSettings s;
  s.maps = {MapKind::Texture};
  s.width = s.height = 8;
  s.high = &high;
  EXPECT_THROW(bake(low, s), Error);
  s.high = nullptr;
  EXPECT_THROW(bake(low, s), Error);
}

}  // namespace
}  // namespace kiln
