#include "kiln/pipeline/slurm.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/farm.h"
#include "files.h"
#include "process.h"

namespace kiln {

namespace fs = std::filesystem;

std::string shell_quote(const std::string& word) {
  std::string q = "'";
  for (char c : word) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

namespace {

std::string command_line(const std::vector<std::string>& words) {
  std::string s;
  for (const std::string& w : words) {
    if (!s.empty()) s += ' ';
    s += shell_quote(w);
  }
  return s;
}

// The value of --flag (or --flag=value) in args; none when absent.
std::optional<std::string> flag_value(const std::vector<std::string>& args, const std::string& flag) {
  for (size_t i = 0; i < args.size(); ++i) {
    if (args[i] == flag && i + 1 < args.size()) return args[i + 1];
    if (args[i].rfind(flag + "=", 0) == 0) return args[i].substr(flag.size() + 1);
  }
  return std::nullopt;
}

// A jobs-file word: quoted when it holds anything split_command would read specially.
std::string job_word(const std::string& w) {
  bool plain = !w.empty() && w.find_first_of(" \t\r\n'\"\\#") == std::string::npos;
  return plain ? w : shell_quote(w);
}

std::string sbatch_header(const std::string& name, const fs::path& log, const SlurmSettings& s, const std::string& mem,
                          const std::string& array) {
  std::string h = "#!/bin/bash\n";
  h += "#SBATCH --job-name=" + name + "\n";
  if (!array.empty()) h += "#SBATCH --array=" + array + "\n";
  h += "#SBATCH --output=" + log.string() + "\n";
  h += "#SBATCH --cpus-per-task=" + std::to_string(s.cpus) + "\n";
  if (!mem.empty()) h += "#SBATCH --mem=" + mem + "\n";
  if (!s.partition.empty()) h += "#SBATCH --partition=" + s.partition + "\n";
  if (!s.time.empty()) h += "#SBATCH --time=" + s.time + "\n";
  return h;
}

std::string array_range(size_t elements, size_t max_running) {
  // append, not "x" + s: GCC 12's -Wrestrict false positive on that operator+
  std::string a = std::string("0-").append(std::to_string(elements - 1));
  if (max_running > 0) a.append("%").append(std::to_string(max_running));
  return a;
}

void check_settings(const SlurmSettings& s) {
  if (!s.kiln.is_absolute()) throw Error(s.kiln.string() + ": the kiln executable must be named by its absolute path");
  if (s.cpus < 1) throw Error("--cpus must be at least 1");
}

}  // namespace

SlurmPlan plan_tiled_bake(const std::vector<std::string>& bake_args, size_t tiles, const SlurmSettings& settings,
                          const fs::path& cwd) {
  check_settings(settings);
  if (tiles < 1) throw Error("--tiles must be at least 1");
  std::optional<std::string> out = flag_value(bake_args, "--out");
  if (!out) throw Error("the bake has no --out DIR: the tiles, the merged maps and the scripts go there");
  if (flag_value(bake_args, "--tile")) throw Error("the bake gives --tile: kiln submit adds it, one per array element");
  const fs::path dir = fs::absolute(cwd / *out).lexically_normal();
  SlurmPlan plan;
  plan.dir = dir / "slurm";
  plan.jobs = plan.dir / "tiles.jobs";
  plan.elements = tiles;
  plan.jobs_text = "# kiln submit --tiles " + std::to_string(tiles) + ": one line per tile, run by kiln batch in " +
                   fs::absolute(cwd).lexically_normal().string() + "\n";
  for (size_t i = 0; i < tiles; ++i) {
    std::string line = "bake";
    for (const std::string& w : bake_args) line.append(" ").append(job_word(w));  // as array_range
    plan.jobs_text += line + " --tile " + std::to_string(i) + "/" + std::to_string(tiles) + "\n";
  }
  const std::string mem = !settings.mem.empty() ? settings.mem
                                                : std::to_string(estimate_bake_mib(bake_args, tiles, cwd)) + "M";
  const std::string merge_mem = !settings.merge_mem.empty() ? settings.merge_mem
                                                            : std::to_string(estimate_bake_mib(bake_args, 1, cwd)) + "M";
  const std::string kiln = settings.kiln.string();
  plan.array_script = sbatch_header("kiln-tiles", plan.dir / "tile-%A_%a.out", settings, mem,
                                    array_range(tiles, settings.max_running)) +
                      "# Tile $SLURM_ARRAY_TASK_ID of " + std::to_string(tiles) +
                      ": line $SLURM_ARRAY_TASK_ID of tiles.jobs (status: tiles.jobs.status/).\n" +
                      "exec " + command_line({kiln, "batch", plan.jobs.string(), "--dir",
                                              fs::absolute(cwd).lexically_normal().string(), "--threads",
                                              std::to_string(settings.cpus)}) + "\n";
  plan.merge_script = sbatch_header("kiln-merge", plan.dir / "merge-%j.out", settings, merge_mem, "") +
                      "# Submitted with --dependency=afterok:<the tiles' array>: runs once every tile succeeded.\n" +
                      "exec " + command_line({kiln, "merge", dir.string(), "--threads", std::to_string(settings.cpus)}) + "\n";
  return plan;
}

SlurmPlan plan_batch(const fs::path& jobs_file, size_t count, const SlurmSettings& settings) {
  check_settings(settings);
  if (count < 1) throw Error("--count must be at least 1");
  JobFile jobs = load_job_file(jobs_file);
  SlurmPlan plan;
  plan.jobs = fs::absolute(jobs_file).lexically_normal();
  plan.dir = fs::path(plan.jobs.string() + ".slurm");
  plan.elements = (jobs.lines.size() + count - 1) / count;
  plan.array_script = sbatch_header("kiln-batch", plan.dir / "batch-%A_%a.out", settings, settings.mem,
                                    array_range(plan.elements, settings.max_running)) +
                      "# Lines $SLURM_ARRAY_TASK_ID*" + std::to_string(count) + " .. of " + plan.jobs.filename().string() +
                      " (status: " + plan.jobs.filename().string() + ".status/).\n" +
                      "exec " + command_line({settings.kiln.string(), "batch", plan.jobs.string(), "--count",
                                              std::to_string(count), "--threads", std::to_string(settings.cpus)}) + "\n";
  return plan;
}

void write_plan(const SlurmPlan& plan) {
  detail::create_output_dir(plan.dir);
  if (!plan.jobs_text.empty()) write_text_atomically(plan.jobs, plan.jobs_text, "the tiles' jobs file");
  write_text_atomically(plan.array_file(), plan.array_script, "the array's sbatch script");
  if (!plan.merge_script.empty()) write_text_atomically(plan.merge_file(), plan.merge_script, "the merge's sbatch script");
}

std::vector<std::string> sbatch_array_command(const SlurmPlan& plan) {
  return {"sbatch", "--parsable", plan.array_file().string()};
}

std::vector<std::string> sbatch_merge_command(const SlurmPlan& plan, const std::string& array_id) {
  return {"sbatch", "--parsable", "--dependency=afterok:" + array_id, plan.merge_file().string()};
}

namespace {

// A program on $PATH (as a shell finds it).
fs::path find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "/usr/bin:/bin");
  for (std::string d; std::getline(dirs, d, ':');) {
    fs::path p = fs::path(d.empty() ? "." : d) / name;
    if (::access(p.c_str(), X_OK) == 0) return p;
  }
  throw Error(name + ": not found on $PATH (is Slurm installed on this machine?)");
}

struct Captured {
  int code = 0;
  std::string out, err;
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// Runs a Slurm command and returns its exit code and output. Its output goes through two files
// in the temporary directory (run_process writes files), removed after.
Captured capture(const std::vector<std::string>& words) {
  static int serial = 0;
  const fs::path base = fs::temp_directory_path() / ("kiln-slurm-" + std::to_string(::getpid()) + "-" + std::to_string(serial++));
  const fs::path out = base.string() + ".out", err = base.string() + ".err";
  Captured c;
  c.code = detail::run_process(find_program(words[0]), {words.begin() + 1, words.end()}, fs::current_path(), out, err);
  c.out = slurp(out), c.err = slurp(err);
  std::error_code ec;
  fs::remove(out, ec), fs::remove(err, ec);
  return c;
}

std::string trimmed(std::string s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
  size_t a = 0;
  while (a < s.size() && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  return s.substr(a);
}

// sbatch --parsable prints "ID" or "ID;CLUSTER".
std::string run_sbatch(const std::vector<std::string>& words) {
  Captured c = capture(words);
  if (c.code != 0) throw Error("sbatch failed (exit " + std::to_string(c.code) + "): " + trimmed(c.err.empty() ? c.out : c.err));
  std::string id = trimmed(c.out);
  id = id.substr(0, id.find(';'));
  if (id.empty() || !std::all_of(id.begin(), id.end(), [](unsigned char ch) { return std::isdigit(ch); }))
    throw Error("sbatch printed no job id: '" + trimmed(c.out) + "'");
  return id;
}

}  // namespace

SubmittedJobs submit_plan(const SlurmPlan& plan) {
  SubmittedJobs s;
  s.array_id = run_sbatch(sbatch_array_command(plan));
  if (!plan.merge_script.empty()) s.merge_id = run_sbatch(sbatch_merge_command(plan, s.array_id));
  return s;
}

std::vector<std::vector<std::pair<std::string, std::string>>> parse_scontrol_jobs(const std::string& text) {
  std::vector<std::vector<std::pair<std::string, std::string>>> jobs;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.find("JobId=") == std::string::npos) continue;
    std::vector<std::pair<std::string, std::string>> fields;
    std::stringstream words(line);
    // One line per job (-o): Key=Value words; a value with spaces (Command=..., Reason=...)
    // would be cut, but JobState, Reason, ArrayTaskId and ExitCode never hold one.
    for (std::string w; words >> w;)
      if (size_t eq = w.find('='); eq != std::string::npos) fields.emplace_back(w.substr(0, eq), w.substr(eq + 1));
    jobs.push_back(std::move(fields));
  }
  return jobs;
}

namespace {

std::string field(const std::vector<std::pair<std::string, std::string>>& job, const std::string& key) {
  for (const auto& [k, v] : job)
    if (k == key) return v;
  return "";
}

bool finished(const std::string& state) {
  static const std::set<std::string> running = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "SUSPENDED",
                                                "REQUEUED", "RESIZING", "SIGNALING", "STAGE_OUT", "REQUEUE_HOLD",
                                                "REQUEUE_FED", "RESV_DEL_HOLD", "STOPPED"};
  return !running.count(state);
}

std::vector<std::vector<std::pair<std::string, std::string>>> show_job(const std::string& id) {
  Captured c = capture({"scontrol", "show", "job", "-o", id});
  if (c.code != 0) throw Error("scontrol show job " + id + " failed: " + trimmed(c.err));
  return parse_scontrol_jobs(c.out);
}

// "task 3 FAILED (exit 1:0)" for every array element that ended otherwise than COMPLETED.
std::vector<std::string> failed_elements(const std::string& array_id) {
  std::vector<std::string> failed;
  for (const auto& job : show_job(array_id)) {
    std::string state = field(job, "JobState");
    if (finished(state) && state != "COMPLETED")
      failed.push_back("element " + field(job, "ArrayTaskId") + " " + state + " (exit " + field(job, "ExitCode") + ")");
  }
  return failed;
}

}  // namespace

int wait_for_jobs(const SubmittedJobs& jobs, const std::function<void(const std::string&)>& say) {
  std::string last;
  for (;;) {
    if (!jobs.merge_id.empty()) {
      auto merge = show_job(jobs.merge_id);
      if (merge.empty()) throw Error("scontrol knows no job " + jobs.merge_id);
      const std::string state = field(merge[0], "JobState"), reason = field(merge[0], "Reason");
      if (state + reason != last) say("merge job " + jobs.merge_id + ": " + state + (reason == "None" ? "" : " (" + reason + ")"));
      last = state + reason;
      if (finished(state)) return state == "COMPLETED" ? 0 : 1;
      if (reason == "DependencyNeverSatisfied") {
        for (const std::string& f : failed_elements(jobs.array_id)) say("array " + jobs.array_id + ": " + f);
        say("merge job " + jobs.merge_id + " can never run: cancelled (resubmit to redo the failed tiles)");
        capture({"scancel", jobs.merge_id});
        return 1;
      }
    } else {
      auto elements = show_job(jobs.array_id);
      if (elements.empty()) throw Error("scontrol knows no job " + jobs.array_id);
      size_t done = 0;
      for (const auto& e : elements) done += finished(field(e, "JobState"));
      const std::string now = std::to_string(done);
      if (now != last) say("array " + jobs.array_id + ": " + now + " of " + std::to_string(elements.size()) + " records ended");
      last = now;
      if (done == elements.size()) {
        std::vector<std::string> failed = failed_elements(jobs.array_id);
        for (const std::string& f : failed) say("array " + jobs.array_id + ": " + f);
        return failed.empty() ? 0 : 1;
      }
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
}

namespace {

// The bake's --size as width × height (N or WxH; 1024 by default, as kiln bake).
std::pair<double, double> bake_size(const std::vector<std::string>& args) {
  std::string s = flag_value(args, "--size").value_or("1024");
  size_t x = s.find('x');
  try {
    if (x == std::string::npos) return {std::stod(s), std::stod(s)};
    return {std::stod(s.substr(0, x)), std::stod(s.substr(x + 1))};
  } catch (const std::exception&) {
    throw Error("--size " + s + ": not N or WxH");
  }
}

}  // namespace

size_t estimate_bake_mib(const std::vector<std::string>& args, size_t tiles, const fs::path& cwd) {
  // Coarse constants, chosen as upper bounds of what the bake allocates (against the peak RSS
  // of bench/results/2026-12-22-tiles-8k.txt: 7.2 GiB measured untiled, 0.85 GiB per 16th tile,
  // where this gives about 11.7 and 1.4): per G-buffer sample its position, normal,
  // tangent frame, UVs, barycentrics and ids plus its primary hit, ~128 bytes; per texel and
  // map up to 4 float channels and a padding mask, 20 bytes; each mesh file expands about 8×
  // into the model, its welded topology and the BVH; the process itself (libraries, TBB) 200 MiB.
  const double kSampleBytes = 128, kMapTexelBytes = 20, kMeshExpansion = 8, kBaseMiB = 200;
  auto [w, h] = bake_size(args);
  std::string maps = flag_value(args, "--maps").value_or("");
  const double rows = std::ceil(h / double(std::max<size_t>(tiles, 1)));  // a tile holds only its rows
  const double supersample = std::stod(flag_value(args, "--supersample").value_or("1"));
  const double map_count = maps.empty() ? 1 : 1 + double(std::count(maps.begin(), maps.end(), ','));
  double bytes = w * rows * (supersample * kSampleBytes + map_count * kMapTexelBytes);
  for (const fs::path& input : command_files([&] {
         std::vector<std::string> words{"bake"};
         words.insert(words.end(), args.begin(), args.end());
         return words;
       }()).inputs) {
    std::error_code ec;
    fs::path p = input.is_absolute() ? input : cwd / input;
    if (fs::is_regular_file(p, ec)) bytes += kMeshExpansion * double(fs::file_size(p, ec));
  }
  return size_t(std::ceil(kBaseMiB + bytes / (1024.0 * 1024.0)));
}

}  // namespace kiln
