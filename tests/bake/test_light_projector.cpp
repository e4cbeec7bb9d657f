// Projector lights: a spot light's slide projected onto a receiver, perspective-correct,
// filtered bilinearly, black outside its frustum; scene files, the plan, bounces, bad slides.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstring>
#include <fstream>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "kiln/raster/sample.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

using nlohmann::json;

// The oblique projector of these tests: at P, looking along d = (0.6, 0, -0.8) (37° from the
// plane's normal, so depth varies by 1.6x across the footprint: a keystoned trapezoid), image up
// +Y, right r = d × up = (0.8, 0, 0.6); fov 34° across an 8x6 slide.
const Vec3 kP{-0.06, 0.5, 0.72}, kD{0.6, 0, -0.8}, kUp{0, 1, 0}, kRight{0.8, 0, 0.6};
constexpr double kFov = 34;
constexpr int kSlideW = 8, kSlideH = 6, kN = 64;

// Columns alternate in red (sharp vertical edges), rows in green, and one blue texel at the
// top left tells the image's orientation.
Image slide_pattern() {
  Image s(kSlideW, kSlideH, 3);
  for (int y = 0; y < kSlideH; ++y)
    for (int x = 0; x < kSlideW; ++x) {
      float* t = s.at(x, y);
      t[0] = x % 2 ? 1.0f : 0.1f;
      t[1] = y % 2 ? 0.8f : 0.3f;
      t[2] = x == 0 && y == 0 ? 1.0f : 0.2f;
    }
  s.color_space = ColorSpace::sRGB;
  return s;
}

// The slide's (u, v) (kiln's v up) that the ray from the light to x passes through, by the
// pinhole model written out in the projector's fixed frame.
Vec2 analytic_uv(Vec3 x) {
  const double half_w = std::tan(kFov / 2 * M_PI / 180), half_h = half_w * kSlideH / kSlideW;
  const Vec3 w = x - kP;
  const double depth = dot(w, kD);
  return {0.5 + dot(w, kRight) / depth / (2 * half_w), 0.5 + dot(w, kUp) / depth / (2 * half_h)};
}

LightBakeSettings direct_settings(int n) {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.width = s.height = n;
  s.padding = 0;
  s.uv_set = 0;
  s.bounces = 0;
  s.indirect = false;
  return s;
}

Image bake_irradiance(const Scene& scene, const LightBakeSettings& st) {
  return test::map_named(bake_lighting(scene, st), "irradiance").image;
}

struct Files {
  std::filesystem::path dir, slide, plane;
};

// The slide as an 8-bit sRGB PNG and the plane as glTF in a fresh directory.
Files write_inputs(const std::string& name) {
  Files f;
  f.dir = test::temp_dir(name);
  f.slide = f.dir / "slide.png";
  write_image(slide_pattern(), f.slide, {PixelType::UInt8});
  f.plane = f.dir / "plane.gltf";
  save_gltf(test::unit_square(4, 3), f.plane);
  return f;
}

std::filesystem::path json_scene(const Files& f, const json& projector, double inner = 0.4, double outer = 0.5,
                                 const json& extra_objects = json::array()) {
  json objects = json::array({{{"file", "plane.gltf"}, {"name", "plane"}}});
  for (const json& o : extra_objects) objects.push_back(o);
  json light = {{"type", "spot"}, {"name", "slide"}, {"intensity", 30}, {"position", {kP.x, kP.y, kP.z}},
                {"direction", {kD.x, kD.y, kD.z}}, {"inner_cone_angle", inner}, {"outer_cone_angle", outer}};
  if (!projector.is_null()) light["projector"] = projector;
  return test::write_file(f.dir / "s.json", json{{"objects", objects}, {"lights", json::array({light})}}.dump());
}

json default_projector() { return {{"image", "slide.png"}, {"fov", kFov}, {"up", {0, 1, 0}}}; }

// tinted / untinted per texel against the bilinear lookup of the slide at each texel centre's
// analytic projection; black outside the image's rectangle. Returns the largest difference.
double compare_with_projection(const Image& tinted, const Image& plain, const Image& slide, int& inside, int& outside) {
  double worst = 0;
  inside = outside = 0;
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) {
      if (!(plain.at(x, y)[0] > 0)) {
        for (int c = 0; c < 3; ++c) EXPECT_EQ(tinted.at(x, y)[c], 0.0f) << x << "," << y;
        continue;
      }
      Vec2 uv = analytic_uv(test::texel_center(x, y, kN, kN));
      const double margin = 1e-9;
      if (uv.x < -margin || uv.x > 1 + margin || uv.y < -margin || uv.y > 1 + margin) {
        for (int c = 0; c < 3; ++c) EXPECT_EQ(tinted.at(x, y)[c], 0.0f) << "outside the frustum at " << x << "," << y;
        ++outside;
        continue;
      }
      if (uv.x < margin || uv.x > 1 - margin || uv.y < margin || uv.y > 1 - margin) continue;  // on the frame's edge
      float expect[3];
      sample_bilinear(slide, uv, Wrap::Clamp, Wrap::Clamp, expect);
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(double(tinted.at(x, y)[c]) / plain.at(x, y)[c] - expect[c]));
      ++inside;
    }
  return worst;
}

TEST(LightProjector, ObliqueSlideIsReproducedPerspectiveCorrect) {
  Files f = write_inputs("projector_oblique");
  Scene tinted = load_scene(json_scene(f, default_projector()));
  Scene plain = load_scene(json_scene(f, nullptr));
  const Image slide = read_image(f.slide);
  // The 8-bit sRGB file is decoded to linear: 0.1 is stored as sRGB 89/255 and read back near 0.1.
  ASSERT_EQ(slide.width, kSlideW);
  EXPECT_NEAR(slide.at(0, 0)[0], 0.1, 0.002);

  const Image e = bake_irradiance(tinted, direct_settings(kN)), e0 = bake_irradiance(plain, direct_settings(kN));
  int inside = 0, outside = 0;
  EXPECT_LT(compare_with_projection(e, e0, slide, inside, outside), 2e-5);
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);  // the plane beyond the slide's frame is lit by the spot alone, and black here

  // Feature edges: along one texel row, where the red stripes' bilinear ramp crosses its
  // midpoint (the slide's column border u = k/8) against where that border's ray meets the plane.
  const int row = 30;
  const double yc = test::texel_center(0, row, kN, kN).y, half_w = std::tan(kFov / 2 * M_PI / 180);
  std::vector<double> baked_edges;
  for (int x = 0; x + 1 < kN; ++x) {
    double a = e.at(x, row)[0] / std::max(e0.at(x, row)[0], 1e-30f), b = e.at(x + 1, row)[0] / std::max(e0.at(x + 1, row)[0], 1e-30f);
    const double mid = (0.1 + 1.0) / 2;
    if (e.at(x, row)[0] > 0 && e.at(x + 1, row)[0] > 0 && (a - mid) * (b - mid) < 0)
      baked_edges.push_back((x + 0.5 + (mid - a) / (b - a)) / kN);
  }
  ASSERT_EQ(baked_edges.size(), size_t(kSlideW - 1));
  double worst_edge = 0, worst_affine = 0;
  // Where the plane's row y = yc meets image coordinate s (right of the axis at unit depth).
  auto plane_x = [&](double s) {
    const Vec3 w0{-kP.x, yc - kP.y, -kP.z};  // from P to (0, yc, 0)
    // (w0 + a e_x)·(r - s d) = 0 for the offset a along x.
    return -dot(w0, kRight - kD * s) / dot(Vec3{1, 0, 0}, kRight - kD * s);
  };
  const double left = plane_x(-half_w), right = plane_x(half_w);
  for (int k = 1; k < kSlideW; ++k) {
    const double s = (double(k) / kSlideW - 0.5) * 2 * half_w;
    const double exact = plane_x(s), affine = left + (right - left) * k / kSlideW;
    worst_edge = std::max(worst_edge, std::abs(baked_edges[size_t(k - 1)] - exact) * kN);
    worst_affine = std::max(worst_affine, std::abs(affine - exact) * kN);
  }
  EXPECT_LE(worst_edge, 1.0) << "texels";
  // An affine (non-perspective) map of the footprint would misplace an edge by this much: the
  // test tells the two apart.
  EXPECT_GT(worst_affine, 3.0) << "texels";
}

TEST(LightProjector, SpotConeAndSlideMultiply) {
  Files f = write_inputs("projector_cone");
  // A cone narrower than the slide's frustum: the untinted bake carries the cone's falloff.
  Scene tinted = load_scene(json_scene(f, default_projector(), 0.15, 0.3));
  Scene plain = load_scene(json_scene(f, nullptr, 0.15, 0.3));
  const Image e = bake_irradiance(tinted, direct_settings(kN)), e0 = bake_irradiance(plain, direct_settings(kN));
  int inside = 0, outside = 0, dark_in_frame = 0;
  EXPECT_LT(compare_with_projection(e, e0, read_image(f.slide), inside, outside), 2e-5);
  for (int y = 0; y < kN; ++y)
    for (int x = 0; x < kN; ++x) {
      Vec2 uv = analytic_uv(test::texel_center(x, y, kN, kN));
      if (uv.x > 0 && uv.x < 1 && uv.y > 0 && uv.y < 1 && e0.at(x, y)[0] == 0) {
        EXPECT_EQ(e.at(x, y)[0], 0.0f);
        ++dark_in_frame;
      }
    }
  EXPECT_GT(dark_in_frame, 100);  // inside the slide's frame but outside the cone
  EXPECT_GT(inside, 200);
}

// The glTF: the plane, and the spot on a node whose matrix puts -Z along kD and +Y along kUp.
std::filesystem::path gltf_scene(const Files& f, const json& light_extras, const json& node_extras) {
  json j;
  std::ifstream(f.plane) >> j;
  json light = {{"type", "spot"}, {"name", "slide"}, {"intensity", 30}, {"spot", {{"innerConeAngle", 0.4}, {"outerConeAngle", 0.5}}}};
  if (!light_extras.is_null()) light["extras"] = light_extras;
  j["extensions"]["KHR_lights_punctual"]["lights"] = json::array({light});
  j["extensionsUsed"].push_back("KHR_lights_punctual");
  json node = {{"name", "projector"},
               {"matrix", {kRight.x, kRight.y, kRight.z, 0, kUp.x, kUp.y, kUp.z, 0, -kD.x, -kD.y, -kD.z, 0, kP.x, kP.y, kP.z, 1}},
               {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}};
  if (!node_extras.is_null()) node["extras"] = node_extras;
  j["nodes"].push_back(node);
  j["scenes"][0]["nodes"].push_back(j["nodes"].size() - 1);
  auto path = f.dir / "scene.gltf";
  std::ofstream(path) << j.dump();
  return path;
}

TEST(LightProjector, JsonAndGltfScenesGiveTheSameBytes) {
  Files f = write_inputs("projector_gltf");
  const json slide = {{"image", "slide.png"}, {"fov", kFov}};
  const Image from_json = bake_irradiance(load_scene(json_scene(f, default_projector())), direct_settings(kN));
  for (bool on_node : {false, true}) {
    Scene g = load_scene(gltf_scene(f, on_node ? json(nullptr) : json{{"projector", slide}},
                                    on_node ? json{{"projector", slide}} : json(nullptr)));
    ASSERT_TRUE(g.lights.at(0).projector.has_value());
    const Image from_gltf = bake_irradiance(g, direct_settings(kN));
    ASSERT_EQ(from_gltf.pixels.size(), from_json.pixels.size());
    EXPECT_EQ(std::memcmp(from_gltf.pixels.data(), from_json.pixels.data(), from_json.pixels.size() * sizeof(float)), 0)
        << (on_node ? "node extras" : "light extras");
  }
  // Both given: the light's own wins.
  Scene both = load_scene(gltf_scene(f, json{{"projector", slide}}, json{{"projector", {{"image", "slide.png"}, {"fov", 90}}}}));
  EXPECT_EQ(both.lights.at(0).projector->fov_deg, kFov);
  // The same bake for any thread count.
  LightBakeSettings one = direct_settings(kN);
  one.threads = 1;
  const Image single = bake_irradiance(load_scene(json_scene(f, default_projector())), one);
  EXPECT_EQ(std::memcmp(single.pixels.data(), from_json.pixels.data(), from_json.pixels.size() * sizeof(float)), 0);
}

TEST(LightProjector, PlanListsTheReceiversInTheFrustum) {
  Files f = write_inputs("projector_plan");
  // A second plane off to the side: inside the spot's cone, outside the slide's frame.
  save_gltf(test::unit_square(2, 1), f.dir / "side.gltf");
  json side = json::array({{{"file", "side.gltf"}, {"name", "side"}, {"translation", {0.45, 1.1, 0}}, {"scale", {0.3, 0.3, 1}}}});
  auto path = json_scene(f, default_projector(), 0.4, 0.7, side);
  Scene s = load_scene(path);
  BakePlan plan = plan_lighting(s, direct_settings(16));
  ASSERT_EQ(plan.sources.size(), 1u);
  EXPECT_NE(plan.sources[0].reach[0], Reach::None);
  EXPECT_EQ(plan.sources[0].reach[1], Reach::None);
  bool culled = false;
  for (const std::string& c : plan.culled) culled = culled || c == "light 'slide' -> 'side': outside the frustum of projector 'slide.png'";
  EXPECT_TRUE(culled);
  auto r = test::run_kiln("plan --scene '" + path.string() + "' --uv-set 0 --size 16 --per-object");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("projects 'slide.png' (fov 34 deg) onto: plane\n"), std::string::npos) << r.out;
  r = test::run_kiln("plan --scene '" + path.string() + "' --uv-set 0 --json --per-object");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["sources"][0]["projector"]["image"], "slide.png");
  EXPECT_EQ(j["sources"][0]["receivers"]["plane"], "unshadowed");
  EXPECT_EQ(j["sources"][0]["receivers"]["side"], "none") << r.out;
  // ... and culling it is right: without the projector the spot lights the side plane, with it
  // nothing reaches it (this rewrites the scene file, so it comes last).
  Scene plain = load_scene(json_scene(f, nullptr, 0.4, 0.7, side));
  EXPECT_NE(plan_lighting(plain, direct_settings(16)).sources[0].reach[1], Reach::None);
}

TEST(LightProjector, BouncedAndPerLightLightCarryTheTint) {
  // A spot aimed at a wall; the floor sees only the wall's reflection. A uniformly coloured slide
  // scales the floor's (indirect) light by its colour, the same paths with and without it.
  Model m = test::unit_square(3, 2);
  m.objects.push_back(test::quad({1, 0, 0}, {0, 0, 1}, {0, 1, 0}, "wall"));  // faces -x
  Scene scene = scene_from_model(m);
  scene.receive[1] = 0;
  Light spot;
  spot.type = LightType::Spot;
  spot.name = "gobo";
  spot.intensity = 20;
  spot.position = {0.5, 0.5, 0.5};
  spot.direction = {1, 0, 0};
  spot.inner_cone = 0.3, spot.outer_cone = 0.5;  // misses the floor: 45° and more off the axis
  scene.lights.push_back(spot);
  scene.lights.push_back(test::point_light({0.3, 0.3, 0.6}, 2));
  Scene tinted = scene;
  const Vec3 colour{0.25, 0.5, 1.0};
  Light::Projector p;
  p.image = "uniform";
  p.fov_deg = 120;  // wider than the cone: the cone alone limits the light
  p.slide = Image(2, 2, 3);
  for (size_t i = 0; i < p.slide.pixels.size(); ++i) p.slide.pixels[i] = float(colour[int(i % 3)]);
  tinted.lights[0].projector = p;

  LightBakeSettings st;

  st.footprint = 0;  // at the texel centres, where the analytic answers are
  st.width = st.height = 16;
  st.padding = 0;
  st.samples = 16;
  st.per_light = true;
  LightBakeResult a = bake_lighting(tinted, st), b = bake_lighting(scene, st);
  ASSERT_TRUE(a.plan.indirect);
  const Image &ga = test::map_named(a, "irradiance_gobo").image, &gb = test::map_named(b, "irradiance_gobo").image;
  const Image &pa = test::map_named(a, "irradiance_point").image, &pb = test::map_named(b, "irradiance_point").image;
  int lit = 0;
  for (size_t i = 0; i < ga.pixels.size(); ++i) {
    const double expect = gb.pixels[i] * colour[int(i % 3)];
    ASSERT_NEAR(ga.pixels[i], expect, 1e-5 * expect + 1e-12) << i;
    ASSERT_EQ(pa.pixels[i], pb.pixels[i]) << i;  // the other light is not tinted
    lit += gb.pixels[i] > 0;
  }
  EXPECT_GT(lit, 300);  // the floor is lit, all by the wall's reflection
}

TEST(LightProjector, BadSlidesAndFovsAreRefused) {
  Files f = write_inputs("projector_bad");
  test::write_file(f.dir / "broken.png", "not a PNG");
  struct Case {
    json projector;
    std::string expect;
  } cases[] = {
      {{{"image", "missing.png"}, {"fov", 30}}, "light 0 ('slide'): projector image 'missing.png': "},
      {{{"image", "broken.png"}, {"fov", 30}}, "light 0 ('slide'): projector image 'broken.png': "},
      {{{"image", "slide.png"}, {"fov", 0}}, "fov must be in (0, 180)"},
      {{{"image", "slide.png"}, {"fov", 180}}, "fov must be in (0, 180)"},
      {{{"image", "slide.png"}, {"fov", -20}}, "fov must be in (0, 180)"},
      {{{"image", "slide.png"}}, "has no \"fov\""},
      {{{"fov", 30}}, "has no \"image\""},
      {{{"image", "slide.png"}, {"fov", 30}, {"up", {0.6, 0, -0.8}}}, "up must be finite and not along"},
      {{{"image", "slide.png"}, {"fov", 30}, {"size", 3}}, "unknown key 'size'"},
  };
  for (const Case& c : cases) {
    auto path = json_scene(f, c.projector);
    std::string e;
    try {
      load_scene(path);
    } catch (const Error& err) {
      e = err.what();
    }
    EXPECT_NE(e.find("s.json"), std::string::npos) << c.projector << " -> " << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << c.projector << " -> " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
  // glTF: image up is the node's +Y, so "up" is refused; a projector needs a spot light.
  auto gltf = gltf_scene(f, json{{"projector", {{"image", "slide.png"}, {"fov", 30}, {"up", {0, 1, 0}}}}}, nullptr);
  EXPECT_THROW(load_scene(gltf), Error);
  test::write_file(f.dir / "p.json", json{{"objects", {{{"file", "plane.gltf"}}}},
                                          {"lights", {{{"type", "point"}, {"position", {0, 0, 1}},
                                                       {"projector", {{"image", "slide.png"}, {"fov", 30}}}}}}}.dump());
  EXPECT_THROW(load_scene(f.dir / "p.json"), Error);
  // Through the CLI: one line naming the file and the light, exit 1.
  auto missing = json_scene(f, {{"image", "missing.png"}, {"fov", 30}});
  auto r = test::run_kiln("bake --scene '" + missing.string() + "' --maps irradiance --out '" + (f.dir / "out").string() + "'");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("'slide'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace kiln
