// Scene files (glTF lights, JSON scenes), bad input, and environment SH irradiance.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "kiln/bake/env_irradiance.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

using nlohmann::json;

// A glTF of the unit square with `extra` merged into its JSON.
std::filesystem::path gltf_with(const std::string& name, const json& lights, const json& node_ext) {
  auto dir = test::temp_dir("light_scene");
  auto path = dir / (name + ".gltf");
  save_gltf(test::unit_square(2, 1), path);
  json j;
  std::ifstream(path) >> j;
  j["extensions"]["KHR_lights_punctual"]["lights"] = lights;
  j["extensionsUsed"] = {"KHR_lights_punctual"};
  json node = {{"name", "lamp"}, {"translation", {0.5, 0.5, 2.0}}, {"extensions", {{"KHR_lights_punctual", node_ext}}}};
  j["nodes"].push_back(node);
  j["scenes"][0]["nodes"].push_back(j["nodes"].size() - 1);
  std::ofstream(path) << j.dump();
  return path;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(LightScene, GltfPointLightIsPlacedByItsNode) {
  auto path = gltf_with("point", json::array({{{"type", "point"}, {"intensity", 40}, {"color", {1, 0.5, 0.5}}}}),
                        {{"light", 0}});
  Scene s = load_scene(path);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::Point);
  EXPECT_EQ(s.lights[0].name, "lamp");
  EXPECT_NEAR(s.lights[0].position.x, 0.5, 1e-12);
  EXPECT_NEAR(s.lights[0].position.z, 2.0, 1e-12);
  EXPECT_EQ(s.lights[0].intensity, 40);
  // Baked: I cos θ / d² at the texel under it, in lux, no 683.
  LightBakeSettings st;
  st.footprint = 0;  // at the texel centres, where the analytic answers are
  st.width = st.height = 2;
  st.padding = 0;
  LightBakeResult r = bake_lighting(s, st);
  Vec3 c = test::texel_center(0, 0, 2, 2);
  double d = length(s.lights[0].position - c);
  EXPECT_NEAR(r.maps[0].image.at(0, 0)[0], 40 * 2.0 / (d * d * d), 1e-4);
}

TEST(LightScene, BadLightsAreRefusedNamingFileAndLight) {
  auto unknown = gltf_with("unknown", json::array({{{"type", "area"}}}), {{"light", 0}});
  std::string e = error_of([&] { load_scene(unknown); });
  EXPECT_NE(e.find("unknown.gltf"), std::string::npos) << e;
  EXPECT_NE(e.find("light 0"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown light type 'area'"), std::string::npos) << e;

  auto negative = gltf_with("negative", json::array({{{"type", "point"}, {"intensity", -3}}}), {{"light", 0}});
  e = error_of([&] { load_scene(negative); });
  EXPECT_NE(e.find("negative.gltf"), std::string::npos) << e;
  EXPECT_NE(e.find("negative intensity"), std::string::npos) << e;

  auto dangling = gltf_with("dangling", json::array({{{"type", "point"}}}), {{"light", 5}});
  e = error_of([&] { load_scene(dangling); });
  EXPECT_NE(e.find("dangling.gltf: node"), std::string::npos) << e;
}

TEST(LightScene, JsonSceneReadsObjectsLightsAndEnvironment) {
  auto dir = test::temp_dir("json_scene");
  save_obj(test::unit_square(2, 1), dir / "floor.obj");
  test::write_file(dir / "s.json", R"({
    "objects": [{"file": "floor.obj", "name": "floor", "translation": [0, 0, 1], "albedo": [0.5, 0.5, 0.5]}],
    "lights": [{"type": "directional", "name": "sun", "intensity": 3, "direction": [0, 0, -1]}],
    "env_color": [0.1, 0.2, 0.3], "env_intensity": 2
  })");
  Scene s = load_scene(dir / "s.json");
  ASSERT_EQ(s.model.objects.size(), 1u);
  EXPECT_EQ(s.model.objects[0].name, "floor");
  EXPECT_EQ(s.model.objects[0].transform(2, 3), 1.0);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].name, "sun");
  EXPECT_TRUE(s.env.present && s.env.uniform());
  LightBakeSettings st;
  st.footprint = 0;  // at the texel centres, where the analytic answers are
  st.maps = {MapKind::Irradiance, MapKind::Lightmap};
  st.width = st.height = 4;
  LightBakeResult r = bake_lighting(s, st);
  // Sun 3 lux + uniform sky π L for L = 2 * (0.1, 0.2, 0.3); lightmap = E * 0.5 / π.
  EXPECT_FLOAT_EQ(r.maps[0].image.at(1, 1)[2], float(3 + M_PI * 0.6));
  EXPECT_FLOAT_EQ(r.maps[1].image.at(1, 1)[2], float((3 + M_PI * 0.6) * 0.5 / M_PI));
}

TEST(LightScene, BadJsonScenesNameTheElement) {
  auto dir = test::temp_dir("bad_json_scene");
  save_obj(test::unit_square(2, 1), dir / "floor.obj");
  struct Case {
    std::string text, expect;
  } cases[] = {
      {R"({"objects": [{"file": "floor.obj"}], "lights": [{"type": "laser"}]})", "lights[0]: unknown light type 'laser'"},
      {R"({"objects": [{"file": "floor.obj"}], "lights": [{"type": "point", "intensity": -1}]})", "negative intensity"},
      {R"({"objects": [{"file": "floor.obj"}], "env": "missing.hdr"})", "missing.hdr: environment file not found"},
      {R"({"objects": [{"file": "floor.obj", "translation": [1e999, 0, 0]}]})", "invalid JSON"},
      {R"({"objects": [{"file": "floor.obj", "rotation": [0, 0, 0, 0]}]})", "objects[0]: rotation is a zero quaternion"},
      {R"({"objects": [{"file": "floor.obj", "matrix": [1, 0, 0]}]})", "objects[0]: matrix: needs an array of 16 numbers"},
      {R"({"objects": [{"file": "floor.obj", "colour": [1, 0, 0]}]})", "objects[0]: unknown key 'colour'"},
      {R"({"objects": []})", "objects: needs a non-empty array"},
  };
  for (const Case& c : cases) {
    auto path = test::write_file(dir / "s.json", c.text);
    std::string e = error_of([&] { load_scene(path); });
    EXPECT_NE(e.find("s.json"), std::string::npos) << c.text << " -> " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.text << " -> " << e;
  }
}

TEST(LightScene, EnvironmentWithNonFiniteTexelsOrZeroSizeIsRefused) {
  auto dir = test::temp_dir("bad_env");
  Image img(8, 4, 3, 1.0f);
  img.at(3, 2)[1] = INFINITY;  // (the image reader turns NaN into 0; Inf arrives)
  write_image(img, dir / "nan.exr");
  SceneOptions o;
  o.env = dir / "nan.exr";
  save_obj(test::unit_square(2, 1), dir / "floor.obj");
  std::string e = error_of([&] { load_scene(dir / "floor.obj", o); });
  EXPECT_NE(e.find("nan.exr: texel (3, 2) channel 1 is not finite"), std::string::npos) << e;
  EXPECT_NE(e.find("floor.obj: env: "), std::string::npos) << e;
  e = error_of([] { check_environment_image(Image(), "empty.hdr"); });
  EXPECT_NE(e.find("empty.hdr: environment image has zero size"), std::string::npos) << e;
}

TEST(EnvIrradiance, UniformEnvironmentIsPiL) {
  Environment env;
  env.present = true;
  env.color = {1, 2, 3};
  ShIrradiance sh = sh_irradiance(env);
  for (Vec3 n : {Vec3{0, 1, 0}, Vec3{1, 0, 0}, normalize(Vec3{1, -2, 3})}) {
    Vec3 e = sh.evaluate(n);
    EXPECT_NEAR(e.x, M_PI * 1, 1e-12);
    EXPECT_NEAR(e.z, M_PI * 3, 1e-12);
  }
  // The same from an image of the constant.
  env.file = "const.exr";
  env.image = Image(64, 32, 3, 2.0f);
  sh = sh_irradiance(env);
  EXPECT_NEAR(sh.evaluate({0, 0, 1}).x, 2 * M_PI, 1e-4 * 2 * M_PI);  // quadrature of the l = 2 terms
}

TEST(EnvIrradiance, LinearSkyIsReproducedExactly) {
  // L(ω) = a + b ω_y lies in bands 0 and 1, so E(n) = π a + (2π/3) b n_y exactly.
  const double a = 1.0, b = 0.8;
  Environment env;
  env.present = true;
  env.file = "linear.exr";
  env.image = Image(256, 128, 3);
  for (int y = 0; y < 128; ++y)
    for (int x = 0; x < 256; ++x) {
      double cy = std::cos(M_PI * (y + 0.5) / 128);
      for (int c = 0; c < 3; ++c) env.image.at(x, y)[c] = float(a + b * cy);
    }
  ShIrradiance sh = sh_irradiance(env);
  for (Vec3 n : {Vec3{0, 1, 0}, Vec3{0, -1, 0}, normalize(Vec3{1, 1, 0}), Vec3{0, 0, 1}}) {
    double expect = M_PI * a + 2 * M_PI / 3 * b * n.y;
    EXPECT_NEAR(sh.evaluate(n).x, expect, 2e-3 * expect) << n.x << "," << n.y << "," << n.z;
  }
  Image map = sh_irradiance_map(sh, 16, 8);
  EXPECT_NEAR(map.at(0, 0)[0], M_PI * a + 2 * M_PI / 3 * b * std::cos(M_PI / 16), 5e-3);
  EXPECT_NE(sh_json(sh).find("\"irradiance\""), std::string::npos);
}

TEST(EnvIrradiance, ShMatchesTheBakedIrradianceOfAnOpenPlane) {
  // An upward plane under a sky map: the baker's MIS estimate agrees with the SH irradiance
  // (band-limited, within R&H's 3% bound) in the average.
  Scene scene = scene_from_model(test::unit_square(2, 1));
  Object occluder = test::polyhedron(test::box_faces({5, 5, -3}, {6, 6, -2}), "far", 3);
  scene.model.objects.push_back(occluder);
  scene.receive = {1, 0};
  scene.cast = {1, 1};
  scene.albedo_override.push_back({0, 0, 0});
  scene.emission_override.push_back({NAN, 0, 0});
  scene.env.present = true;
  scene.env.file = "sky.exr";
  scene.env.image = Image(64, 32, 3);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 64; ++x)
      for (int c = 0; c < 3; ++c) scene.env.image.at(x, y)[c] = float(0.2 + (y < 12 ? 1.5 + 0.02 * x : 0.0));
  // Kiln's world is +Y up, the unit square faces +Z: the plane sees the horizon band.
  LightBakeSettings st;
  st.footprint = 0;  // at the texel centres, where the analytic answers are
  st.width = st.height = 4;
  st.samples = 4096;
  st.bounces = 0;
  LightBakeResult r = bake_lighting(scene, st);
  EXPECT_EQ(r.plan.env, EnvStrategy::Mis);
  ShIrradiance sh = sh_irradiance(scene.env);
  double expect = sh.evaluate({0, 0, 1}).x, got = 0;
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 4; ++x) got += r.maps[0].image.at(x, y)[0] / 16.0;
  EXPECT_NEAR(got, expect, 0.03 * expect);
}

}  // namespace
}  // namespace kiln
