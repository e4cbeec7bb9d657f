// MIP chains: sizes, constants, mean preservation, normals, linear light, alpha, files.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/mip.h"
#include "test_support.h"

namespace kiln {
namespace {

const MipFilter kFilters[] = {MipFilter::Box, MipFilter::Kaiser, MipFilter::Lanczos};

double mean(const Image& img, int channel) {
  double s = 0;
  for (size_t i = channel; i < img.pixels.size(); i += img.channels) s += img.pixels[i];
  return s / (double(img.width) * img.height);
}

TEST(Mip, LevelSizesHalveWithFloorDownToOne) {
  Image img(13, 6, 1, 0.25f);
  const std::vector<Image> levels = build_mip_chain(img);
  const int want[][2] = {{13, 6}, {6, 3}, {3, 1}, {1, 1}};
  ASSERT_EQ(levels.size(), 4u);
  for (size_t k = 0; k < levels.size(); ++k) {
    EXPECT_EQ(levels[k].width, want[k][0]);
    EXPECT_EQ(levels[k].height, want[k][1]);
  }
  MipOptions two;
  two.max_levels = 2;
  EXPECT_EQ(build_mip_chain(img, two).size(), 2u);
  EXPECT_EQ(build_mip_chain(Image(1, 1, 3, 0.5f)).size(), 1u);
}

TEST(Mip, ConstantImageStaysConstantForEveryFilterAndSize) {
  for (MipFilter f : kFilters)
    for (auto [w, h] : {std::pair{64, 64}, {17, 9}, {7, 31}, {5, 1}}) {
      Image img(w, h, 4);
      for (size_t i = 0; i < img.pixels.size(); i += 4) img.pixels[i] = 0.3f, img.pixels[i + 1] = 0.7f, img.pixels[i + 2] = 2.5f, img.pixels[i + 3] = 0.6f;
      MipOptions o;
      o.filter = f;
      for (const Image& l : build_mip_chain(img, o))
        for (size_t i = 0; i < l.pixels.size(); i += 4) {
          ASSERT_NEAR(l.pixels[i], 0.3f, 1e-6) << w << "x" << h << " filter " << int(f);
          ASSERT_NEAR(l.pixels[i + 1], 0.7f, 1e-6);
          ASSERT_NEAR(l.pixels[i + 2], 2.5f, 1e-6);
          ASSERT_NEAR(l.pixels[i + 3], 0.6f, 1e-6);
        }
    }
}

TEST(Mip, EvenBoxIsTheTwoByTwoAverage) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(0, 1);
  Image one(8, 6, 1);
  for (float& v : one.pixels) v = d(rng);
  Image l = downsample(one);
  ASSERT_EQ(l.width, 4);
  ASSERT_EQ(l.height, 3);
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      double want = (one.at(2 * x, 2 * y)[0] + one.at(2 * x + 1, 2 * y)[0] + one.at(2 * x, 2 * y + 1)[0] +
                     one.at(2 * x + 1, 2 * y + 1)[0]) / 4.0;
      EXPECT_NEAR(l.at(x, y)[0], want, 1e-6);
    }
}

TEST(Mip, OddSizeBoxPreservesTheMeanAndWeighsByArea) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> d(0, 1);
  for (auto [w, h] : {std::pair{7, 5}, {9, 9}, {3, 8}, {101, 37}}) {
    Image img(w, h, 1);
    for (float& v : img.pixels) v = d(rng);
    Image l = downsample(img);
    EXPECT_NEAR(mean(l, 0), mean(img, 0), 1e-6) << w << "x" << h;
  }
  // A 3x1 row (1, 2, 4) to one texel: the plain mean, not texel 0 and 1 only.
  Image row(3, 1, 1);
  row.pixels = {1, 2, 4};
  EXPECT_NEAR(downsample(row).pixels[0], 7.0 / 3, 1e-6);
  // 5 -> 2: output 0 covers texels 0, 1 and half of 2.
  Image five(5, 1, 1);
  five.pixels = {1, 2, 3, 4, 5};
  Image two = downsample(five);
  EXPECT_NEAR(two.pixels[0], (1 + 2 + 0.5 * 3) / 2.5, 1e-6);
  EXPECT_NEAR(two.pixels[1], (0.5 * 3 + 4 + 5) / 2.5, 1e-6);
}

TEST(Mip, WindowedSincFiltersAreSymmetricAndSharperThanBox) {
  // A centered impulse stays centered and symmetric; Lanczos and Kaiser keep more of it than box.
  Image img(32, 1, 1, 0.0f);
  img.pixels[15] = img.pixels[16] = 1;
  double peak[3];
  for (int f = 0; f < 3; ++f) {
    MipOptions o;
    o.filter = kFilters[f];
    Image l = downsample(img, o);
    for (int x = 0; x < 16; ++x) EXPECT_NEAR(l.pixels[x], l.pixels[15 - x], 1e-6);
    EXPECT_NEAR(mean(l, 0), mean(img, 0), 1e-3);
    peak[f] = l.pixels[7];
  }
  EXPECT_GT(peak[1], peak[0]);
  EXPECT_GT(peak[2], peak[0]);
}

TEST(Mip, NormalMapLevelsHaveUnitNormals) {
  std::mt19937 rng(3);
  std::normal_distribution<double> d(0, 1);
  for (MipFilter f : kFilters)
    for (auto [w, h] : {std::pair{32, 32}, {21, 11}}) {
      Image img(w, h, 3);
      for (size_t i = 0; i < img.pixels.size(); i += 3) {
        Vec3 n = normalize(Vec3{d(rng), d(rng), std::abs(d(rng)) + 0.2});
        img.pixels[i] = float(n.x * 0.5 + 0.5), img.pixels[i + 1] = float(n.y * 0.5 + 0.5), img.pixels[i + 2] = float(n.z * 0.5 + 0.5);
      }
      MipOptions o;
      o.filter = f;
      o.normal_map = true;
      const std::vector<Image> levels = build_mip_chain(img, o);
      for (size_t k = 1; k < levels.size(); ++k)
        for (size_t i = 0; i < levels[k].pixels.size(); i += 3) {
          const float* p = &levels[k].pixels[i];
          const double len = length(Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1});
          ASSERT_NEAR(len, 1.0, 1e-5) << "level " << k;
        }
      // Without renormalization the averages of differing normals are shorter: the test bites.
      o.normal_map = false;
      const Image plain = build_mip_chain(img, o)[1];
      const float* p = plain.at(0, 0);
      EXPECT_LT(length(Vec3{2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1}), 0.99);
    }
  // Opposite normals average to zero: +z, not NaN.
  Image opp(2, 1, 3);
  opp.pixels = {0.5f, 0.5f, 0.0f, 0.5f, 0.5f, 1.0f};
  MipOptions o;
  o.normal_map = true;
  Image l = downsample(opp, o);
  EXPECT_EQ(l.pixels, (std::vector<float>{0.5f, 0.5f, 1.0f}));
  EXPECT_THROW(build_mip_chain(Image(4, 4, 2), o), Error);
}

TEST(Mip, SrgbImagesAreFilteredInLinearLight) {
  // A checkerboard of black and sRGB code 188 (linear 0.5) read from an 8-bit sRGB PNG: the
  // linear-light average is 0.25. Averaging the codes instead would give code 94, linear 0.11.
  auto dir = test::temp_dir("mip-srgb");
  const float gray = float(std::pow((188 / 255.0 + 0.055) / 1.055, 2.4));
  Image img(8, 8, 3);
  img.color_space = ColorSpace::sRGB;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x)
      for (int c = 0; c < 3; ++c) img.at(x, y)[c] = (x + y) % 2 ? gray : 0.0f;
  write_image(img, dir / "checker.png", {PixelType::UInt8});
  const std::vector<Image> levels = build_mip_chain(read_image(dir / "checker.png"));
  EXPECT_EQ(levels[1].color_space, ColorSpace::sRGB);
  for (float v : levels[1].pixels) EXPECT_NEAR(v, gray / 2, 1e-6);
  // Written and read back as sRGB, it stays linear 0.25 to 8-bit precision.
  write_image(levels[1], dir / "level1.png", {PixelType::UInt8});
  for (float v : read_image(dir / "level1.png").pixels) EXPECT_NEAR(v, gray / 2, 0.003);
}

TEST(Mip, TransparentTexelsDoNotTintTheirNeighbours) {
  // Red texels with alpha 0 next to blue texels with alpha 1: the average is pure blue.
  Image img(2, 2, 4);
  img.pixels = {1, 0, 0, 0, 0, 0, 1, 1, 0, 0, 1, 1, 1, 0, 0, 0};
  MipOptions o;
  o.preserve_alpha_coverage = false;
  Image l = downsample(img, o);
  EXPECT_NEAR(l.pixels[0], 0.0f, 1e-6);
  EXPECT_NEAR(l.pixels[2], 1.0f, 1e-6);
  EXPECT_NEAR(l.pixels[3], 0.5f, 1e-6);
}

TEST(Mip, AlphaCoverageIsPreservedDownTheChain) {
  // Sparse alpha-tested detail (alpha = u^2, u uniform): averaging pulls alpha toward its mean
  // 1/3, below the cutoff, so plain filtering thins the coverage out level after level.
  const int w = 128;
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> d(0, 1);
  Image img(w, w, 4, 1.0f);
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) {
      const float u = d(rng);
      img.at(x, y)[3] = u * u;
    }
  auto coverage = [](const Image& l) {
    size_t n = 0;
    for (size_t i = 3; i < l.pixels.size(); i += 4) n += l.pixels[i] >= 0.5f;
    return double(n) / (double(l.width) * l.height);
  };
  const double target = coverage(img);
  MipOptions o;
  const std::vector<Image> levels = build_mip_chain(img, o);
  for (size_t k = 1; k < 5; ++k)
    EXPECT_NEAR(coverage(levels[k]), target, 1.0 / (levels[k].width * levels[k].height) + 1e-9) << "level " << k;
  o.preserve_alpha_coverage = false;
  EXPECT_LT(coverage(build_mip_chain(img, o)[2]), target - 0.1);  // what preservation fixes
}

TEST(Mip, TiledFileHoldsEveryLevel) {
  auto dir = test::temp_dir("mip-tiled");
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> d(0, 1);
  Image img(40, 24, 3);
  for (float& v : img.pixels) v = d(rng);
  const std::vector<Image> levels = build_mip_chain(img);
  for (const char* name : {"t.exr", "t.tif"}) {
    write_mipmapped_image(levels, dir / name, {PixelType::Float});
    const std::vector<Image> back = read_image_levels(dir / name);
    ASSERT_EQ(back.size(), levels.size()) << name;
    for (size_t k = 0; k < levels.size(); ++k) EXPECT_EQ(back[k].pixels, levels[k].pixels) << name << " level " << k;
  }
  EXPECT_THROW(write_mipmapped_image(levels, dir / "t.png"), Error);
  std::vector<Image> wrong = levels;
  wrong[1] = Image(5, 5, 3);
  EXPECT_THROW(write_mipmapped_image(wrong, dir / "w.exr"), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "w.exr"));
}

TEST(Mip, LevelPathsAndFilterNames) {
  EXPECT_EQ(mip_level_path("out/a.png", 3), std::filesystem::path("out/a.mip3.png"));
  EXPECT_EQ(parse_mip_filter("lanczos"), MipFilter::Lanczos);
  EXPECT_THROW(parse_mip_filter("gauss"), Error);
}

}  // namespace
}  // namespace kiln
