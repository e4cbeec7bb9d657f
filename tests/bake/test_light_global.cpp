// Environment, indirect light, emissive area lights, per-light sums and the plan.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "light_fixtures.h"

namespace kiln {
namespace {

Scene scene_of(std::vector<Object> objects) {
  Model m;
  for (auto& o : objects) m.objects.push_back(std::move(o));
  return scene_from_model(std::move(m));
}

TEST(LightGlobal, ConvexObjectInUniformEnvHasIrradiancePiLExactlyAndTracesNothing) {
  Scene scene = scene_of({test::polyhedron(test::box_faces({-1, -1, -1}, {1, 2, 1}), "box", 3)});
  scene.env.present = true;
  scene.env.color = {0.5, 1.0, 2.0};
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 48;
  s.padding = 0;
  s.bounces = 4;
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_FALSE(r.plan.indirect);
  EXPECT_FALSE(r.plan.needs_ray_scene);
  EXPECT_EQ(r.plan.env, EnvStrategy::Analytic);
  ASSERT_EQ(r.plan.sources.size(), 1u);
  EXPECT_EQ(r.plan.sources[0].reach[0], Reach::Unshadowed);
  EXPECT_EQ(r.rays, 0u);
  const Image& e = test::map_named(r, "irradiance").image;
  size_t covered = 0;
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 48; ++x) {
      if (e.at(x, y)[1] == 0) continue;
      ++covered;
      ASSERT_EQ(e.at(x, y)[0], float(M_PI * 0.5));
      ASSERT_EQ(e.at(x, y)[1], float(M_PI * 1.0));
      ASSERT_EQ(e.at(x, y)[2], float(M_PI * 2.0));
    }
  EXPECT_EQ(covered, r.raster.covered_texels);
  EXPECT_GT(covered, 300u);
}

TEST(LightGlobal, WhiteFurnaceNonConvexObjectReflectsTheEnvironment) {
  Scene scene = scene_of({test::polyhedron(test::l_prism_faces(), "L", 4)});
  const double L = 0.75;
  scene.env.present = true;
  scene.env.color = {L, L, L};
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Lightmap};
  s.width = s.height = 32;
  s.padding = 0;
  s.bounces = 64;
  s.samples = 64;
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_TRUE(r.plan.indirect);
  EXPECT_EQ(r.plan.sources.at(0).reach[0], Reach::Shadowed);
  EXPECT_GT(r.rays, 0u);
  const Image& e = test::map_named(r, "lightmap").image;
  size_t covered = 0;
  for (float v : e.pixels)
    if (v != 0) {
      ++covered;
      ASSERT_NEAR(v, L, 0.01 * L);
    }
  EXPECT_EQ(covered, 3 * r.raster.covered_texels);
}

// The convergence curve is read off the texels' own samples: its last point is the bake's error
// estimate, and the error falls as 1/sqrt(n) (each doubling divides it by about sqrt 2).
TEST(LightGlobal, ConvergenceEndsAtTheEstimatedErrorAndFallsAsOneOverRootN) {
  Scene scene = scene_of({test::polyhedron(test::l_prism_faces(), "L", 4)});
  scene.env.present = true;
  scene.env.color = {0.75, 0.75, 0.75};
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance};
  s.width = s.height = 32;
  s.bounces = 2;
  s.samples = 128;
  const LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.convergence.size(), 4u);  // 16, 32, 64, 128
  EXPECT_EQ(r.convergence.front().first, 16.0);
  EXPECT_EQ(r.convergence.back().first, 128.0);
  EXPECT_NEAR(r.convergence.back().second, r.rms_relative_error, 1e-6 * r.rms_relative_error);
  for (size_t k = 1; k < r.convergence.size(); ++k) {
    const double ratio = r.convergence[k - 1].second / r.convergence[k].second;
    EXPECT_NEAR(ratio, std::sqrt(2.0), 0.25) << "from " << r.convergence[k - 1].first << " samples";
  }
}

TEST(LightGlobal, EmissiveQuadMatchesTheRectangleFormFactor) {
  // A quad of radiance Le at height 0.5 facing down over the unit square, with and without
  // another caster (which makes the emission MIS-sampled with shadow rays).
  const double Le = 10;
  const std::vector<Vec3> rect{{0.2, 0.3, 0.5}, {0.2, 0.9, 0.5}, {0.8, 0.9, 0.5}, {0.8, 0.3, 0.5}};
  for (bool with_caster : {false, true}) {
    std::vector<Object> objects{test::unit_square(2, 1).objects[0], test::polyhedron({{rect}}, "lamp", 1)};
    if (with_caster) objects.push_back(test::polyhedron(test::box_faces({3, 3, 0}, {4, 4, 1}), "far box", 3));
    Scene scene = scene_of(std::move(objects));
    scene.receive = {1, 0, 0};
    scene.receive.resize(scene.model.objects.size(), 0);
    scene.emission_override[1] = {Le, Le, Le};
    LightBakeSettings s;
    s.footprint = 0;  // at the texel centres, where the analytic answers are
    s.width = s.height = 8;
    s.padding = 0;
    s.samples = 2048;
    s.bounces = 0;
    LightBakeResult r = bake_lighting(scene, s);
    const PlannedSource* e = r.plan.find(SourceKind::Emission);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->reach[0], with_caster ? Reach::Shadowed : Reach::Unshadowed);
    EXPECT_EQ(r.plan.emissive_triangles, 2u);
    const Image& img = test::map_named(r, "irradiance").image;
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x) {
        double expect = test::polygon_irradiance(rect, test::texel_center(x, y, 8, 8), {0, 0, 1}, Le);
        ASSERT_NEAR(img.at(x, y)[0], expect, 0.01 * expect) << x << "," << y << " caster " << with_caster;
      }
  }
}

// A plane, a box above it casting shadows and reflecting, and every kind of source.
Scene busy_scene() {
  Scene scene = scene_of({test::unit_square(4, 9).objects[0], test::polyhedron(test::box_faces({0.3, 0.3, 0.3}, {0.6, 0.5, 0.5}), "box", 3),
                          test::quad({-0.5, -0.5, 1.5}, {0, 2, 0}, {2, 0, 0}, "lamp")});
  scene.receive = {1, 0, 0};
  scene.albedo_override[0] = {0.8, 0.7, 0.6};
  scene.albedo_override[1] = {0.5, 0.9, 0.3};
  scene.emission_override[2] = {0.3, 0.3, 0.3};
  scene.lights.push_back(test::point_light({0.5, 0.4, 1.0}, 3));
  Light sun;
  sun.type = LightType::Directional;
  sun.name = "sun";
  sun.intensity = 2;
  sun.direction = normalize(Vec3{0.3, 0.1, -1});
  scene.lights.push_back(sun);
  Light dead = test::point_light({0, 0, 1}, 0);
  dead.name = "dead";
  scene.lights.push_back(dead);
  scene.env.present = true;
  scene.env.file = "procedural";
  scene.env.image = Image(16, 8, 3);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 16; ++x)
      for (int c = 0; c < 3; ++c) scene.env.image.at(x, y)[c] = float(0.1 + 0.05 * x + (y < 3 ? 1.0 : 0.0) + 0.1 * c);
  return scene;
}

TEST(LightGlobal, PerLightMapsSumToTheAllLightsBake) {
  Scene scene = busy_scene();
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = 16;
  s.samples = 16;
  s.per_light = true;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.plan.sources.size(), 4u);  // point, sun, environment, emission; "dead" culled
  EXPECT_TRUE(r.plan.indirect);
  EXPECT_EQ(r.plan.env, EnvStrategy::Mis);
  s.per_light = false;
  LightBakeResult all = bake_lighting(scene, s);
  for (const std::string map : {"irradiance", "lightmap"}) {
    const Image& total = test::map_named(r, map).image;
    EXPECT_EQ(total.pixels, test::map_named(all, map).image.pixels);  // the same paths, whatever is requested
    Image sum(16, 16, 3);
    for (const PlannedSource& src : r.plan.sources) {
      const Image& part = test::map_named(r, map + "_" + src.name).image;
      for (size_t i = 0; i < sum.pixels.size(); ++i) sum.pixels[i] += part.pixels[i];
    }
    for (size_t i = 0; i < sum.pixels.size(); ++i)
      ASSERT_NEAR(sum.pixels[i], total.pixels[i], 1e-5f * std::max(1.0f, std::abs(total.pixels[i]))) << map << " " << i;
  }
  EXPECT_EQ(r.rays, all.rays);
}

TEST(LightGlobal, OneAndTwoThreadsGiveTheSameMaps) {
  Scene scene = busy_scene();
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 16;
  s.samples = 8;
  LightBakeResult a = bake_lighting(scene, s);
  LightBakeResult b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    b = bake_lighting(scene, s);
  }
  EXPECT_EQ(a.maps[0].image.pixels, b.maps[0].image.pixels);
}

TEST(LightGlobal, ZeroPowerLightIsCulledAndTracesNothing) {
  Scene scene = busy_scene();
  scene.env.present = false;
  scene.emission_override[2] = {0, 0, 0};
  scene.lights = {scene.lights[2]};  // "dead" alone
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 16;
  LightBakeResult r = bake_lighting(scene, s);
  EXPECT_TRUE(r.plan.sources.empty());
  EXPECT_FALSE(r.plan.indirect);
  EXPECT_FALSE(r.plan.needs_ray_scene);
  EXPECT_EQ(r.rays, 0u);
  EXPECT_EQ(r.plan.culled.at(0), "light 'dead': zero power");
  for (float v : r.maps[0].image.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(LightGlobal, ShadowedPlaneHasLessLightUnderTheBox) {
  Scene scene = busy_scene();
  scene.env.present = false;
  scene.emission_override[2] = {0, 0, 0};
  scene.cast[2] = 0;  // the dark lamp would shade the sun
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 32;
  s.padding = 0;
  s.bounces = 0;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.plan.sources.size(), 2u);
  EXPECT_EQ(r.plan.sources[0].reach[0], Reach::Shadowed);
  EXPECT_FALSE(r.plan.indirect);
  EXPECT_EQ(r.plan.indirect_reason, "bounces = 0");
  // Directly below the box centre, the point light is blocked; the corner sees it.
  const Image& e = r.maps[0].image;
  Vec3 P = scene.lights[0].position;
  Vec3 corner = test::texel_center(1, 1, 32, 32);
  double d = length(P - corner);
  double sun = 2 * dot(-scene.lights[1].direction, Vec3{0, 0, 1});
  EXPECT_NEAR(e.at(1, 1)[0], 3 * P.z / (d * d * d) + sun, 1e-4);
  int bx = int(0.45 * 32), by = int((1 - 0.4) * 32);
  EXPECT_LT(e.at(bx, by)[0], sun + 1e-4);
}

TEST(LightGlobal, DirectAndIndirectOnlySplitTheFullBake) {
  Scene scene = busy_scene();
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 16;
  s.samples = 8;
  LightBakeResult full = bake_lighting(scene, s);
  s.indirect = false;
  LightBakeResult direct = bake_lighting(scene, s);
  s.indirect = true;
  s.direct = false;
  LightBakeResult indirect = bake_lighting(scene, s);
  const auto &f = full.maps[0].image.pixels, &d = direct.maps[0].image.pixels, &i = indirect.maps[0].image.pixels;
  double sum_i = 0;
  for (size_t k = 0; k < f.size(); ++k) {
    ASSERT_NEAR(f[k], d[k] + i[k], 1e-4f * std::max(1.0f, f[k])) << k;
    sum_i += i[k];
  }
  EXPECT_GT(sum_i, 0);
  EXPECT_FALSE(direct.plan.indirect);
}

TEST(LightGlobal, AdaptiveSamplingReachesItsTargetAndWritesAnErrorMap) {
  Scene scene = busy_scene();
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 8;
  s.padding = 0;
  s.target_error = 0.02;
  s.min_samples = 16;
  s.max_samples = 1 << 14;
  s.error_map = true;
  LightBakeResult r = bake_lighting(scene, s);
  const Image& e = test::map_named(r, "irradiance").image;
  const Image& err = test::map_named(r, "irradiance-error").image;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      double lum = 0.2126 * e.at(x, y)[0] + 0.7152 * e.at(x, y)[1] + 0.0722 * e.at(x, y)[2];
      ASSERT_LE(err.at(x, y)[0], 0.02 * lum * 1.0001 + 1e-9) << x << "," << y;
    }
  EXPECT_GT(r.samples_max, 16);
  EXPECT_LE(r.rms_relative_error, 0.02);
}

TEST(LightGlobal, LightInsideAClosedMeshLightsNothingOutside) {
  Scene scene = scene_of({test::polyhedron(test::l_prism_faces(), "L", 4)});
  scene.lights.push_back(test::point_light({0.5, 0.5, 0.5}, 100));
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 32;
  s.bounces = 3;
  s.samples = 8;
  LightBakeResult r = bake_lighting(scene, s);
  for (float v : r.maps[0].image.pixels) ASSERT_EQ(v, 0.0f);
}

TEST(LightGlobal, PlanPrintsWhatRuns) {
  Scene scene = busy_scene();
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = 64;
  BakePlan p = plan_lighting(scene, s);
  std::string text = plan_text(p, scene), json = plan_json(p, scene);
  EXPECT_NE(text.find("indirect: runs"), std::string::npos) << text;
  EXPECT_NE(text.find("culled: light 'dead': zero power"), std::string::npos) << text;
  EXPECT_NE(json.find("\"estimated_rays\""), std::string::npos);
  EXPECT_GT(p.estimated_rays, 0u);
  EXPECT_NEAR(p.estimated_points, 64.0 * 64.0, 1e-6);
}

}  // namespace
}  // namespace kiln
