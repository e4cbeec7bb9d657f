// kiln view: the three.js viewer page of a baked glTF, rendered in headless Chromium
// (tests/tools/render_html.sh, WebGL on SwiftShader) when `chromium` is installed.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "kiln/pipeline/viewer.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = fs::path(KILN_TEST_DATA).parent_path().parent_path();

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool chromium_installed() { return std::system("command -v chromium >/dev/null 2>&1") == 0; }

// Renders page#hash to png; returns the page's console messages, one a line, less the two
// kinds that are not the page's: SwiftShader's "GL Driver Message" (a ReadPixels stall notice)
// and three.js's informational "Duplicating UVs to support aoMap".
std::string render(const fs::path& page, const std::string& hash, const fs::path& png) {
  const fs::path log = png.string() + ".console";
  const std::string cmd = test::shell_quote(kSource / "tests/tools/render_html.sh") + " " +
                          test::shell_quote(page.string() + hash) + " " + test::shell_quote(png) + " 640x480 > " +
                          test::shell_quote(log);
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::istringstream lines(slurp(log));
  std::string line, messages;
  while (std::getline(lines, line))
    if (line.find("GL Driver Message") == std::string::npos && line.find("Duplicating UVs") == std::string::npos)
      messages += line + "\n";
  return messages;
}

// Pixels below the toolbar and caption (y >= 48) in columns [x0, x1) that differ from the
// canvas background (the bottom-left pixel) by more than 4/255 in some channel.
double model_share(const Image& shot, int x0 = 0, int x1 = -1) {
  if (x1 < 0) x1 = shot.width;
  const float* bg = shot.at(0, shot.height - 1);
  size_t model = 0, total = 0;
  for (int y = 48; y < shot.height; ++y)
    for (int x = x0; x < x1; ++x, ++total) {
      const float* p = shot.at(x, y);
      for (int c = 0; c < 3; ++c)
        if (std::abs(p[c] - bg[c]) > 4.0f / 255.0f) {
          ++model;
          break;
        }
    }
  return double(model) / double(total);
}

size_t changed_pixels(const Image& a, const Image& b) {
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = 0; x < a.width; ++x)
      for (int c = 0; c < 3; ++c)
        if (std::abs(a.at(x, y)[c] - b.at(x, y)[c]) > 2.0f / 255.0f) {
          ++n;
          break;
        }
  return n;
}

TEST(ViewCli, WritesOneOfflinePageBesideTheAssetAndFailsInOneLine) {
  const fs::path dir = test::temp_dir("view-cli");
  test::Run bake = test::run_kiln("bake --quiet --low " + test::shell_quote(kSource / "samples/bunny_low.obj") + " --high " +
                                  test::shell_quote(kSource / "samples/bunny.obj") + " --maps normal,ao --size 128 --out " +
                                  test::shell_quote(dir / "maps") + " --out-gltf " + test::shell_quote(dir / "bunny.glb"));
  ASSERT_EQ(bake.exit_code, 0) << bake.err;
  test::Run view = test::run_kiln("view " + test::shell_quote(dir / "bunny.glb"));
  ASSERT_EQ(view.exit_code, 0) << view.err;
  EXPECT_NE(view.out.find("bunny.html"), std::string::npos) << view.out;
  const std::string page = slurp(dir / "bunny.html");
  EXPECT_EQ(page.rfind("<!DOCTYPE html>", 0), 0u);
  EXPECT_NE(page.find("kilnViewer("), std::string::npos);
  if (viewer_available()) {
    EXPECT_NE(page.find("THREE.GLTFLoader"), std::string::npos);
  }
  // Offline: no script, style or model comes from elsewhere (three.js's comments name web
  // sites; render_html.sh also resolves no host, so a fetch would be a console error).
  for (const char* ref : {"<script src", "src=\"http", "href=\"http", "<link"})
    EXPECT_EQ(page.find(ref), std::string::npos) << ref;

  test::Run html = test::run_kiln("view -q " + test::shell_quote(dir / "bunny.glb") + " --html " + test::shell_quote(dir / "v.html"));
  EXPECT_EQ(html.exit_code, 0) << html.err;
  EXPECT_TRUE(html.out.empty());
  EXPECT_EQ(slurp(dir / "v.html"), page);  // the same page for the same asset

  // Over the size limit: the page says so instead of embedding the model.
  test::Run small = test::run_kiln("view -q " + test::shell_quote(dir / "bunny.glb") + " --html " + test::shell_quote(dir / "s.html") +
                                   " --max-embed-mib 0.01");
  EXPECT_EQ(small.exit_code, 0) << small.err;
  EXPECT_NE(small.err.find("over the 0 MiB embedding limit"), std::string::npos) << small.err;
  EXPECT_NE(slurp(dir / "s.html").find("embedding limit: left out of the page"), std::string::npos);

  test::Run missing = test::run_kiln("view " + test::shell_quote(dir / "nothere.glb"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nothere.glb: no such file"), std::string::npos) << missing.err;
  test::write_file(dir / "text.glb", "hello");
  test::Run bad = test::run_kiln("view " + test::shell_quote(dir / "text.glb"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("text.glb: not a glTF file"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_FALSE(fs::exists(dir / "text.html"));
  EXPECT_EQ(test::run_kiln("view").exit_code, 2);
}

TEST(ViewCli, ChromiumDrawsTheModelAndTheNormalMapToggleChangesIt) {
  if (!chromium_installed()) GTEST_SKIP() << "chromium not installed (apt install chromium): the viewer is not rendered";
  if (!viewer_available()) GTEST_SKIP() << "kiln was built without three.js (apt install libjs-three, reconfigure)";
  const fs::path dir = test::temp_dir("view-chromium");
  test::Run bake = test::run_kiln("bake --quiet --low " + test::shell_quote(kSource / "samples/bunny_low.obj") + " --high " +
                                  test::shell_quote(kSource / "samples/bunny.obj") + " --maps normal,ao --size 128 --out " +
                                  test::shell_quote(dir / "maps") + " --out-gltf " + test::shell_quote(dir / "bunny.glb"));
  ASSERT_EQ(bake.exit_code, 0) << bake.err;
  ASSERT_EQ(test::run_kiln("view -q " + test::shell_quote(dir / "bunny.glb")).exit_code, 0);
  const std::string on_console = render(dir / "bunny.html", "", dir / "on.png");
  const std::string off_console = render(dir / "bunny.html", "#normal=off", dir / "off.png");
  EXPECT_EQ(on_console, "");
  EXPECT_EQ(off_console, "");
  const Image on = read_image(dir / "on.png"), off = read_image(dir / "off.png");
  ASSERT_EQ(on.width, 640);
  ASSERT_EQ(on.height, 480);
  ASSERT_EQ(off.width, on.width);
  ASSERT_EQ(off.height, on.height);
  const double share_on = model_share(on), share_off = model_share(off);
  const size_t changed = changed_pixels(on, off);
  std::printf("model pixels: %.1f %% (normal map on), %.1f %% (off); the toggle changed %zu pixels\n", 100 * share_on,
              100 * share_off, changed);
  EXPECT_GE(share_on, 0.05);
  EXPECT_GE(share_off, 0.05);
  EXPECT_GE(changed, 1000u);  // the checkbox itself is a few hundred pixels

  // The harness sees the page's errors: a .glb with a glTF header and nothing valid after it.
  test::write_file(dir / "broken.glb", std::string("glTF\x02\0\0\0\x20\0\0\0", 12) + std::string(20, 'x'));
  ASSERT_EQ(test::run_kiln("view -q " + test::shell_quote(dir / "broken.glb")).exit_code, 0);
  EXPECT_NE(render(dir / "broken.html", "", dir / "broken.png").find("kiln viewer: "), std::string::npos);

  // Side by side (the library call the bake report uses): two canvases, each draws its model.
  const std::string pair = viewer_page({read_viewer_model(dir / "bunny.glb", "baked"), read_viewer_model(dir / "bunny.glb", "high")},
                                       {}, "pair");
  test::write_file(dir / "pair.html", pair);
  EXPECT_EQ(render(dir / "pair.html", "", dir / "pair.png"), "");
  const Image shot = read_image(dir / "pair.png");
  const double left = model_share(shot, 0, shot.width / 2), right = model_share(shot, shot.width / 2, shot.width);
  std::printf("side by side: model pixels %.1f %% (left), %.1f %% (right)\n", 100 * left, 100 * right);
  EXPECT_GE(left, 0.03);
  EXPECT_GE(right, 0.03);
}

// The bake report (--html) in Chromium: no console message but its own count of decoded images,
// and that count is every <img> of the page (maps, overlays).
TEST(ViewCli, ChromiumDecodesEveryImageOfABakeReport) {
  if (!chromium_installed()) GTEST_SKIP() << "chromium not installed (apt install chromium): the report is not rendered";
  const fs::path dir = test::temp_dir("view-report");
  const fs::path samples = kSource / "samples";
  test::Run r = test::run_kiln("bake --quiet --low " + test::shell_quote(samples / "bunny_low.obj") + " --high " +
                               test::shell_quote(samples / "bunny.obj") +
                               " --maps normal,ao,coverage --samples 8 --size 64 --html " +
                               test::shell_quote(dir / "report.html") + " --out " + test::shell_quote(dir / "maps"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = slurp(dir / "report.html");
  size_t images = 0;
  for (size_t at = html.find("<img"); at != std::string::npos; at = html.find("<img", at + 1)) ++images;
  ASSERT_GE(images, 3u);
  const std::string console = render(dir / "report.html", "", dir / "report.png");
  const std::string expected = "kiln report: " + std::to_string(images) + " of " + std::to_string(images) +
                               " images decoded";
  EXPECT_NE(console.find(expected), std::string::npos) << console;
  EXPECT_EQ(std::count(console.begin(), console.end(), '\n'), 1) << console;  // nothing else said
}

TEST(ViewCli, ChromiumShowsABakedLightMapInPlaceOfTheViewersLights) {
  if (!chromium_installed()) GTEST_SKIP() << "chromium not installed (apt install chromium): the viewer is not rendered";
  if (!viewer_available()) GTEST_SKIP() << "kiln was built without three.js (apt install libjs-three, reconfigure)";
  const fs::path dir = test::temp_dir("view-lightmap");
  // A .gltf: its buffers and images beside it are inlined into the page.
  test::Run bake = test::run_kiln("bake --quiet --scene " + test::shell_quote(test::data_dir() / "blender/crate_scene.glb") +
                                  " --maps irradiance,lightmap --samples 16 --size 128 --out " + test::shell_quote(dir / "maps") +
                                  " --out-gltf " + test::shell_quote(dir / "crate.gltf"));
  ASSERT_EQ(bake.exit_code, 0) << bake.err;
  ASSERT_EQ(test::run_kiln("view -q " + test::shell_quote(dir / "crate.gltf")).exit_code, 0);
  EXPECT_EQ(slurp(dir / "crate.html").find("\"uri\":\"crate"), std::string::npos);  // nothing left to fetch
  EXPECT_EQ(render(dir / "crate.html", "", dir / "on.png"), "");
  EXPECT_EQ(render(dir / "crate.html", "#lightmap=off", dir / "off.png"), "");
  const Image on = read_image(dir / "on.png"), off = read_image(dir / "off.png");
  const size_t changed = changed_pixels(on, off);
  std::printf("light map: model pixels %.1f %%; the toggle changed %zu pixels\n", 100 * model_share(on), changed);
  EXPECT_GE(model_share(on), 0.05);
  EXPECT_GE(changed, 1000u);
}

}  // namespace
}  // namespace kiln
