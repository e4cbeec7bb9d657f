#include "kiln/pipeline/farm.h"

#include <xxhash.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>

#include "files.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/test_cases.h"
#include "kiln/pipeline/tiles.h"
#include "process.h"

namespace kiln {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

fs::path JobFile::status_dir() const { return fs::path(file.string() + ".status"); }

std::vector<JobLine> parse_job_lines(const std::string& text, const std::string& name) {
  std::vector<JobLine> lines;
  std::stringstream in(text);
  size_t number = 0;
  for (std::string l; std::getline(in, l);) {
    ++number;
    if (!l.empty() && l.back() == '\r') l.pop_back();
    size_t first = l.find_first_not_of(" \t");
    if (first == std::string::npos || l[first] == '#') continue;
    JobLine job;
    job.index = lines.size();
    job.line = number;
    job.text = l;
    try {
      job.args = split_command(l);
    } catch (const Error& e) {
      throw Error(name + ":" + std::to_string(number) + ": " + e.what());
    }
    if (!job.args.empty() && job.args[0] == "kiln") job.args.erase(job.args.begin());
    if (job.args.empty()) throw Error(name + ":" + std::to_string(number) + ": `kiln` without a command");
    lines.push_back(std::move(job));
  }
  return lines;
}

JobFile load_job_file(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read the jobs file");
  std::string text{std::istreambuf_iterator<char>(in), {}};
  JobFile jobs;
  jobs.file = file;
  jobs.dir = fs::absolute(file).parent_path();
  jobs.lines = parse_job_lines(text, file.string());
  if (jobs.lines.empty()) throw Error(file.string() + ": no command line (only blank lines and # comments)");
  return jobs;
}

namespace {

// Flags whose value is a file the command reads or writes.
const std::set<std::string> kInputFlags = {"--low", "--high", "--cage", "--scene", "--env", "--high-texture", "--mask"};
const std::set<std::string> kOutputFlags = {"--out", "-o", "--report", "--html", "--out-gltf",
                                            "--heatmap", "--preview", "--map", "--junit"};
// Flags without a value among the commands that take positional files (and the global ones):
// what follows them is a positional word, not their value.
const std::set<std::string> kSwitches = {"-q", "--quiet", "-v", "--verbose", "--json", "--reparam", "--lightmap",
                                         "--normal-map", "--include-padding", "--bless"};

bool is_flag(const std::string& w) { return w.size() > 1 && w[0] == '-'; }

}  // namespace

CommandFiles command_files(const std::vector<std::string>& args) {
  CommandFiles files;
  if (args.empty()) return files;
  const std::string& command = args[0];
  std::vector<std::string> positional;
  std::optional<std::string> out_dir, tile;
  for (size_t i = 1; i < args.size(); ++i) {
    std::string flag = args[i], value;
    bool has_value = false;
    if (!is_flag(flag)) {
      positional.push_back(flag);
      continue;
    }
    if (size_t eq = flag.find('='); flag.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = flag.substr(eq + 1), flag = flag.substr(0, eq), has_value = true;
    } else if (!kSwitches.count(flag) && i + 1 < args.size() && !is_flag(args[i + 1])) {
      value = args[++i], has_value = true;
    }
    if (!has_value) continue;
    if (flag == "--tile") tile = value;
    if (kInputFlags.count(flag)) {
      files.inputs.push_back(value);
    } else if (flag == "--pair") {
      // LOW=HIGH: both are meshes the bake reads.
      size_t eq = value.find('=');
      files.inputs.push_back(value.substr(0, eq));
      if (eq != std::string::npos) files.inputs.push_back(value.substr(eq + 1));
    } else if (kOutputFlags.count(flag)) {
      if (command == "bake" && flag == "--out") out_dir = value;
      files.outputs.push_back(value);
    }
  }
  // A tiled bake writes its tile's two files and nothing else (tiles.h): other tiles baking
  // into the same DIR/tiles/ at the same time are not this line's outputs.
  if (tile && out_dir) {
    try {
      fs::path stem = tile_stem(*out_dir, parse_tile(*tile));
      std::erase(files.outputs, fs::path(*out_dir));
      files.outputs.push_back(stem.string() + ".bin");
      files.outputs.push_back(stem.string() + ".json");
    } catch (const Error&) {
      // A malformed --tile: the bake itself refuses it, and a failed line has no stamp.
    }
  }
  if (command == "mip") {
    if (!positional.empty()) files.inputs.push_back(positional[0]);
    if (positional.size() > 1) files.outputs.push_back(positional[1]);
  } else if (command == "merge") {
    // Reads the tiles, writes the maps beside them.
    if (!positional.empty()) files.inputs.push_back(fs::path(positional[0]) / "tiles"), files.outputs.push_back(positional[0]);
  } else if (command == "info" || command == "param" || command == "bump" || command == "compare" ||
             command == "combine" || command == "view" || command == "env-irradiance" || command == "test") {
    files.inputs.insert(files.inputs.end(), positional.begin(), positional.end());
  }
  return files;
}

namespace {

// Streams a file through XXH3-128. xxHash (libxxhash) rather than a hand-written hash: it
// reads at memory speed, so hashing a bake's inputs costs little next to the bake.
class Hasher {
 public:
  Hasher() : state_(XXH3_createState()) { XXH3_128bits_reset(state_); }
  ~Hasher() { XXH3_freeState(state_); }
  Hasher(const Hasher&) = delete;
  Hasher& operator=(const Hasher&) = delete;
  void add(const void* data, size_t n) { XXH3_128bits_update(state_, data, n); }
  void add(const std::string& s) { add(s.data(), s.size() + 1); }  // with its terminator: words stay apart
  std::string hex() const {
    XXH128_hash_t h = XXH3_128bits_digest(state_);
    char buf[33];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", (unsigned long long)h.high64, (unsigned long long)h.low64);
    return buf;
  }

 private:
  XXH3_state_t* state_;
};

void add_file(Hasher& h, const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read");
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    h.add(buf.data(), size_t(in.gcount()));
  }
  if (in.bad()) throw Error(file.string() + ": read error");
}

// Regular files under `p` (itself when it is one), sorted.
std::vector<fs::path> files_under(const fs::path& p) {
  std::vector<fs::path> files;
  std::error_code ec;
  if (fs::is_regular_file(p, ec)) return {p};
  if (!fs::is_directory(p, ec)) return files;
  for (const auto& e : fs::recursive_directory_iterator(p, ec))
    if (e.is_regular_file(ec)) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

fs::path resolve(const fs::path& p, const fs::path& cwd) { return p.is_absolute() ? p : cwd / p; }

std::string relative_name(const fs::path& p, const fs::path& cwd) {
  fs::path rel = p.lexically_relative(cwd);
  return rel.empty() || *rel.begin() == ".." ? p.string() : rel.string();
}

}  // namespace

std::string file_hash(const fs::path& file) {
  Hasher h;
  add_file(h, file);
  return h.hex();
}

std::string stamp_key(const std::vector<std::string>& args, const fs::path& cwd, const std::string& kiln_hash) {
  Hasher h;
  h.add(std::string("kiln batch stamp 1"));
  h.add(kiln_hash);
  h.add(fs::absolute(cwd).lexically_normal().string());
  for (const std::string& a : args) h.add(a);
  h.add(std::string("inputs"));
  for (const fs::path& input : command_files(args).inputs) {
    h.add(input.string());
    std::vector<fs::path> files = files_under(resolve(input, cwd));
    if (files.empty()) h.add(std::string("missing"));
    for (const fs::path& f : files) {
      h.add(relative_name(f, cwd));
      h.add(file_hash(f));
    }
  }
  return h.hex();
}

std::vector<FileDigest> written_outputs(const std::vector<std::string>& args, const fs::path& cwd,
                                        fs::file_time_type since) {
  std::vector<FileDigest> out;
  std::set<std::string> seen;
  for (const fs::path& output : command_files(args).outputs)
    for (const fs::path& f : files_under(resolve(output, cwd))) {
      std::error_code ec;
      if (fs::last_write_time(f, ec) < since || ec) continue;
      std::string name = relative_name(f, cwd);
      if (!seen.insert(name).second) continue;
      out.push_back({name, uint64_t(fs::file_size(f, ec)), file_hash(f)});
    }
  return out;
}

bool stamp_holds(const Stamp& stamp, const std::string& key, const fs::path& cwd) {
  if (stamp.key != key) return false;
  for (const FileDigest& d : stamp.outputs) {
    fs::path f = resolve(d.path, cwd);
    std::error_code ec;
    if (!fs::is_regular_file(f, ec) || fs::file_size(f, ec) != d.size || ec) return false;
    try {
      if (file_hash(f) != d.hash) return false;
    } catch (const Error&) {
      return false;
    }
  }
  return true;
}

std::string status_json(const LineStatus& s) {
  json j;
  j["index"] = s.index;
  j["line"] = s.line;
  j["command"] = s.command;
  j["exit_code"] = s.exit_code ? json(*s.exit_code) : json(nullptr);
  j["seconds"] = s.seconds;
  j["message"] = s.message;
  j["skipped"] = s.skipped;
  if (s.stamp) {
    json outputs = json::array();
    for (const FileDigest& d : s.stamp->outputs) outputs.push_back({{"path", d.path}, {"size", d.size}, {"hash", d.hash}});
    j["stamp"] = {{"key", s.stamp->key}, {"outputs", outputs}};
  }
  return j.dump(2) + "\n";
}

std::optional<LineStatus> read_status(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  try {
    json j = json::parse(in);
    LineStatus s;
    s.index = j.at("index").get<size_t>();
    s.line = j.at("line").get<size_t>();
    s.command = j.at("command").get<std::string>();
    if (!j.at("exit_code").is_null()) s.exit_code = j["exit_code"].get<int>();
    s.seconds = j.at("seconds").get<double>();
    s.message = j.at("message").get<std::string>();
    s.skipped = j.at("skipped").get<bool>();
    if (j.contains("stamp")) {
      Stamp st;
      st.key = j["stamp"].at("key").get<std::string>();
      for (const json& o : j["stamp"].at("outputs"))
        st.outputs.push_back({o.at("path").get<std::string>(), o.at("size").get<uint64_t>(), o.at("hash").get<std::string>()});
      s.stamp = std::move(st);
    }
    return s;
  } catch (const json::exception&) {
    return std::nullopt;  // a damaged status: the line runs again and rewrites it
  }
}

fs::path status_file(const JobFile& jobs, size_t index) { return jobs.status_dir() / (std::to_string(index) + ".json"); }
fs::path log_file(const JobFile& jobs, size_t index) { return jobs.status_dir() / (std::to_string(index) + ".log"); }

std::optional<size_t> array_index_from_environment() {
  for (const char* name : {"SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"}) {
    const char* v = std::getenv(name);
    if (!v || !*v) continue;
    std::string s = v;
    if (!std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }) || s.size() > 18)
      throw Error(std::string("$") + name + " is '" + s + "', not a non-negative integer");
    return size_t(std::stoull(s));
  }
  return std::nullopt;
}

namespace {

std::string last_line(const fs::path& log) {
  std::ifstream in(log, std::ios::binary);
  std::string last;
  for (std::string l; std::getline(in, l);)
    if (l.find_first_not_of(" \t\r") != std::string::npos) last = l;
  return last;
}

void write_status(const JobFile& jobs, const LineStatus& s) {
  write_text_atomically(status_file(jobs, s.index), status_json(s), "the line's status");
}

LineStatus run_line(const JobFile& jobs, const JobLine& line, const BatchOptions& o, const fs::path& cwd,
                    const std::string& kiln_hash) {
  LineStatus s;
  s.index = line.index;
  s.line = line.line;
  s.command = line.text;
  auto t0 = std::chrono::steady_clock::now();
  auto seconds = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const std::string key = stamp_key(line.args, cwd, kiln_hash);
  std::optional<LineStatus> before = read_status(status_file(jobs, line.index));
  if (!o.force && before && before->exit_code == 0 && before->stamp && before->command == line.text &&
      stamp_holds(*before->stamp, key, cwd)) {
    s.exit_code = 0;
    s.skipped = true;
    s.stamp = before->stamp;
    s.message = "skipped: inputs, arguments and outputs unchanged since it last succeeded";
    s.seconds = seconds();
    write_status(jobs, s);
    return s;
  }
  write_status(jobs, s);  // started: no exit code until it ends (an interrupted batch leaves it so)
  std::vector<std::string> args = line.args;
  bool has_threads = std::any_of(args.begin(), args.end(), [](const std::string& a) { return a.rfind("--threads", 0) == 0; });
  if (o.threads > 0 && !has_threads) args.push_back("--threads"), args.push_back(std::to_string(o.threads));
  // Outputs written from now on are this line's; a second of slack for file systems that keep
  // coarse times is harmless (a file from just before only makes the stamp stricter).
  const fs::file_time_type since = fs::file_time_type::clock::now() - std::chrono::seconds(1);
  const fs::path log = log_file(jobs, line.index);
  int code = detail::run_process(o.kiln, args, cwd, log, log);
  s.exit_code = code;
  if (code == 0) {
    s.stamp = Stamp{key, written_outputs(line.args, cwd, since)};
  } else {
    s.message = last_line(log);
    if (s.message.empty()) s.message = code > 128 ? "killed by signal " + std::to_string(code - 128) : "exit " + std::to_string(code);
  }
  s.seconds = seconds();
  write_status(jobs, s);
  return s;
}

}  // namespace

std::vector<LineStatus> run_batch(const JobFile& jobs, const BatchOptions& o,
                                  const std::function<void(const LineStatus&)>& on_line) {
  if (o.count == 0) throw Error("--count must be at least 1");
  const size_t first = o.index * o.count;
  if (first >= jobs.lines.size())
    throw Error(jobs.file.string() + ": index " + std::to_string(o.index) + " × count " + std::to_string(o.count) +
                " is past its last line (" + std::to_string(jobs.lines.size()) + " command lines: indices 0.." +
                std::to_string((jobs.lines.size() - 1) / o.count) + ")");
  const fs::path cwd = o.dir ? fs::absolute(*o.dir) : jobs.dir;
  std::error_code ec;
  if (!fs::is_directory(cwd, ec)) throw Error(cwd.string() + ": the lines' working directory does not exist");
  detail::create_output_dir(jobs.status_dir());
  const std::string kiln_hash = file_hash(o.kiln);
  std::vector<LineStatus> done;
  for (size_t i = first; i < std::min(jobs.lines.size(), first + o.count); ++i) {
    done.push_back(run_line(jobs, jobs.lines[i], o, cwd, kiln_hash));
    if (on_line) on_line(done.back());
  }
  return done;
}

}  // namespace kiln
