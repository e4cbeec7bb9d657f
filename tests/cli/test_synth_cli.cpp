// kiln synth through the command line: a seed reproduces a file byte for byte, the file carries
// what the generator decided, the exemplar is read as its file says, and bad flags are refused
// without writing anything.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <iterator>

#include "kiln/raster/image.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

std::string q(const fs::path& p) { return test::shell_quote(p); }

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

TEST(SynthCli, ASeedReproducesTheFileAndAnotherSeedChangesIt) {
  const fs::path dir = test::temp_dir("synth_seed");
  for (const char* g : {"perlin", "fourier", "reaction-diffusion"}) {
    SCOPED_TRACE(g);
    const std::string base = std::string("synth ") + g + " --size 48 --quiet";
    const std::string extra = std::string(g) == "reaction-diffusion" ? " --steps 800" : "";
    test::Run r = test::run_kiln(base + extra + " --seed 3 -o " + q(dir / "a.png"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = test::run_kiln(base + extra + " --seed 3 --threads 1 -o " + q(dir / "b.png"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = test::run_kiln(base + extra + " --seed 4 -o " + q(dir / "c.png"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(bytes_of(dir / "a.png"), bytes_of(dir / "b.png"));
    EXPECT_NE(bytes_of(dir / "a.png"), bytes_of(dir / "c.png"));
    const Image im = read_image(dir / "a.png");
    EXPECT_EQ(im.width, 48);
    EXPECT_EQ(im.channels, 1);
  }
}

TEST(SynthCli, TheFileAndTheJsonCarryWhatTheGeneratorDecided) {
  const fs::path dir = test::temp_dir("synth_meta");
  test::Run r = test::run_kiln("synth reaction-diffusion --size 32 --steps 100 --json -o " + q(dir / "rd.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["generator"], "reaction-diffusion");
  EXPECT_EQ(j["metadata"]["steps"], "100");
  ASSERT_TRUE(j["metadata"].contains("time_step"));
  // PNG tEXt chunks hold them uncompressed: key, NUL, value.
  const std::string png = bytes_of(dir / "rd.png");
  EXPECT_NE(png.find(std::string("kiln:time_step") + '\0' + j["metadata"]["time_step"].get<std::string>()),
            std::string::npos);
  EXPECT_NE(png.find(std::string("kiln:stability_bound") + '\0'), std::string::npos);
}

TEST(SynthCli, ExemplarKeepsTheExemplarsChannelsAndColourSpace) {
  const fs::path dir = test::temp_dir("synth_exemplar");
  const fs::path rock = test::data_dir() / "blender" / "rock_albedo.png";
  test::Run r = test::run_kiln("synth exemplar --exemplar " + q(rock) + " --size 64 --bits 8 --quiet -o " + q(dir / "e.png"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Image e = read_image(dir / "e.png"), src = read_image(rock);
  EXPECT_EQ(e.channels, src.channels);
  EXPECT_EQ(e.color_space, src.color_space);
  EXPECT_EQ(e.width, 64);
}

TEST(SynthCli, BadFlagsAreRefusedAndWriteNothing) {
  const fs::path dir = test::temp_dir("synth_bad");
  const fs::path out = dir / "x.png";
  struct Case {
    std::string args;
    int code;
    std::string says;
  } cases[] = {
      {"synth perlin --beta 2", 2, "--beta"},
      {"synth fourier --octaves 3", 2, "--octaves"},
      {"synth exemplar", 2, "--exemplar"},
      {"synth exemplar --exemplar " + q(dir / "missing.png"), 1, "missing.png"},
      {"synth perlin --size 0", 2, "--size"},
      {"synth marble", 2, "generator"},
      {"synth perlin --bits 12", 2, "--bits"},
  };
  for (const Case& c : cases) {
    test::Run r = test::run_kiln(c.args + " -o " + q(out));
    EXPECT_EQ(r.exit_code, c.code) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

}  // namespace
}  // namespace kiln
