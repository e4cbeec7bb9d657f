// Padding modes: jump flooding's exact reach and nearest values, push-pull's complete smooth
// fill, and the default padding's MIP protection on a baked chart layout.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdlib>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/dilate.h"
#include "kiln/raster/mip.h"
#include "kiln/raster/padding.h"
#include "kiln/raster/rasterize.h"

namespace kiln {
namespace {

struct Seeds {
  Image image;
  std::vector<uint8_t> filled;
};

Seeds random_seeds(int w, int h, int count, unsigned seed) {
  std::mt19937 rng(seed);
  Seeds s{Image(w, h, 2), std::vector<uint8_t>(size_t(w) * h, 0)};
  for (int k = 0; k < count; ++k) {
    const int x = int(rng() % w), y = int(rng() % h);
    s.filled[size_t(y) * w + x] = 1;
    s.image.at(x, y)[0] = float(rng() % 1000);
    s.image.at(x, y)[1] = float(k);
  }
  return s;
}

TEST(Padding, JumpFloodReachesExactlyTheFloodsTexels) {
  for (int radius : {1, 2, 5, 16, 40}) {
    Seeds a = random_seeds(97, 61, 25, unsigned(radius)), b = a;
    dilate(a.image, a.filled, radius);
    dilate_jump_flood(b.image, b.filled, radius);
    EXPECT_EQ(a.filled, b.filled) << "radius " << radius;
  }
}

TEST(Padding, JumpFloodCopiesTheNearestFilledTexel) {
  const int w = 80, h = 50, radius = 20;
  Seeds s = random_seeds(w, h, 30, 4);
  const Seeds before = s;
  dilate_jump_flood(s.image, s.filled, radius);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (before.filled[size_t(y) * w + x]) {
        EXPECT_EQ(s.image.at(x, y)[0], before.image.at(x, y)[0]);  // seeds keep their values
        continue;
      }
      if (!s.filled[size_t(y) * w + x]) continue;
      // The copied seed (channel 1 = its id) must be at the minimal Chebyshev distance.
      int best = 1 << 30, got = -1;
      for (int sy = 0; sy < h; ++sy)
        for (int sx = 0; sx < w; ++sx) {
          if (!before.filled[size_t(sy) * w + sx]) continue;
          const int d = std::max(std::abs(sx - x), std::abs(sy - y));
          best = std::min(best, d);
          if (before.image.at(sx, sy)[1] == s.image.at(x, y)[1]) got = d;
        }
      ASSERT_LE(best, radius);
      EXPECT_EQ(got, best) << x << "," << y;
    }
}

TEST(Padding, PushPullFillsEveryTexelWithinTheSeedRange) {
  Seeds s = random_seeds(123, 77, 15, 9);
  const Seeds before = s;
  push_pull(s.image, s.filled);
  EXPECT_EQ(std::count(s.filled.begin(), s.filled.end(), 1), 123 * 77);
  float lo = INFINITY, hi = -INFINITY;
  for (size_t p = 0; p < before.filled.size(); ++p)
    if (before.filled[p]) lo = std::min(lo, before.image.pixels[2 * p]), hi = std::max(hi, before.image.pixels[2 * p]);
  for (size_t p = 0; p < s.filled.size(); ++p) {
    const float v = s.image.pixels[2 * p];
    EXPECT_TRUE(v >= lo - 1e-3f && v <= hi + 1e-3f) << v;  // convex blends of the seeds
    if (before.filled[p]) {
      EXPECT_EQ(v, before.image.pixels[2 * p]);
    }
  }
  // Smooth: a constant seed field fills as that constant, with no blockiness.
  Seeds c = random_seeds(40, 40, 6, 1);
  for (size_t p = 0; p < c.filled.size(); ++p)
    if (c.filled[p]) c.image.pixels[2 * p] = 0.75f;
  push_pull(c.image, c.filled);
  for (size_t p = 0; p < c.filled.size(); ++p) EXPECT_NEAR(c.image.pixels[2 * p], 0.75f, 1e-6);
  // And nothing to fill from: nothing happens.
  Image empty(4, 4, 1);
  std::vector<uint8_t> none(16, 0);
  push_pull(empty, none);
  EXPECT_EQ(std::count(none.begin(), none.end(), 1), 0);
}

TEST(Padding, ModesAreDeterministicAcrossThreadCounts) {
  for (PaddingMode mode : {PaddingMode::Jump, PaddingMode::PushPull}) {
    Seeds a = random_seeds(300, 200, 40, 2), b = a;
    {
      tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
      pad(a.image, a.filled, 12, mode);
    }
    {
      tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
      pad(b.image, b.filled, 12, mode);
    }
    EXPECT_EQ(a.image.pixels, b.image.pixels);
    EXPECT_EQ(a.filled, b.filled);
  }
}

TEST(Padding, NamesLevelsAndBadMasks) {
  EXPECT_EQ(parse_padding_mode("push-pull"), PaddingMode::PushPull);
  EXPECT_THROW(parse_padding_mode("smear"), Error);
  EXPECT_EQ(padding_for_mip_level(3), 7);
  EXPECT_EQ(protected_mip_level(kDefaultPadding), kDefaultProtectedMipLevel);
  EXPECT_EQ(protected_mip_level(6), 2);
  EXPECT_EQ(protected_mip_level(0), 0);
  Image img(4, 4, 1);
  std::vector<uint8_t> wrong(3, 0);
  EXPECT_THROW(pad(img, wrong, 2, PaddingMode::Jump), Error);
  EXPECT_THROW(pad(img, wrong, 2, PaddingMode::PushPull), Error);
}

// A baked layout of random triangles ("charts"), one per cell of a grid, each an object.
Model chart_layout(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> d(0.1, 0.9);
  Model m;
  for (int cy = 0; cy < 3; ++cy)
    for (int cx = 0; cx < 4; ++cx) {
      Object o;
      CornerAttribute<Vec2> uv;
      for (int k = 0; k < 3; ++k) {
        const Vec2 p{(cx + d(rng)) / 4, (cy + d(rng)) / 3};
        uv.values.push_back(p);
        o.positions.push_back({p.x, p.y, 0});
        uv.index.push_back(uint32_t(k));
      }
      o.triangles = {{0, 1, 2}};
      o.uvs.push_back(uv);
      m.objects.push_back(o);
    }
  return m;
}

// Level-l texels whose 2^l block holds a covered texel but whose box-filtered mask is below 1.
size_t background_in_footprints(const GBuffer& g, const std::vector<uint8_t>& filled, int level) {
  Image mask(g.width, g.height, 1);
  for (size_t p = 0; p < filled.size(); ++p) mask.pixels[p] = filled[p];
  MipOptions o;
  o.max_levels = level + 1;
  const std::vector<Image> levels = build_mip_chain(mask, o);
  const Image& l = levels[level];
  const int b = 1 << level;
  size_t bad = 0;
  for (int y = 0; y < l.height; ++y)
    for (int x = 0; x < l.width; ++x) {
      bool chart = false;
      for (int yy = y * b; yy < (y + 1) * b && !chart; ++yy)
        for (int xx = x * b; xx < (x + 1) * b && !chart; ++xx) chart = g.coverage(xx, yy) > 0;
      if (chart && l.at(x, y)[0] < 1.0f - 1e-6f) ++bad;
    }
  return bad;
}

TEST(Padding, DefaultPaddingKeepsProtectedMipLevelsFreeOfBackground) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const Model m = chart_layout(seed);
    RasterOptions opt;
    opt.width = opt.height = 256;
    opt.supersample = 4;
    const GBuffer g = rasterize(m, opt);
    for (PaddingMode mode : {PaddingMode::Flood, PaddingMode::Jump, PaddingMode::PushPull}) {
      Image img(256, 256, 1);
      std::vector<uint8_t> filled(size_t(256) * 256, 0);
      for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x)
          if (g.coverage(x, y) > 0) {
            filled[size_t(y) * 256 + x] = 1;
            img.at(x, y)[0] = float(g.sample(x, y, 0).covered() ? g.sample(x, y, 0).object + 1 : 1);
          }
      std::vector<uint8_t> weak = filled;
      Image weak_img = img;
      pad(img, filled, kDefaultPadding, mode);
      for (int level = 0; level <= kDefaultProtectedMipLevel; ++level)
        EXPECT_EQ(background_in_footprints(g, filled, level), 0u) << "seed " << seed << " mode " << int(mode) << " level " << level;
      // The bound is tight enough to matter: padding for level 2 leaves background at level 3
      // (push-pull fills everything, so only the radius-bound modes can fail).
      if (mode != PaddingMode::PushPull) {
        pad(weak_img, weak, padding_for_mip_level(kDefaultProtectedMipLevel - 1), mode);
        EXPECT_GT(background_in_footprints(g, weak, kDefaultProtectedMipLevel), 0u) << "seed " << seed;
      }
    }
  }
}

}  // namespace
}  // namespace kiln
