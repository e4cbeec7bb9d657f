// Atlas benchmark: every reference mesh at 1024^2 with 4 texels of padding, the report table of
// issue 3 (charts, utilization, stretch, flips, overlapping texels, seconds), and the machine.
// `param_bench --big` also builds a procedural ~1M-triangle mesh and reports time and peak
// memory. Plain main: the numbers are the report's, not a google-benchmark loop.
#include <sys/resource.h>
#include <sys/utsname.h>
#include <tbb/info.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"

namespace {

std::string cpu_model() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

double peak_mb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

void row(const std::string& name, kiln::Model& model) {
  for (kiln::Object& o : model.objects) o.uvs.clear();
  auto t0 = std::chrono::steady_clock::now();
  kiln::AtlasReport r = kiln::build_atlas(model, {});
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const kiln::UvMetrics& m = r.metrics;
  std::printf("| %s | %zu | %zu | %.3f | %.4f | %.2f | %.4f | %zu | %zu | %.3f | %.2f (seg %.2f, param %.2f, pack %.2f) | %.0f |\n",
              name.c_str(), model.triangle_count(), r.charts, m.utilization, m.stretch_l2, m.stretch_linf,
              m.angle_distortion, m.flipped, m.overlaps, m.seam_ratio, wall, r.seconds_segment, r.seconds_parametrize,
              r.seconds_pack, peak_mb());
  std::fflush(stdout);
}

// A bumpy sphere of about `triangles` triangles (rings x segments grid, poles as fans).
kiln::Model bumpy_sphere(size_t triangles) {
  int n = int(std::sqrt(triangles / 2.0));
  kiln::Object o;
  o.name = "bumpy";
  o.positions.push_back({0, 0, 1});
  for (int i = 1; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double th = M_PI * i / n, ph = 2 * M_PI * j / n;
      double r = 1 + 0.05 * std::sin(7 * th) * std::cos(5 * ph);
      o.positions.push_back({r * std::sin(th) * std::cos(ph), r * std::sin(th) * std::sin(ph), r * std::cos(th)});
    }
  o.positions.push_back({0, 0, -1});
  auto at = [&](int i, int j) { return uint32_t(1 + (i - 1) * n + (j % n)); };
  uint32_t south = uint32_t(o.positions.size() - 1);
  for (int j = 0; j < n; ++j) o.triangles.push_back({0, at(1, j), at(1, j + 1)});
  for (int i = 1; i < n - 1; ++i)
    for (int j = 0; j < n; ++j) {
      o.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      o.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  for (int j = 0; j < n; ++j) o.triangles.push_back({at(n - 1, j), south, at(n - 1, j + 1)});
  kiln::Model m;
  m.objects.push_back(std::move(o));
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  // Arguments: --big adds the 1M-triangle sphere; other arguments are reference mesh names (or
  // paths) to run instead of all of them, e.g. for `valgrind --tool=callgrind param_bench woody`.
  bool big = false;
  std::vector<std::string> names;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--big") == 0)
      big = true;
    else
      names.push_back(argv[i]);
  }
  if (names.empty())
    names = {"spot", "stanford-bunny", "fandisk", "rocker-arm", "cheburashka", "teapot", "suzanne", "woody"};
  utsname u{};
  uname(&u);
  std::printf("kiln param_bench: %s, %d threads, %s %s\n\n", cpu_model().c_str(), tbb::info::default_concurrency(),
              u.sysname, u.release);
  std::printf("| mesh | triangles | charts | utilization | L2 stretch | Linf stretch | angle | flipped | overlapping texels | seam ratio | seconds | peak MB |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& name : names) {
    try {
      std::filesystem::path path = name;
      if (!std::filesystem::exists(path)) path = std::filesystem::path(KILN_TEST_DATA) / "meshes" / (name + ".obj");
      kiln::Model m = kiln::load_mesh(path);
      row(name, m);
    } catch (const std::exception& e) {
      std::printf("| %s | failed: %s |\n", name.c_str(), e.what());
    }
  }
  if (big) {
    kiln::Model m = bumpy_sphere(1000000);
    row("bumpy-sphere-1M", m);
  }
  return 0;
}
