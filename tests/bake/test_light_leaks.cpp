// Light leaking: floor texels under a wall standing on the floor are found and moved out of the
// wall (or discarded), and the wall's dark side stays dark.
#include <gtest/gtest.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

// The unit floor quad (UV 0.1 + 0.8 xy, test::quad) at N = 40 texels: texel column i has its
// centre at x = (i - 3.5) / 32, one texel is 1/32 wide. The wall (a closed box standing on the
// floor, spanning it in y) covers x in [(19.75 - 3.5)/32, (22.25 - 3.5)/32]: the centres of
// columns 20 and 22 lie 1/4 texel inside its -x and +x faces, column 21's 1.25 texels inside.
constexpr int N = 40;

// 100 lux from the +x side at 45 degrees.
Light sun_from_plus_x() {
  Light sun;
  sun.type = LightType::Directional;
  sun.name = "sun";
  sun.intensity = 100;
  sun.direction = normalize(Vec3{-1, 0, -1});
  return sun;
}

Scene wall_on_floor() {
  Model m;
  m.objects.push_back(test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, "floor"));
  m.objects.push_back(test::polyhedron(test::box_faces({16.25 / 32, -0.1, 0}, {18.75 / 32, 1.1, 0.7}), "wall", 3));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 0};
  // Sun from the +x side at 45 degrees: the wall's shadow (0.7 long) covers the whole -x side.
  scene.lights.push_back(sun_from_plus_x());
  return scene;
}

LightBakeSettings settings(LeakMode mode, int bounces) {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = N;
  s.padding = 0;
  s.bounces = bounces;
  s.samples = 16;
  s.leaks = mode;
  return s;
}

// Covered rows of the floor: v in [0.1, 0.9] -> rows 4..35.
constexpr int kRow0 = 4, kRows = 32;

TEST(LightLeaks, FloorTexelsUnderAWallAreMovedOutToTheNearerSide) {
  const double lit = 100 * std::cos(M_PI / 4);
  LightBakeResult r = bake_lighting(wall_on_floor(), settings(LeakMode::Move, 0));
  ASSERT_TRUE(r.plan.leak_check.at(0));
  const Image& e = test::map_named(r, "irradiance").image;
  for (int y = kRow0; y < kRow0 + kRows; ++y) {
    for (int i = 4; i <= 20; ++i) ASSERT_EQ(e.at(i, y)[0], 0.0f) << i << "," << y;  // the dark side, and under its face
    ASSERT_EQ(e.at(21, y)[0], 0.0f) << y;   // deeper than the probes reach: invalid, left to padding (0 here)
    ASSERT_NEAR(e.at(22, y)[0], lit, 1e-6 * lit) << y;  // moved out of the lit face: lit
    for (int i = 23; i < 36; ++i) ASSERT_NEAR(e.at(i, y)[0], lit, 1e-6 * lit) << i << "," << y;
  }
  // Exactly columns 20 and 22 of every covered row moved; column 21, too deep to move out,
  // discarded (its texels invalid, filled by padding from their neighbours).
  EXPECT_EQ(r.leaks.texels_moved, size_t(2 * kRows));
  EXPECT_EQ(r.leaks.points_moved, size_t(2 * kRows));
  EXPECT_EQ(r.leaks.texels_discarded, size_t(kRows));
  EXPECT_GT(r.leaks.rays, size_t(16 * 32 * 32));
  bool pass = false;
  for (const LightPassStats& p : r.passes) pass = pass || (p.name == "leak probes" && p.rays == r.leaks.rays);
  EXPECT_TRUE(pass);

  // Without the probes, column 22 is dark under the wall: bilinear lookups on the lit floor
  // next to the wall would blend that shadow in.
  LightBakeResult off = bake_lighting(wall_on_floor(), settings(LeakMode::Off, 0));
  EXPECT_EQ(test::map_named(off, "irradiance").image.at(22, 10)[0], 0.0f);
  EXPECT_EQ(off.leaks.rays, 0u);
  EXPECT_FALSE(off.plan.leak_check.at(0));
}

TEST(LightLeaks, FloorDeepInsideABoxSunkIntoItIsInvalidAndFilledFromItsNeighbours) {
  // A box 8 texels wide (columns 16..23) sunk into the floor, lit from above: the floor
  // columns 17..22 are more than a probe's length inside, so no move gets them out. They are
  // invalid in every mode, counted, and padding fills them from the lit floor around the box,
  // neither black (as inside it) nor anything the floor around it is not.
  Model m;
  m.objects.push_back(test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, "floor"));
  m.objects.push_back(test::polyhedron(test::box_faces({12.0 / 32, -0.1, -0.2}, {20.0 / 32, 1.1, 0.3}), "box", 3));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 0};
  Light sun;
  sun.type = LightType::Directional;
  sun.intensity = 100;
  sun.direction = {0, 0, -1};
  scene.lights.push_back(sun);
  for (LeakMode mode : {LeakMode::Move, LeakMode::Discard}) {
    LightBakeSettings s = settings(mode, 0);
    s.padding = 8;
    LightBakeResult r = bake_lighting(scene, s);
    const Image& e = test::map_named(r, "irradiance").image;
    EXPECT_GE(r.leaks.texels_discarded, size_t(6 * kRows)) << int(mode);
    for (int y = kRow0; y < kRow0 + kRows; ++y)
      for (int i = 17; i <= 22; ++i) ASSERT_NEAR(e.at(i, y)[0], 100.0, 1e-4) << i << "," << y;  // the floor's light
  }
}

TEST(LightLeaks, FloorBehindASingleSidedWallPlaneIsNotInside) {
  // A zero-thickness wall plane facing the sun (+x): the floor just behind it sees the plane's
  // back within the probe distance, as a point under a solid wall does, but encloses nothing.
  // Moving it through the plane would light the shaded side (found against Blender).
  Model m;
  m.objects.push_back(test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, "floor"));
  const double x0 = 20.0 / 32;  // between the centres of columns 23 and 24
  m.objects.push_back(test::quad({x0, -0.1, 0}, {0, 1.2, 0}, {0, 0, 0.7}, "plane"));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 0};
  scene.lights.push_back(sun_from_plus_x());
  LightBakeResult r = bake_lighting(scene, settings(LeakMode::Move, 0));
  EXPECT_EQ(r.leaks.texels_moved, 0u);
  EXPECT_EQ(r.leaks.texels_discarded, 0u);
  const Image& e = test::map_named(r, "irradiance").image;
  for (int y = kRow0; y < kRow0 + kRows; ++y) ASSERT_EQ(e.at(23, y)[0], 0.0f) << y;  // behind the plane: shadow
}

TEST(LightLeaks, WithBouncesTheDarkSideNextToTheWallStaysDark) {
  // Indirect light cannot reach the -x side (the wall hides every lit surface from it), so any
  // light there would be a leak through the wall. Bound: 1e-6 of the lit floor's irradiance.
  const double lit = 100 * std::cos(M_PI / 4);
  for (LeakMode mode : {LeakMode::Move, LeakMode::Discard}) {
    LightBakeSettings s = settings(mode, 2);
    s.padding = 2;
    LightBakeResult r = bake_lighting(wall_on_floor(), s);
    EXPECT_TRUE(r.plan.indirect);
    const Image& e = test::map_named(r, "irradiance").image;
    for (int y = kRow0; y < kRow0 + kRows; ++y) {
      // Column 21 lies under the wall's middle, invalid in both modes and filled from its
      // neighbours; it is never seen (bilinear lookups of visible texels stop at 20 and 22).
      for (int i = 4; i <= 20; ++i) ASSERT_LE(e.at(i, y)[0], 1e-6 * lit) << i << "," << y;
      ASSERT_GE(e.at(22, y)[0], mode == LeakMode::Move ? lit * (1 - 1e-6) : 0.0) << y;
    }
    if (mode == LeakMode::Discard) {
      // Columns 20 and 22 lost their only point, and 21 is too deep: uncovered, filled by
      // padding from their neighbours (column 20's are dark).
      EXPECT_EQ(r.leaks.texels_discarded, size_t(3 * kRows));
      EXPECT_EQ(r.leaks.texels_moved, 0u);
    } else {
      EXPECT_EQ(r.leaks.texels_moved, size_t(2 * kRows));
      EXPECT_EQ(r.leaks.texels_discarded, size_t(kRows));
    }
  }
}

TEST(LightLeaks, PlanProbesOnlyReceiversGeometryCanStandOn) {
  Scene scene = wall_on_floor();
  LightBakeSettings s = settings(LeakMode::Move, 0);
  BakePlan p = plan_lighting(scene, s);
  EXPECT_TRUE(p.leak_check[0]);
  EXPECT_NEAR(double(p.estimated_leak_rays), 16.0 * 32 * 32, 1.0);
  EXPECT_NE(plan_text(p, scene).find("leaks: 1 receivers probed"), std::string::npos) << plan_text(p, scene);
  // The wall lifted 2 texels off the floor cannot enclose floor points: no probes.
  for (Vec3& q : scene.model.objects[1].positions) q.z += 2.0 / 32;
  p = plan_lighting(scene, s);
  EXPECT_FALSE(p.leak_check[0]);
  EXPECT_EQ(p.estimated_leak_rays, 0u);
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_EQ(r.leaks.rays, 0u);
}

}  // namespace
}  // namespace kiln
