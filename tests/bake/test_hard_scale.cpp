// Huge and tiny coordinates (issue 7): the same low/high pair scaled by 1e-4 and by 1e4, and
// translated by 1e6, bakes the same maps as at unit scale once every length the user gives (ray
// extrusion and max distance, AO distance, height range) is scaled by the same factor.
//
// Tolerances (stated per map, against the unit-scale bake at the same texel):
//   normal, normal-object: 0.05 degrees between decoded normals;
//   height (normalized by the scaled range): 1e-4 of the range;
//   position: 1e-5 of the scaled mesh size beyond two float ulps of the expected value (the map
//       is float32, so at 1e6 it cannot resolve a 1e-4 mesh: a limit of the format, not the bake);
//   ao: 2e-2 absolute, since a hemisphere ray grazing the high can flip between hit and miss
//       under float rounding of the Embree scene (one of the 64 samples = 1/64 of AO).
// The geometry is a Gaussian bump over a plane (bake_fixtures.h), so normals vary everywhere and
// AO is below one near the bump.
#include <gtest/gtest.h>

#include <cmath>

#include "bake_fixtures.h"

namespace kiln {
namespace {

using test::angle_deg;
using test::decode;

constexpr int kSize = 48;

struct Pair {
  Model low, high;
};

Pair scaled_pair(double k, Vec3 t) {
  test::Bump bump;
  Pair p{test::unit_square(6, 2), bump.mesh(120)};
  for (Model* m : {&p.low, &p.high})
    for (Object& o : m->objects)
      for (Vec3& q : o.positions) q = q * k + t;
  return p;
}

BakeSettings settings_for(const Model& high, double k) {
  BakeSettings s;
  s.maps = {MapKind::Normal, MapKind::NormalObject, MapKind::Height, MapKind::Ao, MapKind::Position};
  s.width = s.height = kSize;
  s.padding = 0;
  s.high = &high;
  s.rays.mode = RayMode::Extrusion;
  s.rays.extrusion = 0.1 * k;
  s.rays.max_distance = 0.2 * k;
  s.height_range = std::pair{0.0, 0.1 * k};
  s.occlusion.samples = 64;
  s.occlusion.distance = 0.3 * k;
  return s;
}

const BakedMap& map_named(const BakeResult& r, const std::string& name) {
  for (const BakedMap& m : r.maps)
    if (m.name == name) return m;
  throw std::runtime_error("no map " + name);
}

struct Worst {
  double normal = 0, normal_object = 0, height = 0, position = 0, ao = 0;
};

// Compares the bake at scale k, translation t with the unit-scale bake.
Worst compare(const BakeResult& ref, const BakeResult& r, double k, Vec3 t) {
  Worst w;
  GBuffer g = test::gbuffer(test::unit_square(6, 2), kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      if (!g.sample(x, y, 0).covered()) continue;
      for (const BakedMap& m : r.maps)
        for (int c = 0; c < m.image.channels; ++c)
          EXPECT_TRUE(std::isfinite(m.image.at(x, y)[c])) << m.name << " at " << x << "," << y;
      w.normal = std::max(w.normal, angle_deg(decode(map_named(ref, "normal").image.at(x, y)),
                                              decode(map_named(r, "normal").image.at(x, y))));
      w.normal_object = std::max(w.normal_object, angle_deg(decode(map_named(ref, "normal-object").image.at(x, y)),
                                                            decode(map_named(r, "normal-object").image.at(x, y))));
      w.height = std::max(w.height, double(std::abs(map_named(ref, "height").image.at(x, y)[0] -
                                                    map_named(r, "height").image.at(x, y)[0])));
      w.ao = std::max(w.ao, double(std::abs(map_named(ref, "ao").image.at(x, y)[0] - map_named(r, "ao").image.at(x, y)[0])));
      const float *pa = map_named(ref, "position").image.at(x, y), *pb = map_named(r, "position").image.at(x, y);
      // The map is float: at 1e6 its resolution is 1/16, so the error is measured beyond two
      // float ulps of the expected value, in units of the scaled mesh size k.
      for (int c = 0; c < 3; ++c) {
        double expected = double(pa[c]) * k + (c == 0 ? t.x : c == 1 ? t.y : t.z);
        float e = float(expected);
        double ulp = double(std::nextafter(std::abs(e), INFINITY)) - std::abs(e);
        double err = std::max(0.0, std::abs(double(pb[c]) - expected) - 2 * ulp) / k;
        w.position = std::max(w.position, err);
      }
    }
  return w;
}

class HardScale : public testing::TestWithParam<std::pair<double, double>> {};

TEST_P(HardScale, ScaledAndTranslatedPairBakesTheSameMaps) {
  const auto [k, shift] = GetParam();
  const Vec3 t{shift, -0.5 * shift, 0.25 * shift};
  Pair unit = scaled_pair(1.0, {});
  BakeResult ref = bake(unit.low, settings_for(unit.high, 1.0));
  ASSERT_EQ(ref.missed_texels, 0u);

  Pair p = scaled_pair(k, t);
  BakeResult r = bake(p.low, settings_for(p.high, k));
  EXPECT_EQ(r.missed_texels, 0u);
  EXPECT_EQ(r.covered_samples, ref.covered_samples);
  ASSERT_TRUE(r.stats[2].range);
  EXPECT_DOUBLE_EQ(r.stats[2].range->second, 0.1 * k);

  Worst w = compare(ref, r, k, t);
  EXPECT_LT(w.normal, 0.05) << "k=" << k << " t=" << shift;
  EXPECT_LT(w.normal_object, 0.05) << "k=" << k << " t=" << shift;
  EXPECT_LT(w.height, 1e-4) << "k=" << k << " t=" << shift;
  EXPECT_LT(w.position, 1e-5) << "k=" << k << " t=" << shift;
  EXPECT_LT(w.ao, 2e-2) << "k=" << k << " t=" << shift;
}

INSTANTIATE_TEST_SUITE_P(Factors, HardScale,
                         testing::Values(std::pair{1e-4, 0.0}, std::pair{1e4, 0.0}, std::pair{1.0, 1e6},
                                         std::pair{1e-4, 1e6}, std::pair{1e4, 1e6}),
                         [](const auto& info) {
                           const char* k = info.param.first < 1 ? "Tiny" : info.param.first > 1 ? "Huge" : "Unit";
                           return std::string(k) + (info.param.second != 0 ? "TranslatedByAMillion" : "AtOrigin");
                         });

}  // namespace
}  // namespace kiln
