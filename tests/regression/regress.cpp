// Regression bakes on reference meshes: runs the kiln executable for every case of cases.json
// and compares per-map statistics with the stored references. `--bless` rewrites the references
// and prints what moved. A change that moves a reference beyond its tolerance fails until blessed.
#include <nlohmann/json.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Per channel over the covered texels (coverage > 0 if the case baked coverage, else non-zero
// texels of the map itself): mean, RMS, min, max, 1st/50th/99th percentiles, and the count.
json channel_stats(const kiln::Image& image, const std::vector<uint8_t>& mask) {
  json channels = json::array();
  for (int c = 0; c < image.channels; ++c) {
    std::vector<double> v;
    for (size_t i = 0; i < mask.size(); ++i)
      if (mask[i]) v.push_back(image.pixels[i * image.channels + c]);
    json s;
    if (v.empty()) {
      channels.push_back({{"count", 0}});
      continue;
    }
    double sum = 0, sq = 0;
    for (double x : v) sum += x, sq += x * x;
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) { return v[std::min(v.size() - 1, size_t(p * (v.size() - 1) + 0.5))]; };
    channels.push_back({{"mean", sum / v.size()},
                        {"rms", std::sqrt(sq / v.size())},
                        {"min", v.front()},
                        {"max", v.back()},
                        {"p01", pct(0.01)},
                        {"p50", pct(0.5)},
                        {"p99", pct(0.99)}});
  }
  return channels;
}

std::vector<uint8_t> nonzero_mask(const kiln::Image& image) {
  std::vector<uint8_t> m(size_t(image.width) * image.height, 0);
  for (size_t i = 0; i < m.size(); ++i)
    for (int c = 0; c < image.channels; ++c) m[i] |= image.pixels[i * image.channels + c] != 0.0f;
  return m;
}

json run_case(const json& c, const fs::path& kiln, const fs::path& data, const fs::path& scratch) {
  fs::path out = scratch / c["name"].get<std::string>();
  fs::remove_all(out);
  // "{data}" in args stands for tests/data (e.g. a --high mesh).
  std::string args = c["args"].get<std::string>();
  for (size_t at; (at = args.find("{data}")) != std::string::npos;) args.replace(at, 6, data.string());
  std::string cmd = "'" + kiln.string() + "' bake --quiet --low '" + (data / c["mesh"].get<std::string>()).string() +
                    "' " + args + " --out '" + out.string() + "' >/dev/null";
  if (std::system(cmd.c_str()) != 0) throw kiln::Error(c["name"].get<std::string>() + ": kiln bake failed: " + cmd);
  std::vector<uint8_t> mask;
  for (auto& e : fs::directory_iterator(out))
    if (e.path().stem() == "coverage") {
      kiln::Image cov = kiln::read_image(e.path());
      mask.resize(size_t(cov.width) * cov.height);
      for (size_t i = 0; i < mask.size(); ++i) mask[i] = cov.pixels[i] > 0;
    }
  json maps;
  std::vector<fs::path> files;
  // Maps only: a bake may also write meshes (--out-gltf, generated lightmap UVs) and reports.
  for (auto& e : fs::directory_iterator(out))
    if (const std::string x = e.path().extension().string(); x == ".png" || x == ".exr" || x == ".tif")
      files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const fs::path& f : files) {
    kiln::Image image = kiln::read_image(f);
    const std::vector<uint8_t>& m = mask.empty() ? nonzero_mask(image) : mask;
    size_t count = std::count(m.begin(), m.end(), 1);
    maps[f.stem().string()] = {{"file", f.filename().string()},
                               {"width", image.width},
                               {"height", image.height},
                               {"count", count},
                               {"channels", channel_stats(image, m)}};
  }
  return maps;
}

// Prints each statistic that moved by more than `tolerance`; returns how many did.
int compare(const std::string& where, const json& ref, const json& got, double tolerance) {
  int moved = 0;
  if (ref.is_object()) {
    for (auto& [k, v] : ref.items()) {
      if (!got.contains(k)) {
        std::printf("  %s/%s: missing now\n", where.c_str(), k.c_str());
        ++moved;
        continue;
      }
      moved += compare(where + "/" + k, v, got[k], tolerance);
    }
    for (auto& [k, v] : got.items())
      if (!ref.contains(k)) std::printf("  %s/%s: new\n", where.c_str(), k.c_str()), ++moved;
  } else if (ref.is_array()) {
    if (ref.size() != got.size()) return std::printf("  %s: %zu entries, was %zu\n", where.c_str(), got.size(), ref.size()), 1;
    for (size_t i = 0; i < ref.size(); ++i) moved += compare(where + "/" + std::to_string(i), ref[i], got[i], tolerance);
  } else if (ref.is_number_float() || got.is_number_float()) {
    double a = ref.get<double>(), b = got.get<double>();
    if (!(std::fabs(a - b) <= tolerance)) std::printf("  %s: %.9g -> %.9g\n", where.c_str(), a, b), ++moved;
  } else if (ref != got) {
    std::printf("  %s: %s -> %s\n", where.c_str(), ref.dump().c_str(), got.dump().c_str());
    ++moved;
  }
  return moved;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: regress KILN TESTS_DIR [--check|--bless]\n");
    return 2;
  }
  fs::path kiln = argv[1], tests = argv[2];
  bool bless = std::string(argv[3]) == "--bless";
  fs::path data = tests / "data", dir = tests / "regression";
  fs::path scratch = fs::temp_directory_path() / ("kiln-regress-" + std::to_string(::getpid()));
  fs::create_directories(scratch);
  json cases = json::parse(std::ifstream(dir / "cases.json"));
  int failed = 0, passed = 0;
  try {
    for (const json& c : cases["cases"]) {
      std::string name = c["name"];
      json got = run_case(c, kiln, data, scratch);
      fs::path ref_path = dir / "references" / (name + ".json");
      json ref = fs::exists(ref_path) ? json::parse(std::ifstream(ref_path)) : json();
      int moved = 0;
      if (ref.is_null()) {
        std::printf("%s: no reference yet\n", name.c_str());
        moved = 1;
      } else {
        for (auto& [map, stats] : got.items()) {
          double tol = c["tolerance"].value(map, 0.0);
          moved += compare(name + "/" + map, ref.value(map, json()), stats, tol);
        }
        for (auto& [map, stats] : ref.items())
          if (!got.contains(map)) std::printf("  %s/%s: no longer written\n", name.c_str(), map.c_str()), ++moved;
      }
      if (bless) {
        std::ofstream(ref_path) << got.dump(2) << "\n";
        std::printf("%s: %s\n", name.c_str(), moved ? "blessed (changed)" : "unchanged");
      } else {
        std::printf("%s: %s\n", name.c_str(), moved ? "FAILED" : "ok");
        (moved ? failed : passed)++;
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "regress: %s\n", e.what());
    fs::remove_all(scratch);
    return 1;
  }
  fs::remove_all(scratch);
  if (!bless) std::printf("%d passed, %d failed\n", passed, failed);
  return failed ? 1 : 0;
}
