// --target-rmse for light bakes (LightBakeSettings::target_rmse) on a scene Blender exported (a
// crate on a floor, a sun and a point light, two bounces): without --denoise, samples allocated
// by the texels' variances until the map's RMS error over its mean, estimated from two halves,
// meets the target; with it, rounds of more samples until the denoised map's estimate does.
// Each checked against a 2048-sample reference.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"
#include "kiln/mesh/error.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

LightBakeSettings settings(uint32_t seed) {
  LightBakeSettings s;
  s.maps = {MapKind::Irradiance};
  s.width = s.height = 64;
  s.samples = 2048;
  s.seed = seed;
  s.padding = 0;  // texels outside the charts stay 0 in every map, so they drop out below
  return s;
}

const Image& irradiance(const LightBakeResult& r) { return test::map_named(r, "irradiance").image; }

using test::normalized_rmse;

bool said(const LightBakeResult& r, const std::string& what) {
  for (const std::string& w : r.warnings)
    if (w.find(what) != std::string::npos) return true;
  return false;
}

class LightTarget : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(load_scene(test::data_dir() / "blender" / "crate_scene.glb"));
    reference_ = new Image(irradiance(bake_lighting(*scene_, settings(7))));
  }
  static void TearDownTestSuite() { delete scene_, delete reference_; }
  static Scene* scene_;
  static Image* reference_;
};
Scene* LightTarget::scene_ = nullptr;
Image* LightTarget::reference_ = nullptr;

// Measured: the halves' estimate 0.0100 and 0.0069 after the pilot's 8 and 16 samples, then
// 0.00243 at 38.7 samples per texel on average (the most 176; each texel's sample variance says
// 0.00299); against the reference 0.00260, where 39 samples everywhere give 0.00442.
TEST_F(LightTarget, MapRmsTargetIsMetWithSamplesWhereTheNoiseIs) {
  LightBakeSettings s = settings(0);
  s.target_rmse = 0.003;
  const LightBakeResult r = bake_lighting(*scene_, s);
  const auto& passes = r.target_passes;
  ASSERT_GE(passes.size(), 3u);  // the pilot's two steps, then passes
  EXPECT_EQ(passes[0].first, s.min_samples / 2);
  EXPECT_EQ(passes[1].first, s.min_samples);
  EXPECT_GT(passes[1].second, 0.003);
  EXPECT_LE(passes.back().second, 0.003);
  EXPECT_GT(passes.back().second, 0.5 * 0.003);  // the allocation aims at the target, not far below it
  EXPECT_NEAR(passes.back().first, r.samples_mean, 1e-9);
  EXPECT_GT(r.samples_max, 3 * r.samples_mean);
  EXPECT_FALSE(said(r, "not reached"));
  // The halves' estimate holds against the reference (whose own noise is in the difference);
  // each texel's sample variance overstates it.
  const double actual = normalized_rmse(irradiance(r), *reference_);
  EXPECT_NEAR(actual / passes.back().second, 1.0, 0.3) << actual << " vs " << passes.back().second;
  EXPECT_GT(r.normalized_rmse, 1.1 * passes.back().second);
  // As many samples spread evenly do worse.
  LightBakeSettings even = settings(0);
  even.samples = int(std::lround(r.samples_mean));
  const double even_actual = normalized_rmse(irradiance(bake_lighting(*scene_, even)), *reference_);
  EXPECT_LT(actual, 0.8 * even_actual);
  // Deterministic for any thread count.
  LightBakeSettings one = s;
  one.threads = 1;
  EXPECT_EQ(irradiance(bake_lighting(*scene_, one)).pixels, irradiance(r).pixels);
  // Out of reach within max_samples: the bake stops there and says so.
  s.target_rmse = 1e-5;
  s.max_samples = 32;
  const LightBakeResult capped = bake_lighting(*scene_, s);
  EXPECT_EQ(capped.samples_max, 32);
  EXPECT_TRUE(said(capped, "not reached"));
}

// Measured: rounds of 16, 28 and 66 samples per texel, estimated 0.00245, 0.00232, 0.00181 after
// denoising; against the reference 0.00228 (the filter's bias is not in the estimate).
TEST_F(LightTarget, DenoisedRoundsMeetTheTarget) {
  LightBakeSettings s = settings(0);
  s.target_rmse = 0.002;
  s.denoise = true;
  const LightBakeResult r = bake_lighting(*scene_, s);
  const DenoiseStats& d = r.denoise;
  ASSERT_TRUE(d.ran);
  ASSERT_GE(d.rounds.size(), 2u);
  EXPECT_EQ(d.rounds.front().first, s.min_samples);
  for (size_t k = 0; k + 1 < d.rounds.size(); ++k) {
    EXPECT_GT(d.rounds[k + 1].first, d.rounds[k].first);
    EXPECT_GT(d.rounds[k].second, 0.002);
  }
  EXPECT_LE(d.rounds.back().second, 0.002);
  EXPECT_EQ(d.normalized_rmse_after, d.rounds.back().second);
  EXPECT_EQ(d.samples[0] + d.samples[1], d.rounds.back().first);
  EXPECT_EQ(r.samples_max, d.rounds.back().first);
  EXPECT_LT(normalized_rmse(irradiance(r), *reference_), 1.5 * 0.002);
  EXPECT_FALSE(said(r, "not reached"));
  LightBakeSettings one = s;
  one.threads = 1;
  EXPECT_EQ(irradiance(bake_lighting(*scene_, one)).pixels, irradiance(r).pixels);
}

TEST_F(LightTarget, RefusesWhatItCannotDo) {
  LightBakeSettings s = settings(0);
  s.target_rmse = 0.01;
  s.target_error = 0.05;
  EXPECT_THROW(bake_lighting(*scene_, s), Error);  // two targets
  s = settings(0);
  s.target_rmse = 0.01;
  s.rows = {0, 32};
  EXPECT_THROW(bake_lighting(*scene_, s), Error);  // the allocation needs the whole image
  s = settings(0);
  s.target_rmse = -1;
  EXPECT_THROW(bake_lighting(*scene_, s), Error);
  s = settings(0);
  s.target_rmse = 0.01;
  s.denoise = true;
  s.min_samples = s.max_samples = 1;
  EXPECT_THROW(bake_lighting(*scene_, s), Error);  // two halves need two samples
}

}  // namespace
}  // namespace kiln
