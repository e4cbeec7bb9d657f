// `kiln submit --tiles N ... -- bake ARGS` and `kiln submit --batch JOBS ...`: sbatch scripts,
// the job array (and the merge job), optionally waiting for the end (kiln/pipeline/slurm.h).
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/slurm.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct SubmitArgs {
  size_t tiles = 0, count = 1;
  std::string batch;
  std::vector<std::string> command;
  SlurmSettings slurm;
  bool wait = false, dry_run = false;
};

SlurmPlan make_plan(SubmitArgs& args) {
  std::error_code ec;
  args.slurm.kiln = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw kiln::Error("/proc/self/exe: cannot find the kiln executable: " + ec.message());
  if ((args.tiles > 0) == !args.batch.empty())
    throw UsageError{"submit: give either --tiles N -- bake ARGS, or --batch JOBS"};
  if (!args.batch.empty()) {
    if (!args.command.empty()) throw UsageError{"submit --batch: the command comes from the jobs file, not after --"};
    return plan_batch(args.batch, args.count, args.slurm);
  }
  if (args.command.empty() || args.command[0] != "bake")
    throw UsageError{"submit --tiles: give the bake after --: kiln submit --tiles N -- bake --low ... --out DIR"};
  if (args.count != 1) throw UsageError{"submit --tiles: --count is for --batch (each element bakes one tile)"};
  try {
    return plan_tiled_bake({args.command.begin() + 1, args.command.end()}, args.tiles, args.slurm,
                           std::filesystem::current_path());
  } catch (const kiln::Error& e) {
    throw UsageError{std::string("submit: ") + e.what()};
  }
}

std::string words(const std::vector<std::string>& w) {
  std::string s;
  for (const std::string& x : w) s += (s.empty() ? "" : " ") + shell_quote(x);
  return s;
}

int run_submit(SubmitArgs& args, const GlobalOptions& global) {
  SlurmPlan plan = make_plan(args);
  if (args.dry_run) {
    if (!plan.jobs_text.empty()) std::printf("# %s\n%s\n", plan.jobs.string().c_str(), plan.jobs_text.c_str());
    std::printf("# %s\n%s\n", plan.array_file().string().c_str(), plan.array_script.c_str());
    if (!plan.merge_script.empty()) std::printf("# %s\n%s\n", plan.merge_file().string().c_str(), plan.merge_script.c_str());
    std::printf("# submitted with:\n%s\n", words(sbatch_array_command(plan)).c_str());
    if (!plan.merge_script.empty()) std::printf("%s\n", words(sbatch_merge_command(plan, "ARRAY_ID")).c_str());
    return 0;
  }
  write_plan(plan);
  SubmittedJobs jobs = submit_plan(plan);
  // The ids on stdout even with --quiet: scripts read them.
  std::printf("array %s (%zu elements)\n", jobs.array_id.c_str(), plan.elements);
  if (!jobs.merge_id.empty()) std::printf("merge %s (after every element succeeded)\n", jobs.merge_id.c_str());
  std::fflush(stdout);
  if (!args.wait) return 0;
  int code = wait_for_jobs(jobs, [&](const std::string& line) {
    if (!global.quiet) std::printf("%s\n", line.c_str()), std::fflush(stdout);
  });
  if (code != 0) std::fprintf(stderr, "kiln: submit: the jobs failed; status files in %s.status/, logs in %s/\n",
                              plan.jobs.string().c_str(), plan.dir.string().c_str());
  return code == 0 ? 0 : kExitFailure;
}
}  // namespace

Command add_submit(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<SubmitArgs>();
  app.add_option("--tiles", args->tiles, "Bake the command after -- as N tiles, one array element each, then merge")
      ->check(CLI::Range(size_t(1), size_t(1) << 20));
  app.add_option("--batch", args->batch, "Run a jobs file (kiln batch) as an array instead");
  app.add_option("--count", args->count, "With --batch: lines per array element")
      ->check(CLI::Range(size_t(1), size_t(1) << 40))->capture_default_str();
  app.add_option("--max-running", args->slurm.max_running, "At most K array elements at once (sbatch --array=...%K)");
  app.add_option("--partition", args->slurm.partition, "sbatch --partition");
  app.add_option("--time", args->slurm.time, "sbatch --time (time limit of each job)");
  app.add_option("--mem", args->slurm.mem,
                 "sbatch --mem of each array element (default for tiles: kiln's estimate for one tile)");
  app.add_option("--merge-mem", args->slurm.merge_mem, "sbatch --mem of the merge job (default: kiln's estimate)");
  app.add_option("--cpus", args->slurm.cpus, "CPUs per job (--cpus-per-task), and each command's --threads")
      ->check(CLI::Range(1, 1024))->capture_default_str();
  app.add_flag("--wait", args->wait, "Wait for the merge (or every element) to end; exit 1 unless it succeeded");
  app.add_flag("--dry-run", args->dry_run, "Print the scripts and sbatch commands instead of submitting");
  app.add_option("command", args->command, "After --: the bake to tile (bake --low ... --out DIR)");
  return [args, &global] { return run_submit(*args, global); };
}

}  // namespace kiln::cli
