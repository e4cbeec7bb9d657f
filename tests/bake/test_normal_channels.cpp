// Two-channel tangent-space normal maps (--channels 2, kiln/bake/bump.h): the 3-channel map's
// (r, g), z rebuilt by the consumer; how files hold them; kiln bump, kiln compare, usage errors.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bake_fixtures.h"
#include "kiln/bake/bump.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"

namespace kiln {
namespace {

constexpr int kN = 48;

// A wavy high over the unit square (tilts up to 24°) and the flat low.
Model wavy_high() {
  Model high;
  high.objects.push_back(test::sliver_plane(64, 0.3, [](double x, double y) {
    return 0.04 * std::sin(2 * M_PI * x) * std::cos(2 * M_PI * y);
  }));
  high.objects[0].name = "high";
  return high;
}

struct Inputs {
  std::filesystem::path dir, low, high;
};

Inputs write_pair(const std::string& name) {
  Inputs in{test::temp_dir(name), {}, {}};
  in.low = in.dir / "low.obj";
  in.high = in.dir / "high.obj";
  save_obj(test::unit_square(2, 1), in.low);
  save_obj(wavy_high(), in.high);
  return in;
}

std::string bake_command(const Inputs& in, const std::string& maps, const std::string& out, const std::string& extra) {
  return "bake --low " + test::shell_quote(in.low) + " --high " + test::shell_quote(in.high) + " --maps " + maps +
         " --size " + std::to_string(kN) + " --front 0.2 --back 0.2 --quiet --out " + test::shell_quote(in.dir / out) +
         " " + extra;
}

// The largest |B rebuilt from (r, g) - B| over covered texels, and how many texels exceeded
// `bound(x, y)`: the error that rounding r and g (and B) to `levels` steps can make.
struct Rebuilt {
  double worst = 0;
  size_t over = 0, covered = 0;
};
Rebuilt rebuild_against(const Image& rg, const Image& rgb, const Image& coverage, double levels) {
  Rebuilt out;
  for (int y = 0; y < rgb.height; ++y)
    for (int x = 0; x < rgb.width; ++x) {
      if (!(coverage.at(x, y)[0] > 0)) continue;
      ++out.covered;
      const float* p = rg.at(x, y);
      const double nx = 2.0 * p[0] - 1, ny = 2.0 * p[1] - 1, nz = std::sqrt(std::max(1e-12, 1 - nx * nx - ny * ny));
      // dz = -(x dx + y dy) / z with |dx|, |dy| <= 1/levels (r, g rounded to half a step, times 2);
      // B = z/2 + 1/2 halves it; B itself is rounded by half a step.
      const double bound = 0.5 * (std::abs(nx) + std::abs(ny)) / nz / levels + 0.5 / levels + 1e-6;
      const double e = std::abs(rebuilt_normal_b(p[0], p[1]) - rgb.at(x, y)[2]);
      out.worst = std::max(out.worst, e);
      out.over += e > bound;
    }
  return out;
}

TEST(NormalChannels, TwoChannelsAreTheThreeChannelMapsRgAndRebuildItsB) {
  Model low = test::unit_square(2, 1), high = wavy_high();
  BakeSettings s;
  s.width = s.height = kN;
  s.maps = {MapKind::Normal, MapKind::Coverage};
  s.high = &high;
  s.rays.mode = RayMode::FrontBack;
  s.rays.front = s.rays.back = 0.2;
  s.rays.relative = false;
  BakeResult three = bake(low, s);
  s.normal_channels = 2;
  BakeResult two = bake(low, s);
  const Image &n3 = three.maps[0].image, &n2 = two.maps[0].image, &coverage = three.maps[1].image;
  ASSERT_EQ(n3.channels, 3);
  ASSERT_EQ(n2.channels, 2);
  double tilt = 0;
  for (size_t i = 0; i < size_t(kN) * kN; ++i) {
    ASSERT_EQ(n2.pixels[2 * i], n3.pixels[3 * i]) << i;
    ASSERT_EQ(n2.pixels[2 * i + 1], n3.pixels[3 * i + 1]) << i;
    if (coverage.pixels[i] > 0) tilt = std::max(tilt, std::acos(2.0 * n3.pixels[3 * i + 2] - 1) * 180 / M_PI);
  }
  // In floats, z rebuilt from (x, y) is the baked z: the baked normals are unit.
  Rebuilt r = rebuild_against(n2, n3, coverage, 1e9);
  EXPECT_EQ(r.over, 0u) << "worst " << r.worst;
  EXPECT_EQ(r.covered, size_t(kN) * kN);
  EXPECT_GT(tilt, 10.0);  // the normals do tilt: z is not trivially 1

  // Only the tangent-space map: normal-object's z can be negative; and 2 or 3 channels only.
  s.maps = {MapKind::Normal, MapKind::NormalObject};
  EXPECT_THROW(bake(low, s), Error);
  s.maps = {MapKind::Coverage};
  EXPECT_THROW(bake(low, s), Error);
  s.maps = {MapKind::Normal};
  s.normal_channels = 1;
  EXPECT_THROW(bake(low, s), Error);
}

TEST(NormalChannels, FilesHoldRgbWithZeroBlueOrTwoExrChannels) {
  Inputs in = write_pair("normal_channels_files");
  auto r = test::run_kiln(bake_command(in, "normal,coverage", "three", ""));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln(bake_command(in, "normal,coverage,ao", "two", "--channels 2 --samples 4"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image n3 = read_image(in.dir / "three" / "normal.png"), n2 = read_image(in.dir / "two" / "normal.png");
  const Image coverage = read_image(in.dir / "three" / "coverage.exr");
  // PNG: RGB, B = 0, R and G the 3-channel file's own 16-bit values.
  ASSERT_EQ(n2.channels, 3);
  for (size_t i = 0; i < size_t(kN) * kN; ++i) {
    ASSERT_EQ(n2.pixels[3 * i + 2], 0.0f) << i;
    ASSERT_EQ(n2.pixels[3 * i], n3.pixels[3 * i]) << i;
    ASSERT_EQ(n2.pixels[3 * i + 1], n3.pixels[3 * i + 1]) << i;
  }
  Rebuilt rb = rebuild_against(n2, n3, coverage, 65535);
  EXPECT_EQ(rb.over, 0u) << "worst " << rb.worst * 65535 << " steps";
  EXPECT_GT(rb.covered, 1000u);
  // Other maps are unaffected.
  EXPECT_EQ(read_image(in.dir / "two" / "ao.png").channels, 1);

  // EXR: two channels.
  r = test::run_kiln(bake_command(in, "normal,coverage", "three_exr", "--format exr"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln(bake_command(in, "normal,coverage", "two_exr", "--format exr --channels 2"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image e3 = read_image(in.dir / "three_exr" / "normal.exr"), e2 = read_image(in.dir / "two_exr" / "normal.exr");
  ASSERT_EQ(e2.channels, 2);
  rb = rebuild_against(e2, e3, coverage, 1e9);
  EXPECT_EQ(rb.over, 0u) << "worst " << rb.worst;

  // kiln compare reads either layout as a tangent-space normal map (by the file name) and
  // measures the 16-bit rounding of (r, g) alone.
  for (const auto& [a, b] : {std::pair{"two/normal.png", "three/normal.png"}, std::pair{"two_exr/normal.exr", "three/normal.png"}}) {
    r = test::run_kiln("compare " + test::shell_quote(in.dir / a) + " " + test::shell_quote(in.dir / b) +
                       " --mask " + test::shell_quote(in.dir / "three" / "coverage.exr") + " --tolerance 0.01 --json");
    ASSERT_EQ(r.exit_code, 0) << a << ": " << r.out << r.err;
    nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["measure"], "normal");
    EXPECT_LT(j["max"].get<double>(), 0.01) << a;
    EXPECT_EQ(j["count"].get<size_t>(), rb.covered);
  }
}

TEST(NormalChannels, BumpWritesTwoChannelsAndBadFlagsAreUsageErrors) {
  Inputs in = write_pair("normal_channels_bump");
  Image ramp(32, 32, 1);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) ramp.at(x, y)[0] = float(0.5 * (x + 0.5) / 32);
  write_image(ramp, in.dir / "h.exr");
  const std::string bump = "bump " + test::shell_quote(in.dir / "h.exr") + " --low " + test::shell_quote(in.low) + " -o ";
  auto r = test::run_kiln(bump + test::shell_quote(in.dir / "n3.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln(bump + test::shell_quote(in.dir / "n2.png") + " --channels 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_kiln(bump + test::shell_quote(in.dir / "n2.exr") + " --channels 2");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image n3 = read_image(in.dir / "n3.png"), n2 = read_image(in.dir / "n2.png"), e2 = read_image(in.dir / "n2.exr");
  ASSERT_EQ(n2.channels, 3);
  ASSERT_EQ(e2.channels, 2);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      ASSERT_EQ(n2.at(x, y)[0], n3.at(x, y)[0]);
      ASSERT_EQ(n2.at(x, y)[1], n3.at(x, y)[1]);
      ASSERT_EQ(n2.at(x, y)[2], 0.0f);
      // The EXR holds half floats (11 significant bits), the PNG 16-bit steps: both roundings.
      ASSERT_NEAR(e2.at(x, y)[0], n3.at(x, y)[0], std::ldexp(std::abs(n3.at(x, y)[0]), -11) + 0.5 / 65535 + 1e-7);
    }
  // The ramp tilts the normal by 0.5 per unit along x: z rebuilt from (r, g) is cos of that tilt.
  EXPECT_NEAR(2 * rebuilt_normal_b(n2.at(16, 16)[0], n2.at(16, 16)[1]) - 1, 1 / std::sqrt(1.25), 2e-4);

  struct Case {
    std::string command, expect;
  } cases[] = {
      {bake_command(in, "normal-object", "x", "--channels 2"), "normal-object"},
      {bake_command(in, "height", "x", "--channels 2"), "needs normal in --maps"},
      {bake_command(in, "normal", "x", "--channels 2 --out-gltf " + test::shell_quote(in.dir / "x.glb")), "--out-gltf"},
      {bake_command(in, "normal", "x", "--channels 4"), "--channels"},
      {bump + test::shell_quote(in.dir / "x.png") + " --channels 1", "--channels"},
  };
  for (const Case& c : cases) {
    r = test::run_kiln(c.command);
    EXPECT_EQ(r.exit_code, 2) << c.command << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.command << ": " << r.err;
  }
  EXPECT_FALSE(std::filesystem::exists(in.dir / "x"));
  EXPECT_FALSE(std::filesystem::exists(in.dir / "x.png"));
}

}  // namespace
}  // namespace kiln
