// --denoise for light bakes (LightBakeSettings::denoise) on a scene Blender exported (a crate on
// a floor, a sun and a point light, two bounces): the denoised map is closer to a 1024-sample
// reference than the noisy one, and the error estimated from the two halves matches the noisy
// map's measured error before denoising and does not exceed the denoised map's after.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

LightBakeSettings settings(int samples, uint32_t seed, bool denoise) {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance};
  s.width = s.height = 128;
  s.samples = samples;
  s.bounces = 2;
  s.seed = seed;
  s.denoise = denoise;
  s.padding = 0;  // texels outside the charts stay 0 in every map, so they drop out below
  return s;
}

const Image& irradiance(const LightBakeResult& r) { return test::map_named(r, "irradiance").image; }

using test::normalized_rmse;

TEST(LightDenoise, CloserToTheReferenceAndItsErrorEstimatedFromTwoHalves) {
  Scene scene = load_scene(test::data_dir() / "blender" / "crate_scene.glb");
  LightBakeResult ref = bake_lighting(scene, settings(1024, 7, false));
  LightBakeResult raw = bake_lighting(scene, settings(16, 0, false));
  LightBakeResult dn = bake_lighting(scene, settings(16, 0, true));
  ASSERT_TRUE(dn.denoise.ran);
  EXPECT_EQ(dn.denoise.samples[0] + dn.denoise.samples[1], 16);
  EXPECT_NE(dn.denoise.seeds[0], dn.denoise.seeds[1]);
  const double e_raw = normalized_rmse(irradiance(raw), irradiance(ref));
  const double e_dn = normalized_rmse(irradiance(dn), irradiance(ref));
  // Measured: 0.0065 -> 0.0026; estimated 0.0068 before, 0.0018 after.
  EXPECT_LT(e_dn, 0.5 * e_raw) << e_raw << " -> " << e_dn;
  // Before: the halves' difference predicts the error of a 16-sample map.
  EXPECT_NEAR(dn.denoise.normalized_rmse_before / e_raw, 1.0, 0.35) << dn.denoise.normalized_rmse_before << " vs " << e_raw;
  // After: the noise left, without the filter's bias, so at most what is measured.
  EXPECT_GT(dn.denoise.normalized_rmse_after, 0.0);
  EXPECT_LT(dn.denoise.normalized_rmse_after, 1.1 * e_dn) << dn.denoise.normalized_rmse_after << " vs " << e_dn;
  EXPECT_LT(dn.denoise.normalized_rmse_after, dn.denoise.normalized_rmse_before);
  // The same rays as the undenoised bake, give or take the halves' scrambling.
  EXPECT_NEAR(double(dn.rays) / double(raw.rays), 1.0, 0.02);
}

// One image per receiver: each takes all its samples (an image once read the halves' counts the
// one before it had taken as its own), and the figures pool the images'.
TEST(LightDenoise, EveryImageOfAPerObjectBakeIsSampledAndCounted) {
  Scene scene = load_scene(test::data_dir() / "blender" / "crate_scene.glb");
  LightBakeSettings s = settings(16, 0, true);
  s.width = s.height = 64;
  s.per_object = true;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_TRUE(r.denoise.ran);
  EXPECT_GE(r.plan.images.size(), 2u);
  EXPECT_EQ(r.samples_max, 16);
  EXPECT_DOUBLE_EQ(r.samples_mean, 16.0);
  EXPECT_EQ(r.denoise.texels, r.raster.covered_texels);
  EXPECT_GT(r.denoise.normalized_rmse_before, r.denoise.normalized_rmse_after);
  EXPECT_GT(r.denoise.normalized_rmse_after, 0.0);
}

TEST(LightDenoise, TheSameBytesForAnyThreadCount) {
  Scene scene = load_scene(test::data_dir() / "blender" / "crate_scene.glb");
  LightBakeSettings a = settings(8, 3, true), b = a;
  a.threads = 1, b.threads = 2;
  EXPECT_EQ(irradiance(bake_lighting(scene, a)).pixels, irradiance(bake_lighting(scene, b)).pixels);
}

TEST(LightDenoise, RefusesWhatItCannotEstimateAndSaysWhenThereIsNoNoise) {
  Scene scene = load_scene(test::data_dir() / "blender" / "crate_scene.glb");
  LightBakeSettings s = settings(16, 0, true);
  s.target_error = 0.05;
  EXPECT_THROW(bake_lighting(scene, s), Error);
  s = settings(1, 0, true);
  EXPECT_THROW(bake_lighting(scene, s), Error);
  s = settings(16, 0, true);
  s.rows = {0, 32};
  EXPECT_THROW(bake_lighting(scene, s), Error);
  s = settings(16, 0, true);
  s.bounces = 0;  // direct light from a sun and a point light: every term exact
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_FALSE(r.denoise.ran);
  bool said = false;
  for (const std::string& w : r.warnings) said = said || w.find("no noise to remove") != std::string::npos;
  EXPECT_TRUE(said);
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// Blender's Suzanne under a uniform sky: some denoised texels come out at almost nothing, and
// the per-texel relative error must not divide by them (it read 1e15 once).
TEST(LightDenoise, ErrorFiguresStayFiniteOnABlenderExport) {
  Scene scene = scene_from_model(load_mesh(test::data_dir() / "blender" / "suzanne.glb"));
  scene.env.present = true;
  scene.env.color = {1, 1, 1};
  LightBakeSettings s = settings(16, 0, true);
  s.bounces = 1;
  s.uv_set = 0;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_TRUE(r.denoise.ran);
  EXPECT_LT(r.denoise.rms_relative_error_after, 1.0);
  EXPECT_LT(r.denoise.normalized_rmse_after, r.denoise.normalized_rmse_before);
}

}  // namespace
}  // namespace kiln
