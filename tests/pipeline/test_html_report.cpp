// The HTML report (--html, kiln/pipeline/html_report.h): every map embedded as a PNG that
// decodes at the map's (or the stated downscaled) size, the table's figures are the JSON
// report's, nothing is fetched from the network, a failed bake writes no page, and the param
// page's figures are param's report's.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <regex>

#include "kiln/pipeline/pipeline.h"
#include "kiln/pipeline/viewer.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string text_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  EXPECT_TRUE(f) << p;
  return {std::istreambuf_iterator<char>(f), {}};
}

std::vector<uint8_t> unbase64(const std::string& s) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<uint8_t> out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    if (c == '=') break;
    const int v = value(c);
    EXPECT_GE(v, 0) << "not base64: " << c;
    if (v < 0) return {};
    acc = (acc << 6) | uint32_t(v), bits += 6;
    if (bits >= 8) bits -= 8, out.push_back(uint8_t((acc >> bits) & 0xff));
  }
  return out;
}

struct MapImage {
  std::string name;
  Image image;
};

// Every <img class="map"> of the page: its name (alt) and decoded image.
std::vector<MapImage> map_images(const std::string& html) {
  std::vector<MapImage> out;
  const std::regex img("<img class=\"map\" alt=\"([^\"]*)\"[^>]*src=\"data:image/png;base64,([A-Za-z0-9+/=]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), img); it != std::sregex_iterator(); ++it)
    out.push_back({(*it)[1].str(), decode_image(unbase64((*it)[2].str()), (*it)[1].str(), "image/png")});
  return out;
}

// The page fetches nothing: no http(s) URL anywhere, and every src= is a data: URI.
void expect_offline(const std::string& html) {
  EXPECT_EQ(html.find("http://"), std::string::npos);
  EXPECT_EQ(html.find("https://"), std::string::npos);
  for (size_t p = html.find("src=\""); p != std::string::npos; p = html.find("src=\"", p + 1))
    EXPECT_EQ(html.compare(p + 5, 5, "data:"), 0) << html.substr(p, 60);
}

// The rays column of the table row of `map`.
std::string table_rays(const std::string& html, const std::string& map) {
  std::smatch m;
  const std::regex row("<tr data-map=\"" + map + "\">.*?<td class=\"rays\">([0-9]+)</td>");
  return std::regex_search(html, m, row) ? m[1].str() : "";
}

const fs::path kLow = test::data_dir() / "golden" / "bunny_low.obj";
const fs::path kHigh = test::data_dir() / "meshes" / "stanford-bunny.obj";

TEST(HtmlReport, EmbedsEveryMapWithTheReportsRaysAndFetchesNothing) {
  const fs::path dir = test::temp_dir("html_bake");
  auto r = test::run_kiln("bake --low " + test::shell_quote(kLow) + " --high " + test::shell_quote(kHigh) +
                          " --maps normal,ao,coverage,miss --size 64 --target-error 0.05 --max-samples 128 "
                          "--error-map --extrusion 0.005 --max-distance 0.01 --out " + test::shell_quote(dir / "maps") +
                          " --report " + test::shell_quote(dir / "report.json") + " --html " +
                          test::shell_quote(dir / "report.html"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("report.html (the HTML report)"), std::string::npos) << r.out;
  const std::string html = text_of(dir / "report.html");
  const nlohmann::json report = nlohmann::json::parse(text_of(dir / "report.json"));

  std::vector<MapImage> images = map_images(html);
  std::vector<std::string> names;
  for (const MapImage& m : images) {
    names.push_back(m.name);
    EXPECT_EQ(m.image.width, 64) << m.name;
    EXPECT_EQ(m.image.height, 64) << m.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"normal", "ao", "coverage", "miss", "ao-error"}));
  for (const auto& m : report["maps"]) {
    EXPECT_EQ(table_rays(html, m["name"].get<std::string>()), std::to_string(m["rays"].get<size_t>())) << m["name"];
  }
  // ao's overlays: coverage, misses, its error map, chart outlines; the links to the full files.
  for (const char* kind : {"ov-coverage", "ov-misses", "ov-error", "ov-outlines"})
    EXPECT_NE(html.find(kind), std::string::npos) << kind;
  EXPECT_NE(html.find("href=\"maps/ao.png\""), std::string::npos);
  // The convergence plot: the pilot and the adaptive pass of ao, as in the JSON report.
  const auto& ao = report["maps"][1];
  ASSERT_EQ(ao["name"], "ao");
  ASSERT_EQ(ao["convergence"].size(), 2u);
  EXPECT_DOUBLE_EQ(ao["convergence"][0][0].get<double>(), 32.0);
  EXPECT_LT(ao["convergence"][1][1].get<double>(), ao["convergence"][0][1].get<double>());
  EXPECT_NE(html.find("<svg class=\"convergence\""), std::string::npos);
  // With the 3D view (three.js holds XML namespace URIs such as http://www.w3.org/1999/xhtml,
  // which are names, not fetches): every src= is a data: URI, nothing links or loads http(s).
  for (size_t p = html.find("src=\""); p != std::string::npos; p = html.find("src=\"", p + 1))
    EXPECT_EQ(html.compare(p + 5, 5, "data:"), 0) << html.substr(p, 60);
  for (const char* fetch : {"href=\"http", "url(http", "import(\"http", "from \"http", "fetch(\"http"})
    EXPECT_EQ(html.find(fetch), std::string::npos) << fetch;
  // The baked low is embedded as a .glb (base64 of its "glTF" magic) in the 3D view.
  if (viewer_available()) {
    EXPECT_NE(html.find("Z2xURg"), std::string::npos);
  }
}

TEST(HtmlReport, LargeMapsAreEmbeddedDownscaledWithALinkAndThePageIsOffline) {
  BakeSettings s;
  s.maps = parse_maps("normal-object,ao");
  s.width = s.height = 48;
  s.occlusion.samples = 8;
  GeometryBake b = bake_geometry_files(kLow, {}, {}, s);
  const fs::path dir = test::temp_dir("html_downscaled");
  OutputOptions out;
  out.dir = dir / "maps";
  std::vector<WrittenFile> files = write_outputs(b, out);
  HtmlOptions o;
  o.path = dir / "page.html";
  o.max_image_size = 20;  // 48 / 3 = 16
  o.viewer = false;
  const std::string html = html_report(b, files, o);
  std::vector<MapImage> images = map_images(html);
  ASSERT_EQ(images.size(), 2u);
  for (const MapImage& m : images) EXPECT_EQ(m.image.width, 16) << m.name;
  EXPECT_NE(html.find("shown at 16&times;16 (1/3)"), std::string::npos);
  EXPECT_NE(html.find("href=\"maps/normal-object.png\""), std::string::npos);
  expect_offline(html);
}

// Without the miss map, the misses overlay comes from the bake's own record of texels whose rays
// missed the high; a bake without a high has none to show.
TEST(HtmlReport, MissesAreShownWithoutTheMissMapWhenAHighWasTraced) {
  const fs::path dir = test::temp_dir("html_misses");
  auto with_high = test::run_kiln("bake --quiet --low " + test::shell_quote(kLow) + " --high " + test::shell_quote(kHigh) +
                                  " --maps normal --size 32 --out " + test::shell_quote(dir / "a") + " --html " +
                                  test::shell_quote(dir / "a.html"));
  ASSERT_EQ(with_high.exit_code, 0) << with_high.err;
  EXPECT_NE(text_of(dir / "a.html").find("ov-misses"), std::string::npos);
  auto low_only = test::run_kiln("bake --quiet --low " + test::shell_quote(kLow) + " --maps position --size 32 --out " +
                                 test::shell_quote(dir / "b") + " --html " + test::shell_quote(dir / "b.html"));
  ASSERT_EQ(low_only.exit_code, 0) << low_only.err;
  EXPECT_EQ(text_of(dir / "b.html").find("ov-misses"), std::string::npos);
}

TEST(HtmlReport, AFailedBakeWritesNoPage) {
  const fs::path dir = test::temp_dir("html_failed");
  auto r = test::run_kiln("bake --low " + test::shell_quote(kLow) + " --high " + test::shell_quote(dir / "missing.obj") +
                          " --maps normal --size 32 --out " + test::shell_quote(dir / "maps") + " --html " +
                          test::shell_quote(dir / "report.html") + " --quiet");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  for (const auto& e : fs::directory_iterator(dir)) ADD_FAILURE() << "left " << e.path();
  // A page that could not be written is refused before baking: no maps either.
  r = test::run_kiln("bake --low " + test::shell_quote(kLow) + " --maps ao --samples 4 --size 16 --out " +
                     test::shell_quote(dir / "maps") + " --html " + test::shell_quote(dir / "nowhere" / "r.html") +
                     " --quiet");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cannot write the HTML report"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "maps"));
}

TEST(HtmlReport, ParamPageShowsTheAtlasAndTheReportsUtilization) {
  const fs::path dir = test::temp_dir("html_param");
  auto r = test::run_kiln("param " + test::shell_quote(test::data_dir() / "meshes" / "suzanne.obj") + " -o " +
                          test::shell_quote(dir / "out.obj") + " --size 256 --report " + test::shell_quote(dir / "r.json") +
                          " --html " + test::shell_quote(dir / "p.html") + " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = text_of(dir / "p.html");
  const nlohmann::json report = nlohmann::json::parse(text_of(dir / "r.json"));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(html, m, std::regex("<td id=\"utilization\">([^<]+)</td>")));
  EXPECT_EQ(std::stod(m[1].str()), report["utilization"].get<double>());
  ASSERT_TRUE(std::regex_search(html, m, std::regex("<td id=\"flipped\">([^<]+)</td>")));
  EXPECT_EQ(m[1].str(), report["flipped"].dump());
  ASSERT_TRUE(std::regex_search(html, m, std::regex("<img class=\"atlas\" alt=\"atlas\" src=\"data:image/png;base64,([A-Za-z0-9+/=]+)\"")));
  const Image atlas = decode_image(unbase64(m[1].str()), "atlas", "image/png");
  EXPECT_EQ(atlas.width, 256);
  expect_offline(html);
}

TEST(HtmlReport, LightBakeShowsThePlanAndTheReportsRays) {
  const fs::path dir = test::temp_dir("html_light");
  auto r = test::run_kiln("bake --low " + test::shell_quote(kLow) + " --maps irradiance --env-color 1,1,1 --size 32 "
                          "--samples 32 --bounces 1 --out " + test::shell_quote(dir / "maps") + " --report " +
                          test::shell_quote(dir / "report.json") + " --html " + test::shell_quote(dir / "report.html") +
                          " --quiet");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = text_of(dir / "report.html");
  const nlohmann::json report = nlohmann::json::parse(text_of(dir / "report.json"));
  EXPECT_NE(html.find("<pre class=\"plan\">"), std::string::npos);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(html, m, std::regex("<td class=\"rays\">([0-9]+)</td>")));
  EXPECT_EQ(m[1].str(), std::to_string(report["rays"].get<size_t>()));
  std::vector<MapImage> images = map_images(html);
  ASSERT_EQ(images.size(), 1u);
  EXPECT_EQ(images[0].name, "irradiance");
  EXPECT_EQ(images[0].image.width, 32);
  // What accuracy costs: the error at 16 and 32 samples per texel, as the report says.
  ASSERT_EQ(report["convergence"].size(), 2u);
  EXPECT_NE(html.find("<svg class=\"convergence\""), std::string::npos);
  EXPECT_NE(html.find("irradiance (relative): 16 rays"), std::string::npos);
  EXPECT_NE(html.find("irradiance (relative): 32 rays"), std::string::npos);
}

}  // namespace
}  // namespace kiln
