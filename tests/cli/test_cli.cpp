// End-to-end: the kiln executable as users and scripts call it.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "app.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) { return test::shell_quote(p); }

size_t count_files(const fs::path& dir) {
  if (!fs::exists(dir)) return 0;
  size_t n = 0;
  for (auto& e : fs::recursive_directory_iterator(dir)) n += e.is_regular_file();
  return n;
}

// Every flag of every command, as the parser knows them, has help text and is in its --help.
TEST(Cli, HelpListsEveryBakeFlag) {
  cli::App app = cli::make_app();
  size_t checked = 0;
  for (CLI::App* sub : app.parser->get_subcommands({})) {
    test::Run r = test::run_kiln(sub->get_name() + " --help");
    ASSERT_EQ(r.exit_code, 0) << sub->get_name();
    for (const CLI::Option* o : sub->get_options()) {
      const std::string name = o->get_name(false, true);  // "--maps" / "-o,--output" / "input"
      EXPECT_FALSE(o->get_description().empty()) << sub->get_name() << " " << name << " has no help text";
      const std::string shown = o->get_lnames().empty() ? o->get_name() : "--" + o->get_lnames().front();
      EXPECT_NE(r.out.find(shown), std::string::npos) << sub->get_name() << " --help lacks " << shown;
      ++checked;
    }
  }
  EXPECT_GT(checked, 60u);  // bake alone has about 45
}

TEST(Cli, BakesSpotIntoNamedFiles) {
  fs::path out = test::temp_dir("cli-spot");
  test::Run r = test::run_kiln("bake --low " + q(test::data_dir() / "meshes" / "spot.obj") +
                               " --maps position,normal-object,coverage --size 128 --out " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* f : {"position.exr", "normal-object.png", "coverage.exr"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  EXPECT_EQ(count_files(out), 3u);  // no temporary left behind
  Image cov = read_image(out / "coverage.exr");
  EXPECT_EQ(cov.width, 128);
  double covered = 0;
  for (float v : cov.pixels) covered += v;
  EXPECT_GT(covered, 0.2 * 128 * 128);  // Spot's atlas fills a good part of the square
}

// --format tif writes a TIFF that holds the same values as the default EXR.
TEST(Cli, FormatOverridesExtension) {
  fs::path out = test::temp_dir("cli-format");
  const std::string low = " --low " + q(test::data_dir() / "meshes" / "spot.obj") + " --maps coverage,position --size 32";
  test::Run r = test::run_kiln("bake" + low + " --format tif --out " + q(out / "tif"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(test::run_kiln("bake" + low + " --out " + q(out / "exr")).exit_code, 0);
  EXPECT_EQ(count_files(out / "tif"), 2u);
  for (const char* map : {"coverage", "position"}) {
    std::ifstream f(out / "tif" / (std::string(map) + ".tif"), std::ios::binary);
    char magic[4] = {};
    f.read(magic, 4);
    EXPECT_TRUE((magic[0] == 'I' && magic[1] == 'I' && magic[2] == 42) || (magic[0] == 'M' && magic[1] == 'M'))
        << map << ".tif is not a TIFF";
    Image tif = read_image(out / "tif" / (std::string(map) + ".tif"));
    Image exr = read_image(out / "exr" / (std::string(map) + ".exr"));
    ASSERT_EQ(tif.pixels.size(), exr.pixels.size()) << map;
    EXPECT_TRUE(tif.pixels == exr.pixels) << map << ": the float maps differ between TIFF and EXR";
  }
}

// Spherical UVs, then a position bake into them: every covered texel's position projects back
// onto the texel's own u (s = atan2(y, x) / 2pi + 1/2 about the bounding-box center).
TEST(Cli, ParamThenBakeGivesUvsToBunny) {
  fs::path dir = test::temp_dir("cli-param");
  test::Run p = test::run_kiln("param " + q(test::data_dir() / "meshes" / "stanford-bunny.obj") + " -o " +
                               q(dir / "bunny.obj") + " --method spherical");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const int N = 64;
  test::Run b = test::run_kiln("bake --low " + q(dir / "bunny.obj") + " --maps position,coverage --padding 0 --size " +
                               std::to_string(N) + " --out " + q(dir / "maps"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  Bounds3 box = load_mesh(dir / "bunny.obj").bounds();
  Vec3 c = (box.lo + box.hi) * 0.5;
  Image pos = read_image(dir / "maps" / "position.exr"), cov = read_image(dir / "maps" / "coverage.exr");
  size_t texels = 0, off = 0;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) {
      if (cov.at(x, y)[0] < 1) continue;  // whole texels only: a partly covered one averages its triangles
      const float* v = pos.at(x, y);
      double s = std::atan2(v[1] - c.y, v[0] - c.x) / (2 * M_PI) + 0.5;
      double u = (x + 0.5) / N;
      double d = std::abs(s - u);
      d = std::min(d, 1 - d);  // the seam
      ++texels;
      off += d > 1.0 / N;  // more than a texel away
    }
  EXPECT_GT(texels, size_t(N * N / 4));
  EXPECT_LT(double(off), 0.01 * texels) << off << " of " << texels << " texels hold a position of another longitude";
}

TEST(Cli, InfoJsonHasCounts) {
  test::Run r = test::run_kiln("info --json " + q(test::data_dir() / "meshes" / "woody.obj"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"vertices\": 694"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"triangles\": 1267"), std::string::npos) << r.out;
}

struct BadInput {
  const char* name;
  const char* file;
  const char* text;  // nullptr: do not create
};

class CliBadInput : public testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, FailsWithOneLineNamingTheFileAndWritesNothing) {
  const BadInput& c = GetParam();
  fs::path dir = test::temp_dir(std::string("bad-") + c.name);
  fs::path mesh = dir / c.file;
  if (c.text) test::write_file(mesh, c.text);
  if (std::string(c.name) == "directory") fs::create_directories(mesh);
  fs::path out = dir / "out";
  test::Run r = test::run_kiln("bake --low " + q(mesh) + " --maps position --size 16 --out " + q(out));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(mesh.filename().string()), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_EQ(count_files(out), 0u);
}

INSTANTIATE_TEST_SUITE_P(
    Files, CliBadInput,
    testing::Values(
        BadInput{"empty", "empty.obj", ""}, BadInput{"truncated", "truncated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/"},
        BadInput{"nan", "nan.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"},
        BadInput{"range", "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"},
        BadInput{"missing", "missing.obj", nullptr}, BadInput{"directory", "dir.obj", nullptr},
        BadInput{"gltf-short-buffer", "short.gltf",
                 R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":36,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAA"}],
                    "bufferViews":[{"buffer":0,"byteLength":36}],
                    "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}],
                    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}],"scene":0})"}),
    [](const testing::TestParamInfo<BadInput>& i) {
      std::string n = i.param.name;
      std::replace(n.begin(), n.end(), '-', '_');
      return n;
    });

TEST(Cli, UsageErrorsExitTwo) {
  fs::path spot = test::data_dir() / "meshes" / "spot.obj";
  fs::path out = test::temp_dir("usage");
  for (std::string args : {"bake --low " + q(spot) + " --maps nosuchmap --out " + q(out),
                           "bake --low " + q(spot) + " --maps position --size 0 --out " + q(out),
                           "bake --low " + q(spot) + " --maps position --size 8 --padding 9 --out " + q(out),
                           "bake --low " + q(spot) + " --maps position --supersample -1 --out " + q(out),
                           "bake --low " + q(spot) + " --maps ao --target-error 0.02 --target-rmse 0.01 --out " + q(out),
                           "bake --low " + q(spot) + " --maps ao --target-rmse -1 --out " + q(out),
                           std::string("frobnicate"), std::string("param in.obj -o x.obj --axis 1,2")}) {
    test::Run r = test::run_kiln(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty());
  }
  EXPECT_EQ(count_files(out), 0u);
}

std::string bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(Cli, ImagesAreByteIdenticalForOneAndTwoThreadsAndAcrossRuns) {
  fs::path dir = test::temp_dir("threads");
  fs::path spot = test::data_dir() / "meshes" / "spot.obj";
  std::string maps = " --maps position,normal-object,coverage --size 128 --supersample 4 --out ";
  ASSERT_EQ(test::run_kiln("bake --threads 1 --low " + q(spot) + maps + q(dir / "t1")).exit_code, 0);
  ASSERT_EQ(test::run_kiln("bake --threads 2 --low " + q(spot) + maps + q(dir / "t2")).exit_code, 0);
  ASSERT_EQ(test::run_kiln("bake --threads 2 --low " + q(spot) + maps + q(dir / "t2b")).exit_code, 0);
  for (const char* f : {"position.exr", "normal-object.png", "coverage.exr"}) {
    EXPECT_EQ(bytes(dir / "t1" / f), bytes(dir / "t2" / f)) << f;
    EXPECT_EQ(bytes(dir / "t2" / f), bytes(dir / "t2b" / f)) << f;
  }
}

TEST(Cli, FailedRunKeepsTheGoodFile) {
  fs::path dir = test::temp_dir("keep");
  fs::path spot = test::data_dir() / "meshes" / "spot.obj";
  ASSERT_EQ(test::run_kiln("bake --low " + q(spot) + " --maps coverage --size 16 --out " + q(dir)).exit_code, 0);
  auto read_bytes = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  const std::string before = read_bytes(dir / "coverage.exr");
  ASSERT_FALSE(before.empty());
  test::write_file(dir / "bad.obj", "v 0 0 0\nf 1 2 3\n");
  EXPECT_EQ(test::run_kiln("bake --low " + q(dir / "bad.obj") + " --maps coverage --size 16 --out " + q(dir)).exit_code, 1);
  EXPECT_TRUE(read_bytes(dir / "coverage.exr") == before) << "the good file changed";
  EXPECT_EQ(count_files(dir), 2u);  // coverage.exr and bad.obj: no temporary left
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

TEST(Cli, RequestTooLargeForTheMachineIsRefusedWithTheEstimate) {
  // 16384^2 texels x 256 samples x 16 bytes = 1 TiB: refused before any allocation.
  fs::path out = test::temp_dir("too-large");
  test::Run r = test::run_kiln("bake --low " + test::shell_quote(test::data_dir() / "meshes" / "spot.obj") +
                               " --maps position --size 16384 --supersample 256 --out " + test::shell_quote(out));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("GiB"), std::string::npos) << r.err;
  EXPECT_EQ(count_files(out), 0u);
}

}  // namespace
}  // namespace kiln

namespace kiln {
namespace {

// --quiet is the Unix convention: a successful run prints nothing at all.
TEST(Cli, QuietPrintsNothingOnSuccess) {
  fs::path dir = test::temp_dir("cli-quiet");
  const fs::path low = test::data_dir() / "golden" / "bunny_low.obj", high = test::data_dir() / "meshes" / "stanford-bunny.obj";
  for (const std::string& args :
       {"bake --low " + q(low) + " --high " + q(high) + " --maps normal,ao --samples 4 --size 32 --report " +
            q(dir / "r.json") + " --out " + q(dir / "geo"),
        "bake --low " + q(low) + " --env-color 1,1,1 --maps irradiance --samples 4 --size 16 --out " + q(dir / "lit"),
        "param " + q(test::data_dir() / "meshes" / "suzanne.obj") + " -o " + q(dir / "s.obj") + " --size 256"}) {
    test::Run loud = test::run_kiln(args);
    ASSERT_EQ(loud.exit_code, 0) << args << ": " << loud.err;
    EXPECT_FALSE(loud.out.empty()) << args;  // the default prints its summary
    test::Run quiet = test::run_kiln(args + " --quiet");
    ASSERT_EQ(quiet.exit_code, 0) << args << ": " << quiet.err;
    EXPECT_EQ(quiet.out, "") << args;
    // stderr keeps the warnings (the bunny pair has no _low/_high names to match), nothing else.
    std::istringstream err(quiet.err);
    for (std::string line; std::getline(err, line);) EXPECT_EQ(line.rfind("kiln: warning: ", 0), 0u) << line;
  }
  // Failures still say why.
  test::Run bad = test::run_kiln("bake --low " + q(dir / "missing.obj") + " --maps position --out " + q(dir / "x") + " --quiet");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("missing.obj"), std::string::npos) << bad.err;
}

// Maps read off the primary rays' hits show those rays and their time, marked as shared.
TEST(Cli, HitPointMapsShowTheSharedPrimaryRays) {
  fs::path dir = test::temp_dir("cli-shared");
  test::Run r = test::run_kiln("bake --low " + q(test::data_dir() / "golden" / "bunny_low.obj") + " --high " +
                               q(test::data_dir() / "meshes" / "stanford-bunny.obj") +
                               " --maps position,normal-object,curvature,ao --samples 4 --size 32 --report " +
                               q(dir / "r.json") + " --out " + q(dir / "maps"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::ifstream f(dir / "r.json");
  nlohmann::json j = nlohmann::json::parse(f);
  const size_t primary = j["primary_rays"]["rays"].get<size_t>();
  ASSERT_GT(primary, 0u);
  for (const auto& m : j["maps"]) {
    if (m["name"] == "ao") {
      EXPECT_FALSE(m.contains("shared_with"));  // its own hemisphere rays
      EXPECT_GT(m["rays"].get<size_t>(), primary);
      continue;
    }
    EXPECT_EQ(m["shared_with"], "primary rays") << m["name"];
    EXPECT_EQ(m["rays"].get<size_t>(), primary) << m["name"];
    EXPECT_GT(m["seconds"].get<double>(), 0.0) << m["name"];
  }
  EXPECT_NE(r.out.find("* the primary rays"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace kiln
