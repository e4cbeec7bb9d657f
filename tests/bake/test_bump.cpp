// Bump to normal (kiln/bake/bump.h): physical slopes from world-space texel sizes, in the low's
// own tangent frame, the same at any resolution.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/bump.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

Vec3 decode(const float* px) { return normalize(Vec3{2.0 * px[0] - 1, 2.0 * px[1] - 1, 2.0 * px[2] - 1}); }

// h = a u on a square whose UVs are its (x, y) scaled by `size`: a ramp of slope a / size in world.
Image ramp(int n, double a) {
  Image h(n, n, 1);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) *h.at(x, y) = float(a * (x + 0.5) / n);
  return h;
}

Model square(double size) {
  Model m = test::unit_square(3, 2);
  for (Vec3& p : m.objects[0].positions) p = p * size;
  return m;
}

TEST(Bump, ARampTiltsTheNormalByItsWorldSlopeAtAnyResolution) {
  const double a = 0.5, S = 0.8;
  for (double size : {1.0, 2.0})
    for (int n : {32, 128}) {
      BumpSettings s;
      s.height_scale = S;
      Image nm = bump_to_normal(square(size), ramp(n, a), s);
      // The surface z = S a x / size has normal (-S a / size, 0, 1); the square's MikkTSpace frame
      // is (x, y, z), so that is the tangent-space normal too.
      const Vec3 expected = normalize(Vec3{-S * a / size, 0, 1});
      double worst = 0;
      for (int y = 1; y < n - 1; ++y)
        for (int x = 1; x < n - 1; ++x) worst = std::max(worst, length(decode(nm.at(x, y)) - expected));
      EXPECT_LT(worst, 2e-4) << "size " << size << ", " << n << "^2";  // 16-bit-free: the float map itself
    }
}

TEST(Bump, TheDirectXConventionFlipsGreen) {
  Image h(16, 16, 1);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) *h.at(x, y) = float(0.3 * (15.5 - y) / 16);  // rising with v
  BumpSettings s;
  Image gl = bump_to_normal(square(1), h, s);
  s.normal_y_down = true;
  Image dx = bump_to_normal(square(1), h, s);
  const Vec3 a = decode(gl.at(8, 8)), b = decode(dx.at(8, 8));
  EXPECT_LT(a.y, -0.2);  // the slope rises along +v: the normal leans toward -y
  EXPECT_NEAR(b.y, -a.y, 1e-6);
  EXPECT_NEAR(b.x, a.x, 1e-6);
}

TEST(Bump, ImageSpaceStrengthIsPerTexel) {
  Image h(8, 8, 1);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) *h.at(x, y) = float(x);  // one unit per texel along x
  Image nm = bump_to_normal_image(h, 1.0, false);
  const Vec3 n = decode(nm.at(4, 4));
  EXPECT_NEAR(std::atan2(-n.x, n.z), M_PI / 4, 1e-6);  // 45 degrees
  EXPECT_NEAR(n.y, 0, 1e-6);
}

TEST(Bump, TheCliWritesTheSameNormalMapAndRefusesBadFlags) {
  auto dir = test::temp_dir("bump_cli");
  save_obj(square(1), dir / "sq.obj");
  write_image(ramp(32, 0.5), dir / "h.exr");
  auto r = test::run_kiln("bump " + test::shell_quote(dir / "h.exr") + " --low " + test::shell_quote(dir / "sq.obj") +
                          " --height-scale 0.8 -o " + test::shell_quote(dir / "n.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image nm = read_image(dir / "n.png");
  const Vec3 expected = normalize(Vec3{-0.4, 0, 1});
  EXPECT_LT(length(decode(nm.at(16, 16)) - expected), 1e-3);  // 16-bit quantization
  r = test::run_kiln("bump " + test::shell_quote(dir / "h.exr") + " --height-scale 2 -o " + test::shell_quote(dir / "x.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--low"), std::string::npos) << r.err;
  r = test::run_kiln("bump " + test::shell_quote(dir / "missing.exr") + " -o " + test::shell_quote(dir / "x.png"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("missing.exr"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.png"));
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// A height baked from a high height field and turned into normals agrees with the normal map
// baked from the same high, where the height field describes the surface (the plane's interior).
TEST(Bump, AHeightBakedFromAHighGivesTheHighsNormals) {
  auto dir = test::temp_dir("bump_vs_normal");
  Model high;
  high.objects.push_back(test::sliver_plane(96, 0.3, [](double x, double y) {
    return 0.04 * std::sin(2 * M_PI * x) * std::cos(2 * M_PI * y);
  }));
  high.objects[0].name = "high";
  save_obj(high, dir / "high.obj");
  save_obj(test::unit_square(2, 1), dir / "low.obj");
  const int N = 64;
  auto r = test::run_kiln("bake --low " + test::shell_quote(dir / "low.obj") + " --high " + test::shell_quote(dir / "high.obj") +
                          " --maps height,normal --size " + std::to_string(N) + " --height-range -0.1,0.1 --front 0.2 --back 0.2" +
                          " --format exr --quiet --out " + test::shell_quote(dir / "maps"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image h = read_image(dir / "maps" / "height.exr"), baked = read_image(dir / "maps" / "normal.exr");
  BumpSettings s;
  s.height_scale = 0.2;  // the height range: 0..1 spans 0.2 world units
  Image bumped = bump_to_normal(test::unit_square(2, 1), h, s);
  double sum = 0, worst = 0;
  size_t n = 0;
  for (int y = 2; y < N - 2; ++y)
    for (int x = 2; x < N - 2; ++x) {
      const double angle = std::acos(std::clamp(dot(decode(bumped.at(x, y)), decode(baked.at(x, y))), -1.0, 1.0)) * 180 / M_PI;
      sum += angle, worst = std::max(worst, angle), ++n;
    }
  // The surface tilts by up to 24 degrees; central differences of the texel heights recover it.
  EXPECT_LT(sum / n, 0.2) << "mean angle";  // measured 0.060°
  EXPECT_LT(worst, 0.5) << "max angle";  // measured 0.168°
}

}  // namespace
}  // namespace kiln
