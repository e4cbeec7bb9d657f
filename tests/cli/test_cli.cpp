// End-to-end: the kiln executable as users and scripts call it.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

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

TEST(Cli, HelpListsEveryBakeFlag) {
  test::Run r = test::run_kiln("bake --help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* flag : {"--low", "--maps", "--size", "--out", "--supersample", "--padding", "--format", "--uv-set"})
    EXPECT_NE(r.out.find(flag), std::string::npos) << flag;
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

TEST(Cli, FormatOverridesExtension) {
  fs::path out = test::temp_dir("cli-format");
  test::Run r = test::run_kiln("bake --low " + q(test::data_dir() / "meshes" / "spot.obj") +
                               " --maps coverage --size 32 --format tif --out " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "coverage.tif"));
}

TEST(Cli, ParamThenBakeGivesUvsToBunny) {
  fs::path dir = test::temp_dir("cli-param");
  test::Run p = test::run_kiln("param " + q(test::data_dir() / "meshes" / "stanford-bunny.obj") + " -o " +
                               q(dir / "bunny.obj") + " --method spherical");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  test::Run b = test::run_kiln("bake --low " + q(dir / "bunny.obj") + " --maps position --size 64 --out " + q(dir / "maps"));
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_TRUE(fs::exists(dir / "maps" / "position.exr"));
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
  auto before = fs::file_size(dir / "coverage.exr");
  test::write_file(dir / "bad.obj", "v 0 0 0\nf 1 2 3\n");
  EXPECT_EQ(test::run_kiln("bake --low " + q(dir / "bad.obj") + " --maps coverage --size 16 --out " + q(dir)).exit_code, 1);
  EXPECT_EQ(fs::file_size(dir / "coverage.exr"), before);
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
