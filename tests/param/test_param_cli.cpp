#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <set>

#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;
std::string q(const fs::path& p) { return std::string("'").append(p.string()).append("'"); }  // GCC 12 -Wrestrict on "'" + s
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

TEST(ParamCli, PackRotationAndEffortReachTheReport) {
  fs::path dir = test::temp_dir("param-cli-pack");
  test::Run r = test::run_kiln("param " + q(mesh("suzanne.obj")) + " -o " + q(dir / "out.obj") +
                               " --pack-rotate 90 --pack-effort 3 --report " + q(dir / "r.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(std::ifstream(dir / "r.json"));
  EXPECT_EQ(j["pack"]["rotate"], "90");
  EXPECT_EQ(j["pack"]["effort"], 3);
  ASSERT_EQ(j["pack"]["utilization_by_effort"].size(), 3u);
  EXPECT_NEAR(j["pack"]["utilization_by_effort"][2].get<double>(), j["utilization"].get<double>(), 1e-9);
  EXPECT_GT(j["seam_length"].get<double>(), 0.0);
  for (const char* bad : {"--pack-rotate 45", "--pack-effort 0", "--pack-effort 65"}) {
    test::Run b = test::run_kiln("param " + q(mesh("suzanne.obj")) + " -o " + q(dir / "bad.obj") + " " + bad);
    EXPECT_EQ(b.exit_code, 2) << bad;
    EXPECT_NE(b.err.find(std::string(bad).substr(0, std::string(bad).find(' '))), std::string::npos) << b.err;
    EXPECT_FALSE(fs::exists(dir / "bad.obj"));
  }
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

// Each projection writes the UVs its formula gives (README, Conventions), corner by corner; only
// the corners the pole fix-up moves (on or next to the axis) may differ, and only in s.
TEST(ParamCli, ProjectionsStillWork) {
  fs::path dir = test::temp_dir("param-cli-proj");
  const Model in = load_mesh(mesh("suzanne.obj"));
  const Bounds3 box = in.bounds();
  const Vec3 c = (box.lo + box.hi) * 0.5;
  for (const std::string m : {"spherical", "cylindrical", "planar"}) {
    const fs::path out = dir / (m + ".obj");
    test::Run r = test::run_kiln("param " + q(mesh("suzanne.obj")) + " -o " + q(out) + " --method " + m);
    ASSERT_EQ(r.exit_code, 0) << m << ": " << r.err;
    const Model model = load_mesh(out);
    const Object& o = model.objects.at(0);
    ASSERT_TRUE(o.has_uvs(0)) << m;
    const CornerAttribute<Vec2>& uv = o.uvs[0];
    size_t checked = 0, moved_s = 0;
    double scale = 0;  // planar: |duv| / |dxy|, the same for every pair of corners
    const Vec3 p0 = o.positions[o.triangles[0][0]] - c;
    for (size_t t = 0; t < o.triangles.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const Vec3 p = o.positions[o.triangles[t][k]] - c;
        const Vec2 st = uv.at(t, k);
        ASSERT_TRUE(std::isfinite(st.x) && std::isfinite(st.y)) << m;
        ++checked;
        if (m == "planar") {
          const double dxy = std::hypot(p.x - p0.x, p.y - p0.y);
          if (dxy < 1e-3) continue;
          const double ratio = std::hypot(st.x - uv.at(0, 0).x, st.y - uv.at(0, 0).y) / dxy;
          if (scale == 0) scale = ratio;
          EXPECT_NEAR(ratio, scale, 1e-4 * scale) << "planar: not a similarity of (x, y)";
          continue;
        }
        const double t_expected = m == "spherical" ? std::asin(std::clamp(p.z / length(p), -1.0, 1.0)) / M_PI + 0.5
                                                   : (p.z + c.z - box.lo.z) / (box.hi.z - box.lo.z);
        EXPECT_NEAR(st.y, t_expected, 1e-5) << m << " triangle " << t;
        double ds = std::abs(st.x - (std::atan2(p.y, p.x) / (2 * M_PI) + 0.5));
        ds = std::abs(ds - std::round(ds));  // across the seam s is raised by a period
        moved_s += ds > 1e-5;
      }
    EXPECT_GT(checked, 2000u) << m;
    EXPECT_LT(double(moved_s), 0.02 * checked) << m << ": " << moved_s << " corners off the formula's s";
  }
}

// box is an atlas method, not a projection: charts without overlaps.
TEST(ParamCli, BoxAtlasPacksWithoutOverlaps) {
  fs::path dir = test::temp_dir("param-cli-box");
  test::Run r = test::run_kiln("param " + q(mesh("woody.obj")) + " -o " + q(dir / "o.obj") + " --method box --report " +
                               q(dir / "r.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(f);
  // Woody is flat: every triangle faces +z, so the box gives one chart, an exact projection. A
  // split would lengthen its outline by more than it gains in density, so it stays whole.
  EXPECT_EQ(j["charts"].get<int>(), 1);
  EXPECT_NEAR(j["stretch_l2"].get<double>(), 1.0, 1e-9);
  EXPECT_EQ(j["overlaps"], 0);
  EXPECT_EQ(j["flipped"], 0);
  EXPECT_GT(j["utilization"].get<double>(), 0.2);
}

// The preview shows the charts: one colour per chart, black where the atlas is empty.
TEST(ParamCli, PreviewHasOneColourPerChart) {
  fs::path dir = test::temp_dir("param-cli-preview");
  test::Run r = test::run_kiln("param " + q(mesh("suzanne.obj")) + " -o " + q(dir / "o.obj") + " --size 512 --report " +
                               q(dir / "r.json") + " --preview " + q(dir / "p.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.json");
  const size_t charts = nlohmann::json::parse(f)["charts"].get<size_t>();
  Image img = read_image(dir / "p.png");
  ASSERT_EQ(img.width, 512);
  // Which colours the texels whose centre lies inside a UV triangle carry, and what the others carry.
  Model out = load_mesh(dir / "o.obj");
  RasterOptions ro;
  ro.width = ro.height = 512;
  GBuffer g = rasterize(out, ro);
  std::set<std::array<int, 3>> colours;
  size_t covered = 0, background = 0, black_inside = 0;
  for (int y = 0; y < 512; ++y)
    for (int x = 0; x < 512; ++x) {
      const float* px = img.at(x, y);
      std::array<int, 3> rgb{int(std::lround(px[0] * 255)), int(std::lround(px[1] * 255)), int(std::lround(px[2] * 255))};
      const bool black = rgb == std::array<int, 3>{0, 0, 0};
      if (g.sample(x, y, 0).covered()) {
        ++covered;
        black_inside += black;
        colours.insert(rgb);
      } else {
        EXPECT_TRUE(black) << "texel " << x << "," << y << " is outside every chart but not background";
        ++background;
      }
    }
  EXPECT_EQ(black_inside, 0u);
  EXPECT_GT(background, 0u);
  EXPECT_GT(covered, 0u);
  // Distinct charts get distinct colours (a hash can rarely collide: allow one pair).
  EXPECT_GE(colours.size() + 1, charts);
  EXPECT_LE(colours.size(), charts);
}

}  // namespace
}  // namespace kiln
