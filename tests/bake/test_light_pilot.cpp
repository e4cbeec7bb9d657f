// The pilot that measures a light bake's estimates (kiln/bake/lighting.h: pilot_plan): on a
// scene Blender exported (a crate on a floor, a sun and a point light), the rays it predicts
// are within a quarter of what the bake then traces, pass by pass. Its seconds are checked in
// bench (light_bench), not here: tests do not time.
#include <gtest/gtest.h>

#include <cmath>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"
#include "test_support.h"

namespace kiln {
namespace {

Scene crate() { return load_scene(test::data_dir() / "blender" / "crate_scene.glb"); }

LightBakeSettings settings(int size, int bounces) {
  LightBakeSettings s;
  s.maps = {MapKind::Irradiance};
  s.width = s.height = size;
  s.samples = 16;
  s.bounces = bounces;
  return s;
}

double off(size_t estimate, size_t actual) { return double(estimate) / double(actual) - 1; }

TEST(LightPilot, PredictsTheRaysOfEachPassWithinAQuarter) {
  Scene scene = crate();
  for (int bounces : {0, 4}) {
    LightBakeResult r = bake_lighting(scene, settings(256, bounces));
    const BakePlan& p = r.plan;
    ASSERT_TRUE(p.piloted);
    EXPECT_EQ(p.pilot_width, 64);
    ASSERT_GT(r.rays, 0u);
    EXPECT_LT(std::fabs(off(p.estimated_rays, r.rays)), 0.25) << bounces << ": " << p.estimated_rays << " vs " << r.rays;
    int judged = 0;
    for (const LightPassStats& pass : r.passes) {
      size_t estimate = 0;
      if (pass.name == "indirect") estimate = p.estimated_indirect_rays;
      else if (pass.name == "leak probes") estimate = p.estimated_leak_rays;
      else
        for (const PlannedSource& s : p.sources)
          if (pass.name == "light '" + s.name + "'" || pass.name == s.name) estimate = s.estimated_rays;
      if (pass.rays < 1000) continue;  // a pass too small to judge by a sixteenth of the texels
      EXPECT_LT(std::fabs(off(estimate, pass.rays)), 0.25) << pass.name << ": " << estimate << " vs " << pass.rays;
      ++judged;
    }
    EXPECT_GE(judged, bounces ? 3 : 2);  // the lights' shadow rays, leak probes, and the paths
    // The analytic guess it replaces was several times off with bounces (measured: 7.7x).
    if (bounces == 4) {
      EXPECT_GT(off(p.analytic_rays, r.rays), 1.0);
    }
  }
}

TEST(LightPilot, PredictsADenoisedTargetsRaysWithinAQuarter) {
  // The pilot's filter works on charts a quarter as wide, so it aims at the target corrected
  // for the size (light_baker.cpp). Targets of one round (16 samples) and of three: measured
  // +0 % and +12 %; aiming at the target itself the pilot predicted +58 % and +265 %.
  Scene scene = crate();
  for (double target : {0.002, 0.001}) {
    LightBakeSettings s = settings(256, 4);
    s.denoise = true;
    s.target_rmse = target;
    LightBakeResult r = bake_lighting(scene, s);
    ASSERT_TRUE(r.plan.piloted);
    EXPECT_LE(r.denoise.normalized_rmse_after, target);
    EXPECT_LT(std::fabs(off(r.plan.estimated_rays, r.rays)), 0.25) << target << ": " << r.plan.estimated_rays << " vs " << r.rays;
  }
}

TEST(LightPilot, APlanIsTheEstimateItsBakeMakes) {
  Scene scene = crate();
  LightBakeSettings s = settings(256, 2);
  BakePlan plan = pilot_plan(scene, s);
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_TRUE(plan.piloted);
  EXPECT_EQ(plan.estimated_rays, r.plan.estimated_rays);  // each texel's samples depend on the seed only
  EXPECT_EQ(plan.pilot_rays, r.plan.pilot_rays);
  EXPECT_EQ(plan.estimated_indirect_rays, r.plan.estimated_indirect_rays);
}

TEST(LightPilot, ImagesOfAtMost64TexelsKeepTheAnalyticEstimate) {
  Scene scene = crate();
  BakePlan plan = pilot_plan(scene, settings(64, 1));
  EXPECT_FALSE(plan.piloted);
  EXPECT_GT(plan.estimated_rays, 0u);
}

}  // namespace
}  // namespace kiln
