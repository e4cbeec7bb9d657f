#include <gtest/gtest.h>

#include "bake_fixtures.h"
#include "kiln/mesh/error.h"

namespace kiln {
namespace {

// Two low objects on the same unit square, baked into the left and right halves of the texture,
// and two high planes above them: a_high tilted (normal (-0.1, 0, 1)), b_high flat and nearer.
struct TwoPairs {
  Model low, high;
  TwoPairs() {
    for (int k = 0; k < 2; ++k) {
      Model sq = test::unit_square(3, 7 + k);
      Object o = sq.objects[0];
      o.name = k == 0 ? "a_low" : "b_low";
      for (Vec2& uv : o.uvs[0].values) uv.x = 0.5 * uv.x + 0.5 * k;
      low.objects.push_back(o);
    }
    Model a = test::height_field(4, -0.5, 1.5, [](double x, double) { return 0.01 + 0.1 * x; },
                                 [](double, double) { return normalize(Vec3{-0.1, 0, 1}); });
    Model b = test::height_field(4, -0.5, 1.5, [](double, double) { return 0.005; },
                                 [](double, double) { return Vec3{0, 0, 1}; });
    a.objects[0].name = "a_high";
    b.objects[0].name = "b_high";
    high.objects = {a.objects[0], b.objects[0]};
  }
  // Mean decoded tangent-space x of the left and right halves.
  static std::pair<double, double> halves(const BakeResult& r) {
    double left = 0, right = 0;
    const Image& im = r.maps[0].image;
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) (x < im.width / 2 ? left : right) += test::decode(im.at(x, y)).x;
    double n = im.width / 2.0 * im.height;
    return {left / n, right / n};
  }
};

BakeSettings settings(const Model& high) {
  BakeSettings s;
  s.maps = {MapKind::Normal};
  s.width = s.height = 32;
  s.padding = 0;
  s.high = &high;
  s.rays.relative = false;
  s.rays.front = s.rays.back = 0.5;
  return s;
}

TEST(NameMatching, LowSuffixBakesFromHighSuffix) {
  TwoPairs p;
  BakeResult r = bake(p.low, settings(p.high));
  EXPECT_EQ(r.matched_pairs, 2u);
  auto [left, right] = TwoPairs::halves(r);
  EXPECT_NEAR(left, normalize(Vec3{-0.1, 0, 1}).x, 1e-3);  // a_low saw a_high behind the nearer b_high
  EXPECT_NEAR(right, 0.0, 1e-3);
}

TEST(NameMatching, ExplicitPairsOverrideNames) {
  TwoPairs p;
  BakeSettings s = settings(p.high);
  s.pairs = {{"a_low", "b_high"}, {"b_low", "a_high"}};
  auto [left, right] = TwoPairs::halves(bake(p.low, s));
  EXPECT_NEAR(left, 0.0, 1e-3);
  EXPECT_NEAR(right, normalize(Vec3{-0.1, 0, 1}).x, 1e-3);
}

TEST(NameMatching, UnmatchedNamesSeeTheWholeHigh) {
  TwoPairs p;
  p.low.objects[0].name = "left", p.low.objects[1].name = "right";
  BakeResult r = bake(p.low, settings(p.high));
  EXPECT_EQ(r.matched_pairs, 0u);
  auto [left, right] = TwoPairs::halves(r);
  EXPECT_NEAR(left, 0.0, 1e-3);  // the nearest surface, b_high, wins for both
  EXPECT_NEAR(right, 0.0, 1e-3);
}

TEST(NameMatching, PairNamingAMissingObjectIsRefused) {
  TwoPairs p;
  BakeSettings s = settings(p.high);
  s.pairs = {{"a_low", "c_high"}};
  try {
    bake(p.low, s);
    FAIL() << "expected kiln::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("c_high"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace kiln
