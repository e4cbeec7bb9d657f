// `kiln test CASES.json`: runs a user's regression cases (kiln command lines) and compares
// their maps with the references beside the case file (kiln/pipeline/test_cases.h).
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/test_cases.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct TestArgs {
  std::string cases, junit, out = "kiln-test-out";
  std::vector<std::string> only;
  bool bless = false;
  int jobs = 1;
};

int run_test(const TestArgs& args, const GlobalOptions& global) {
  TestSuite suite = load_test_suite(args.cases);
  TestOptions o;
  std::error_code ec;
  o.kiln = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw kiln::Error("/proc/self/exe: cannot find the kiln executable: " + ec.message());
  o.bless = args.bless;
  o.jobs = args.jobs;
  o.threads = global.threads;
  o.output = std::filesystem::absolute(args.out);
  o.only = args.only;
  size_t counts[5] = {0, 0, 0, 0, 0};
  std::vector<CaseOutcome> outcomes = run_test_suite(suite, o, [&](const CaseOutcome& c) {
    ++counts[int(c.status)];
    // --quiet: only the cases that did not pass.
    if (global.quiet && (c.status == TestStatus::Pass || c.status == TestStatus::Blessed)) return;
    std::printf("%s\n", c.line.c_str());
    std::fflush(stdout);
  });
  const bool failed = counts[int(TestStatus::Fail)] || counts[int(TestStatus::Missing)] || counts[int(TestStatus::Error)];
  if (!args.junit.empty()) {
    write_junit(suite, outcomes, args.junit);
    if (!global.quiet) std::printf("wrote %s\n", args.junit.c_str());
  }
  if (global.quiet && !failed) return 0;
  const size_t pass = counts[int(TestStatus::Pass)], fail = counts[int(TestStatus::Fail)],
               missing = counts[int(TestStatus::Missing)], error = counts[int(TestStatus::Error)],
               blessed = counts[int(TestStatus::Blessed)];
  if (args.bless)
    std::printf("%zu blessed, %zu failed to run\n", blessed, error);
  else
    std::printf("%zu passed, %zu failed, %zu missing references, %zu errors\n", pass, fail, missing, error);
  return failed ? kExitFailure : 0;
}
}  // namespace

Command add_test(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<TestArgs>();
  app.add_option("cases", args->cases, "The case file (JSON); references are read from <its dir>/references/<case>/")
      ->required();
  app.add_flag("--bless", args->bless, "Write the references from this run, printing what moved since the last ones");
  app.add_option("--junit", args->junit, "Write a JUnit XML report: one test case per case and map");
  app.add_option("--jobs,-j", args->jobs, "Cases run at once")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--out", args->out, "Failures' maps and heat maps go to OUT/<case>/")->capture_default_str();
  app.add_option("--case", args->only, "Run only this case (repeatable)");
  return [args, &global] { return run_test(*args, global); };
}

}  // namespace kiln::cli
