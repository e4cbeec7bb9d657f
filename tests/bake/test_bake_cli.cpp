#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>

#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

const char* kQuadWithUvs =
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
    "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
const char* kQuadNoUvs = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";
const char* kTriangle = "v 0 0 0.01\nv 1 0 0.01\nv 1 1 0.01\nf 1 2 3\n";

std::string q(const std::filesystem::path& p) { return test::shell_quote(p); }

TEST(BakeCli, MissingHighIsAClearError) {
  auto dir = test::temp_dir("bake_cli_high");
  auto low = test::write_file(dir / "low.obj", kQuadWithUvs);
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(dir / "nope.obj") + " --maps normal --size 16 --out " +
                          q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("nope.obj"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "normal.png"));
}

TEST(BakeCli, NormalMapWithoutHighIsAUsageError) {
  auto dir = test::temp_dir("bake_cli_nohigh");
  auto low = test::write_file(dir / "low.obj", kQuadWithUvs);
  auto r = test::run_kiln("bake --low " + q(low) + " --maps normal --size 16 --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--high"), std::string::npos) << r.err;
}

TEST(BakeCli, LowWithoutUvsIsAClearError) {
  auto dir = test::temp_dir("bake_cli_nouv");
  auto low = test::write_file(dir / "low.obj", kQuadNoUvs);
  auto high = test::write_file(dir / "high.obj", kQuadWithUvs);
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(high) + " --maps normal --size 16 --out " +
                          q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("low.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("UV"), std::string::npos) << r.err;
}

TEST(BakeCli, CageWithOtherTopologyIsAClearError) {
  auto dir = test::temp_dir("bake_cli_cage");
  auto low = test::write_file(dir / "low.obj", kQuadWithUvs);
  auto cage = test::write_file(dir / "cage.obj", kTriangle);
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(low) + " --cage " + q(cage) +
                          " --maps normal --size 16 --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("cage.obj"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("topology"), std::string::npos) << r.err;
}

TEST(BakeCli, ConflictingRayBoundsAreAUsageError) {
  auto dir = test::temp_dir("bake_cli_bounds");
  auto low = test::write_file(dir / "low.obj", kQuadWithUvs);
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(low) +
                          " --maps normal --extrusion 0.1 --front 0.2 --size 16 --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST(BakeCli, ReportAndGltfListEveryMap) {
  auto dir = test::temp_dir("bake_cli_report");
  auto low = test::write_file(dir / "low.obj", kQuadWithUvs);
  auto high = test::write_file(dir / "high.obj", kQuadWithUvs);
  auto r = test::run_kiln("bake --low " + q(low) + " --high " + q(high) +
                          " --maps normal,ao,height,miss --samples 16 --size 16 --out " + q(dir / "out") + " --report " +
                          q(dir / "r.json") + " --out-gltf " + q(dir / "baked.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rms error"), std::string::npos) << r.out;  // the table on stdout
  std::ifstream f(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(f);
  ASSERT_EQ(j["maps"].size(), 4u);
  EXPECT_EQ(j["maps"][0]["name"], "normal");
  EXPECT_EQ(j["maps"][0]["rays"], 2 * 16 * 16);  // the default two-way search: 2 rays per texel
  EXPECT_EQ(j["maps"][1]["name"], "ao");
  EXPECT_EQ(j["maps"][1]["samples_per_texel_mean"], 16.0);
  EXPECT_EQ(j["maps"][1]["rays"], 16 * 16 * 16);
  EXPECT_EQ(j["maps"][3]["misses"], 0);
  EXPECT_EQ(j["primary_rays"]["missed_texels"], 0);
  Model baked = load_mesh(dir / "baked.glb");
  ASSERT_EQ(baked.materials.size(), 1u);
  EXPECT_FALSE(baked.materials[0].normal_texture.empty());
  EXPECT_FALSE(baked.materials[0].occlusion_texture.empty());
}

}  // namespace
}  // namespace kiln
