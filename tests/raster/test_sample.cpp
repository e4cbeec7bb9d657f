// Texture lookups: texel-center conventions, exactness of bilinear, trilinear levels, wraps.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/sample.h"

namespace kiln {
namespace {

// A 1-row image holding 0, 1, ..., w-1.
Image ramp(int w) {
  Image img(w, 1, 1);
  for (int x = 0; x < w; ++x) img.at(x, 0)[0] = float(x);
  return img;
}

float nearest(const Image& img, double u, double v, Wrap wu, Wrap wv) {
  float out;
  sample_nearest(img, {u, v}, wu, wv, &out);
  return out;
}
float bilinear(const Image& img, double u, double v, Wrap wu, Wrap wv) {
  float out;
  sample_bilinear(img, {u, v}, wu, wv, &out);
  return out;
}

TEST(Sample, BilinearReproducesAnyBilinearFunction) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> coef(-3, 3);
  const int w = 23, h = 17;
  for (int trial = 0; trial < 5; ++trial) {
    double a[3][4];
    for (auto& ch : a)
      for (double& k : ch) k = coef(rng);
    // f(s, t) = a0 + a1 s + a2 t + a3 s t in continuous texel coordinates (texel centers at integers).
    auto f = [&](int ch, double s, double t) { return a[ch][0] + a[ch][1] * s + a[ch][2] * t + a[ch][3] * s * t; };
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        for (int ch = 0; ch < 3; ++ch) img.at(x, y)[ch] = float(f(ch, x, y));
    std::uniform_real_distribution<double> us(0.5 / w, 1 - 0.5 / w), vs(0.5 / h, 1 - 0.5 / h);
    for (int k = 0; k < 500; ++k) {
      const Vec2 uv{us(rng), vs(rng)};
      float out[3];
      sample_bilinear(img, uv, Wrap::Clamp, Wrap::Clamp, out);
      const double s = uv.x * w - 0.5, t = (1 - uv.y) * h - 0.5;
      for (int ch = 0; ch < 3; ++ch) EXPECT_NEAR(out[ch], f(ch, s, t), 2e-5 * (1 + std::abs(f(ch, s, t))));
    }
  }
}

TEST(Sample, TexelCentersReturnTheTexelForBothFilters) {
  Image img(5, 4, 2);
  for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = float(i) * 0.37f - 2.0f;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 5; ++x) {
      const Vec2 uv{(x + 0.5) / 5, 1 - (y + 0.5) / 4};
      float n[2], b[2];
      sample_nearest(img, uv, Wrap::Repeat, Wrap::Repeat, n);
      sample_bilinear(img, uv, Wrap::Repeat, Wrap::Repeat, b);
      for (int c = 0; c < 2; ++c) {
        EXPECT_EQ(n[c], img.at(x, y)[c]);
        EXPECT_EQ(b[c], img.at(x, y)[c]);
      }
    }
}

TEST(Sample, BilinearBlendsFromTheFirstTexelNotPastTheSecond) {
  // Between centers of texels holding 10 and 20, a quarter of the way: 12.5 (the notes'
  // colour1 + s (colour1 - colour0) would give 22.5).
  Image img(2, 1, 1);
  img.pixels = {10, 20};
  EXPECT_FLOAT_EQ(bilinear(img, (0.5 + 0.25) / 2, 0.5, Wrap::Clamp, Wrap::Clamp), 12.5f);
  // v up: the top row is v near 1.
  Image col(1, 2, 1);
  col.pixels = {1, 3};  // top, bottom
  EXPECT_FLOAT_EQ(bilinear(col, 0.5, 0.75, Wrap::Clamp, Wrap::Clamp), 1.0f);
  EXPECT_FLOAT_EQ(bilinear(col, 0.5, 0.5, Wrap::Clamp, Wrap::Clamp), 2.0f);
  EXPECT_FLOAT_EQ(nearest(col, 0.5, 0.9, Wrap::Clamp, Wrap::Clamp), 1.0f);
}

TEST(Sample, WrapIndexModes) {
  // Repeat: period 4. Clamp: edge texels. Mirror: 0 1 2 3 3 2 1 0 0 1 ...
  const int repeat[] = {2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0};
  const int clamp[] = {0, 0, 0, 1, 2, 3, 3, 3, 3, 3, 3};
  const int mirror[] = {1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0};
  for (int i = -2; i <= 8; ++i) {
    EXPECT_EQ(wrap_index(i, 4, Wrap::Repeat), repeat[i + 2]) << i;
    EXPECT_EQ(wrap_index(i, 4, Wrap::Clamp), clamp[i + 2]) << i;
    EXPECT_EQ(wrap_index(i, 4, Wrap::Mirror), mirror[i + 2]) << i;
  }
  EXPECT_EQ(wrap_index(-9, 4, Wrap::Mirror), 0);  // -9 = -16 + 7, and 7 mirrors to 0
  EXPECT_EQ(wrap_index(-9, 4, Wrap::Repeat), 3);
}

TEST(Sample, NearestWrapsAtAndPastTheEdges) {
  const Image r = ramp(4);
  struct Case {
    double u;
    float repeat, clamp, mirror;
  };
  for (Case c : {Case{0.0, 0, 0, 0}, Case{0.999, 3, 3, 3}, Case{1.0, 0, 3, 3}, Case{-0.1, 3, 0, 0},
                 Case{1.1, 0, 3, 3}, Case{1.3, 1, 3, 2}, Case{-0.3, 2, 0, 1}, Case{2.1, 0, 3, 0}, Case{-1.1, 3, 0, 3}}) {
    EXPECT_EQ(nearest(r, c.u, 0.5, Wrap::Repeat, Wrap::Clamp), c.repeat) << c.u;
    EXPECT_EQ(nearest(r, c.u, 0.5, Wrap::Clamp, Wrap::Clamp), c.clamp) << c.u;
    EXPECT_EQ(nearest(r, c.u, 0.5, Wrap::Mirror, Wrap::Clamp), c.mirror) << c.u;
  }
}

TEST(Sample, BilinearWrapsAtAndPastTheEdges) {
  const Image r = ramp(4);
  struct Case {
    double u;
    float repeat, clamp, mirror;
  };
  // u = 0 is half a texel left of texel 0's center: repeat blends texels 3 and 0, clamp and
  // mirror read texel 0 twice. u = 1.125 is the center of texel index 4.
  for (Case c : {Case{0.0, 1.5, 0, 0}, Case{1.0, 1.5, 3, 3}, Case{1.125, 0, 3, 3}, Case{-0.125, 3, 0, 0},
                 Case{1.25, 0.5, 3, 2.5}, Case{-0.25, 2.5, 0, 0.5}, Case{0.0625, 0.75, 0, 0}}) {
    EXPECT_FLOAT_EQ(bilinear(r, c.u, 0.5, Wrap::Repeat, Wrap::Clamp), c.repeat) << c.u;
    EXPECT_FLOAT_EQ(bilinear(r, c.u, 0.5, Wrap::Clamp, Wrap::Clamp), c.clamp) << c.u;
    EXPECT_FLOAT_EQ(bilinear(r, c.u, 0.5, Wrap::Mirror, Wrap::Clamp), c.mirror) << c.u;
  }
}

TEST(Sample, WrapModesArePerAxis) {
  // A column ramp: top row 0 ... bottom row 3; v past the top (v > 1) reads rows above row 0.
  Image col(1, 4, 1);
  col.pixels = {0, 1, 2, 3};
  EXPECT_EQ(nearest(col, 0.5, 1.1, Wrap::Clamp, Wrap::Repeat), 3.0f);  // row -1 -> 3
  EXPECT_EQ(nearest(col, 0.5, 1.1, Wrap::Repeat, Wrap::Mirror), 0.0f);  // row -1 -> 0
  EXPECT_EQ(nearest(col, 0.5, 1.1, Wrap::Mirror, Wrap::Clamp), 0.0f);
  EXPECT_EQ(nearest(col, 0.5, -0.3, Wrap::Clamp, Wrap::Mirror), 2.0f);  // row 5 -> 2
  EXPECT_EQ(nearest(col, 7.3, -0.3, Wrap::Repeat, Wrap::Repeat), 1.0f);  // u wraps too, single column
}

TEST(Sample, NonFiniteAndFarUvsStayFinite) {
  const Image r = ramp(4);
  for (double u : {double(NAN), double(INFINITY), -double(INFINITY), 1e300, -1e17})
    for (Wrap wrap : {Wrap::Repeat, Wrap::Clamp, Wrap::Mirror}) {
      float b = bilinear(r, u, 0.5, wrap, wrap), n = nearest(r, u, 0.5, wrap, wrap);
      EXPECT_TRUE(std::isfinite(b) && b >= 0 && b <= 3) << u;
      EXPECT_TRUE(std::isfinite(n) && n >= 0 && n <= 3) << u;
    }
}

std::vector<Image> random_chain(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(0, 1);
  std::vector<Image> levels;
  while (true) {
    Image img(w, h, c);
    for (float& v : img.pixels) v = d(rng);
    levels.push_back(img);
    if (w == 1 && h == 1) break;
    w = std::max(1, w / 2), h = std::max(1, h / 2);
  }
  return levels;
}

TEST(Sample, TrilinearEqualsBilinearAtIntegerLod) {
  const std::vector<Image> levels = random_chain(64, 32, 3, 2);
  ASSERT_EQ(levels.size(), 7u);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> d(-0.2, 1.2);
  for (int k = 0; k < int(levels.size()); ++k) {
    // Footprint of 2^k level-0 texels along x (and a shorter one along y).
    const Vec2 dx{std::ldexp(1.0, k) / 64, 0}, dy{0, std::ldexp(1.0, k) / 64};
    EXPECT_EQ(lod_from_derivatives(dx, dy, 64, 32), double(k));
    for (int i = 0; i < 50; ++i) {
      const Vec2 uv{d(rng), d(rng)};
      float t[3], b[3];
      sample_trilinear(levels, uv, dx, dy, Wrap::Repeat, Wrap::Mirror, t);
      sample_bilinear(levels[k], uv, Wrap::Repeat, Wrap::Mirror, b);
      for (int c = 0; c < 3; ++c) EXPECT_EQ(t[c], b[c]) << "level " << k;
    }
  }
}

TEST(Sample, TrilinearBlendsTheTwoNearestLevelsAndClamps) {
  const std::vector<Image> levels = random_chain(16, 16, 1, 4);
  const Vec2 uv{0.3, 0.6};
  auto at = [&](int l) { return bilinear(levels[l], uv.x, uv.y, Wrap::Clamp, Wrap::Clamp); };
  float out;
  // rho = 2^1.25 texels: 3/4 of level 1 plus 1/4 of level 2.
  const double len = std::pow(2.0, 1.25) / 16;
  sample_trilinear(levels, uv, {len, 0}, {0, len / 3}, Wrap::Clamp, Wrap::Clamp, &out);
  EXPECT_NEAR(out, 0.75 * at(1) + 0.25 * at(2), 1e-6);
  // Magnification (rho < 1) reads level 0; a footprint larger than the image the last level.
  sample_trilinear(levels, uv, {0.1 / 16, 0}, {0, 0.1 / 16}, Wrap::Clamp, Wrap::Clamp, &out);
  EXPECT_EQ(out, at(0));
  sample_trilinear(levels, uv, {100, 0}, {0, 0}, Wrap::Clamp, Wrap::Clamp, &out);
  EXPECT_EQ(out, at(4));
  sample_trilinear(levels, uv, {0, 0}, {0, 0}, Wrap::Clamp, Wrap::Clamp, &out);  // zero footprint
  EXPECT_EQ(out, at(0));
  sample_lod(levels, uv, NAN, Wrap::Clamp, Wrap::Clamp, &out);
  EXPECT_EQ(out, at(0));
  EXPECT_THROW(sample_lod({}, uv, 0, Wrap::Clamp, Wrap::Clamp, &out), Error);
}

TEST(Sample, DispatchFollowsTheFilter) {
  const std::vector<Image> levels = random_chain(8, 8, 1, 7);
  const Vec2 uv{0.41, 0.77}, dx{4.0 / 8, 0}, dy{0, 0};
  float a, b;
  SampleOptions o;
  o.filter = Filter::Nearest;
  sample(levels, uv, dx, dy, o, &a);
  EXPECT_EQ(a, nearest(levels[0], uv.x, uv.y, Wrap::Repeat, Wrap::Repeat));
  o.filter = Filter::Bilinear;
  sample(levels, uv, dx, dy, o, &a);
  EXPECT_EQ(a, bilinear(levels[0], uv.x, uv.y, Wrap::Repeat, Wrap::Repeat));
  o.filter = Filter::Trilinear;
  sample(levels, uv, dx, dy, o, &a);
  sample_bilinear(levels[2], uv, Wrap::Repeat, Wrap::Repeat, &b);
  EXPECT_EQ(a, b);
}

}  // namespace
}  // namespace kiln
