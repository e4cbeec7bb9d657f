// Solid textures (kiln/bake/solid.h): improved gradient noise, patterns as functions of position,
// antialiasing by frequency clamping, the solid map across UV charts.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>

#include "kiln/bake/bake.h"
#include "kiln/bake/solid.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

TEST(SolidNoise, ZeroOnTheLatticeBoundedAndContinuous) {
  for (int i = -3; i <= 3; ++i)
    for (int j = -3; j <= 3; ++j) EXPECT_EQ(gradient_noise({double(i), double(j), 7.0}, 5), 0.0);
  double lo = 1, hi = -1, steepest = 0;
  for (int k = 0; k < 20000; ++k) {
    const Vec3 p{k * 0.0137, std::sin(k * 0.01) * 9, k * 0.0071 - 40};
    const double n = gradient_noise(p, 1);
    lo = std::min(lo, n), hi = std::max(hi, n);
    steepest = std::max(steepest, std::abs(gradient_noise(p + Vec3{1e-4, 0, 0}, 1) - n) / 1e-4);
  }
  EXPECT_GE(lo, -1.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_LT(lo, -0.4);  // it does swing both ways
  EXPECT_GT(hi, 0.4);
  EXPECT_LT(steepest, 4.0);  // the gradients are cube-edge vectors (|g| = sqrt 2): no jumps
  // Another seed, another lattice.
  EXPECT_NE(gradient_noise({0.3, 0.4, 0.5}, 1), gradient_noise({0.3, 0.4, 0.5}, 2));
}

TEST(SolidNoise, TooFineOctavesFadeToTheMean) {
  SolidSettings s;
  s.pattern = SolidPattern::Fbm;
  s.frequency = 1000;  // wavelength 1 mm
  double used = -1;
  // A texel footprint of 1 cm: every octave is below two footprints.
  EXPECT_EQ(solid_value({0.123, 0.456, 0.789}, s, 0.01, &used), 0.5);
  EXPECT_EQ(used, 0.0);
  // At a footprint of 0.1 mm: wavelengths of 1 and 0.5 mm (10 and 5 footprints) stay whole, 0.25 mm
  // (2.5 footprints, between two and four) at weight 2.5 / 2 - 1 = 1/4, the finer ones not at all.
  solid_value({0.123, 0.456, 0.789}, s, 1e-4, &used);
  EXPECT_NEAR(used, 2.25, 1e-9);
  for (SolidPattern p : {SolidPattern::Noise, SolidPattern::Turbulence, SolidPattern::Marble, SolidPattern::Wood,
                         SolidPattern::Cells}) {
    s.pattern = p;
    const double v = solid_value({0.1, 0.2, 0.3}, s, 1.0);  // everything far below the footprint
    EXPECT_TRUE(std::isfinite(v));
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
    EXPECT_EQ(v, solid_value({5.1, -2.2, 9.3}, s, 1.0)) << int(p) << ": a clamped pattern is the same everywhere";
  }
  EXPECT_THROW(parse_solid_pattern("plaid"), Error);
}

// Two charts of one square: A in the lower-left quadrant, B the same square turned by 90 degrees
// in the upper-right one. Texel centres of both land on the same 3D points, so a solid map must
// give them the same colour: it is a function of position, not of the layout.
Model two_charts_of_one_square(int cells) {
  Model m = test::unit_square(cells, 3);
  Object b = m.objects[0];
  for (Vec2& uv : m.objects[0].uvs[0].values) uv = {uv.x * 0.5, uv.y * 0.5};
  for (Vec2& uv : b.uvs[0].values) uv = {0.5 + uv.y * 0.5, 0.5 + (1 - uv.x) * 0.5};
  b.name = std::string(1, 'b');  // not = "b": GCC 12's -Wrestrict false positive (GCC bug 105329)
  m.objects.push_back(b);
  return m;
}

TEST(SolidMap, TexelsOfDifferentChartsAtOnePointAgree) {
  const Model m = two_charts_of_one_square(4);
  const int N = 64, H = N / 2;
  for (SolidPattern p : {SolidPattern::Fbm, SolidPattern::Marble, SolidPattern::Wood, SolidPattern::Cells}) {
    BakeSettings s;
    s.maps = {MapKind::Solid};
    s.width = s.height = N;
    s.padding = 0;
    s.solid.pattern = p;
    s.solid.frequency = 3;
    s.solid.axis = {1, 2, 0.5};
    BakeResult r = bake(m, s);
    const Image& img = r.maps[0].image;
    ASSERT_EQ(r.maps[0].name, "solid");
    double worst = 0, spread = 0;
    for (int j = 0; j < H; ++j)
      for (int i = 0; i < H; ++i) {
        // Chart A texel (i, row N-1-j) has centre (x, y) = ((i+.5)/H, (j+.5)/H); in chart B that
        // point is at u = 0.5 + y/2, v = 0.5 + (1-x)/2: column H + j, row from the top H-1-... .
        const float* a = img.at(i, N - 1 - j);
        const int bx = H + j, by_from_bottom = H + (H - 1 - i);
        const float* b = img.at(bx, N - 1 - by_from_bottom);
        for (int c = 0; c < 3; ++c) worst = std::max(worst, double(std::abs(a[c] - b[c])));
        spread = std::max(spread, double(std::abs(a[0] - img.at(0, N - 1)[0])));
      }
    EXPECT_LT(worst, 1e-3) << "pattern " << int(p);
    EXPECT_GT(spread, 0.05) << "pattern " << int(p) << " is flat: the test would not see a layout dependence";
    ASSERT_TRUE(r.stats[0].octaves.has_value());
  }
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

TEST(SolidMap, TheSeedChangesItAndTheSameSeedReproducesItByteForByte) {
  auto dir = test::temp_dir("solid_seed");
  save_obj(two_charts_of_one_square(3), dir / "sq.obj");
  auto run = [&](const std::string& name, int seed) {
    auto r = test::run_kiln("bake --low " + test::shell_quote(dir / "sq.obj") + " --maps solid --solid marble --size 64 " +
                            "--solid-frequency 2 --solid-seed " + std::to_string(seed) + " --quiet --out " +
                            test::shell_quote(dir / name));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return file_bytes(dir / name / "solid.png");
  };
  const std::string a = run("a", 1), again = run("again", 1), other = run("other", 2);
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(a == again);
  EXPECT_FALSE(a == other);
}

TEST(SolidMap, AHighFrequencyAtLowResolutionAveragesToGreyAndTheReportSaysSo) {
  auto dir = test::temp_dir("solid_alias");
  save_obj(test::unit_square(2, 1), dir / "sq.obj");
  // 50 cycles per unit on a 16-texel square: wavelength 0.02, footprint 1/16: every octave clamped.
  auto r = test::run_kiln("bake --low " + test::shell_quote(dir / "sq.obj") + " --maps solid --solid fbm --size 16 " +
                          "--solid-frequency 50 --padding 0 --report " + test::shell_quote(dir / "r.json") + " --out " +
                          test::shell_quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("octaves after frequency clamping: mean 0.00"), std::string::npos) << r.out;
  const std::string report = file_bytes(dir / "r.json");
  EXPECT_NE(report.find("\"octaves\""), std::string::npos) << report;
}

}  // namespace
}  // namespace kiln
