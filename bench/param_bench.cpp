// Atlas benchmark: every reference mesh at 1024^2 with 4 texels of padding, the report table of
// issue 3 (charts, utilization, stretch, flips, overlapping texels, seconds), and the machine.
// `param_bench --big` also builds a procedural ~1M-triangle mesh and reports time and peak
// memory; `--sweep` the size sweep of one subdivided scan (the Stanford bunny decimated to 25k
// triangles by OpenMesh's quadric decimater, then 1 to 4 Loop subdivisions: 0.1M, 0.4M, 1.6M,
// 6.4M triangles), each size in its own process so that its peak memory is its own. Plain main:
// the numbers are the report's, not a google-benchmark loop. Each row shows beside it the last
// recorded figures of the same mesh (bench/results/param_bench_last.csv); `--save` records this
// run's instead.
#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <sys/utsname.h>
#include <tbb/info.h>

#include <chrono>
#include <ctime>
#include <map>
#include <sstream>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// The last recorded figures per mesh: utilization, seam length, seconds, date, kernel (this VM's
// speed has changed with its kernel).
struct Last {
  double utilization = 0, seam_length = 0, seconds = 0;
  std::string date, kernel;
};

std::filesystem::path last_path() {
  return (std::filesystem::path(KILN_TEST_DATA) / ".." / ".." / "bench" / "results" / "param_bench_last.csv")
      .lexically_normal();
}

std::map<std::string, Last> read_last() {
  std::map<std::string, Last> out;
  std::ifstream f(last_path());
  std::string line;
  std::getline(f, line);  // header
  while (std::getline(f, line)) {
    std::stringstream ss(line);
    std::string name, u, l, t, d, k;
    if (std::getline(ss, name, ',') && std::getline(ss, u, ',') && std::getline(ss, l, ',') &&
        std::getline(ss, t, ',') && std::getline(ss, d, ',') && std::getline(ss, k))
      out[name] = {std::atof(u.c_str()), std::atof(l.c_str()), std::atof(t.c_str()), d, k};
  }
  return out;
}

// Replaces (or adds) one mesh's line: written to a temporary name and renamed, so that a run
// stopped half-way leaves the last figures whole. Each sweep size runs in its own process.
void save_last(const std::string& name, const Last& now) {
  std::map<std::string, Last> all = read_last();
  all[name] = now;
  const std::filesystem::path path = last_path(), tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp);
    f << "mesh,utilization,seam_length,seconds,date,kernel\n";
    for (const auto& [n, l] : all) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "%s,%.4f,%.2f,%.2f,%s,%s\n", n.c_str(), l.utilization, l.seam_length, l.seconds,
                    l.date.c_str(), l.kernel.c_str());
      f << buf;
    }
  }
  std::filesystem::rename(tmp, path);
}

std::string kernel() {
  utsname u{};
  uname(&u);
  return u.release;
}

std::string today() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d", std::gmtime(&t));
  return buf;
}

void row(const std::string& name, kiln::Model& model) {
  for (kiln::Object& o : model.objects) o.uvs.clear();
  auto t0 = std::chrono::steady_clock::now();
  kiln::AtlasReport r = kiln::build_atlas(model, {});
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const kiln::UvMetrics& m = r.metrics;
  const std::map<std::string, Last> last = read_last();
  char before[192] = "none";
  if (auto it = last.find(name); it != last.end())
    std::snprintf(before, sizeof before, "%.3f, %.1f, %.2f s (%s, %s)", it->second.utilization, it->second.seam_length,
                  it->second.seconds, it->second.date.c_str(), it->second.kernel.c_str());
  std::printf("| %s | %zu | %zu | %.3f | %.4f | %.2f | %.4f | %zu | %zu | %.3f | %.1f | %.2f (seg %.2f, param %.2f, pack %.2f) | %.2f | %.0f | %s |\n",
              name.c_str(), model.triangle_count(), r.charts, m.utilization, m.stretch_l2, m.stretch_linf,
              m.angle_distortion, m.flipped, m.overlaps, m.seam_ratio, m.seam_length, wall, r.seconds_segment,
              r.seconds_parametrize, r.seconds_pack, wall / double(model.triangle_count()) * 1e6, peak_mb(), before);
  if (std::getenv("KILN_BENCH_SAVE")) save_last(name, {m.utilization, m.seam_length, wall, today(), kernel()});
  std::fflush(stdout);
}

using OmMesh = OpenMesh::TriMesh_ArrayKernelT<>;

// The sweep's scan: the bunny decimated to 25k triangles, Loop-subdivided `levels` times.
kiln::Model subdivided_scan(int levels) {
  OmMesh mesh;
  std::string path = std::string(KILN_TEST_DATA) + "/meshes/stanford-bunny.obj";
  if (!OpenMesh::IO::read_mesh(mesh, path)) throw std::runtime_error(path + ": cannot read");
  OpenMesh::Decimater::DecimaterT<OmMesh> decimater(mesh);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  decimater.add(quadric);
  decimater.initialize();
  decimater.decimate_to_faces(0, 25000);
  mesh.garbage_collection();
  OpenMesh::Subdivider::Uniform::LoopT<OmMesh> loop;
  loop.attach(mesh);
  loop(size_t(levels));
  loop.detach();
  kiln::Object o;
  o.name = "bunny-loop" + std::to_string(levels);
  for (auto v : mesh.vertices()) {
    auto p = mesh.point(v);
    o.positions.push_back({p[0], p[1], p[2]});
  }
  for (auto f : mesh.faces()) {
    std::array<uint32_t, 3> t{};
    int k = 0;
    for (auto v : mesh.fv_range(f)) t[k++] = uint32_t(v.idx());
    o.triangles.push_back(t);
  }
  kiln::Model m;
  m.objects.push_back(std::move(o));
  return m;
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
  // Arguments: --big adds the 1M-triangle sphere; --save records this run as the last figures;
  // other arguments are reference mesh names (or paths) to run instead of all of them, e.g. for
  // `valgrind --tool=callgrind param_bench woody`.
  bool big = false, sweep = false;
  std::vector<std::string> names;
  if (argc == 3 && std::strcmp(argv[1], "--sweep-level") == 0) {  // one size of the sweep (see below)
    kiln::Model m = subdivided_scan(std::atoi(argv[2]));
    row(m.objects[0].name, m);
    return 0;
  }
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--big") == 0)
      big = true;
    else if (std::strcmp(argv[i], "--sweep") == 0)
      sweep = true;
    else if (std::strcmp(argv[i], "--save") == 0)
      setenv("KILN_BENCH_SAVE", "1", 1);  // inherited by the sweep's processes
    else
      names.push_back(argv[i]);
  }
  if (names.empty() && sweep) names = {"none"};
  if (names.empty())
    names = {"spot", "stanford-bunny", "fandisk", "rocker-arm", "cheburashka", "teapot", "suzanne", "woody"};
  utsname u{};
  uname(&u);
  std::printf("kiln param_bench: %s, %d threads, %s %s\n\n", cpu_model().c_str(), tbb::info::default_concurrency(),
              u.sysname, u.release);
  std::printf("| mesh | triangles | charts | utilization | L2 stretch | Linf stretch | angle | flipped | overlapping texels | seam ratio | seam length | seconds | us/triangle | peak MB | last: utilization, seam length, seconds |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const std::string& name : names) {
    try {
      std::filesystem::path path = name;
      if (!std::filesystem::exists(path)) path = std::filesystem::path(KILN_TEST_DATA) / "meshes" / (name + ".obj");
      kiln::Model m = kiln::load_mesh(path);
      row(name, m);
    } catch (const std::exception& e) {
      if (name != "none") std::printf("| %s | failed: %s |\n", name.c_str(), e.what());
    }
  }
  int sweep_from = 1, sweep_to = 4;
  if (const char* only = std::getenv("KILN_SWEEP_LEVEL")) sweep_from = sweep_to = std::atoi(only);  // for profiling one size
  for (int levels = sweep_from; sweep && levels <= sweep_to; ++levels) {
    std::fflush(stdout);
    pid_t child = fork();
    if (child == 0) {
      // A fresh image of this program: a forked child keeps only the forking thread, and TBB,
      // once started by the meshes above, would run the child's work on that one thread.
      const std::string level = std::to_string(levels);
      execl("/proc/self/exe", argv[0], "--sweep-level", level.c_str(), static_cast<char*>(nullptr));
      std::perror("param_bench: exec /proc/self/exe");
      _exit(1);
    }
    int status = 0;
    waitpid(child, &status, 0);
  }
  if (big) {
    kiln::Model m = bumpy_sphere(1000000);
    row("bumpy-sphere-1M", m);
  }
  return 0;
}
