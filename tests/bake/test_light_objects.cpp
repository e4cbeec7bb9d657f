// Receivers with UV layouts of their own: --per-object images, and the one atlas's overlap check.
#include <gtest/gtest.h>

#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

// Two floor quads whose UVs are the same square, a box shading both, a point light and a sky:
// shadow rays, MIS and indirect paths all run.
Scene two_floors() {
  Model m;
  m.objects.push_back(test::quad({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, "left"));
  m.objects.push_back(test::quad({1.2, 0, 0}, {1, 0, 0}, {0, 1, 0}, "right"));
  m.objects.push_back(test::polyhedron(test::box_faces({0.9, 0.3, 0.1}, {1.3, 0.7, 0.5}), "box", 3));
  Scene scene = scene_from_model(std::move(m));
  scene.receive = {1, 1, 0};
  scene.lights.push_back(test::point_light({1.1, 0.5, 1.2}, 5));
  scene.env.present = true;
  scene.env.color = {0.2, 0.3, 0.4};
  return scene;
}

LightBakeSettings small() {
  LightBakeSettings s;
  s.footprint = 0;  // at the texel centres, where the analytic answers are
  s.maps = {MapKind::Irradiance, MapKind::Lightmap};
  s.width = s.height = 16;
  s.samples = 8;
  s.bounces = 1;
  return s;
}

TEST(LightObjects, PerObjectImagesEqualTheSingleObjectBakes) {
  Scene scene = two_floors();
  LightBakeSettings s = small();
  s.per_object = true;
  LightBakeResult both = bake_lighting(scene, s);
  ASSERT_EQ(both.plan.images, (std::vector<std::string>{"left", "right"}));
  EXPECT_TRUE(both.overlaps.empty());
  EXPECT_TRUE(both.plan.indirect);
  s.per_object = false;
  for (uint32_t o : {0u, 1u}) {
    Scene alone = two_floors();
    alone.receive = {uint8_t(o == 0), uint8_t(o == 1), 0};  // the other still casts
    LightBakeResult single = bake_lighting(alone, s);
    ASSERT_EQ(single.plan.receivers, std::vector<uint32_t>{o});
    const std::string name = o == 0 ? "left" : "right";
    for (const std::string map : {"irradiance", "lightmap"}) {
      const Image& a = test::map_named(both, name + "_" + map).image;
      const Image& b = test::map_named(single, map).image;
      ASSERT_EQ(a.width, 16);
      EXPECT_EQ(a.pixels, b.pixels) << name << " " << map;
    }
  }
  // The two images differ (the light is nearer the right quad's left edge than the left's).
  EXPECT_NE(test::map_named(both, "left_irradiance").image.pixels,
            test::map_named(both, "right_irradiance").image.pixels);
}

TEST(LightObjects, OneAtlasReportsTheObjectsWhoseUvsOverlap) {
  Scene scene = two_floors();
  LightBakeSettings s = small();
  s.bounces = 0;
  LightBakeResult r = bake_lighting(scene, s);
  ASSERT_EQ(r.overlaps.size(), 1u);
  EXPECT_EQ(r.overlaps[0].a, "left");
  EXPECT_EQ(r.overlaps[0].b, "right");
  // Both quads cover UV [0.1, 0.9]^2: every sample the right one covers, the left one has.
  EXPECT_EQ(r.overlaps[0].samples, r.raster.covered_texels);
  bool named = false;
  for (const std::string& w : r.warnings) named = named || (w.find("'left' and 'right' overlap") != std::string::npos);
  EXPECT_TRUE(named);
  // Objects apart in UV space share the atlas without a report.
  Object& right = scene.model.objects[1];
  for (Vec2& uv : right.uvs[0].values) uv = {uv.x * 0.4 + 0.55, uv.y};
  for (Vec2& uv : scene.model.objects[0].uvs[0].values) uv = {uv.x * 0.4, uv.y};
  LightBakeResult apart = bake_lighting(scene, s);
  EXPECT_TRUE(apart.overlaps.empty());
  EXPECT_EQ(apart.raster.overlapping_samples, 0u);
}

TEST(LightObjects, PerObjectFlagWritesObjectNamedFiles) {
  auto dir = test::temp_dir("per_object_cli");
  save_obj(test::unit_square(2, 1), dir / "floor.obj");
  test::write_file(dir / "s.json", R"({"objects": [{"file": "floor.obj", "name": "a"},
      {"file": "floor.obj", "name": "b", "translation": [2, 0, 0]}],
    "lights": [{"type": "point", "name": "bulb", "intensity": 10, "position": [1.5, 0.5, 1]}]})");
  const std::string scene = test::shell_quote(dir / "s.json");
  // --light-footprint 0: the values at the texel centres, where the analytic answers are.
  auto r = test::run_kiln("bake --scene " + scene + " --maps irradiance --size 8 --uv-set 0 --per-object --light-footprint 0 --out " +
                          test::shell_quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image a = read_image(dir / "out" / "a_irradiance.exr"), b = read_image(dir / "out" / "b_irradiance.exr");
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "irradiance.exr"));
  // The light is mirror-symmetric between the two squares: a's image is b's mirrored in x.
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      Vec3 c = test::texel_center(x, y, 8, 8);
      Vec3 d = Vec3{1.5, 0.5, 1} - c;
      double expect = 10 * d.z / std::pow(length(d), 3);
      ASSERT_NEAR(a.at(x, y)[0], expect, 1e-4 * expect) << x << "," << y;
      ASSERT_NEAR(b.at(7 - x, y)[0], expect, 1e-4 * expect) << x << "," << y;
    }
  r = test::run_kiln("bake --scene " + scene + " --maps irradiance --size 8 --uv-set 0 --out " + test::shell_quote(dir / "one"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("the lightmap UVs of 'a' and 'b' overlap"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace kiln
