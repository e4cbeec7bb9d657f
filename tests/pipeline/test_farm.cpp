// kiln batch and kiln submit without Slurm: jobs-file parsing, the files a command reads and
// writes, stamps (skipping what is done, redoing what changed or failed) and the sbatch
// scripts. The real Slurm runs are tests/slurm/farm_test.sh (ctest -L slurm).
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>

#include "kiln/mesh/error.h"
#include "kiln/pipeline/farm.h"
#include "kiln/pipeline/slurm.h"
#include "test_support.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;
using Words = std::vector<std::string>;

TEST(JobLines, CommentsAndBlankLinesAreSkippedAndLinesKeepTheirNumbers) {
  auto lines = parse_job_lines("# header\n\nbake --low a.obj --out A\n   # indented comment\n"
                               "kiln info 'my mesh.obj' --json\r\n\t\nmip \"x \\\"y\\\".png\" b\\ c.png\n",
                               "jobs.txt");
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[0].index, 0u);
  EXPECT_EQ(lines[0].line, 3u);
  EXPECT_EQ(lines[0].args, (Words{"bake", "--low", "a.obj", "--out", "A"}));
  EXPECT_EQ(lines[1].index, 1u);
  EXPECT_EQ(lines[1].line, 5u);
  EXPECT_EQ(lines[1].args, (Words{"info", "my mesh.obj", "--json"}));  // leading kiln dropped, \r stripped
  EXPECT_EQ(lines[2].line, 7u);
  EXPECT_EQ(lines[2].args, (Words{"mip", "x \"y\".png", "b c.png"}));
}

TEST(JobLines, AnUnterminatedQuoteNamesTheFileAndLine) {
  try {
    parse_job_lines("info a.obj\n\ninfo 'b.obj\n", "jobs.txt");
    FAIL() << "accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("jobs.txt:3:"), std::string::npos) << e.what();
  }
  EXPECT_THROW(parse_job_lines("kiln\n", "j"), Error);
  fs::path empty = test::write_file(test::temp_dir("farm_empty") / "jobs", "# nothing\n\n");
  EXPECT_THROW(load_job_file(empty), Error);
  EXPECT_THROW(load_job_file(test::temp_dir("farm_none") / "absent.jobs"), Error);
}

TEST(CommandFiles, BakeReadsItsMeshesAndWritesItsOutputs) {
  CommandFiles f = command_files({"bake", "--low", "l.obj", "--high=h.obj", "--maps", "ao", "--pair", "a=b",
                                  "--cage", "c.obj", "--out", "D", "--report", "r.json", "--quiet", "--out-gltf", "g.glb"});
  EXPECT_EQ(f.inputs, (std::vector<fs::path>{"l.obj", "h.obj", "a", "b", "c.obj"}));
  EXPECT_EQ(f.outputs, (std::vector<fs::path>{"D", "r.json", "g.glb"}));
  CommandFiles light = command_files({"bake", "--scene", "s.gltf", "--env", "e.hdr", "--out", "L"});
  EXPECT_EQ(light.inputs, (std::vector<fs::path>{"s.gltf", "e.hdr"}));
}

TEST(CommandFiles, ATileWritesItsOwnTwoFilesOnly) {
  CommandFiles f = command_files({"bake", "--low", "l.obj", "--out", "D", "--tile", "2/5"});
  EXPECT_EQ(f.outputs, (std::vector<fs::path>{"D/tiles/tile-2-of-5.bin", "D/tiles/tile-2-of-5.json"}));
  CommandFiles merge = command_files({"merge", "D"});
  EXPECT_EQ(merge.inputs, (std::vector<fs::path>{"D/tiles"}));
  EXPECT_EQ(merge.outputs, (std::vector<fs::path>{"D"}));
}

TEST(CommandFiles, PositionalFilesAfterSwitchesAreFiles) {
  CommandFiles mip = command_files({"mip", "--normal-map", "in.png", "out.png", "--mip-filter", "box"});
  EXPECT_EQ(mip.inputs, (std::vector<fs::path>{"in.png"}));
  EXPECT_EQ(mip.outputs, (std::vector<fs::path>{"out.png"}));
  CommandFiles param = command_files({"param", "--reparam", "a.obj", "b.obj", "-o", "out.obj", "--size", "512"});
  EXPECT_EQ(param.inputs, (std::vector<fs::path>{"a.obj", "b.obj"}));
  EXPECT_EQ(param.outputs, (std::vector<fs::path>{"out.obj"}));
}

TEST(FileHash, DiffersWhenOneByteDoes) {
  fs::path dir = test::temp_dir("farm_hash");
  std::string text(3000000, 'a');
  fs::path a = test::write_file(dir / "a", text);
  text[2999999] = 'b';
  fs::path b = test::write_file(dir / "b", text);
  fs::path c = test::write_file(dir / "c", std::string(3000000, 'a'));
  EXPECT_EQ(file_hash(a).size(), 32u);
  EXPECT_NE(file_hash(a), file_hash(b));
  EXPECT_EQ(file_hash(a), file_hash(c));
  EXPECT_THROW(file_hash(dir / "absent"), Error);
}

// A jobs file of small real bakes run by the kiln executable.
struct Batch {
  fs::path dir;
  JobFile jobs;
  BatchOptions options;
  explicit Batch(const std::string& name, const std::string& text) : dir(test::temp_dir(name)) {
    fs::copy_file(test::data_dir() / "meshes" / "spot.obj", dir / "spot.obj");
    jobs = load_job_file(test::write_file(dir / "assets.jobs", text));
    options.kiln = KILN_BINARY;
    options.count = 8;
  }
  std::vector<LineStatus> run() { return run_batch(jobs, options); }
};

const char* kTwoBakes =
    "bake --low spot.obj --maps position --size 16 --out a\n"
    "bake --low spot.obj --maps normal-object --size 16 --out b\n"
    "bake --low missing.obj --maps position --size 16 --out c\n";

TEST(Batch, RunsEachLineOnceAndSkipsItWhileItsStampHolds) {
  Batch b("farm_stamps", kTwoBakes);
  std::vector<LineStatus> first = b.run();
  ASSERT_EQ(first.size(), 3u);
  EXPECT_EQ(first[0].exit_code, 0);
  EXPECT_FALSE(first[0].skipped);
  ASSERT_TRUE(first[0].stamp);
  ASSERT_EQ(first[0].stamp->outputs.size(), 1u);
  EXPECT_EQ(first[0].stamp->outputs[0].path, "a/position.exr");
  EXPECT_EQ(first[0].stamp->outputs[0].hash, file_hash(b.dir / "a/position.exr"));
  // The failed line: exit 1, the bake's own message naming the file, no stamp.
  EXPECT_EQ(first[2].exit_code, 1);
  EXPECT_NE(first[2].message.find("missing.obj"), std::string::npos) << first[2].message;
  EXPECT_FALSE(first[2].stamp);
  std::optional<LineStatus> on_disk = read_status(status_file(b.jobs, 2));
  ASSERT_TRUE(on_disk);
  EXPECT_EQ(on_disk->exit_code, 1);
  EXPECT_EQ(on_disk->message, first[2].message);
  EXPECT_TRUE(fs::is_regular_file(log_file(b.jobs, 2)));

  // Rerun: the two done lines are skipped, the failed one runs again (and fails again).
  std::vector<LineStatus> second = b.run();
  EXPECT_TRUE(second[0].skipped);
  EXPECT_TRUE(second[1].skipped);
  EXPECT_FALSE(second[2].skipped);
  EXPECT_EQ(second[2].exit_code, 1);

  // The missing input appears: that line runs and succeeds; the others stay skipped.
  fs::copy_file(b.dir / "spot.obj", b.dir / "missing.obj");
  std::vector<LineStatus> third = b.run();
  EXPECT_TRUE(third[0].skipped && third[1].skipped);
  EXPECT_EQ(third[2].exit_code, 0);
  EXPECT_FALSE(third[2].skipped);
}

TEST(Batch, AChangedInputOrAMissingOutputRunsTheLineAgain) {
  Batch b("farm_changes", kTwoBakes);
  b.options.count = 2;
  b.run();
  // An input changed (one more comment line: the same mesh, other bytes): both lines read it.
  { std::ofstream(b.dir / "spot.obj", std::ios::app) << "# touched\n"; }
  auto after_input = b.run();
  EXPECT_FALSE(after_input[0].skipped);
  EXPECT_FALSE(after_input[1].skipped);
  // An output removed: that line alone.
  fs::remove(b.dir / "b/normal-object.png");
  auto after_output = b.run();
  EXPECT_TRUE(after_output[0].skipped);
  EXPECT_FALSE(after_output[1].skipped);
  EXPECT_TRUE(fs::is_regular_file(b.dir / "b/normal-object.png"));
  // An output altered by hand: redone.
  { std::ofstream(b.dir / "a/position.exr", std::ios::app) << "x"; }
  EXPECT_FALSE(b.run()[0].skipped);
  // --force runs everything.
  b.options.force = true;
  auto forced = b.run();
  EXPECT_FALSE(forced[0].skipped || forced[1].skipped);
}

TEST(Batch, ChangedArgumentsRunTheLineAgain) {
  Batch b("farm_args", "bake --low spot.obj --maps position --size 16 --out a\n");
  b.run();
  EXPECT_TRUE(b.run()[0].skipped);
  b.jobs = load_job_file(test::write_file(b.jobs.file, "bake --low spot.obj --maps position --size 24 --out a\n"));
  EXPECT_FALSE(b.run()[0].skipped);
}

TEST(Batch, IndexAndCountPickTheSlice) {
  Batch b("farm_slice", kTwoBakes);
  b.options.count = 2;
  b.options.index = 1;
  std::vector<LineStatus> s = b.run();
  ASSERT_EQ(s.size(), 1u);  // the last slice is short
  EXPECT_EQ(s[0].index, 2u);
  EXPECT_FALSE(fs::exists(status_file(b.jobs, 0)));
  b.options.index = 2;
  EXPECT_THROW(b.run(), Error);
}

TEST(Batch, TheIndexComesFromSlurmThenKubernetes) {
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("JOB_COMPLETION_INDEX");
  EXPECT_FALSE(array_index_from_environment());
  ::setenv("JOB_COMPLETION_INDEX", "7", 1);
  EXPECT_EQ(array_index_from_environment(), 7u);
  ::setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  EXPECT_EQ(array_index_from_environment(), 3u);
  ::setenv("SLURM_ARRAY_TASK_ID", "-1", 1);
  EXPECT_THROW(array_index_from_environment(), Error);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("JOB_COMPLETION_INDEX");
}

TEST(SlurmScripts, ATiledBakeIsAnArrayOfBatchLinesAndAMergeAfterIt) {
  SlurmSettings s;
  s.kiln = "/opt/kiln/bin/kiln";
  s.max_running = 2;
  s.partition = "bake";
  s.time = "1:00:00";
  const Words bake = {"--low", "my low.obj", "--maps", "normal,ao", "--size", "512", "--out", "out dir"};
  SlurmPlan p = plan_tiled_bake(bake, 4, s, "/work");
  EXPECT_EQ(p.dir, "/work/out dir/slurm");
  EXPECT_EQ(p.elements, 4u);
  EXPECT_NE(p.array_script.find("#SBATCH --array=0-3%2\n"), std::string::npos) << p.array_script;
  EXPECT_NE(p.array_script.find("#SBATCH --partition=bake\n"), std::string::npos);
  EXPECT_NE(p.array_script.find("#SBATCH --time=1:00:00\n"), std::string::npos);
  EXPECT_NE(p.array_script.find("#SBATCH --mem="), std::string::npos);
  EXPECT_NE(p.array_script.find("exec '/opt/kiln/bin/kiln' 'batch' '/work/out dir/slurm/tiles.jobs' '--dir' '/work'"),
            std::string::npos) << p.array_script;
  EXPECT_NE(p.merge_script.find("exec '/opt/kiln/bin/kiln' 'merge' '/work/out dir'"), std::string::npos) << p.merge_script;
  // The jobs file's lines are the bake with --tile I/4, words intact through its quoting.
  auto lines = parse_job_lines(p.jobs_text, "tiles.jobs");
  ASSERT_EQ(lines.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    Words expected = {"bake"};
    expected.insert(expected.end(), bake.begin(), bake.end());
    expected.insert(expected.end(), {"--tile", std::to_string(i) + "/4"});
    EXPECT_EQ(lines[i].args, expected);
  }
  EXPECT_EQ(sbatch_merge_command(p, "17"),
            (Words{"sbatch", "--parsable", "--dependency=afterok:17", "/work/out dir/slurm/merge.sbatch"}));
  EXPECT_THROW(plan_tiled_bake({"--low", "a.obj"}, 2, s, "/work"), Error);                          // no --out
  EXPECT_THROW(plan_tiled_bake({"--out", "D", "--tile", "0/2"}, 2, s, "/work"), Error);             // --tile given
  s.kiln = "kiln";
  EXPECT_THROW(plan_tiled_bake(bake, 2, s, "/work"), Error);  // not absolute
}

TEST(SlurmScripts, ABatchIsAnArrayOverItsSlices) {
  fs::path dir = test::temp_dir("farm_plan_batch");
  fs::path jobs = test::write_file(dir / "a.jobs", "info a.obj\ninfo b.obj\n# c\ninfo c.obj\ninfo d.obj\ninfo e.obj\n");
  SlurmSettings s;
  s.kiln = "/k";
  SlurmPlan p = plan_batch(jobs, 2, s);
  EXPECT_EQ(p.elements, 3u);  // ceil(5 / 2)
  EXPECT_TRUE(p.merge_script.empty());
  EXPECT_NE(p.array_script.find("#SBATCH --array=0-2\n"), std::string::npos) << p.array_script;
  EXPECT_EQ(p.array_script.find("--mem"), std::string::npos);  // none asked, none estimated
  EXPECT_NE(p.array_script.find("'--count' '2'"), std::string::npos);
  write_plan(p);
  EXPECT_TRUE(fs::is_regular_file(dir / "a.jobs.slurm" / "array.sbatch"));
}

TEST(SlurmScripts, ShellQuotingSurvivesAQuote) {
  EXPECT_EQ(shell_quote("it's"), "'it'\\''s'");
  EXPECT_EQ(shell_quote(""), "''");
}

TEST(SlurmScripts, ScontrolLinesAreParsedPerJob) {
  auto jobs = parse_scontrol_jobs(
      "JobId=12 ArrayJobId=10 ArrayTaskId=2 JobName=kiln-tiles JobState=FAILED Reason=NonZeroExitCode ExitCode=1:0\n"
      "JobId=13 JobName=kiln-merge JobState=PENDING Reason=DependencyNeverSatisfied Dependency=afterok:10_*(failed)\n");
  ASSERT_EQ(jobs.size(), 2u);
  EXPECT_EQ(jobs[0][4], (std::pair<std::string, std::string>{"JobState", "FAILED"}));
  EXPECT_EQ(jobs[1][3], (std::pair<std::string, std::string>{"Reason", "DependencyNeverSatisfied"}));
}

TEST(MemoryEstimate, ATileReservesItsShareOfTheTexels) {
  const Words bake = {"--low", "absent.obj", "--maps", "normal,ao", "--size", "4096", "--out", "D"};
  const size_t whole = estimate_bake_mib(bake, 1, "/nowhere"), quarter = estimate_bake_mib(bake, 4, "/nowhere");
  const size_t base = estimate_bake_mib({"--size", "1"}, 1, "/nowhere");  // one texel: the process alone
  EXPECT_GT(whole, quarter);
  // The texel part scales with the rows: a quarter of it, to the MiB it is rounded up to.
  EXPECT_NEAR(double(quarter - base), double(whole - base) / 4, 1.0);
  // A 4096² bake with 2 maps: at least its float maps (2 × 4 channels × 4 bytes per texel).
  EXPECT_GT(whole, 4096.0 * 4096 * 32 / (1 << 20));
}

}  // namespace
}  // namespace kiln
