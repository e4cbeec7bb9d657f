// Lightmap UVs of `kiln bake --scene`: TEXCOORD_1 where present, else generated, else TEXCOORD_0.
#include <gtest/gtest.h>

#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

TEST(LightUvs, ObjectWithoutUvSet1GetsGeneratedLightmapUvsAndTheMapFollowsThem) {
  auto dir = test::temp_dir("light_uvs");
  Model floor = test::unit_square(3, 4);
  ASSERT_FALSE(floor.objects[0].has_uvs(1));
  // Scale UV set 0 into a corner: a layout the generated atlas does not reproduce.
  for (Vec2& uv : floor.objects[0].uvs[0].values) uv = uv * 0.5;
  save_obj(floor, dir / "floor.obj");
  const Vec3 P{0.3, 0.6, 0.5};
  const double I = 20;
  test::write_file(dir / "s.json", R"({"objects": [{"file": "floor.obj", "name": "floor"}],
    "lights": [{"type": "point", "name": "bulb", "intensity": 20, "position": [0.3, 0.6, 0.5]}]})");
  const int N = 32;
  auto r = test::run_kiln("bake --scene " + test::shell_quote(dir / "s.json") + " --maps irradiance --size 32 --padding 0 --light-footprint 0 --out " +
                          test::shell_quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lightmap UVs: UV set 1 generated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("for 'floor'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("UV set 1, 1 receivers"), std::string::npos) << r.out;  // the plan baked set 1
  // The generated UVs come with the maps; every covered texel of that layout holds the analytic
  // irradiance of its surface point.
  Model uv = load_mesh(dir / "out" / "lightmap-uvs.glb");
  ASSERT_EQ(uv.objects.size(), 1u);
  ASSERT_TRUE(uv.objects[0].has_uvs(1));
  RasterOptions ro;
  ro.width = ro.height = N;
  ro.uv_set = 1;
  GBuffer g = rasterize(uv, ro);
  Image e = read_image(dir / "out" / "irradiance.exr");
  size_t covered = 0, outside_uv0 = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered()) {
        ASSERT_EQ(e.at(x, y)[0], 0.0f) << x << "," << y;
        continue;
      }
      ++covered;
      const Object& o = uv.objects[0];
      const auto& t = o.triangles[s.triangle];
      Vec3 p = o.positions[t[0]] * double(s.b0()) + o.positions[t[1]] * double(s.b1) + o.positions[t[2]] * double(s.b2);
      Vec3 d = P - p;
      double expect = I * d.z / std::pow(length(d), 3);
      ASSERT_NEAR(e.at(x, y)[0], expect, 2e-4 * expect) << x << "," << y;
      outside_uv0 += (x >= N / 2 || y < N / 2);  // UV set 0 covers only the lower-left quarter
    }
  EXPECT_GT(covered, size_t(0.5 * N * N));
  EXPECT_GT(outside_uv0, 0u);

  // The written mesh has TEXCOORD_1: baked again, it is used as it is.
  r = test::run_kiln("bake --low " + test::shell_quote(dir / "out" / "lightmap-uvs.glb") +
                     " --env-color 1,1,1 --maps irradiance --size 8 --out " + test::shell_quote(dir / "again"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lightmap UVs: UV set 1 (TEXCOORD_1) of every receiver, not generated"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir / "again" / "lightmap-uvs.glb"));
  // --uv-set overrides.
  r = test::run_kiln("bake --scene " + test::shell_quote(dir / "s.json") + " --maps irradiance --size 8 --padding 0 --uv-set 0 --out " +
                     test::shell_quote(dir / "uv0"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lightmap UVs: UV set 0 (--uv-set), not generated"), std::string::npos) << r.out;
  Image e0 = read_image(dir / "uv0" / "irradiance.exr");
  EXPECT_EQ(e0.at(7, 0)[0], 0.0f);  // the upper right is outside UV set 0 (no padding)
  EXPECT_GT(e0.at(1, 6)[0], 0.0f);
  // kiln plan chooses as bake does.
  r = test::run_kiln("plan --scene " + test::shell_quote(dir / "s.json") + " --size 32");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lightmap UVs: UV set 1 generated"), std::string::npos) << r.out;
}

TEST(LightUvs, PerObjectGeneratesOneAtlasPerObjectWithoutUvSet1) {
  auto dir = test::temp_dir("light_uvs_per_object");
  save_obj(test::unit_square(2, 1), dir / "a.obj");
  save_obj(test::unit_square(3, 2), dir / "b.obj");
  test::write_file(dir / "s.json", R"({"objects": [{"file": "a.obj", "name": "a"},
      {"file": "b.obj", "name": "b", "translation": [2, 0, 0]}],
    "lights": [{"type": "point", "name": "bulb", "intensity": 10, "position": [1.5, 0.5, 1]}]})");
  auto r = test::run_kiln("bake --scene " + test::shell_quote(dir / "s.json") + " --maps irradiance --size 16 --padding 0 --per-object --out " +
                          test::shell_quote(dir / "out"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("charts, one per object) for 'a', 'b'"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("overlap"), std::string::npos) << r.err;
  Model uv = load_mesh(dir / "out" / "lightmap-uvs.glb");
  ASSERT_EQ(uv.objects.size(), 2u);
  // Each object's own atlas fills its image: more than half of it covered (two squares sharing
  // one atlas would cover less than half each).
  for (const std::string name : {"a", "b"}) {
    Image e = read_image(dir / "out" / (name + "_irradiance.exr"));
    size_t lit = 0;
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) lit += e.at(x, y)[0] > 0;
    EXPECT_GT(lit, 16u * 16 / 2) << name;
  }
}

}  // namespace
}  // namespace kiln
