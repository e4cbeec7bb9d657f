// What a new user does first with files Blender 3.4's glTF exporter wrote (tests/data/blender):
// inspect them, bake a texture from an embedded image, light a scene whose albedo is embedded.
#include <gtest/gtest.h>

#include <fstream>

#include "kiln/mesh/file.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string blender(const char* name) { return test::shell_quote(test::data_dir() / "blender" / name); }

TEST(BlenderAssetsCli, InfoCountsTheWeldedSurfaceNotTheExportersSplitVertices) {
  test::Run sphere = test::run_kiln("info " + blender("uv_sphere.glb"));
  ASSERT_EQ(sphere.exit_code, 0) << sphere.err;
  EXPECT_NE(sphere.out.find("problems: none"), std::string::npos) << sphere.out;  // closed: no boundary
  EXPECT_NE(sphere.out.find("UV seams: 78 edges"), std::string::npos) << sphere.out;
  test::Run suzanne = test::run_kiln("info " + blender("suzanne.glb"));
  ASSERT_EQ(suzanne.exit_code, 0) << suzanne.err;
  EXPECT_NE(suzanne.out.find("84 boundary edges"), std::string::npos) << suzanne.out;  // its eye sockets, by bmesh
}

TEST(BlenderAssetsCli, InfoListsEachMaterialsTexturesWithTheirSizes) {
  test::Run rock = test::run_kiln("info " + blender("rock_high.glb"));
  ASSERT_EQ(rock.exit_code, 0) << rock.err;
  EXPECT_NE(rock.out.find("texture: material 'rock_albedo' baseColor embedded image 'rock_albedo': 128x128, 3 channels, "
                          "UV set 0\n"),
            std::string::npos)
      << rock.out;
  test::Run plane = test::run_kiln("info " + blender("textured_transform.glb"));
  ASSERT_EQ(plane.exit_code, 0) << plane.err;
  EXPECT_NE(plane.out.find("embedded image 'quadrants': 64x64, 3 channels, UV set 0, KHR_texture_transform"),
            std::string::npos)
      << plane.out;
}

TEST(BlenderAssetsCli, TextureBakeReadsTheHighsEmbeddedBaseColor) {
  const fs::path dir = test::temp_dir("blender-rock");
  test::Run r = test::run_kiln("bake --quiet --low " + blender("rock_low.glb") + " --high " + blender("rock_high.glb") +
                               " --maps texture --size 64 --out " + test::shell_quote(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "texture.png"));
}

TEST(BlenderAssetsCli, AnUndecodableEmbeddedTextureStopsATextureBakeWithOneLine) {
  const fs::path dir = test::temp_dir("blender-broken-rock");
  std::string glb = read_file(test::data_dir() / "blender" / "rock_high.glb");
  const size_t ihdr = glb.find("IHDR");
  ASSERT_NE(ihdr, std::string::npos);
  for (size_t i = ihdr + 4; i < ihdr + 17; ++i) glb[i] = '\0';
  const fs::path high = test::write_file(dir / "broken_high.glb", glb);
  test::Run r = test::run_kiln("bake --low " + blender("rock_low.glb") + " --high " + test::shell_quote(high) +
                               " --maps texture --size 64 --out " + test::shell_quote(dir / "maps"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("broken_high.glb: material 'rock_albedo': baseColor embedded image 'rock_albedo'"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "maps" / "texture.png"));
}

TEST(BlenderAssetsCli, LightBakeUsesTheCratesEmbeddedAlbedoWithoutWarning) {
  const fs::path dir = test::temp_dir("blender-crate");
  test::Run r = test::run_kiln("bake --scene " + blender("crate_scene.glb") + " --maps lightmap --size 32 --out " +
                               test::shell_quote(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("texture"), std::string::npos) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "lightmap.exr"));
}

// Every exported file bakes as a low on its own: position, normal-object and AO, every map
// written, no message on stderr but the one the file deserves (a warning would say it was misread).
TEST(BlenderAssetsCli, EveryExportedFileBakesAsALow) {
  for (const char* name : {"uv_sphere.glb", "suzanne.glb", "rock_high.glb", "rock_low.glb", "two_uv_sets.glb",
                           "crate_scene.glb", "textured_transform.glb"}) {
    const fs::path dir = test::temp_dir(std::string("blender-low-") + name);
    test::Run r = test::run_kiln("bake --quiet --low " + blender(name) +
                                 " --maps position,normal-object,ao --samples 4 --size 32 --out " + test::shell_quote(dir));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    // The crate scene's two objects each fill the unit square: that overlap is real and said.
    if (std::string(name) == "crate_scene.glb") EXPECT_NE(r.err.find("overlapping UVs"), std::string::npos) << r.err;
    else EXPECT_EQ(r.err, "") << name;
    for (const char* map : {"position.exr", "normal-object.png", "ao.png"})
      EXPECT_TRUE(fs::is_regular_file(dir / map)) << name << ": " << map;
  }
}

// A light bake of the file with a Lightmap Pack UV set uses it (TEXCOORD_1), as engines expect.
TEST(BlenderAssetsCli, LightBakeOfTwoUvSetsUsesTheSecond) {
  const fs::path dir = test::temp_dir("blender-two-uv-sets");
  test::Run r = test::run_kiln("bake --scene " + blender("two_uv_sets.glb") +
                               " --maps irradiance --size 32 --env-color 1,1,1 --out " + test::shell_quote(dir));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("lightmap UVs: UV set 1 (TEXCOORD_1) of every receiver"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace kiln
