// `kiln compare` and `kiln test` as users and CI call them: exit codes, --json, heat maps, a
// user's case file blessed then passing, an edited mesh failing with the case, the map and the
// figure named, and the JUnit report.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) { return test::shell_quote(p); }

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// A height field z(x, y) over the unit square in n x n cells, UV = (x, y).
std::string grid_obj(int n, double bump) {
  std::string s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double x = double(i) / n, y = double(j) / n;
      double z = bump * std::sin(3 * x) * std::cos(2 * y);
      s += "v " + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) + "\n";
      s += "vt " + std::to_string(0.05 + 0.9 * x) + " " + std::to_string(0.05 + 0.9 * y) + "\n";
    }
  auto id = [&](int i, int j) { return std::to_string(j * (n + 1) + i + 1); };
  auto c = [&](int i, int j) { return id(i, j) + "/" + id(i, j); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s += "f " + c(i, j) + " " + c(i + 1, j) + " " + c(i + 1, j + 1) + "\n";
      s += "f " + c(i, j) + " " + c(i + 1, j + 1) + " " + c(i, j + 1) + "\n";
    }
  return s;
}

// A minimal well-formedness check: every tag closes in order, attributes are quoted, entities
// are the five XML ones. Returns "" or what is wrong.
std::string xml_problem(const std::string& x) {
  std::vector<std::string> open;
  size_t i = 0;
  if (x.rfind("<?xml", 0) == 0) i = x.find("?>") + 2;
  static const std::regex tag(R"(^<(/?)([A-Za-z_][\w.-]*)((?:\s+[A-Za-z_][\w.-]*="[^"<]*")*)\s*(/?)>)");
  while (i < x.size()) {
    if (x[i] == '<') {
      std::smatch m;
      std::string rest = x.substr(i, 4096);
      if (!std::regex_search(rest, m, tag)) return "bad tag at " + std::to_string(i) + ": " + rest.substr(0, 60);
      if (m[1].length()) {
        if (open.empty() || open.back() != m[2]) return "unbalanced </" + m[2].str() + ">";
        open.pop_back();
      } else if (!m[4].length()) {
        open.push_back(m[2]);
      }
      i += m[0].length();
    } else if (x[i] == '&') {
      static const std::regex ent(R"(^&(amp|lt|gt|quot|apos);)");
      std::smatch m;
      std::string rest = x.substr(i, 8);
      if (!std::regex_search(rest, m, ent)) return "bad entity at " + std::to_string(i);
      i += m[0].length();
    } else {
      ++i;
    }
  }
  return open.empty() ? "" : "unclosed <" + open.back() + ">";
}

size_t occurrences(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(CompareCli, ExitCodesJsonAndHeatMap) {
  fs::path dir = test::temp_dir("compare_cli");
  Image a(16, 16, 1, 0.5f), b = a;
  b.at(3, 4)[0] = 0.6f;
  b.at(10, 11)[0] = 0.52f;
  fs::create_directories(dir / "a");
  fs::create_directories(dir / "b");
  write_image(a, dir / "a" / "ao.exr");
  write_image(b, dir / "b" / "ao.exr");
  write_image(Image(16, 8, 1, 0.5f), dir / "small.exr");
  const std::string ab = q(dir / "a" / "ao.exr") + " " + q(dir / "b" / "ao.exr");

  test::Run same = test::run_kiln("compare " + ab + " --tolerance 0.2");
  EXPECT_EQ(same.exit_code, 0) << same.err;
  EXPECT_NE(same.out.find("within tolerance"), std::string::npos) << same.out;

  test::Run differ = test::run_kiln("compare " + ab + " --tolerance 0.05 --json --heatmap " + q(dir / "heat.png"));
  EXPECT_EQ(differ.exit_code, 1) << differ.err;
  auto j = nlohmann::json::parse(differ.out);
  EXPECT_EQ(j["measure"], "data");
  EXPECT_EQ(j["count"], 256);
  EXPECT_EQ(j["over"], 1);
  EXPECT_NEAR(j["max"].get<double>(), 0.1, 1e-6);
  EXPECT_NEAR(j["mean"].get<double>(), 0.12 / 256, 1e-6);
  EXPECT_TRUE(fs::exists(dir / "heat.png"));
  EXPECT_TRUE(fs::exists(dir / "heat.json"));

  test::Run allowed = test::run_kiln("compare " + ab + " --tolerance 0.05 --max-over 1");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.out << allowed.err;

  // A coverage map beside A masks the comparison.
  Image cov(16, 16, 1, 0.0f);
  cov.at(10, 11)[0] = 1;
  write_image(cov, dir / "a" / "coverage.exr");
  test::Run masked = test::run_kiln("compare " + ab + " --tolerance 0.05 --json");
  EXPECT_EQ(masked.exit_code, 0) << masked.out << masked.err;
  EXPECT_EQ(nlohmann::json::parse(masked.out)["count"], 1);

  test::Run sizes = test::run_kiln("compare " + q(dir / "a" / "ao.exr") + " " + q(dir / "small.exr"));
  EXPECT_EQ(sizes.exit_code, 1);
  EXPECT_NE(sizes.err.find("ao.exr"), std::string::npos) << sizes.err;
  EXPECT_NE(sizes.err.find("small.exr"), std::string::npos) << sizes.err;
  EXPECT_EQ(occurrences(sizes.err, "\n"), 1u) << sizes.err;

  test::Run missing = test::run_kiln("compare " + q(dir / "a" / "ao.exr") + " " + q(dir / "nope.png"));
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("nope.png"), std::string::npos) << missing.err;
  EXPECT_EQ(occurrences(missing.err, "\n"), 1u) << missing.err;

  EXPECT_EQ(test::run_kiln("compare " + ab + " --as angle").exit_code, 2);
}

TEST(KilnTest, BlessPassThenAnEditedMeshFailsWithHeatMapAndJUnit) {
  fs::path dir = test::temp_dir("kiln_test_cli");
  test::write_file(dir / "meshes" / "flat.obj", grid_obj(6, 0.1));
  test::write_file(dir / "meshes" / "bumpy.obj", grid_obj(6, 0.2));
  test::write_file(dir / "cases.json", R"({"cases": [
    {"name": "flat", "command": "bake --low meshes/flat.obj --maps normal-object,position,coverage --size 32",
     "maps": {"normal-object": {"tolerance": 0.01}, "position": {"as": "data", "tolerance": 1e-5}, "coverage": {}}},
    {"name": "bumpy", "command": "bake --low 'meshes/bumpy.obj' --maps normal-object --size 32",
     "maps": {"normal-object": {"as": "normal-object", "tolerance": 0.5, "max_over": 0}}},
    {"name": "atlas", "command": "param meshes/flat.obj -o {out}/flat.obj --size 64 --preview {out}/atlas.png",
     "maps": {"atlas.png": {"as": "id"}}}
  ]})");
  const std::string cases = q(dir / "cases.json");
  const std::string out = " --out " + q(dir / "failures");

  test::Run first = test::run_kiln("test " + cases + out);
  EXPECT_EQ(first.exit_code, 1) << first.out << first.err;
  EXPECT_NE(first.out.find("MISSING flat"), std::string::npos) << first.out;

  test::Run bless = test::run_kiln("test " + cases + " --bless --jobs 2" + out);
  ASSERT_EQ(bless.exit_code, 0) << bless.out << bless.err;
  EXPECT_NE(bless.out.find("blessed bumpy"), std::string::npos) << bless.out;
  EXPECT_TRUE(fs::exists(dir / "references" / "flat" / "normal-object.png"));
  EXPECT_TRUE(fs::exists(dir / "references" / "flat" / "coverage.exr"));
  EXPECT_TRUE(fs::exists(dir / "references" / "bumpy" / "normal-object.png"));
  EXPECT_TRUE(fs::exists(dir / "references" / "atlas" / "atlas.png"));
  EXPECT_FALSE(fs::exists(dir / "references" / "atlas" / "flat.obj"));  // only the maps

  test::Run pass = test::run_kiln("test " + cases + " --jobs 2 --junit " + q(dir / "pass.xml") + out);
  EXPECT_EQ(pass.exit_code, 0) << pass.out << pass.err;
  EXPECT_NE(pass.out.find("pass    flat"), std::string::npos) << pass.out;
  EXPECT_NE(pass.out.find("3 passed, 0 failed"), std::string::npos) << pass.out;
  EXPECT_EQ(occurrences(slurp(dir / "pass.xml"), "<failure"), 0u);
  test::Run quiet = test::run_kiln("test " + cases + " --quiet" + out);
  EXPECT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.out, "");  // --quiet: only what did not pass

  // The user edits the mesh: the bumpy case fails, naming the case, the map and the figure.
  test::write_file(dir / "meshes" / "bumpy.obj", grid_obj(6, 0.25));
  test::Run fail = test::run_kiln("test " + cases + " --junit " + q(dir / "report.xml") + out);
  EXPECT_EQ(fail.exit_code, 1) << fail.out << fail.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(fail.out, m, std::regex(R"(FAIL +bumpy +normal-object: (\d+) texels? over 0\.5° .*max ([0-9.]+)°)")))
      << fail.out;
  EXPECT_GT(std::stoi(m[1]), 0);
  EXPECT_GT(std::stod(m[2]), 0.5);
  EXPECT_NE(fail.out.find("pass    flat"), std::string::npos) << fail.out;
  EXPECT_TRUE(fs::exists(dir / "failures" / "bumpy" / "normal-object.heat.png"));
  EXPECT_TRUE(fs::exists(dir / "failures" / "bumpy" / "normal-object.heat.json"));
  EXPECT_TRUE(fs::exists(dir / "failures" / "bumpy" / "normal-object.png"));
  EXPECT_FALSE(fs::exists(dir / "failures" / "flat"));
  test::Run quiet_fail = test::run_kiln("test " + cases + " --quiet" + out);
  EXPECT_EQ(quiet_fail.exit_code, 1);
  EXPECT_EQ(quiet_fail.out.find("flat"), std::string::npos) << quiet_fail.out;
  EXPECT_NE(quiet_fail.out.find("FAIL    bumpy"), std::string::npos) << quiet_fail.out;
  const std::string xml = slurp(dir / "report.xml");
  EXPECT_EQ(xml_problem(xml), "") << xml;
  EXPECT_EQ(occurrences(xml, "<failure"), 1u) << xml;
  EXPECT_EQ(occurrences(xml, "<testcase "), 5u) << xml;  // one per case and map
  EXPECT_NE(xml.find("classname=\"bumpy\" name=\"normal-object\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("failures=\"1\""), std::string::npos) << xml;

  // --bless takes the edit and says what moved.
  test::Run rebless = test::run_kiln("test " + cases + " --bless" + out);
  EXPECT_EQ(rebless.exit_code, 0) << rebless.out << rebless.err;
  EXPECT_NE(rebless.out.find("normal-object moved: max"), std::string::npos) << rebless.out;
  EXPECT_NE(rebless.out.find("blessed flat  normal-object unchanged"), std::string::npos) << rebless.out;
  EXPECT_EQ(test::run_kiln("test " + cases + out).exit_code, 0);
}

TEST(KilnTest, AFailingCommandOrABadCaseFileIsAnError) {
  fs::path dir = test::temp_dir("kiln_test_errors");
  test::write_file(dir / "cases.json", R"({"cases": [
    {"name": "broken", "command": "bake --low meshes/none.obj --maps ao --size 16", "maps": {"ao": {}}},
    {"name": "outflag", "command": "bake --low x.obj --maps ao --out here", "maps": {"ao": {}}}]})");
  test::Run r = test::run_kiln("test " + q(dir / "cases.json") + " --junit " + q(dir / "r.xml") + " --out " +
                               q(dir / "f"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("ERROR   broken  command failed (exit 1): kiln: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("none.obj"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ERROR   outflag"), std::string::npos) << r.out;
  const std::string xml = slurp(dir / "r.xml");
  EXPECT_EQ(xml_problem(xml), "") << xml;
  EXPECT_EQ(occurrences(xml, "<error "), 2u) << xml;
  EXPECT_FALSE(fs::exists(dir / "references"));

  test::write_file(dir / "bad.json", R"({"cases": [{"name": "x"}]})");
  test::Run bad = test::run_kiln("test " + q(dir / "bad.json"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("bad.json: case 'x'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace kiln
