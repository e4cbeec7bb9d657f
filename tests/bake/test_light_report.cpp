// The per-pass ray accounting of a lighting bake: rays shared between passes are said so.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "light_fixtures.h"

namespace kiln {
namespace {

const LightPassStats& pass_named(const LightBakeResult& r, const std::string& name) {
  for (const LightPassStats& p : r.passes)
    if (p.name == name) return p;
  throw std::runtime_error("no pass " + name);
}

TEST(LightReport, EnvironmentSharingTheIndirectPathsCosineRayIsReportedAsShared) {
  Model m;
  m.objects.push_back(test::polyhedron(test::l_prism_faces(), "L", 4));
  Scene scene = scene_from_model(std::move(m));
  scene.env.present = true;
  scene.env.color = {0.5, 0.5, 0.5};
  LightBakeSettings s;
  s.width = s.height = 16;
  s.padding = 0;
  s.samples = 8;
  s.bounces = 2;
  s.leaks = LeakMode::Off;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_TRUE(r.plan.indirect);
  ASSERT_EQ(r.plan.env, EnvStrategy::Cosine);
  const LightPassStats& env = pass_named(r, "environment");
  const LightPassStats& ind = pass_named(r, "indirect");
  // A uniform sky is estimated by the cosine ray alone, and with indirect light that ray is the
  // first of each path: counted once, under indirect, and named as shared.
  EXPECT_EQ(env.rays, 0u);
  EXPECT_EQ(env.shared_with, "indirect");
  // Flat faces: every sample's cosine direction leaves the surface, so one ray per sample.
  EXPECT_EQ(env.shared_rays, size_t(s.samples) * r.raster.covered_texels);
  EXPECT_GT(ind.rays, env.shared_rays);  // the paths' further rays
  size_t sum = 0;
  for (const LightPassStats& p : r.passes) sum += p.rays;
  EXPECT_EQ(r.rays, sum);  // shared rays are not counted twice

  auto dir = test::temp_dir("light_report");
  write_light_report(r, scene, dir / "r.json");
  std::ifstream in(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(in);
  bool found = false;
  for (const auto& p : j["passes"])
    if (p["name"] == "environment") {
      found = true;
      EXPECT_EQ(p["rays"], 0);
      EXPECT_EQ(p["shared_with"], "indirect");
      EXPECT_EQ(p["shared_rays"].get<size_t>(), env.shared_rays);
    }
  EXPECT_TRUE(found);

  // Direct light only: the same cosine rays are the environment's own.
  s.indirect = false;
  LightBakeResult direct = bake_lighting(scene, s);
  const LightPassStats& env_d = pass_named(direct, "environment");
  EXPECT_EQ(env_d.rays, env.shared_rays);
  EXPECT_EQ(env_d.shared_rays, 0u);
  EXPECT_TRUE(env_d.shared_with.empty());
}

}  // namespace
}  // namespace kiln
