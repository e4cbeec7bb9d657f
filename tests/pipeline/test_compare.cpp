// kiln compare's measures (kiln/pipeline/compare.h): the angle between normal maps, linear-light
// colour and data differences against hand-computed values, exact ID mismatch counts, masks,
// heat maps; and the case files of kiln test (kiln/pipeline/test_cases.h).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <random>
#include <set>

#include "kiln/mesh/error.h"
#include "kiln/pipeline/compare.h"
#include "kiln/pipeline/test_cases.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

struct V3 {
  double x, y, z;
};
V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
V3 normalized(V3 a) { return (1.0 / std::sqrt(dot(a, a))) * a; }
// Rodrigues: v rotated by `degrees` about the unit axis k.
V3 rotate(V3 v, V3 k, double degrees) {
  double t = degrees * M_PI / 180, c = std::cos(t), s = std::sin(t);
  return c * v + s * cross(k, v) + (dot(k, v) * (1 - c)) * k;
}

void put_normal(Image& img, int x, int y, V3 n, bool y_down = false) {
  float* p = img.at(x, y);
  p[0] = float(n.x * 0.5 + 0.5);
  p[1] = float((y_down ? -n.y : n.y) * 0.5 + 0.5);
  p[2] = float(n.z * 0.5 + 0.5);
}

// A normal map of random unit vectors and the same map rotated by `degrees` about `axis`,
// written as 16-bit PNGs (b's green flipped when b_y_down). With `perpendicular` the vectors
// are perpendicular to the axis, so each turns by the full angle; else a vector at angle a to
// the axis turns by 2 asin(sin(degrees/2) sin a).
std::pair<fs::path, fs::path> rotated_pair(const fs::path& dir, V3 axis, double degrees, bool b_y_down = false,
                                           bool perpendicular = true) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  Image a(48, 40, 3), b(48, 40, 3);
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x) {
      V3 n = normalized({g(rng), g(rng), g(rng)});
      if (perpendicular) n = normalized(n + (-dot(n, axis)) * axis);
      put_normal(a, x, y, n);
      put_normal(b, x, y, rotate(n, axis, degrees), b_y_down);
    }
  ImageWriteOptions o;
  o.type = PixelType::UInt16;
  write_image(a, dir / "a" / "normal-object.png", o);
  write_image(b, dir / "b" / "normal-object.png", o);
  return {dir / "a" / "normal-object.png", dir / "b" / "normal-object.png"};
}

TEST(Compare, NormalMapRotatedByAKnownAngleReportsItAtEveryTexel) {
  fs::path dir = test::temp_dir("compare_rotation");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const V3 axis = normalized({1, 2, 3});
  for (double degrees : {0.5, 7.0, 90.0}) {
    auto [a, b] = rotated_pair(dir, axis, degrees);
    Comparison c = compare_files(a, b, {});
    EXPECT_EQ(c.stats.measure, Measure::NormalObject);  // from the file name
    EXPECT_EQ(c.stats.unit, "degrees");
    ASSERT_EQ(c.stats.count, size_t(48 * 40));
    for (float e : c.error) ASSERT_NEAR(e, degrees, 0.01) << degrees;
    EXPECT_NEAR(c.stats.mean, degrees, 0.01);
    EXPECT_NEAR(c.stats.p50, degrees, 0.01);
    EXPECT_NEAR(c.stats.p99, degrees, 0.01);
    EXPECT_NEAR(c.stats.max, degrees, 0.01);
    EXPECT_NEAR(c.stats.rms, degrees, 0.01);
    CompareOptions tight;
    tight.tolerance = degrees - 0.05;
    EXPECT_FALSE(compare_files(a, b, tight).stats.passed);
    EXPECT_EQ(compare_files(a, b, tight).stats.over, size_t(48 * 40));
    CompareOptions loose;
    loose.tolerance = degrees + 0.05;
    EXPECT_TRUE(compare_files(a, b, loose).stats.passed);
  }
}

TEST(Compare, NormalMapRotationTurnsEveryTexelByItsOwnAngle) {
  fs::path dir = test::temp_dir("compare_rotation_any");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  const V3 axis = normalized({-2, 1, 0.5});
  const double degrees = 20;
  auto [a, b] = rotated_pair(dir, axis, degrees, false, /*perpendicular=*/false);
  Comparison c = compare_files(a, b, {});
  Image ia = read_image(a);
  double largest = 0;
  for (size_t i = 0; i < c.error.size(); ++i) {
    const float* p = ia.pixels.data() + i * 3;
    V3 n = normalized({2.0 * p[0] - 1, 2.0 * p[1] - 1, 2.0 * p[2] - 1});
    double sin_a = std::sqrt(std::max(0.0, 1 - dot(n, axis) * dot(n, axis)));
    double expect = 2 * std::asin(std::sin(degrees * M_PI / 360) * sin_a) * 180 / M_PI;
    ASSERT_NEAR(c.error[i], expect, 0.01) << i;
    largest = std::max(largest, expect);
  }
  EXPECT_NEAR(c.stats.max, largest, 0.01);
  EXPECT_LE(c.stats.max, degrees + 0.01);
}

TEST(Compare, NormalYDecodesADirectXMapAgainstAnOpenGlOne) {
  fs::path dir = test::temp_dir("compare_normal_y");
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  auto [a, b] = rotated_pair(dir, normalized({0, 0, 1}), 3.0, /*b_y_down=*/true);
  CompareOptions o;
  o.measure = Measure::Normal;
  o.normal_y_down_b = true;
  Comparison c = compare_files(a, b, o);
  EXPECT_EQ(c.stats.measure, Measure::Normal);
  for (float e : c.error) ASSERT_NEAR(e, 3.0, 0.01);
  // Without it the green flip reads as a large angle.
  o.normal_y_down_b = false;
  EXPECT_GT(compare_files(a, b, o).stats.max, 10.0);
}

float srgb_decode(int code) {
  double c = code / 255.0;
  return float(c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4));
}

TEST(Compare, ColorIsTheLinearLightDistanceOfSrgbFiles) {
  fs::path dir = test::temp_dir("compare_color");
  // 3x1 RGBA, 8-bit sRGB: codes chosen by hand.
  const int ca[3][4] = {{255, 0, 0, 255}, {10, 20, 30, 255}, {200, 100, 50, 255}};
  const int cb[3][4] = {{128, 0, 0, 255}, {10, 20, 30, 255}, {200, 110, 40, 128}};
  Image a(3, 1, 4), b(3, 1, 4);
  a.color_space = b.color_space = ColorSpace::sRGB;
  for (int x = 0; x < 3; ++x)
    for (int c = 0; c < 4; ++c) {
      a.at(x, 0)[c] = c < 3 ? srgb_decode(ca[x][c]) : ca[x][c] / 255.0f;
      b.at(x, 0)[c] = c < 3 ? srgb_decode(cb[x][c]) : cb[x][c] / 255.0f;
    }
  ImageWriteOptions o;
  o.type = PixelType::UInt8;
  write_image(a, dir / "a.png", o);
  write_image(b, dir / "b.png", o);
  Comparison c = compare_files(dir / "a.png", dir / "b.png", {});
  EXPECT_EQ(c.stats.measure, Measure::Color);  // an sRGB file with no map name
  // (255 -> 128 red): 1 - 0.21586; (identical): 0; the third: alpha 127/255 beats the RGB distance.
  EXPECT_NEAR(c.error[0], 1.0 - 0.2158605, 1e-4);
  EXPECT_EQ(c.error[1], 0.0f);
  double dg = srgb_decode(110) - srgb_decode(100), db = srgb_decode(40) - srgb_decode(50);
  double rgb = std::sqrt(dg * dg + db * db);
  EXPECT_LT(rgb, 127 / 255.0);
  EXPECT_NEAR(c.error[2], 127 / 255.0, 1e-6);
  EXPECT_NEAR(c.stats.max, 1.0 - 0.2158605, 1e-4);
  EXPECT_EQ(c.stats.count, 3u);
  // Without alpha: the Euclidean RGB distance.
  Image a3(1, 1, 3), b3(1, 1, 3);
  for (int ch = 0; ch < 3; ++ch) a3.pixels[ch] = srgb_decode(ca[2][ch]), b3.pixels[ch] = srgb_decode(cb[2][ch]);
  CompareOptions co;
  co.measure = Measure::Color;
  EXPECT_NEAR(compare_images(a3, b3, co).error[0], rgb, 1e-6);
}

TEST(Compare, DataIsTheLargestAbsoluteDifferenceOverChannels) {
  Image a(2, 2, 2), b(2, 2, 2);
  const float va[4][2] = {{0.1f, 0.5f}, {1.0f, 1.0f}, {0.0f, 0.0f}, {-2.0f, 3.0f}};
  const float vb[4][2] = {{0.3f, 0.45f}, {1.0f, 1.0f}, {0.0f, 0.0f}, {-2.5f, 3.25f}};
  for (int i = 0; i < 4; ++i)
    for (int c = 0; c < 2; ++c) a.pixels[i * 2 + c] = va[i][c], b.pixels[i * 2 + c] = vb[i][c];
  CompareOptions o;
  o.measure = Measure::Data;
  o.tolerance = 0.1;
  Comparison c = compare_images(a, b, o);
  // Texel 2 is zero in both: not covered.
  EXPECT_EQ(c.stats.count, 3u);
  EXPECT_TRUE(std::isnan(c.error[2]));
  EXPECT_NEAR(c.error[0], 0.2, 1e-6);
  EXPECT_EQ(c.error[1], 0.0f);
  EXPECT_NEAR(c.error[3], 0.5, 1e-6);
  EXPECT_NEAR(c.stats.mean, 0.7 / 3, 1e-6);
  EXPECT_NEAR(c.stats.rms, std::sqrt((0.04 + 0.25) / 3), 1e-6);
  EXPECT_NEAR(c.stats.p50, 0.2, 1e-6);
  EXPECT_NEAR(c.stats.max, 0.5, 1e-6);
  EXPECT_EQ(c.stats.max_x, 1);
  EXPECT_EQ(c.stats.max_y, 1);
  EXPECT_EQ(c.stats.over, 2u);
  EXPECT_FALSE(c.stats.passed);
  o.max_over = 2;
  EXPECT_TRUE(compare_images(a, b, o).stats.passed);
}

TEST(Compare, IdMapsCountExactlyTheChangedTexels) {
  Image a(32, 32, 3), b;
  std::mt19937 rng(3);
  for (float& v : a.pixels) v = float(rng() % 6) / 5.0f;
  b = a;
  std::set<size_t> changed;
  while (changed.size() < 37) changed.insert(rng() % (32 * 32));
  for (size_t i : changed) b.pixels[i * 3 + rng() % 3] += 0.004f;  // one channel, slightly
  CompareOptions o;
  o.measure = Measure::Id;
  Comparison c = compare_images(a, b, o);
  EXPECT_EQ(c.stats.over, 37u);
  EXPECT_EQ(c.stats.max, 1.0);
  for (size_t i = 0; i < c.error.size(); ++i)
    if (!std::isnan(c.error[i])) {
      EXPECT_EQ(c.error[i], changed.count(i) ? 1.0f : 0.0f) << i;
    }
  EXPECT_NEAR(c.stats.mean, 37.0 / c.stats.count, 1e-12);
  o.max_over = 37;
  EXPECT_TRUE(compare_images(a, b, o).stats.passed);
}

TEST(Compare, MasksChooseTheTexelsAndPaddingIsExcludedUnlessAsked) {
  Image a(4, 1, 1), b(4, 1, 1), mask(4, 1, 1);
  a.pixels = {1, 1, 1, 0};
  b.pixels = {1, 2, 3, 0};
  mask.pixels = {1, 0.25f, 0, 0};  // texel 2 is padding: non-zero in the maps, not covered
  CompareOptions o;
  o.measure = Measure::Data;
  o.masks = {mask};
  Comparison c = compare_images(a, b, o);
  EXPECT_EQ(c.stats.count, 2u);
  EXPECT_EQ(c.stats.max, 1.0);
  o.include_padding = true;
  c = compare_images(a, b, o);
  EXPECT_EQ(c.stats.count, 3u);
  EXPECT_EQ(c.stats.max, 2.0);
}

TEST(Compare, DifferentSizesOrChannelsOrUnreadableFilesNameBothFiles) {
  fs::path dir = test::temp_dir("compare_errors");
  write_image(Image(8, 8, 3, 0.5f), dir / "a.exr");
  write_image(Image(8, 4, 3, 0.5f), dir / "b.exr");
  write_image(Image(8, 8, 1, 0.5f), dir / "c.exr");
  std::ofstream(dir / "junk.png") << "not a png";
  for (const char* other : {"b.exr", "c.exr", "junk.png", "absent.png"}) {
    try {
      compare_files(dir / "a.exr", dir / other, {});
      ADD_FAILURE() << other;
    } catch (const Error& e) {
      std::string m = e.what();
      EXPECT_NE(m.find("a.exr"), std::string::npos) << m;
      EXPECT_NE(m.find(other), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
}

TEST(Compare, HeatMapRampsToTheToleranceWithItsScaleInASidecar) {
  fs::path dir = test::temp_dir("compare_heatmap");
  Image a(3, 1, 1), b(3, 1, 1);
  a.pixels = {1, 1, 0};
  b.pixels = {1, 1.5f, 0};
  CompareOptions o;
  o.measure = Measure::Data;
  o.tolerance = 0.25;
  Comparison c = compare_images(a, b, o);
  EXPECT_EQ(write_heatmap(c, dir / "heat.png", "a", "b"), 0.25);
  Image h = read_image(dir / "heat.png");
  ASSERT_EQ(h.channels, 3);
  EXPECT_EQ(h.color_space, ColorSpace::sRGB);
  auto code = [&](int x, int ch) { return int(std::lround(std::pow(h.at(x, 0)[ch], 1 / 2.4) * 1.055 * 255 - 0.055 * 255)); };
  EXPECT_NEAR(code(0, 0), 68, 1);   // 0: viridis' dark end
  EXPECT_NEAR(code(0, 2), 84, 1);
  EXPECT_NEAR(code(1, 0), 253, 1);  // over the tolerance: its bright end
  EXPECT_NEAR(code(1, 1), 231, 1);
  EXPECT_NEAR(code(2, 0), 128, 1);  // uncovered: grey
  EXPECT_NEAR(code(2, 1), 128, 1);
  auto side = nlohmann::json::parse(std::ifstream(dir / "heat.json"));
  EXPECT_EQ(side["scale_max"], 0.25);
  EXPECT_EQ(side["measure"], "data");
  EXPECT_EQ(side["stats"]["over"], 1);
  // No tolerance: the scale is the largest error.
  o.tolerance.reset();
  EXPECT_EQ(write_heatmap(compare_images(a, b, o), dir / "heat2.png"), 0.5);
}

TEST(Compare, MeasureFromTheMapName) {
  Image linear(1, 1, 3), srgb(1, 1, 3);
  srgb.color_space = ColorSpace::sRGB;
  EXPECT_EQ(default_measure("x/normal.png", linear), Measure::Normal);
  EXPECT_EQ(default_measure("normal-object.png", linear), Measure::NormalObject);
  EXPECT_EQ(default_measure("bent-normal.png", linear), Measure::NormalObject);
  EXPECT_EQ(default_measure("id.png", srgb), Measure::Id);
  EXPECT_EQ(default_measure("color.png", srgb), Measure::Color);
  EXPECT_EQ(default_measure("ao.png", linear), Measure::Data);
  EXPECT_EQ(default_measure("crate_lightmap_sun.exr", linear), Measure::Color);
  EXPECT_EQ(default_measure("lightmap_sh.exr", linear), Measure::Data);
  EXPECT_EQ(default_measure("albedo.png", srgb), Measure::Color);
  EXPECT_EQ(default_measure("mask.exr", linear), Measure::Data);
}

TEST(Compare, JsonHasTheFigures) {
  Image a(2, 1, 1, 1.0f), b(2, 1, 1, 1.0f);
  b.pixels[1] = 1.5f;
  CompareOptions o;
  o.measure = Measure::Data;
  auto j = nlohmann::json::parse(compare_json(compare_images(a, b, o).stats));
  for (const char* k : {"mean", "rms", "p50", "p99", "max", "count", "over", "measure", "unit"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["count"], 2);
  EXPECT_EQ(j["over"], 1);
  EXPECT_EQ(j["max"], 0.5);
  EXPECT_EQ(j["measure"], "data");
}

TEST(TestCases, CommandsSplitLikeAShell) {
  using V = std::vector<std::string>;
  EXPECT_EQ(split_command("bake --low 'my mesh.obj'  --maps ao"), (V{"bake", "--low", "my mesh.obj", "--maps", "ao"}));
  EXPECT_EQ(split_command(R"(a "b \"c\" d" e\ f '')"), (V{"a", "b \"c\" d", "e f", ""}));
  EXPECT_THROW(split_command("bake 'open"), Error);
  EXPECT_THROW(split_command("bake \"open"), Error);
}

TEST(TestCases, CaseFilesAreCheckedNamingTheCase) {
  fs::path dir = test::temp_dir("test_cases_load");
  auto suite = load_test_suite(test::write_file(
      dir / "ok.json",
      R"({"cases": [{"name": "cow_ao", "command": "bake --low meshes/cow.obj --maps ao,normal-object --size 128",
                    "maps": {"ao": {"as": "data", "tolerance": 0.02},
                             "normal-object": {"as": "normal-object", "tolerance": 0.5, "max_over": 0}}}]})"));
  ASSERT_EQ(suite.cases.size(), 1u);
  EXPECT_EQ(suite.dir, fs::weakly_canonical(dir));
  ASSERT_EQ(suite.cases[0].maps.size(), 2u);
  EXPECT_EQ(suite.cases[0].maps[0].key, "ao");
  EXPECT_EQ(suite.cases[0].maps[0].tolerance, 0.02);
  EXPECT_EQ(suite.cases[0].maps[1].measure, Measure::NormalObject);
  auto bad = [&](const std::string& text, const std::string& expect) {
    try {
      load_test_suite(test::write_file(dir / "bad.json", text));
      ADD_FAILURE() << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  bad(R"({"cases": [{"name": "a b", "command": "bake", "maps": {"ao": {}}}]})", "case 'a b'");
  bad(R"({"cases": [{"name": "x", "command": "bake", "maps": {"ao": {"as": "angle"}}}]})", "map 'ao'");
  bad(R"({"cases": [{"name": "x", "command": "bake", "maps": {"ao": {"tolerance": -1}}}]})", "tolerance");
  bad(R"({"cases": [{"name": "x", "command": "bake", "maps": {"../ao.png": {}}}]})", "relative path");
  bad(R"({"cases": [{"name": "x", "command": "bake 'x", "maps": {"ao": {}}}]})", "unterminated");
  bad(R"({"cases": [{"name": "x", "command": "bake", "maps": {}}]})", "\"maps\"");
  bad(R"({"cases": [{"name": "x", "command": "bake", "maps": {"ao": {}}}, {"name": "x", "command": "bake", "maps": {"ao": {}}}]})",
      "second case");
}

}  // namespace
}  // namespace kiln
