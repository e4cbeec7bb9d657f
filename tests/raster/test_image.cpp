// Image files: round trips per format and type, sRGB encoding, failures leave nothing behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

Image random_image(int w, int h, int c, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(0.0f, 1.0f);
  Image img(w, h, c);
  for (float& v : img.pixels) v = d(rng);
  return img;
}

double max_difference(const Image& a, const Image& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.channels, b.channels);
  if (a.pixels.size() != b.pixels.size()) return INFINITY;
  double m = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) m = std::max(m, std::abs(double(a.pixels[i]) - b.pixels[i]));
  return m;
}

double srgb_decode(double c) { return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4); }

size_t entries(const fs::path& dir) {
  return size_t(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}));
}

TEST(Image, Png8RoundTripWithinHalfStep) {
  auto dir = test::temp_dir("png8");
  for (int c : {1, 2, 3, 4}) {
    Image img = random_image(13, 7, c, 1u + c);
    write_image(img, dir / "a.png", {PixelType::UInt8});
    Image back = read_image(dir / "a.png");
    EXPECT_LE(max_difference(img, back), 0.5 / 255 + 1e-7) << c << " channels";
    EXPECT_EQ(back.color_space, ColorSpace::Linear);
  }
}

TEST(Image, Png16RoundTripWithinHalfStep) {
  auto dir = test::temp_dir("png16");
  Image img = random_image(31, 9, 3, 7);
  write_image(img, dir / "a.png", {PixelType::UInt16});
  Image back = read_image(dir / "a.png");
  EXPECT_LE(max_difference(img, back), 0.5 / 65535 + 1e-7);
  EXPECT_EQ(back.color_space, ColorSpace::Linear);
}

TEST(Image, PngValuesRoundToNearestWithTiesUp) {
  // The integer a PNG stores is lround(clamp(v, 0, 1) * max) of the float in double, NaN 0: on
  // values that lie exactly on, just below and just above half steps, on out-of-range and
  // non-finite values, and on widths that are no multiple of the 8-value vector steps.
  auto dir = test::temp_dir("png_rounding");
  std::mt19937 rng(5);
  for (PixelType type : {PixelType::UInt8, PixelType::UInt16}) {
    const double max = type == PixelType::UInt8 ? 255 : 65535;
    std::vector<float> values = {-0.0f, 0.0f, -1e-30f, 1e-30f, 1.0f, 1.0000001f, -INFINITY, INFINITY, NAN, -NAN};
    std::uniform_int_distribution<int> step(0, int(max) - 1);
    while (values.size() < 3 * 37 * 5) {
      const float tie = float((step(rng) + 0.5) / max);
      values.insert(values.end(), {tie, std::nextafter(tie, 0.0f), std::nextafter(tie, 1.0f)});
    }
    values.resize(3 * 37 * 5);
    Image img(37, 5, 3);
    img.pixels = values;
    SCOPED_TRACE(type == PixelType::UInt8 ? "8-bit" : "16-bit");
    write_image(img, dir / "a.png", {type});
    const Image back = read_image(dir / "a.png");
    ASSERT_EQ(back.pixels.size(), values.size());
    for (size_t i = 0; i < values.size(); ++i) {
      const double v = std::isnan(values[i]) ? 0.0 : std::clamp(double(values[i]), 0.0, 1.0);
      ASSERT_EQ(std::lround(double(back.pixels[i]) * max), std::lround(v * max)) << "value " << values[i];
    }
  }
}

TEST(Image, FloatToPngFallsBackTo16Bit) {
  auto dir = test::temp_dir("pngfloat");
  Image img = random_image(8, 8, 3, 9);
  write_image(img, dir / "a.png", {PixelType::Float});
  EXPECT_LE(max_difference(img, read_image(dir / "a.png")), 0.5 / 65535 + 1e-7);
}

TEST(Image, IntegerFilesClampToUnitRange) {
  auto dir = test::temp_dir("clamp");
  Image img(3, 1, 1);
  img.pixels = {-0.5f, 1.7f, NAN};
  write_image(img, dir / "a.png", {PixelType::UInt8});
  Image back = read_image(dir / "a.png");
  EXPECT_EQ(back.pixels, (std::vector<float>{0.0f, 1.0f, 0.0f}));
}

TEST(Image, ExrFloatRoundTripIsExact) {
  auto dir = test::temp_dir("exr");
  Image img = random_image(17, 11, 4, 3);
  img.pixels[0] = -3.25f;  // outside [0,1] survives in float files
  img.pixels[1] = 1e6f;
  write_image(img, dir / "a.exr", {PixelType::Float});
  Image back = read_image(dir / "a.exr");
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_EQ(back.color_space, ColorSpace::Linear);
}

TEST(Image, ExrHalfRoundTripWithinHalfPrecision) {
  auto dir = test::temp_dir("exrhalf");
  Image img = random_image(9, 5, 3, 4);
  write_image(img, dir / "a.exr", {PixelType::Half});
  Image back = read_image(dir / "a.exr");
  for (size_t i = 0; i < img.pixels.size(); ++i) EXPECT_NEAR(back.pixels[i], img.pixels[i], img.pixels[i] / 1024.0);
  EXPECT_GT(max_difference(img, back), 0.0);  // really stored as half
}

TEST(Image, TiffFloatAnd16BitRoundTrip) {
  auto dir = test::temp_dir("tif");
  Image img = random_image(12, 10, 3, 5);
  write_image(img, dir / "f.tif", {PixelType::Float});
  EXPECT_EQ(read_image(dir / "f.tif").pixels, img.pixels);
  write_image(img, dir / "s.tiff", {PixelType::UInt16});
  EXPECT_LE(max_difference(img, read_image(dir / "s.tiff")), 0.5 / 65535 + 1e-7);
}

TEST(Image, SrgbPngStoresEncodedValuesAndDecodesOnRead) {
  auto dir = test::temp_dir("srgb");
  // Every 8-bit code: linear values that sRGB-encode exactly to k/255 come back exactly.
  Image img(256, 1, 1);
  img.color_space = ColorSpace::sRGB;
  for (int k = 0; k < 256; ++k) img.pixels[k] = float(srgb_decode(k / 255.0));
  write_image(img, dir / "c.png", {PixelType::UInt8});
  Image back = read_image(dir / "c.png");
  EXPECT_EQ(back.color_space, ColorSpace::sRGB);
  EXPECT_LE(max_difference(img, back), 1e-6);

  // A dark value survives far better than linear 8-bit allows (1/510): proof the file is
  // sRGB-encoded, not linear.
  Image dark(1, 1, 1, 0.001f);
  dark.color_space = ColorSpace::sRGB;
  write_image(dark, dir / "d.png", {PixelType::UInt8});
  EXPECT_NEAR(read_image(dir / "d.png").pixels[0], 0.001f, 1e-4);
  dark.color_space = ColorSpace::Linear;
  write_image(dark, dir / "l.png", {PixelType::UInt8});
  EXPECT_EQ(read_image(dir / "l.png").pixels[0], 0.0f);
}

TEST(Image, SrgbRoundTripsThroughTiffAndJpeg) {
  auto dir = test::temp_dir("srgbother");
  Image img(256, 1, 1);
  img.color_space = ColorSpace::sRGB;
  for (int k = 0; k < 256; ++k) img.pixels[k] = float(srgb_decode(k / 255.0));
  write_image(img, dir / "c.tif", {PixelType::UInt8});
  Image tif = read_image(dir / "c.tif");
  EXPECT_EQ(tif.color_space, ColorSpace::sRGB);
  EXPECT_LE(max_difference(img, tif), 1e-6);
  // JPEG is lossy, but a flat image survives to a code or two; its color space must too.
  Image flat(16, 16, 3, float(srgb_decode(0.5)));
  flat.color_space = ColorSpace::sRGB;
  write_image(flat, dir / "c.jpg", {PixelType::UInt8});
  Image jpg = read_image(dir / "c.jpg");
  EXPECT_EQ(jpg.color_space, ColorSpace::sRGB);
  EXPECT_NEAR(jpg.pixels[0], flat.pixels[0], 0.01);
}

TEST(Image, SrgbAlphaStaysLinear) {
  auto dir = test::temp_dir("srgba");
  Image img(1, 1, 4);
  img.color_space = ColorSpace::sRGB;
  img.pixels = {float(srgb_decode(100 / 255.0)), 0.0f, 1.0f, 0.5f};
  write_image(img, dir / "a.png", {PixelType::UInt16});
  Image back = read_image(dir / "a.png");
  EXPECT_NEAR(back.pixels[0], img.pixels[0], 1e-4);
  EXPECT_NEAR(back.pixels[3], 0.5f, 1.0 / 65535);
}

TEST(Image, SrgbExrStaysLinear) {
  auto dir = test::temp_dir("srgbexr");
  Image img = random_image(4, 4, 3, 8);
  img.color_space = ColorSpace::sRGB;
  write_image(img, dir / "a.exr", {PixelType::Float});
  Image back = read_image(dir / "a.exr");
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_EQ(back.color_space, ColorSpace::Linear);
}

TEST(Image, FailedWriteThrowsAndLeavesNoFile) {
  auto dir = test::temp_dir("fail");
  Image img = random_image(4, 4, 3, 1);
  const fs::path missing = dir / "no-such-dir" / "a.png";
  try {
    write_image(img, missing);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(missing.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(missing));
  EXPECT_FALSE(fs::exists(missing.parent_path()));
  EXPECT_EQ(entries(dir), 0u);

  // The target is a directory: nothing is replaced, no temporary is left.
  fs::create_directory(dir / "x.exr");
  EXPECT_THROW(write_image(img, dir / "x.exr"), Error);
  EXPECT_TRUE(fs::is_directory(dir / "x.exr"));
  EXPECT_EQ(entries(dir), 1u);
}

TEST(Image, FailedWriteKeepsTheOldFile) {
  auto dir = test::temp_dir("keep");
  Image good = random_image(4, 4, 3, 2);
  write_image(good, dir / "a.png", {PixelType::UInt16});
  Image bad = random_image(4, 4, 7, 3);  // PNG cannot hold 7 channels
  EXPECT_THROW(write_image(bad, dir / "a.png", {PixelType::UInt16}), Error);
  EXPECT_LE(max_difference(good, read_image(dir / "a.png")), 0.5 / 65535 + 1e-7);
  EXPECT_EQ(entries(dir), 1u);
}

TEST(Image, RejectsEmptyImageAndUnknownExtension) {
  auto dir = test::temp_dir("reject");
  EXPECT_THROW(write_image(Image{}, dir / "a.png"), Error);
  try {
    write_image(Image(2, 2, 1), dir / "a.notaformat");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a.notaformat"), std::string::npos) << e.what();
  }
  EXPECT_EQ(entries(dir), 0u);
}

TEST(Image, ReadingTextNamedPngThrowsNamingIt) {
  auto dir = test::temp_dir("text");
  auto p = test::write_file(dir / "x.png", "this is not an image\n");
  try {
    read_image(p);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("x.png"), std::string::npos) << e.what();
  }
}

TEST(Image, ReadingMissingFileThrowsNamingIt) {
  auto dir = test::temp_dir("missing");
  try {
    read_image(dir / "nothing.exr");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("nothing.exr"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_image(dir), Error);
}

}  // namespace
}  // namespace kiln
