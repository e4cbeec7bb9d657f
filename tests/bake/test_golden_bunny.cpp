// The golden comparison with Blender 3.4 (tests/data/golden/README.md), at 512^2 against the
// 2x2-downsampled references so the suite stays fast; bench/golden_compare runs it at 1024^2.
#include <gtest/gtest.h>

#include <cmath>

#include "golden_metrics.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

struct GoldenBunny : ::testing::Test {
  static void SetUpTestSuite() {
    const auto g = test::data_dir() / "golden";
    low = new Model(load_mesh(g / "bunny_low.glb"));
    high = new Model(load_mesh(test::data_dir() / "meshes/stanford-bunny.obj"));
    mask = new Image(golden::downsample_mask2(golden::raw_values(read_image(g / "bunny_low_uvmask_1024.png"))));
  }
  static void TearDownTestSuite() {
    delete low, delete high, delete mask;
  }
  static Image reference(const char* name) {
    return golden::downsample2(golden::raw_values(read_image(test::data_dir() / "golden" / name)));
  }
  // Blender's settings; 4 samples per texel stand in for the 2x2 box of the reference.
  static BakeSettings settings(std::vector<MapKind> maps) {
    BakeSettings s;
    s.maps = std::move(maps);
    s.width = s.height = 512;
    s.supersample = 4;
    s.high = high;
    s.rays.mode = RayMode::Extrusion;
    s.rays.extrusion = 0.005;
    s.rays.max_distance = 0.01;
    return s;
  }
  static inline Model *low = nullptr, *high = nullptr;
  static inline Image* mask = nullptr;
};

TEST_F(GoldenBunny, NormalMapsMatchBlenderWithinOneDegreeMean) {
  BakeResult r = bake(*low, settings({MapKind::Normal, MapKind::NormalObject}));
  auto tangent = golden::normal_angles(r.maps[0].image, reference("bunny_normal_tangent_1024.png"), *mask);
  auto object = golden::normal_angles(r.maps[1].image, reference("bunny_normal_object_1024.png"), *mask);
  EXPECT_GT(tangent.texels, 80000u);
  EXPECT_LE(tangent.mean, 1.0);
  EXPECT_LE(tangent.p99, 5.0);
  EXPECT_LE(object.mean, 1.0);
  EXPECT_LE(object.p99, 5.0);
  RecordProperty("tangent_mean_deg", std::to_string(tangent.mean));
  RecordProperty("tangent_p99_deg", std::to_string(tangent.p99));
}

TEST_F(GoldenBunny, AmbientOcclusionMatchesBlenderReference) {
  // One point per texel: a texel's rays all serve one stratified sequence. Adaptive sampling
  // (measured: about 380 rays per texel on average, RMSE 0.0058).
  BakeSettings s = settings({MapKind::Ao});
  s.supersample = 1;
  s.occlusion.distance = 0.05;
  s.occlusion.target_error = 0.012;
  s.occlusion.max_samples = 512;
  BakeResult r = bake(*low, s);
  double e = golden::rmse(r.maps[0].image, reference("bunny_ao_high_to_low_1024spp_1024.png"), *mask);
  EXPECT_LE(e, 0.006);
  RecordProperty("ao_rmse", std::to_string(e));
}

// Rays about the smooth normal that dip below their flat triangle start from the smooth surface
// (occlusion_maps.cpp), as in Cycles: without it kiln's AO was darker than Blender's on average
// (high to low by 0.0012, the faceted low on itself by 0.014, measured at 1024²).
TEST_F(GoldenBunny, AmbientOcclusionHasNoBiasAgainstBlender) {
  BakeSettings s = settings({MapKind::Ao});
  s.supersample = 1;
  s.occlusion.distance = 0.05;
  s.occlusion.samples = 128;
  BakeResult r = bake(*low, s);
  double bias = golden::mean_difference(r.maps[0].image, reference("bunny_ao_high_to_low_1024spp_1024.png"), *mask);
  EXPECT_LE(std::abs(bias), 0.0006);
  RecordProperty("ao_mean_difference", std::to_string(bias));

  s.high = nullptr;  // the low on itself
  r = bake(*low, s);
  Image self = reference("bunny_ao_self_1024spp_1024.png");
  double self_bias = golden::mean_difference(r.maps[0].image, self, *mask);
  double self_rmse = golden::rmse(r.maps[0].image, self, *mask);
  EXPECT_LE(std::abs(self_bias), 0.004);
  EXPECT_LE(self_rmse, 0.02);
  RecordProperty("self_ao_mean_difference", std::to_string(self_bias));
  RecordProperty("self_ao_rmse", std::to_string(self_rmse));
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// --denoise on AO (OcclusionSettings::denoise): against Blender's 1024-sample bake the denoised
// 32-ray map is closer than the plain one, and the error estimated from its two halves matches
// the plain map's before denoising (the per-texel sample variance overstates it) and stays
// below what is measured after (it sees the noise left, not the filter's bias nor the few
// thousandths by which kiln and Cycles differ).
TEST_F(GoldenBunny, DenoisedAoIsCloserAndStatesItsError) {
  BakeSettings s = settings({MapKind::Ao});
  s.supersample = 1;
  s.occlusion.distance = 0.05;
  s.occlusion.samples = 32;
  const Image ref = reference("bunny_ao_high_to_low_1024spp_1024.png");
  BakeResult raw = bake(*low, s);
  s.occlusion.denoise = true;
  BakeResult dn = bake(*low, s);
  const double e_raw = golden::rmse(raw.maps[0].image, ref, *mask), e_dn = golden::rmse(dn.maps[0].image, ref, *mask);
  ASSERT_TRUE(dn.stats[0].denoise.has_value());
  const DenoiseFigures& d = *dn.stats[0].denoise;
  // Measured: RMSE 0.0239 -> 0.0100; estimated 0.0272 before (per-texel variance: 0.0456), 0.0081 after.
  EXPECT_LT(e_dn, 0.7 * e_raw) << e_raw << " -> " << e_dn;
  EXPECT_NEAR(d.rms_error_before / e_raw, 1.0, 0.35);
  EXPECT_LT(std::fabs(d.rms_error_before / e_raw - 1), std::fabs(raw.stats[0].rms_error / e_raw - 1));
  EXPECT_GT(d.rms_error_after, 0.0);
  EXPECT_LT(d.rms_error_after, e_dn);
  EXPECT_EQ(raw.stats[0].rays, dn.stats[0].rays);
}

}  // namespace
}  // namespace kiln
