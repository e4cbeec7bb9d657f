// kiln plan, env-irradiance and combine through the executable.
#include <gtest/gtest.h>

#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "light_fixtures.h"

namespace kiln {
namespace {

TEST(LightCli, PlanPrintsCulledLightsWithoutBaking) {
  auto dir = test::temp_dir("plan_cli");
  save_obj(test::unit_square(2, 1), dir / "floor.obj");
  test::write_file(dir / "s.json", R"({"objects": [{"file": "floor.obj", "name": "floor"}],
    "lights": [{"type": "point", "name": "bulb", "intensity": 10, "position": [0.5, 0.5, 1]},
               {"type": "point", "name": "off", "intensity": 0, "position": [0, 0, 1]}]})");
  // --uv-set 0: the square's own UVs (generated lightmap UVs would cover less than all 4096 texels).
  auto r = test::run_kiln("plan --scene '" + (dir / "s.json").string() + "' --size 64 --uv-set 0");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("culled: light 'off': zero power"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("estimate: 4096 surface points, 0 rays"), std::string::npos) << r.out;
  r = test::run_kiln("plan --scene '" + (dir / "s.json").string() + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"unshadowed\""), std::string::npos) << r.out;
}

TEST(LightCli, EnvIrradianceOfAConstantMapAndCombine) {
  auto dir = test::temp_dir("env_cli");
  write_image(Image(32, 16, 3, 0.5f), dir / "c.exr");
  auto r = test::run_kiln("env-irradiance '" + (dir / "c.exr").string() + "' --width 32 --map '" + (dir / "e.exr").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"irradiance\""), std::string::npos);
  Image e = read_image(dir / "e.exr");
  EXPECT_NEAR(e.at(3, 3)[0], M_PI * 0.5, 1e-3);
  r = test::run_kiln("combine '" + (dir / "c.exr").string() + "' '" + (dir / "e.exr").string() +
                     "' --weights 2,0.5 --out '" + (dir / "sum.exr").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Image s = read_image(dir / "sum.exr");
  EXPECT_NEAR(s.at(3, 3)[0], 1.0 + 0.5 * e.at(3, 3)[0], 1e-5);
  r = test::run_kiln("combine '" + (dir / "c.exr").string() + "' --weights 1,2 --out '" + (dir / "x.exr").string() + "'");
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// --denoise and --seed are for ao and light bakes; what they cannot do is a usage error naming them.
TEST(LightCli, DenoiseAndSeedFlags) {
  const auto dir = test::temp_dir("light-cli-denoise");
  // append, not "'" + s: GCC 12's -Wrestrict false positive on that operator+ (GCC bug 105329)
  const std::string scene = std::string("'").append((test::data_dir() / "blender" / "crate_scene.glb").string()).append("'");
  const std::string out = " --out '" + (dir / "o").string() + "'";
  auto r = test::run_kiln("bake --scene " + scene + " --maps irradiance --size 96 --samples 8 --denoise --seed 3" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("denoised in"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("pilot"), std::string::npos) << r.out;
  const std::string mesh = std::string("'").append((test::data_dir() / "golden" / "bunny_low.obj").string()).append("'");
  r = test::run_kiln("bake --low " + mesh + " --maps ao --size 64 --samples 8 --denoise --seed 2" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ao denoised in"), std::string::npos) << r.out;
  // Both targets count the denoiser in: the rounds are in the summary.
  r = test::run_kiln("bake --scene " + scene + " --maps irradiance --size 64 --denoise --target-rmse 0.002" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rounds to the target"), std::string::npos) << r.out;
  r = test::run_kiln("bake --low " + mesh + " --maps ao --size 64 --denoise --target-rmse 0.005" + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ao rounds to the target"), std::string::npos) << r.out;
  struct Case {
    std::string args, names;
  } cases[] = {
      {"bake --low " + mesh + " --maps normal-object --size 32 --denoise" + out, "--denoise"},
      {"bake --low " + mesh + " --maps position --size 32 --seed 4" + out, "--seed"},
      {"bake --low " + mesh + " --maps ao --size 32 --denoise --target-error 0.01" + out, "--denoise"},
      {"bake --scene " + scene + " --maps irradiance --size 96 --target-rmse 0.01 --tile 1/2" + out, "--target-rmse"},
      {"bake --scene " + scene + " --maps irradiance --size 96 --denoise --target-error 0.1" + out, "--denoise"},
      {"bake --scene " + scene + " --maps irradiance --size 96 --denoise --samples 1" + out, "--denoise"},
      {"bake --scene " + scene + " --maps irradiance --size 96 --denoise --tile 1/2" + out, "--denoise"},
  };
  for (const Case& c : cases) {
    auto bad = test::run_kiln(c.args);
    EXPECT_EQ(bad.exit_code, 2) << c.args << "\n" << bad.err;
    EXPECT_NE(bad.err.find(c.names), std::string::npos) << bad.err;
  }
}

}  // namespace
}  // namespace kiln
