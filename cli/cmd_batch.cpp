// `kiln batch JOBS [--index I] [--count C]`: runs lines I·C .. I·C + C − 1 of a jobs file, one
// kiln process per line, skipping lines whose stamp still holds (kiln/pipeline/farm.h).
#include <cstdio>
#include <filesystem>
#include <optional>

#include "commands.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/farm.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct BatchArgs {
  std::string jobs, dir;
  std::optional<size_t> index;
  size_t count = 1;
  bool force = false;
};

int run_batch_command(const BatchArgs& args, const GlobalOptions& global) {
  std::optional<size_t> index = args.index;
  try {
    if (!index) index = array_index_from_environment();
  } catch (const kiln::Error& e) {
    throw UsageError{e.what()};
  }
  if (!index)
    throw UsageError{"batch: no --index, and neither $SLURM_ARRAY_TASK_ID nor $JOB_COMPLETION_INDEX is set"};
  JobFile jobs = load_job_file(args.jobs);
  BatchOptions o;
  std::error_code ec;
  o.kiln = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw kiln::Error("/proc/self/exe: cannot find the kiln executable: " + ec.message());
  o.index = *index;
  o.count = args.count;
  if (!args.dir.empty()) o.dir = args.dir;
  o.threads = global.threads;
  o.force = args.force;
  if (o.index * o.count >= jobs.lines.size())
    throw UsageError{"batch: --index " + std::to_string(o.index) + " with --count " + std::to_string(o.count) +
                     " is past the last of the " + std::to_string(jobs.lines.size()) + " command lines of " + args.jobs};
  size_t failed = 0, skipped = 0, ran = 0;
  run_batch(jobs, o, [&](const LineStatus& s) {
    const bool ok = s.exit_code == 0;
    failed += !ok;
    skipped += s.skipped;
    ran += !s.skipped;
    if (!ok)
      std::fprintf(stderr, "kiln: batch: line %zu (%s:%zu) failed (exit %d, %.1f s): %s; log %s\n", s.index,
                   args.jobs.c_str(), s.line, s.exit_code.value_or(-1), s.seconds, s.message.c_str(),
                   log_file(jobs, s.index).string().c_str());
    else if (!global.quiet)
      std::printf("%-7s %zu  %.2f s  %s\n", s.skipped ? "skipped" : "ok", s.index, s.seconds, s.command.c_str());
    std::fflush(stdout);
  });
  if (!global.quiet || failed)
    std::printf("batch: %zu ran, %zu skipped (up to date), %zu failed; status in %s/\n", ran, skipped, failed,
                jobs.status_dir().string().c_str());
  return failed ? kExitFailure : 0;
}
}  // namespace

Command add_batch(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<BatchArgs>();
  app.add_option("jobs", args->jobs,
                 "The jobs file: one kiln command line per line (as after `kiln`; '...', \"...\" and \\ quote; "
                 "blank lines and # comments skipped)")
      ->required();
  app.add_option("--index", args->index,
                 "Which slice to run: lines INDEX*COUNT .. INDEX*COUNT+COUNT-1, counted from 0 over the command lines "
                 "(default: $SLURM_ARRAY_TASK_ID, else $JOB_COMPLETION_INDEX)");
  app.add_option("--count", args->count, "Lines per index")->check(CLI::Range(size_t(1), size_t(1) << 40))->capture_default_str();
  app.add_option("--dir", args->dir, "The lines' working directory (default: the jobs file's directory)");
  app.add_flag("--force", args->force, "Run every line, even those whose outputs are up to date");
  return [args, &global] { return run_batch_command(*args, global); };
}

}  // namespace kiln::cli
