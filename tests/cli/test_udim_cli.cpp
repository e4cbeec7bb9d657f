// kiln bake --udim and --split-by material, and the UDIM tiles kiln info lists, through the
// command line.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>

#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) { return test::shell_quote(p); }

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), {}};
}

// Three quads: object "a" in tile 1001 (material "Dark Oak"), object "b" with one quad in tile
// 1002 (material "metal") and one in tile 1011 ("Dark Oak" again). UVs are dyadic, so a chart
// moved by whole tiles has exactly the UVs of the unit-square one.
std::string three_tiles_obj(const std::string& b_uv_u = "1.875", const std::string& c_uv_v = "1.875") {
  return R"(v 0 0 0
v 1 0 0.25
v 1 1 0
v 0 1 0.125
v 2 0 0
v 3 0 0.25
v 3 1 0
v 2 1 0.125
v 0 2 0
v 1 2 0.25
v 1 3 0
v 0 3 0.125
vt 0.125 0.125
vt 0.875 0.125
vt 0.875 0.875
vt 0.125 0.875
vt 1.125 0.125
vt )" + b_uv_u + R"( 0.125
vt 1.875 0.875
vt 1.125 0.875
vt 0.125 1.125
vt 0.875 1.125
vt 0.875 )" + c_uv_v + R"(
vt 0.125 1.875
o a
usemtl Dark Oak
f 1/1 2/2 3/3
f 1/1 3/3 4/4
o b
usemtl metal
f 5/5 6/6 7/7
f 5/5 7/7 8/8
usemtl Dark Oak
f 9/9 10/10 11/11
f 9/9 11/11 12/12
)";
}

// One of the quads alone, its UVs moved into the unit square (object and material as above).
std::string one_quad_obj(int quad) {
  const char* positions[] = {"v 0 0 0\nv 1 0 0.25\nv 1 1 0\nv 0 1 0.125\n", "v 2 0 0\nv 3 0 0.25\nv 3 1 0\nv 2 1 0.125\n",
                             "v 0 2 0\nv 1 2 0.25\nv 1 3 0\nv 0 3 0.125\n"};
  const char* head[] = {"o a\nusemtl Dark Oak\n", "o b\nusemtl metal\n", "o b\nusemtl Dark Oak\n"};
  return std::string(positions[quad]) + "vt 0.125 0.125\nvt 0.875 0.125\nvt 0.875 0.875\nvt 0.125 0.875\n" + head[quad] +
         "f 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
}

TEST(UdimCli, EachTileIsWrittenAsItsOwnBakeAndReported) {
  const fs::path dir = test::temp_dir("udim_cli");
  const fs::path mesh = test::write_file(dir / "three.obj", three_tiles_obj());
  const std::string flags = " --maps position,normal-object,coverage --size 32 --padding 2";
  test::Run r = test::run_kiln("bake --low " + q(mesh) + flags + " --udim --out " + q(dir / "out") + " --report " +
                               q(dir / "out" / "report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote " + (dir / "out" / "position.1002.exr").string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tile 1011 (2 triangles):"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "out" / "position.exr"));

  const int tiles[] = {1001, 1002, 1011};
  for (int quad = 0; quad < 3; ++quad) {
    const fs::path single = test::write_file(dir / ("quad" + std::to_string(quad) + ".obj"), one_quad_obj(quad));
    const fs::path ref = dir / ("ref" + std::to_string(quad));
    ASSERT_EQ(test::run_kiln("bake --quiet --low " + q(single) + flags + " --out " + q(ref)).exit_code, 0);
    for (const char* file : {"position.exr", "normal-object.png", "coverage.exr"}) {
      const fs::path p(file);
      const fs::path tiled = dir / "out" / (p.stem().string() + "." + std::to_string(tiles[quad]) + p.extension().string());
      EXPECT_TRUE(bytes_of(tiled) == bytes_of(ref / file)) << tiled;
    }
  }

  nlohmann::json report = nlohmann::json::parse(bytes_of(dir / "out" / "report.json"));
  EXPECT_EQ(report["udim"], true);
  ASSERT_EQ(report["parts"].size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(report["parts"][i]["tile"], tiles[i]);
    EXPECT_EQ(report["parts"][i]["triangles"], 2);
    ASSERT_EQ(report["parts"][i]["maps"].size(), 3u);
    EXPECT_EQ(report["parts"][i]["maps"][0]["file"], "position." + std::to_string(tiles[i]));
    EXPECT_GT(report["parts"][i]["raster"]["covered_texels"].get<int>(), 200);
  }
}

TEST(UdimCli, CrossingTrianglesAreRefusedWithTheirCountAndObject) {
  const fs::path dir = test::temp_dir("udim_cli_crossing");
  // A corner of quad c (object b, tile 1011) reaches into tile 1021: both its triangles cross.
  const fs::path mesh = test::write_file(dir / "crossing.obj", three_tiles_obj("1.875", "2.5"));
  test::Run r = test::run_kiln("bake --low " + q(mesh) + " --maps position --size 16 --udim --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("2 triangles cross a UDIM tile border (object 'b': 2)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(mesh.string()), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out"));
  // Without --udim the mesh bakes as before: UVs outside [0,1] repeat.
  test::Run plain = test::run_kiln("bake --low " + q(mesh) + " --maps position --size 16 --out " + q(dir / "plain"));
  EXPECT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_TRUE(fs::exists(dir / "plain" / "position.exr"));

  const fs::path outside = test::write_file(dir / "outside.obj", three_tiles_obj() + "vt -0.5 0.5\nf 1/13 2/2 3/3\n");
  r = test::run_kiln("bake --low " + q(outside) + " --maps position --size 16 --udim --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1 triangle crosses"), std::string::npos) << r.err;  // -0.5 .. 0.875 spans u = 0
  const fs::path left = test::write_file(dir / "left.obj", three_tiles_obj() + "vt -0.5 0.5\nvt -0.25 0.5\nvt -0.25 0.75\nf 1/13 2/14 3/15\n");
  r = test::run_kiln("bake --low " + q(left) + " --maps position --size 16 --udim --out " + q(dir / "out"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("1 triangle lies outside the UDIM tiles 1001..2000"), std::string::npos) << r.err;
}

TEST(UdimCli, InfoListsTheTilesOnlyWhenUvsLeaveTheUnitSquare) {
  const fs::path dir = test::temp_dir("udim_cli_info");
  const fs::path mesh = test::write_file(dir / "three.obj", three_tiles_obj());
  test::Run r = test::run_kiln("info " + q(mesh));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("UDIM tiles (UV set 0): 1001 (2 triangles), 1002 (2 triangles), 1011 (2 triangles); "
                       "0 triangles cross a tile border\n"),
            std::string::npos)
      << r.out;
  r = test::run_kiln("info --json " + q(mesh));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["udim"].size(), 1u);
  EXPECT_EQ(j["udim"][0]["uv_set"], 0);
  ASSERT_EQ(j["udim"][0]["tiles"].size(), 3u);
  EXPECT_EQ(j["udim"][0]["tiles"][2]["tile"], 1011);
  EXPECT_EQ(j["udim"][0]["tiles"][2]["triangles"], 2);
  EXPECT_EQ(j["udim"][0]["crossing_triangles"], 0);

  // Quad b's second corner reaches into tile 1003 (one triangle), quad c's third into 1021 (two).
  const fs::path crossing = test::write_file(dir / "crossing.obj", three_tiles_obj("2.25", "2.5"));
  r = test::run_kiln("info " + q(crossing));
  EXPECT_NE(r.out.find("UDIM tiles (UV set 0): 1001 (2 triangles), 1002 (1 triangle); 3 triangles cross a tile border"),
            std::string::npos)
      << r.out;
  // A mesh with UVs inside the unit square prints what it printed before.
  for (const char* flag : {"", "--json "}) {
    r = test::run_kiln(std::string("info ") + flag + q(test::data_dir() / "golden" / "bunny_low.obj"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.out.find("UDIM"), std::string::npos);
    EXPECT_EQ(r.out.find("udim"), std::string::npos);
  }
}

TEST(UdimCli, SplitByMaterialWritesOneDirectoryPerMaterialAndCombinesWithUdim) {
  const fs::path dir = test::temp_dir("split_cli");
  const fs::path mesh = test::write_file(dir / "three.obj", three_tiles_obj());
  test::Run r = test::run_kiln("bake --quiet --low " + q(mesh) + " --maps position --size 16 --split-by material --out " +
                               q(dir / "sets"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // The OBJ's quads wrap onto the unit square: b's quad in 1002 and the Dark Oak quad in 1011.
  EXPECT_TRUE(fs::exists(dir / "sets" / "Dark_Oak" / "position.exr"));
  EXPECT_TRUE(fs::exists(dir / "sets" / "metal" / "position.exr"));
  r = test::run_kiln("bake --low " + q(mesh) + " --maps position --size 16 --split-by material --udim --out " +
                     q(dir / "both"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("set Dark_Oak, tile 1011 (2 triangles):"), std::string::npos) << r.out;
  for (const char* file : {"Dark_Oak/position.1001.exr", "Dark_Oak/position.1011.exr", "metal/position.1002.exr"})
    EXPECT_TRUE(fs::exists(dir / "both" / file)) << file;
  EXPECT_FALSE(fs::exists(dir / "both" / "metal" / "position.1001.exr"));
  // Each set on its material in the glTF.
  r = test::run_kiln("bake --quiet --low " + q(mesh) + " --maps normal-object,ao --samples 4 --size 16 --split-by material "
                     "--out " + q(dir / "gltf") + " --out-gltf " + q(dir / "gltf" / "three.glb"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "gltf" / "three.glb"));
}

TEST(UdimCli, LayoutsKilnCannotWriteAreUsageErrors) {
  const fs::path dir = test::temp_dir("udim_cli_usage");
  const fs::path mesh = test::write_file(dir / "three.obj", three_tiles_obj());
  const std::string bake = "bake --low " + q(mesh) + " --size 16 --out " + q(dir / "out");
  struct Case {
    std::string args, message;
  } cases[] = {
      {" --maps position --udim --out-gltf " + q(dir / "x.glb"), "--out-gltf: glTF has no UDIM tiles"},
      {" --maps irradiance --env-color 1,1,1 --udim", "--udim: only for geometry maps"},
      {" --maps lightmap --env-color 1,1,1 --split-by material", "--split-by: only for geometry maps"},
      {" --maps ao --udim --pack-orm", "--pack-orm: not supported yet with --udim"},
      {" --maps position --split-by object", "--split-by"},
  };
  for (const Case& c : cases) {
    test::Run r = test::run_kiln(bake + c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_FALSE(fs::exists(dir / "x.glb"));
}

}  // namespace
}  // namespace kiln
