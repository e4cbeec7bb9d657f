#include "kiln/pipeline/test_cases.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "files.h"
#include "process.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;  // maps in the file's order

namespace {

bool is_image(const fs::path& p) {
  std::string x = p.extension().string();
  std::transform(x.begin(), x.end(), x.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return x == ".png" || x == ".exr" || x == ".tif" || x == ".tiff";
}

// A key with an extension or a directory names a file; else a map name.
bool key_is_path(const std::string& key) { return key.find('/') != std::string::npos || fs::path(key).has_extension(); }

bool safe_name(const std::string& s) {
  if (s.empty() || s[0] == '.') return false;
  return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isalnum(c) || c == '_' || c == '-' || c == '.'; });
}

bool safe_relative(const fs::path& p) {
  if (p.empty() || p.is_absolute()) return false;
  for (const fs::path& part : p)
    if (part == ".." || part == ".") return false;
  return true;
}

// The image files in `dir` whose stem is `stem` (any of kiln's image extensions).
std::vector<fs::path> files_with_stem(const fs::path& dir, const std::string& stem) {
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && is_image(e.path()) && e.path().stem() == stem) found.push_back(e.path());
  std::sort(found.begin(), found.end());
  return found;
}

std::string file_list(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.is_regular_file()) names.push_back(fs::relative(e.path(), dir).string());
  std::sort(names.begin(), names.end());
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none" : s;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::vector<std::string> last_lines(const std::string& text, size_t n) {
  std::vector<std::string> lines;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);)
    if (!l.empty()) lines.push_back(l);
  if (lines.size() > n) lines.erase(lines.begin(), lines.end() - n);
  return lines;
}

void copy_atomically(const fs::path& from, const fs::path& to) {
  detail::create_output_dir(to.parent_path());
  write_atomically(to, [&](const fs::path& tmp) {
    std::error_code ec;
    fs::copy_file(from, tmp, fs::copy_options::overwrite_existing, ec);
    if (ec) throw Error(to.string() + ": cannot write: " + ec.message());
  });
}

std::string xml_escape(const std::string& s) {
  std::string r;
  for (char c : s) switch (c) {
      case '&': r += "&amp;"; break;
      case '<': r += "&lt;"; break;
      case '>': r += "&gt;"; break;
      case '"': r += "&quot;"; break;
      case '\'': r += "&apos;"; break;
      default:
        if ((unsigned char)c < 0x20 && c != '\n' && c != '\t') r += ' ';
        else r += c;
    }
  return r;
}

std::string seconds_text(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", s);
  return b;
}

// "1201 texels over 0.5° (0 allowed), max 23.1° at (10, 20), p99 4.2°"
std::string failure_text(const CompareStats& s) {
  std::string t = std::to_string(s.over) + " texel" + (s.over == 1 ? "" : "s") + " over " +
                  format_error(s, s.tolerance) + " (" + std::to_string(s.max_over) + " allowed), max " +
                  format_error(s, s.max);
  if (s.max_x >= 0) t += " at (" + std::to_string(s.max_x) + ", " + std::to_string(s.max_y) + ")";
  t += ", p99 " + format_error(s, s.p99) + " of " + std::to_string(s.count) + " texels";
  return t;
}

// How bad a failure is, to put the worst first.
double severity(const CompareStats& s) { return s.tolerance > 0 ? s.max / s.tolerance : s.max * 1e12; }

struct Runner {
  const TestSuite& suite;
  const TestOptions& options;
  fs::path scratch;

  CaseOutcome run(const TestCase& c) const {
    CaseOutcome o;
    o.name = c.name;
    for (const TestMap& m : c.maps) {
      MapOutcome mo;
      mo.key = m.key;
      o.maps.push_back(std::move(mo));
    }
    const fs::path run_dir = scratch / c.name;
    try {
      fs::create_directories(run_dir);
      if (!run_command(c, run_dir, o)) {
        o.status = TestStatus::Error;
        for (MapOutcome& m : o.maps) m.status = TestStatus::Error, m.message = o.message;
      } else {
        compare_maps(c, run_dir, o);
      }
    } catch (const std::exception& e) {
      o.status = TestStatus::Error;
      o.message = e.what();
      for (MapOutcome& m : o.maps)
        if (m.message.empty()) m.status = TestStatus::Error, m.message = o.message;
    }
    std::error_code ec;
    fs::remove_all(run_dir, ec);
    o.line = summary_line(o);
    return o;
  }

  // Runs the case's command into run_dir; false (with o.message) when it failed.
  bool run_command(const TestCase& c, const fs::path& run_dir, CaseOutcome& o) const {
    std::vector<std::string> args = split_command(c.command);
    if (!args.empty() && args[0] == "kiln") args.erase(args.begin());
    if (args.empty()) throw Error("empty command");
    bool has_out = false, names_out = false, quiet = false;
    for (std::string& a : args) {
      has_out = has_out || a == "--out" || a.rfind("--out=", 0) == 0;
      quiet = quiet || a == "--quiet" || a == "-q";
      for (size_t at; (at = a.find("{out}")) != std::string::npos; names_out = true) a.replace(at, 5, run_dir.string());
    }
    if (!names_out) {
      if (args[0] != "bake")
        throw Error("`" + args[0] + "` gets no --out from kiln test: name the run directory as {out} (e.g. -o {out}/mesh.obj)");
      if (has_out) throw Error("the command gives --out: leave it out (kiln test adds it), or write --out {out}");
      args.push_back("--out");
      args.push_back(run_dir.string());
    }
    if (!quiet) args.push_back("--quiet");
    if (options.threads > 0) args.push_back("--threads"), args.push_back(std::to_string(options.threads));
    const fs::path out_log = scratch / (c.name + ".stdout"), err_log = scratch / (c.name + ".stderr");
    auto t0 = std::chrono::steady_clock::now();
    int code = detail::run_process(options.kiln, args, suite.dir, out_log, err_log);
    o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (code == 0) return true;
    std::vector<std::string> lines = last_lines(slurp(err_log), 20);
    for (const std::string& l : lines) o.output += l + "\n";
    o.message = "command failed (exit " + std::to_string(code) + ")";
    if (!lines.empty()) o.message += ": " + lines.back();
    return false;
  }

  // The run's file of map `key`, relative to run_dir; throws naming what was written instead.
  fs::path find_run_file(const std::string& key, const fs::path& run_dir) const {
    if (key_is_path(key)) {
      if (fs::is_regular_file(run_dir / key)) return key;
    } else if (auto f = files_with_stem(run_dir, key); f.size() == 1) {
      return f[0].filename();
    } else if (f.size() > 1) {
      throw Error("map '" + key + "': several files (" + file_list(run_dir) + ")");
    }
    throw Error("map '" + key + "': not written by the command (it wrote: " + file_list(run_dir) + ")");
  }

  // The reference of map `key` in ref_dir ("" when there is none).
  fs::path find_reference(const std::string& key, const fs::path& ref_dir) const {
    if (key_is_path(key)) return fs::is_regular_file(ref_dir / key) ? ref_dir / key : fs::path();
    auto f = files_with_stem(ref_dir, key);
    return f.empty() ? fs::path() : f[0];
  }

  void compare_maps(const TestCase& c, const fs::path& run_dir, CaseOutcome& o) const {
    const fs::path ref_dir = suite.references() / c.name;
    // Coverage of the run and of the reference: the texels compared.
    std::vector<fs::path> masks;
    for (const fs::path& dir : {run_dir, ref_dir})
      if (auto f = files_with_stem(dir, "coverage"); !f.empty()) masks.push_back(f[0]);
    bool any_error = false;
    for (size_t i = 0; i < c.maps.size(); ++i) {
      const TestMap& spec = c.maps[i];
      MapOutcome& m = o.maps[i];
      auto t0 = std::chrono::steady_clock::now();
      try {
        m.file = find_run_file(spec.key, run_dir);
        fs::path ref = find_reference(spec.key, ref_dir);
        m.reference = ref.empty() ? ref_dir / m.file : ref;
        if (ref.empty()) {
          m.status = options.bless ? TestStatus::Blessed : TestStatus::Missing;
          m.message = options.bless ? "new" : "no reference";
        } else {
          CompareOptions co;
          co.measure = spec.measure;
          co.normal_y_down_a = co.normal_y_down_b = spec.normal_y_down;
          co.include_padding = spec.include_padding;
          co.tolerance = spec.tolerance;
          co.max_over = spec.max_over;
          // Reference first: its name gives the measure, the heat map reads "what moved".
          Comparison cmp;
          try {
            cmp = compare_files(ref, run_dir / m.file, co, masks);
          } catch (const Error& e) {
            if (!options.bless) throw;
            m.status = TestStatus::Blessed;  // a new size or layout: bless takes it
            m.message = std::string("replaced (") + e.what() + ")";
            continue;
          }
          m.stats = cmp.stats;
          const CompareStats& s = cmp.stats;
          if (options.bless) {
            m.status = TestStatus::Blessed;
            m.message = s.max == 0 ? "unchanged"
                        : "moved: max " + format_error(s, s.max) + ", " + std::to_string(s.over) + " texels over " +
                              format_error(s, s.tolerance);
          } else if (s.passed) {
            m.status = TestStatus::Pass;
          } else {
            m.status = TestStatus::Fail;
            m.message = failure_text(s);
            if (!options.output.empty()) {
              fs::path dir = options.output / c.name;
              m.heatmap = dir / (m.file.stem().string() + ".heat.png");
              write_heatmap(cmp, m.heatmap, m.reference.string(), (dir / m.file).string());
              copy_atomically(run_dir / m.file, dir / m.file);
            }
          }
        }
      } catch (const Error& e) {
        m.status = TestStatus::Error;
        m.message = e.what();
        any_error = true;
      }
      m.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    if (options.bless && !any_error) bless(run_dir, ref_dir, o);
    auto has = [&](TestStatus s) {
      return std::any_of(o.maps.begin(), o.maps.end(), [&](const MapOutcome& m) { return m.status == s; });
    };
    o.status = has(TestStatus::Error)     ? TestStatus::Error
               : has(TestStatus::Fail)    ? TestStatus::Fail
               : has(TestStatus::Missing) ? TestStatus::Missing
               : options.bless            ? TestStatus::Blessed
                                          : TestStatus::Pass;
  }

  // Writes the case's maps (and the run's coverage, the mask) as its references; removes the
  // reference files this run no longer writes.
  void bless(const fs::path& run_dir, const fs::path& ref_dir, CaseOutcome& o) const {
    std::set<fs::path> written;
    for (MapOutcome& m : o.maps) {
      copy_atomically(run_dir / m.file, ref_dir / m.file);
      written.insert(m.file);
      m.reference = ref_dir / m.file;
    }
    for (const fs::path& f : files_with_stem(run_dir, "coverage"))
      if (!written.count(f.filename())) copy_atomically(f, ref_dir / f.filename()), written.insert(f.filename());
    std::vector<fs::path> stale;
    std::error_code ec;
    for (const auto& e : fs::recursive_directory_iterator(ref_dir, ec))
      if (e.is_regular_file() && !written.count(fs::relative(e.path(), ref_dir))) stale.push_back(e.path());
    for (const fs::path& p : stale) {
      fs::remove(p, ec);
      o.message += (o.message.empty() ? "removed " : ", ") + fs::relative(p, ref_dir).string();
    }
  }

  std::string summary_line(const CaseOutcome& o) const {
    char tag[16];
    std::snprintf(tag, sizeof tag, "%-8s", status_name(o.status));
    std::string line = std::string(tag) + o.name + "  ";
    auto join = [&](TestStatus s, auto&& text) {
      std::string r;
      for (const MapOutcome& m : o.maps)
        if (m.status == s) r += (r.empty() ? "" : "; ") + text(m);
      return r;
    };
    switch (o.status) {
      case TestStatus::Pass: {
        std::string worst;
        double sev = -1;
        for (const MapOutcome& m : o.maps)
          if (m.stats && severity(*m.stats) > sev)
            sev = severity(*m.stats), worst = m.key + " max " + format_error(*m.stats, m.stats->max);
        const std::string n = std::to_string(o.maps.size()) + " map" + (o.maps.size() == 1 ? "" : "s");
        return line + n + (sev > 0 ? ", worst " + worst : o.maps.size() == 1 ? ", identical" : ", all identical") +
               ", " + seconds_text(o.seconds) + " s";
      }
      case TestStatus::Fail: {
        std::vector<const MapOutcome*> failed;
        for (const MapOutcome& m : o.maps)
          if (m.status == TestStatus::Fail) failed.push_back(&m);
        std::stable_sort(failed.begin(), failed.end(),
                         [](const MapOutcome* a, const MapOutcome* b) { return severity(*a->stats) > severity(*b->stats); });
        std::string r;
        for (const MapOutcome* m : failed) {
          r += (r.empty() ? "" : "; ") + m->key + ": " + m->message;
          if (!m->heatmap.empty()) r += "; heat map " + m->heatmap.string();
        }
        if (std::string miss = join(TestStatus::Missing, [](const MapOutcome& m) { return m.key; }); !miss.empty())
          r += "; no reference for " + miss;
        return line + r;
      }
      case TestStatus::Missing:
        return line + "no reference for " + join(TestStatus::Missing, [](const MapOutcome& m) { return m.key; }) +
               " (kiln test --bless writes them)";
      case TestStatus::Error: {
        if (!o.message.empty()) return line + o.message;
        return line + join(TestStatus::Error, [](const MapOutcome& m) { return m.message; });
      }
      case TestStatus::Blessed: {
        std::string r = join(TestStatus::Blessed, [](const MapOutcome& m) { return m.key + " " + m.message; });
        if (!o.message.empty()) r += "; " + o.message;
        return line + r;
      }
    }
    return line;
  }
};

}  // namespace

const char* status_name(TestStatus s) {
  switch (s) {
    case TestStatus::Pass: return "pass";
    case TestStatus::Fail: return "FAIL";
    case TestStatus::Missing: return "MISSING";
    case TestStatus::Error: return "ERROR";
    case TestStatus::Blessed: return "blessed";
  }
  return "?";
}

std::vector<std::string> split_command(const std::string& command) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  for (size_t i = 0; i < command.size(); ++i) {
    char c = command[i];
    if (c == '\'') {
      size_t end = command.find('\'', i + 1);
      if (end == std::string::npos) throw Error("unterminated ' in the command");
      word += command.substr(i + 1, end - i - 1);
      i = end;
      in_word = true;
    } else if (c == '"') {
      size_t j = i + 1;
      for (; j < command.size() && command[j] != '"'; ++j) {
        if (command[j] == '\\' && j + 1 < command.size() && (command[j + 1] == '"' || command[j + 1] == '\\')) ++j;
        word += command[j];
      }
      if (j >= command.size()) throw Error("unterminated \" in the command");
      i = j;
      in_word = true;
    } else if (c == '\\') {
      if (i + 1 >= command.size()) throw Error("\\ at the end of the command");
      word += command[++i];
      in_word = true;
    } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r') {
      if (in_word) words.push_back(word), word.clear(), in_word = false;
    } else {
      word += c;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

TestSuite load_test_suite(const fs::path& file) {
  TestSuite suite;
  suite.file = file;
  std::error_code ec;
  fs::path abs = fs::weakly_canonical(fs::absolute(file), ec);
  suite.dir = (ec ? fs::absolute(file) : abs).parent_path();
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error(file.string() + ": cannot read");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw Error(file.string() + ": not JSON: " + e.what());
  }
  const std::string f = file.string();
  if (!j.is_object() || !j.contains("cases") || !j["cases"].is_array())
    throw Error(f + ": expected an object with a \"cases\" array");
  std::set<std::string> names;
  size_t index = 0;
  for (const json& jc : j["cases"]) {
    const std::string where = f + ": case " + std::to_string(index++);
    if (!jc.is_object()) throw Error(where + ": not an object");
    TestCase c;
    if (!jc.contains("name") || !jc["name"].is_string()) throw Error(where + ": \"name\" (a string) is required");
    c.name = jc["name"];
    const std::string at = f + ": case '" + c.name + "'";
    if (!safe_name(c.name)) throw Error(at + ": a name is letters, digits, '_', '-' and '.' (not first)");
    if (!names.insert(c.name).second) throw Error(at + ": a second case of that name");
    if (!jc.contains("command") || !jc["command"].is_string()) throw Error(at + ": \"command\" (a string) is required");
    c.command = jc["command"];
    try {
      std::vector<std::string> words = split_command(c.command);
      if (!words.empty() && words[0] == "kiln") words.erase(words.begin());
      if (words.empty()) throw Error("empty");
      if (words[0] == "test") throw Error("a case cannot run kiln test");
    } catch (const Error& e) {
      throw Error(at + ": command: " + e.what());
    }
    if (!jc.contains("maps") || !jc["maps"].is_object() || jc["maps"].empty())
      throw Error(at + ": \"maps\" (an object of map name -> settings) is required");
    for (const auto& [key, jm] : jc["maps"].items()) {
      const std::string mat = at + ": map '" + key + "'";
      TestMap m;
      m.key = key;
      if (!safe_relative(key)) throw Error(mat + ": a map name or a relative path inside the run directory");
      if (key_is_path(key) && !is_image(key)) throw Error(mat + ": not an image file (.png, .exr, .tif)");
      if (!jm.is_object()) throw Error(mat + ": expected an object like {\"as\": \"data\", \"tolerance\": 0.01}");
      for (const auto& [k, v] : jm.items()) {
        if (k == "as") {
          if (!v.is_string() || !find_measure(v.get<std::string>()))
            throw Error(mat + ": \"as\": one of normal, normal-object, color, data, id");
          m.measure = find_measure(v.get<std::string>());
        } else if (k == "tolerance") {
          if (!v.is_number() || !(v.get<double>() >= 0)) throw Error(mat + ": \"tolerance\": a number >= 0");
          m.tolerance = v.get<double>();
        } else if (k == "max_over") {
          if (!v.is_number_unsigned()) throw Error(mat + ": \"max_over\": a whole number >= 0");
          m.max_over = v.get<size_t>();
        } else if (k == "normal_y") {
          if (v != "+" && v != "-") throw Error(mat + ": \"normal_y\": \"+\" or \"-\"");
          m.normal_y_down = v == "-";
        } else if (k == "include_padding") {
          if (!v.is_boolean()) throw Error(mat + ": \"include_padding\": true or false");
          m.include_padding = v.get<bool>();
        } else if (k != "comment") {
          throw Error(mat + ": unknown setting \"" + k + "\" (as, tolerance, max_over, normal_y, include_padding)");
        }
      }
      c.maps.push_back(std::move(m));
    }
    suite.cases.push_back(std::move(c));
  }
  return suite;
}

std::vector<CaseOutcome> run_test_suite(const TestSuite& suite, const TestOptions& options,
                                        const std::function<void(const CaseOutcome&)>& on_case) {
  if (options.kiln.empty()) throw Error("no kiln executable to run the cases with");
  std::vector<const TestCase*> cases;
  for (const TestCase& c : suite.cases)
    if (options.only.empty() || std::find(options.only.begin(), options.only.end(), c.name) != options.only.end())
      cases.push_back(&c);
  for (const std::string& n : options.only)
    if (std::none_of(suite.cases.begin(), suite.cases.end(), [&](const TestCase& c) { return c.name == n; }))
      throw Error(suite.file.string() + ": no case '" + n + "'");

  static std::atomic<int> counter{0};
  Runner runner{suite, options,
                fs::temp_directory_path() /
                    ("kiln-test-run-" + std::to_string(::getpid()) + "-" + std::to_string(counter++))};
  fs::create_directories(runner.scratch);

  std::vector<CaseOutcome> outcomes(cases.size());
  std::vector<char> done(cases.size(), 0);
  size_t reported = 0;
  std::mutex mutex;
  std::atomic<size_t> next{0};
  auto work = [&] {
    for (size_t i; (i = next++) < cases.size();) {
      CaseOutcome o = runner.run(*cases[i]);
      std::lock_guard<std::mutex> lock(mutex);
      outcomes[i] = std::move(o);
      done[i] = 1;
      while (reported < cases.size() && done[reported]) {
        if (on_case) on_case(outcomes[reported]);
        ++reported;
      }
    }
  };
  const int jobs = std::clamp(options.jobs, 1, std::max(1, int(cases.size())));
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs; ++t) threads.emplace_back(work);
  work();
  for (std::thread& t : threads) t.join();
  std::error_code ec;
  fs::remove_all(runner.scratch, ec);
  return outcomes;
}

std::string junit_xml(const TestSuite& suite, const std::vector<CaseOutcome>& outcomes) {
  size_t tests = 0, failures = 0, errors = 0;
  double time = 0;
  std::string body;
  for (const CaseOutcome& c : outcomes) {
    time += c.seconds;
    bool first = true;
    for (const MapOutcome& m : c.maps) {
      ++tests;
      double t = m.seconds + (first ? c.seconds : 0);
      first = false;
      time += m.seconds;
      body += "    <testcase classname=\"" + xml_escape(c.name) + "\" name=\"" + xml_escape(m.key) + "\" time=\"" +
              seconds_text(t) + "\"";
      if (m.status == TestStatus::Fail || m.status == TestStatus::Missing) {
        ++failures;
        std::string msg = m.status == TestStatus::Fail ? m.message : "no reference (kiln test --bless writes it)";
        body += ">\n      <failure type=\"" + std::string(m.status == TestStatus::Fail ? "tolerance" : "missing-reference") +
                "\" message=\"" + xml_escape(msg) + "\">";
        if (m.stats) body += xml_escape(compare_json(*m.stats));
        if (!m.heatmap.empty()) body += "\nheat map: " + xml_escape(m.heatmap.string());
        body += "</failure>\n    </testcase>\n";
      } else if (m.status == TestStatus::Error) {
        ++errors;
        body += ">\n      <error type=\"error\" message=\"" + xml_escape(m.message) + "\">" + xml_escape(c.output) +
                "</error>\n    </testcase>\n";
      } else {
        body += "/>\n";
      }
    }
  }
  std::string name = xml_escape(suite.file.string());
  std::string counts = "tests=\"" + std::to_string(tests) + "\" failures=\"" + std::to_string(failures) +
                       "\" errors=\"" + std::to_string(errors) + "\" time=\"" + seconds_text(time) + "\"";
  return "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"kiln test\" " + counts +
         ">\n  <testsuite name=\"" + name + "\" " + counts + " skipped=\"0\">\n" + body +
         "  </testsuite>\n</testsuites>\n";
}

void write_junit(const TestSuite& suite, const std::vector<CaseOutcome>& outcomes, const fs::path& path) {
  if (path.has_parent_path()) detail::create_output_dir(path.parent_path());
  write_text_atomically(path, junit_xml(suite, outcomes), "JUnit report");
}

}  // namespace kiln
