#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>

#include "kiln/mesh/io.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;
std::string q(const fs::path& p) { return "'" + p.string() + "'"; }
fs::path mesh(const char* name) { return test::data_dir() / "meshes" / name; }

TEST(ParamCli, ReportHasEveryField) {
  fs::path dir = test::temp_dir("param-cli-report");
  test::Run r = test::run_kiln("param " + q(mesh("suzanne.obj")) + " -o " + q(dir / "out.obj") + " --report " +
                               q(dir / "r.json") + " --preview " + q(dir / "p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(f);
  for (const char* key : {"charts", "width", "height", "utilization", "stretch_l2", "stretch_linf", "angle_distortion",
                          "flipped", "overlaps", "seam_ratio", "seconds"})
    EXPECT_TRUE(j.contains(key)) << key;
  for (const char* key : {"segment", "parametrize", "pack", "total"}) EXPECT_TRUE(j["seconds"].contains(key)) << key;
  EXPECT_EQ(j["width"], 1024);
  EXPECT_EQ(j["flipped"], 0);
  EXPECT_EQ(j["overlaps"], 0);
  EXPECT_TRUE(fs::exists(dir / "p.png"));
  Model out = load_mesh(dir / "out.obj");
  EXPECT_TRUE(out.objects[0].has_uvs(0));
}

TEST(ParamCli, LightmapPacksInputsIntoUvSetOne) {
  fs::path dir = test::temp_dir("param-cli-lightmap");
  test::Run r = test::run_kiln("param " + q(mesh("woody.obj")) + " " + q(mesh("suzanne.obj")) + " --lightmap -o " +
                               q(dir / "out.gltf") + " --report " + q(dir / "r.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  Model out = load_mesh(dir / "out.gltf");
  ASSERT_GE(out.objects.size(), 2u);
  for (const Object& o : out.objects) EXPECT_TRUE(o.has_uvs(1)) << o.name;
  std::ifstream f(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_EQ(j["uv_set"], 1);
  EXPECT_EQ(j["overlaps"], 0);
}

TEST(ParamCli, SeveralInputsNeedLightmap) {
  fs::path dir = test::temp_dir("param-cli-several");
  test::Run r = test::run_kiln("param " + q(mesh("woody.obj")) + " " + q(mesh("suzanne.obj")) + " -o " + q(dir / "o.obj"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--lightmap"), std::string::npos) << r.err;
}

TEST(ParamCli, ProjectionsStillWork) {
  fs::path dir = test::temp_dir("param-cli-proj");
  for (const char* m : {"spherical", "cylindrical", "planar", "box"}) {
    test::Run r = test::run_kiln("param " + q(mesh("woody.obj")) + " -o " + q(dir / "o.obj") + " --method " + m);
    EXPECT_EQ(r.exit_code, 0) << m << ": " << r.err;
  }
}

}  // namespace
}  // namespace kiln
