// `kiln test`: a studio's own regression cases. A case file (JSON) lists kiln command lines and
// the maps they write, each with its measure and tolerance; the references are images beside it
// (<dir>/references/<case>/). Running the cases runs the kiln executable once per case and
// compares each map with its reference by compare.h's measures; blessing writes the references.
//
//   {"cases": [{"name": "cow_ao",
//               "command": "bake --low meshes/cow.obj --maps ao,normal-object --size 128",
//               "maps": {"ao": {"as": "data", "tolerance": 0.02},
//                        "normal-object": {"as": "normal-object", "tolerance": 0.5, "max_over": 0}}}]}
//
// A command is what follows `kiln` (split like a shell does: '...', "..." and \ quote), run with
// the case file's directory as its working directory, so its paths are relative to the case
// file. Its outputs go to a fresh run directory: a `bake` without "{out}" gets `--out RUN`
// appended; any command may name the run directory as {out} instead (`param m.obj -o
// {out}/m.obj --preview {out}/atlas.png`; also --report, --out-gltf). kiln test adds --quiet.
// A map key is a map name (the file RUN/<key>.<png|exr|tif>) or a file name or relative path
// with an extension (RUN/<key>). Per map: "as" (default from the name, as kiln compare),
// "tolerance" (0), "max_over" (0), "normal_y" ("+"/"-"), "include_padding" (false). Maps are
// compared over the texels a coverage map of the run or of the reference (RUN/coverage.*)
// covers, else over the texels non-zero in either.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kiln/pipeline/compare.h"

namespace kiln {

struct TestMap {
  std::string key;                  // "ao", or "atlas.png", "sub/x.exr"
  std::optional<Measure> measure;   // none: from the file name
  double tolerance = 0;
  size_t max_over = 0;
  bool normal_y_down = false;
  bool include_padding = false;
};

struct TestCase {
  std::string name;                 // [A-Za-z0-9._-], unique; names references/<name>/
  std::string command;
  std::vector<TestMap> maps;        // in the file's order
};

struct TestSuite {
  std::filesystem::path file;       // the case file
  std::filesystem::path dir;        // its directory (absolute): commands run here
  std::vector<TestCase> cases;
  std::filesystem::path references() const { return dir / "references"; }
};

// Reads and checks a case file; throws kiln::Error naming the file and the case or key at fault.
TestSuite load_test_suite(const std::filesystem::path& file);

// Shell-like splitting: whitespace separates words; '...' quotes literally; "..." quotes with
// \" and \\ escapes; \ outside quotes escapes the next character. Throws kiln::Error for an
// unterminated quote.
std::vector<std::string> split_command(const std::string& command);

struct TestOptions {
  std::filesystem::path kiln;       // the kiln executable to run (the CLI passes itself)
  bool bless = false;               // write the references from this run
  int jobs = 1;                     // cases run at once
  int threads = 0;                  // > 0: each command gets --threads N
  // Failures' maps and heat maps: <output>/<case>/<map file> and <map>.heat.png (+ .heat.json).
  std::filesystem::path output;
  std::vector<std::string> only;    // case names to run (empty: all)
};

enum class TestStatus {
  Pass,      // every map within its tolerance
  Fail,      // a map over its tolerance
  Missing,   // no reference for a map (kiln test --bless writes them)
  Error,     // the command failed, or a map was not written or not comparable
  Blessed,   // --bless: references written
};
const char* status_name(TestStatus s);  // "pass", "FAIL", "MISSING", "ERROR", "blessed"

struct MapOutcome {
  std::string key;
  TestStatus status = TestStatus::Pass;
  std::filesystem::path file;       // the run's file (relative to the run directory)
  std::filesystem::path reference;  // references/<case>/<file>
  std::optional<CompareStats> stats;  // when it was compared
  std::filesystem::path heatmap;    // written for a failure
  std::string message;              // what went wrong, or (--bless) what moved
  double seconds = 0;               // comparing it
};

struct CaseOutcome {
  std::string name;
  TestStatus status = TestStatus::Pass;
  std::vector<MapOutcome> maps;
  std::string message;              // a command or case-level failure
  std::string output;               // the command's stderr (last lines) when it failed
  double seconds = 0;               // the command
  std::string line;                 // the one line kiln test prints for it
};

// Runs the suite's cases (opts.jobs at a time), compares or (bless) writes the references,
// writes the failures' heat maps, and returns one outcome per case in the file's order.
// `on_case` is called for each case in the file's order as soon as it and those before it are
// done (from any thread, never two at once). Throws kiln::Error only for bad options.
std::vector<CaseOutcome> run_test_suite(const TestSuite& suite, const TestOptions& options,
                                        const std::function<void(const CaseOutcome&)>& on_case = {});

// The outcomes as a JUnit XML report: one <testsuite> (the case file), one <testcase> per case
// and map (classname the case, name the map), <failure> for Fail and Missing, <error> for Error.
std::string junit_xml(const TestSuite& suite, const std::vector<CaseOutcome>& outcomes);
// Writes junit_xml to `path` atomically (its directory created).
void write_junit(const TestSuite& suite, const std::vector<CaseOutcome>& outcomes, const std::filesystem::path& path);

}  // namespace kiln
