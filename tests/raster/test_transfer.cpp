// Transfer between two UV layouts of one mesh: a linear gradient re-laid exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/mesh/error.h"
#include "kiln/raster/mip.h"
#include "kiln/raster/transfer.h"
#include "test_support.h"

namespace kiln {
namespace {

// test::unit_square with a second UV set: the left half of the triangles form chart A (rotated
// a quarter turn), the right half chart B (mirrored in u and shrunk), each corner its own UV.
Model two_layouts(unsigned seed) {
  Model m = test::unit_square(8, seed);
  Object& o = m.objects[0];
  CornerAttribute<Vec2> uv1;
  for (size_t t = 0; t < o.triangle_count(); ++t) {
    const Vec2 centroid = (o.uvs[0].at(t, 0) + o.uvs[0].at(t, 1) + o.uvs[0].at(t, 2)) * (1.0 / 3);
    for (int c = 0; c < 3; ++c) {
      const Vec2 p = o.uvs[0].at(t, c);
      uv1.values.push_back(centroid.x < 0.5 ? Vec2{0.05 + 0.4 * p.y, 0.05 + 0.8 * (0.5 - p.x)}
                                            : Vec2{0.95 - 0.8 * (p.x - 0.5), 0.55 + 0.4 * p.y});
      uv1.index.push_back(uint32_t(uv1.values.size() - 1));
    }
  }
  o.uvs.push_back(uv1);
  return m;
}

Vec3 gradient(Vec2 uv) { return {0.1 + 0.8 * uv.x, 0.9 - 0.7 * uv.y, 0.2 + 0.3 * uv.x + 0.4 * uv.y}; }

TEST(Transfer, LinearGradientReLaidBetweenUvLayoutsWithin1Over255) {
  auto dir = test::temp_dir("transfer");
  // The source texture: the gradient in UV set 1's space, through an 8-bit PNG.
  const int ts = 64;
  Image tex(ts, ts, 3);
  for (int y = 0; y < ts; ++y)
    for (int x = 0; x < ts; ++x) {
      const Vec3 g = gradient({(x + 0.5) / ts, 1 - (y + 0.5) / ts});
      tex.at(x, y)[0] = float(g.x), tex.at(x, y)[1] = float(g.y), tex.at(x, y)[2] = float(g.z);
    }
  write_image(tex, dir / "t.png", {PixelType::UInt8});
  const Image file = read_image(dir / "t.png");

  for (unsigned seed : {1u, 2u}) {
    const Model m = two_layouts(seed);
    RasterOptions opt;
    opt.width = opt.height = 48;
    opt.supersample = 4;
    const GBuffer g = rasterize(m, opt);
    for (Filter f : {Filter::Bilinear, Filter::Trilinear}) {
      SampleOptions so;
      so.filter = f;
      so.wrap_u = so.wrap_v = Wrap::Clamp;
      const TransferResult r = transfer_between_uv_sets(m, g, 1, build_mip_chain(file), so);
      EXPECT_EQ(r.missed_samples, 0u);
      EXPECT_EQ(r.hit_samples, g.samples.size());
      double worst = 0;
      const Object& o = m.objects[0];
      for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 48; ++x) {
          ASSERT_TRUE(r.filled[size_t(y) * 48 + x]);
          // Expected: the mean over the texel's samples of the gradient at their UV-1 point.
          Vec3 want{};
          for (int s = 0; s < 4; ++s) {
            const TexelSample& t = g.sample(x, y, s);
            const Vec2 uv1 = o.uvs[1].at(t.triangle, 0) * double(t.b0()) + o.uvs[1].at(t.triangle, 1) * double(t.b1) +
                             o.uvs[1].at(t.triangle, 2) * double(t.b2);
            want += gradient(uv1) * 0.25;
          }
          const float* got = r.image.at(x, y);
          worst = std::max({worst, std::abs(got[0] - want.x), std::abs(got[1] - want.y), std::abs(got[2] - want.z)});
        }
      EXPECT_LE(worst, 1.0 / 255) << "seed " << seed << " filter " << int(f);
    }
  }
}

TEST(Transfer, NearestReadsTheTexelUnderTheSourceUv) {
  Model m = two_layouts(3);
  RasterOptions opt;
  opt.width = opt.height = 16;
  const GBuffer g = rasterize(m, opt);
  Image tex(8, 8, 1);
  for (int i = 0; i < 64; ++i) tex.pixels[i] = float(i);
  SampleOptions so;
  so.filter = Filter::Nearest;
  const TransferResult r = transfer_between_uv_sets(m, g, 1, {tex}, so);
  const Object& o = m.objects[0];
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const TexelSample& t = g.sample(x, y, 0);
      const Vec2 uv1 = o.uvs[1].at(t.triangle, 0) * double(t.b0()) + o.uvs[1].at(t.triangle, 1) * double(t.b1) +
                       o.uvs[1].at(t.triangle, 2) * double(t.b2);
      const int tx = int(std::floor(uv1.x * 8)), ty = int(std::floor((1 - uv1.y) * 8));
      EXPECT_EQ(r.image.at(x, y)[0], float(ty * 8 + tx));
    }
}

TEST(Transfer, MissesStayEmptyAndBadInputThrows) {
  Model m = two_layouts(1);
  RasterOptions opt;
  opt.width = opt.height = 8;
  const GBuffer g = rasterize(m, opt);
  std::vector<SurfaceHit> hits = g.samples;
  hits[0] = SurfaceHit{};
  const TransferResult r = transfer_texture(g, hits, m, 1, {Image(4, 4, 3, 0.5f)});
  EXPECT_EQ(r.filled[0], 0);
  EXPECT_EQ(r.missed_samples, 1u);
  EXPECT_EQ(r.image.at(1, 0)[0], 0.5f);
  EXPECT_THROW(transfer_texture(g, std::vector<SurfaceHit>(3), m, 1, {Image(4, 4, 3)}), Error);
  EXPECT_THROW(transfer_between_uv_sets(m, g, 2, {Image(4, 4, 3)}), Error);  // no UV set 2
  EXPECT_THROW(transfer_between_uv_sets(m, g, 1, {}), Error);
}

}  // namespace
}  // namespace kiln
