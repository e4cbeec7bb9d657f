// Running many kiln commands on a farm: `kiln batch JOBS --index I [--count C]`.
//
// A jobs file holds one kiln command line per line, as typed after `kiln` (a leading `kiln` is
// dropped). Blank lines and lines whose first non-blank character is `#` are skipped; the others
// are numbered 0, 1, 2, ... (the job index, what --index counts), whatever their line number in
// the file. A line is split as split_command (test_cases.h) splits: whitespace separates words,
// '...' quotes literally, "..." quotes with \" and \\ as the only escapes, \ outside quotes
// escapes the next character. No variables, globs, ~, pipes, redirections or `;`: the words go
// to kiln as they are. A line cannot continue onto the next one.
//
// Lines run with the jobs file's directory as their working directory (or BatchOptions::dir),
// each in its own kiln process (the executable re-run, not a call in this process): a line that
// crashes, runs out of memory or is killed then costs that line alone, and the batch records it
// and goes on; the process start costs a few milliseconds against bakes of seconds.
//
// Each line leaves JOBS.status/<index>.json: the command, exit code, seconds, the last line of
// its error output as the message, and, after a success, its stamp; its stdout and stderr go to
// JOBS.status/<index>.log. The stamp is a hash of the line's words, its working directory, the
// kiln executable and the contents of every file it reads (command_files), and the size and
// hash of every file it wrote. A line whose status holds a stamp equal to the one it would have
// now, and whose recorded outputs are all there unchanged, is skipped: a rerun after a failure
// redoes only the lines that failed, were interrupted or whose inputs changed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace kiln {

struct JobLine {
  size_t index = 0;                 // 0-based among the command lines (what --index counts)
  size_t line = 0;                  // 1-based line number in the file (for messages)
  std::string text;                 // the line as written
  std::vector<std::string> args;    // its words, without a leading "kiln"
};

struct JobFile {
  std::filesystem::path file;       // as given
  std::filesystem::path dir;        // its directory, absolute: where lines run
  std::vector<JobLine> lines;
  std::filesystem::path status_dir() const;  // JOBS.status/ beside the file
};

// Splits the text of a jobs file into its command lines; throws kiln::Error naming
// `name`:line for an unterminated quote.
std::vector<JobLine> parse_job_lines(const std::string& text, const std::string& name);
// Reads and parses a jobs file; throws kiln::Error naming it when it cannot be read or has no
// command line.
JobFile load_job_file(const std::filesystem::path& file);

// The files a kiln command line reads and writes, as written on it (relative paths are relative
// to the line's working directory). Inputs: --low, --high, --cage, --scene, --env, --high-texture,
// --pair's two meshes, --mask, and the commands' positional files (info, param, mip, bump,
// compare, combine, view, env-irradiance, merge, test). Outputs: --out, -o, --report, --html,
// --out-gltf, --heatmap, --preview, --map, --junit and mip's second file. A directory is read or
// written as every file under it.
struct CommandFiles {
  std::vector<std::filesystem::path> inputs;
  std::vector<std::filesystem::path> outputs;
};
CommandFiles command_files(const std::vector<std::string>& args);

// The 128-bit xxHash (XXH3) of a file's bytes as 32 hex digits; throws kiln::Error naming the
// file when it cannot be read.
std::string file_hash(const std::filesystem::path& file);

struct FileDigest {
  std::string path;                 // relative to the line's working directory when under it
  uint64_t size = 0;
  std::string hash;                 // file_hash
  bool operator==(const FileDigest&) const = default;
};

struct Stamp {
  std::string key;                  // the hash of the line's words, directory, kiln and inputs
  std::vector<FileDigest> outputs;  // what the line wrote
};

// The key of a line's stamp as it would be now: `kiln_hash` is file_hash of the kiln
// executable (a new kiln may bake other bytes). A missing input counts as "missing" (the line
// will fail and leave no stamp anyway).
std::string stamp_key(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                      const std::string& kiln_hash);
// The files under the command's outputs (relative to cwd) modified at or after `since`.
std::vector<FileDigest> written_outputs(const std::vector<std::string>& args, const std::filesystem::path& cwd,
                                        std::filesystem::file_time_type since);
// True when `stamp` has `key` and every output it recorded is there with the same size and hash.
bool stamp_holds(const Stamp& stamp, const std::string& key, const std::filesystem::path& cwd);

// A line's status file.
struct LineStatus {
  size_t index = 0;
  size_t line = 0;
  std::string command;
  std::optional<int> exit_code;     // none: started and never finished (killed with the batch)
  double seconds = 0;
  std::string message;              // the last line of its stderr when it failed; "skipped: ..." when skipped
  bool skipped = false;             // its stamp held: not run again
  std::optional<Stamp> stamp;       // after a success
};
std::string status_json(const LineStatus& status);
// Reads a status file; none when it does not exist or cannot be parsed (the line then runs).
std::optional<LineStatus> read_status(const std::filesystem::path& file);
std::filesystem::path status_file(const JobFile& jobs, size_t index);  // JOBS.status/<index>.json
std::filesystem::path log_file(const JobFile& jobs, size_t index);     // JOBS.status/<index>.log

struct BatchOptions {
  std::filesystem::path kiln;       // the kiln executable each line runs
  size_t index = 0;                 // runs lines index*count ... index*count + count - 1
  size_t count = 1;
  std::optional<std::filesystem::path> dir;  // the lines' working directory (default: the file's)
  int threads = 0;                  // > 0: each line gets --threads N unless it gives its own
  bool force = false;               // run even lines whose stamp holds
};

// The array index of this task from the environment: $SLURM_ARRAY_TASK_ID, else
// $JOB_COMPLETION_INDEX (Kubernetes Indexed Jobs); none when neither is set. Throws
// kiln::Error naming the variable when it is not a non-negative integer.
std::optional<size_t> array_index_from_environment();

// Runs the batch's lines in order (one after another), each skipped, run and recorded as the
// header says. Returns their statuses; `on_line` is called after each. Throws kiln::Error when
// the index is past the last line or the status directory cannot be written.
std::vector<LineStatus> run_batch(const JobFile& jobs, const BatchOptions& options,
                                  const std::function<void(const LineStatus&)>& on_line = {});

}  // namespace kiln
