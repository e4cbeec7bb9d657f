// PNG goes through libpng, other formats through the OpenImageIO module (raster/src/image_module.h):
// both codecs must store and read the same values and colour tags, so a file means the same
// whichever reads it.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

#include <zlib.h>

#include "../../raster/src/image_module.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

Image random_image(int w, int h, int c, unsigned seed, ColorSpace cs) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(0.0f, 1.0f);
  Image img(w, h, c);
  for (float& v : img.pixels) v = d(rng);
  img.color_space = cs;
  return img;
}

Image module_read(const fs::path& path) {
  std::vector<Image> levels;
  std::string e = detail::image_module().read(path.string(), false, levels);
  EXPECT_EQ(e, "");
  return levels.empty() ? Image() : levels[0];
}

void expect_same(const Image& a, const Image& b) {
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ASSERT_EQ(a.channels, b.channels);
  EXPECT_EQ(a.color_space, b.color_space);
  double worst = 0;
  for (size_t i = 0; i < a.pixels.size(); ++i) worst = std::max(worst, std::abs(double(a.pixels[i]) - b.pixels[i]));
  EXPECT_LT(worst, 1e-6);
}

TEST(ImageCodecs, KilnPngsReadTheSameThroughOpenImageIO) {
  const fs::path dir = test::temp_dir("codecs_kiln_png");
  for (int c = 1; c <= 4; ++c)
    for (PixelType type : {PixelType::UInt8, PixelType::UInt16})
      for (ColorSpace cs : {ColorSpace::Linear, ColorSpace::sRGB}) {
        SCOPED_TRACE("channels " + std::to_string(c) + (type == PixelType::UInt8 ? " 8" : " 16") + "-bit" +
                     (cs == ColorSpace::sRGB ? " sRGB" : " linear"));
        const fs::path f = dir / "a.png";
        write_image(random_image(13, 7, c, unsigned(c), cs), f, {type});
        expect_same(read_image(f), module_read(f));
      }
}

TEST(ImageCodecs, LargePngsDeflatedInBandsReadBackExactly) {
  // Several MiB of image data: kiln deflates it in bands of rows on every core, one stream.
  const fs::path dir = test::temp_dir("codecs_bands");
  for (int c : {1, 3, 4})
    for (PixelType type : {PixelType::UInt8, PixelType::UInt16}) {
      SCOPED_TRACE("channels " + std::to_string(c) + (type == PixelType::UInt8 ? " 8" : " 16") + "-bit");
      const Image img = random_image(700, 901, c, 40u + unsigned(c), ColorSpace::Linear);
      const fs::path f = dir / "big.png";
      write_image(img, f, {type});
      const Image back = read_image(f);
      expect_same(back, module_read(f));  // OpenImageIO's own libpng reading agrees
      const double step = type == PixelType::UInt8 ? 1.0 / 255 : 1.0 / 65535;
      double worst = 0;
      for (size_t i = 0; i < img.pixels.size(); ++i) worst = std::max(worst, std::abs(double(back.pixels[i]) - img.pixels[i]));
      EXPECT_LE(worst, 0.5 * step + 1e-7);
    }
}

TEST(ImageCodecs, OpenImageIOPngsReadTheSameThroughLibpng) {
  const fs::path dir = test::temp_dir("codecs_oiio_png");
  for (int c = 1; c <= 4; ++c)
    for (ColorSpace cs : {ColorSpace::Linear, ColorSpace::sRGB}) {
      const fs::path f = dir / "b.png";
      const Image img = random_image(9, 11, c, 7u + unsigned(c), cs);
      ASSERT_EQ(detail::image_module().write(img, f.string(), f.string(), PixelType::UInt16, {}), "");
      expect_same(read_image(f), module_read(f));
    }
}

TEST(ImageCodecs, UntaggedPngIsSrgbForBothCodecs) {
  // Blender's mask carries no gAMA, sRGB or text chunk: PNG's default, sRGB, applies.
  const fs::path f = test::data_dir() / "golden" / "bunny_low_uvmask_1024.png";
  Image a = read_image(f);
  EXPECT_EQ(a.color_space, ColorSpace::sRGB);
  expect_same(a, module_read(f));
}

TEST(ImageCodecs, PaletteLowBitDepthAndInterlacedPngsDecodeAsOpenImageIODoes) {
  // Hand-made files of the fuzz corpus: a 2-bit palette with tRNS, 1-bit grey with gAMA 1/2.2
  // (not sRGB, so read as is), Adam7-interlaced RGB.
  const fs::path dir = fs::path(KILN_TEST_DATA).parent_path() / "fuzz/corpus/png";
  for (const char* f : {"palette_2bit.png", "grey_1bit_gamma.png", "rgb_adam7.png"}) {
    SCOPED_TRACE(f);
    expect_same(read_image(dir / f), module_read(dir / f));
  }
  Image palette = read_image(dir / "palette_2bit.png");
  ASSERT_EQ(palette.channels, 4);
  EXPECT_FLOAT_EQ(palette.at(0, 0)[0], 1.0f);              // entry 0: red, opaque
  EXPECT_NEAR(palette.at(1, 0)[3], 128 / 255.0, 1e-6);    // entry 1: half transparent
  EXPECT_NEAR(read_image(dir / "grey_1bit_gamma.png").at(0, 0)[0], 1.0, 1e-6);  // bit 1 = white, not decoded
}

TEST(ImageCodecs, ReaderFollowsTheContentNotTheName) {
  const fs::path dir = test::temp_dir("codecs_sniff");
  const Image img = random_image(5, 4, 3, 3, ColorSpace::Linear);
  write_image(img, dir / "x.png", {PixelType::UInt16});
  fs::copy_file(dir / "x.png", dir / "x.tif", fs::copy_options::overwrite_existing);
  write_image(img, dir / "y.tif", {PixelType::UInt16});
  fs::copy_file(dir / "y.tif", dir / "y.png", fs::copy_options::overwrite_existing);
  expect_same(read_image(dir / "x.tif"), read_image(dir / "x.png"));
  expect_same(read_image(dir / "y.png"), read_image(dir / "y.tif"));
}

TEST(ImageCodecs, TruncatedPngIsRefusedNamingTheFile) {
  const fs::path dir = test::temp_dir("codecs_truncated");
  const fs::path f = dir / "cut.png";
  write_image(random_image(64, 64, 3, 5, ColorSpace::Linear), f, {PixelType::UInt16});
  fs::resize_file(f, fs::file_size(f) / 2);
  try {
    read_image(f);
    FAIL() << "a truncated PNG was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(f.string() + ": not a readable image"), std::string::npos) << e.what();
  }
}

TEST(ImageCodecs, EveryFuzzCorpusPngReadsOrIsRefusedCleanly) {
  // Includes the inputs fuzzing found: chunks claiming gigabytes in a 116-byte file, which libpng
  // would allocate before noticing the file ends.
  const fs::path dir = fs::path(KILN_TEST_DATA).parent_path() / "fuzz/corpus/png";
  size_t files = 0, refused = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    ++files;
    try {
      Image img = read_image(e.path());
      for (float v : img.pixels) ASSERT_TRUE(v >= 0.0f && v <= 1.0f) << e.path();
    } catch (const Error& err) {
      ++refused;
      EXPECT_EQ(std::string(err.what()).rfind(e.path().string() + ": ", 0), 0u) << err.what();
    }
  }
  EXPECT_GE(files, 13u);
  EXPECT_GE(refused, 2u);
}

TEST(ImageCodecs, TinyPngDeclaringAHugeImageIsRefusedBeforeAllocating) {
  // IHDR of 8000 x 8000 16-bit RGBA (512 MB of pixels) and a 2-byte IDAT: a file of 59 bytes.
  auto be32 = [](std::string& s, uint32_t v) {
    for (int k = 3; k >= 0; --k) s += char((v >> (8 * k)) & 255);
  };
  std::string ihdr = "IHDR";
  be32(ihdr, 8000), be32(ihdr, 8000);
  ihdr += std::string("\x10\x06\x00\x00\x00", 5);
  std::string file = "\x89PNG\r\n\x1a\n";
  be32(file, 13);
  file += ihdr;
  be32(file, uint32_t(crc32(0, reinterpret_cast<const Bytef*>(ihdr.data()), uInt(ihdr.size()))));
  std::string idat = std::string("IDAT\x78\x9c", 6);  // the start of a zlib stream, nothing more
  be32(file, 2);
  file += idat;
  be32(file, uint32_t(crc32(0, reinterpret_cast<const Bytef*>(idat.data()), uInt(idat.size()))));
  file += std::string("\0\0\0\0IEND\xae\x42\x60\x82", 12);
  const fs::path f = test::temp_dir("codecs_huge") / "huge.png";
  test::write_file(f, file);
  try {
    read_image(f);
    FAIL() << "read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("8000x8000 pixels cannot fit"), std::string::npos) << e.what();
  }
}

TEST(ImageCodecs, PngHoldsAtMostFourChannels) {
  const fs::path dir = test::temp_dir("codecs_channels");
  EXPECT_THROW(write_image(Image(4, 4, 5), dir / "five.png"), Error);
  EXPECT_FALSE(fs::exists(dir / "five.png"));
}

}  // namespace
}  // namespace kiln
