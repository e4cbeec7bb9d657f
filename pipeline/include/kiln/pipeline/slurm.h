// `kiln submit`: a tiled bake or a jobs file as a Slurm job array (sbatch scripts, submission,
// waiting).
//
//   kiln submit --tiles N ... -- bake ARGS      scripts in DIR/slurm/ (DIR = the bake's --out):
//     tiles.jobs       N lines `bake ARGS --tile I/N`, run by `kiln batch` (farm.h), so every
//                      tile has a status file and a stamp and a resubmission redoes only the
//                      tiles that did not finish;
//     array.sbatch     the job array 0..N-1 (%K at most K running): `kiln batch tiles.jobs
//                      --dir CWD` (CWD: where kiln submit ran, so ARGS' relative paths hold);
//     merge.sbatch     `kiln merge DIR`, submitted with --dependency=afterok:<array id>: it runs
//                      once every tile succeeded and never when one failed.
//   kiln submit --batch JOBS [--count C] ...    scripts in JOBS.slurm/: the array over
//                      ceil(lines / C) elements of `kiln batch JOBS --count C`, no merge.
// The scripts name the kiln executable by its absolute path (compute nodes share the file
// system, not the submitter's PATH). Logs: <scripts dir>/<name>-<array id>_<index>.out.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace kiln {

struct SlurmSettings {
  std::filesystem::path kiln;       // the absolute path of the kiln executable
  size_t max_running = 0;           // at most this many array elements at once (0: no limit)
  std::string partition, time;      // sbatch --partition, --time ("": the cluster's default)
  std::string mem;                  // --mem of each array element ("": the estimate below)
  std::string merge_mem;            // --mem of the merge job ("": the estimate)
  int cpus = 1;                     // --cpus-per-task, and each command's --threads
};

struct SlurmPlan {
  std::filesystem::path dir;        // where the scripts go
  std::filesystem::path jobs;       // the jobs file the array runs (absolute)
  std::string jobs_text;            // tiles: the jobs file this plan writes; batch: empty
  size_t elements = 0;              // array elements
  std::string array_script, merge_script;  // merge: empty for a batch
  std::filesystem::path array_file() const { return dir / "array.sbatch"; }
  std::filesystem::path merge_file() const { return dir / "merge.sbatch"; }
};

// The plan of a tiled bake: `bake_args` are the words after `bake` (with --out DIR, without
// --tile), `cwd` the directory the bake's relative paths are relative to. Throws kiln::Error
// for no --out, a --tile already there, or tiles < 1.
SlurmPlan plan_tiled_bake(const std::vector<std::string>& bake_args, size_t tiles, const SlurmSettings& settings,
                          const std::filesystem::path& cwd);
// The plan of a jobs file run `count` lines per element. Throws kiln::Error as load_job_file.
SlurmPlan plan_batch(const std::filesystem::path& jobs, size_t count, const SlurmSettings& settings);

// Writes the plan's scripts (and jobs file) atomically, creating its directory.
void write_plan(const SlurmPlan& plan);

struct SubmittedJobs {
  std::string array_id;
  std::string merge_id;             // empty for a batch
};
// The sbatch command lines (words) that submit_plan runs; the merge's dependency as
// afterok:ARRAY_ID (the placeholder when not known yet).
std::vector<std::string> sbatch_array_command(const SlurmPlan& plan);
std::vector<std::string> sbatch_merge_command(const SlurmPlan& plan, const std::string& array_id);
// Runs sbatch for the array, then for the merge; throws kiln::Error with sbatch's message.
SubmittedJobs submit_plan(const SlurmPlan& plan);

// Waits (polling scontrol every second) until the merge job ends, or for a batch until every
// array element ended. Returns 0 when it (they) completed, 1 otherwise: a failed or cancelled
// element, or a merge whose dependency can never be satisfied (it is then cancelled, as it
// would wait forever). `say` gets one line per state change worth telling.
int wait_for_jobs(const SubmittedJobs& jobs, const std::function<void(const std::string&)>& say);

// One job's fields from `scontrol show job -o` text ("JobState" -> "FAILED", ...): one map per
// line (an array gives one line per element).
std::vector<std::vector<std::pair<std::string, std::string>>> parse_scontrol_jobs(const std::string& text);

// Memory for one tile (or the whole bake: tiles = 1) of `kiln bake ARGS`, in MiB: a coarse
// upper bound from the band's texels (G-buffer samples and map storage) and the meshes'
// file sizes (model and BVH), for sbatch --mem. See farm.cpp for the constants.
size_t estimate_bake_mib(const std::vector<std::string>& bake_args, size_t tiles, const std::filesystem::path& cwd);

// A word quoted for a POSIX shell ('...' with ' as '\'').
std::string shell_quote(const std::string& word);

}  // namespace kiln
