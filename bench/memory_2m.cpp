// Peak memory of a big bake: a generated high mesh of ~2M triangles (a finely tessellated sphere
// with a smooth radial displacement) onto a coarse low sphere with spherical-projection UVs, normal
// + AO at 4096^2 (AO with few samples, so the run stays short). The target (issue 5) is a peak
// RSS of at most 8 GiB.
//
//   memory_2m [--size 4096] [--rings 708] [--samples 16] [--maps normal,ao] [--threads N]
//
// Prints the resident set at each stage the baker reports (VmRSS and the high-water mark VmHWM
// of /proc/self/status), so the stage that dominates the peak is visible, then the peak RSS
// (getrusage ru_maxrss), wall and CPU time.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>

#include "kiln/bake/bake.h"
#include "kiln/param/projection.h"
#include "process_stats.h"
#include "sphere_mesh.h"

using namespace kiln;
using kiln::bench::cpu_now;
using kiln::bench::status_kb;
using kiln::bench::sphere;

namespace {

std::string mib(long kb) {
  char b[32];
  std::snprintf(b, sizeof b, "%.0f MiB", kb / 1024.0);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  int size = 4096, rings = 708, samples = 16, threads = 0;  // 708 rings x 1416 segments: 2.0M triangles
  std::string maps = "normal,ao";
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--size") size = std::atoi(v.c_str());
    else if (a == "--rings") rings = std::atoi(v.c_str());
    else if (a == "--samples") samples = std::atoi(v.c_str());
    else if (a == "--maps") maps = v;
    else if (a == "--threads") threads = std::atoi(v.c_str());
    else {
      std::fprintf(stderr, "memory_2m: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
  try {
    auto t0 = std::chrono::steady_clock::now();
    double c0 = cpu_now();
    Model high = sphere(rings, 2 * rings, 0.02);
    Model low = sphere(32, 64, 0.0);
    project(low, ProjectionOptions{});
    std::printf("high: %zu triangles, %zu vertices; low: %zu triangles; RSS after generating %s\n",
                high.triangle_count(), high.vertex_count(), low.triangle_count(), mib(status_kb("VmRSS")).c_str());

    BakeSettings st;
    std::stringstream list(maps);
    for (std::string m; std::getline(list, m, ',');) st.maps.push_back(parse_map(m));
    st.width = st.height = size;
    st.high = &high;
    st.occlusion.samples = samples;
    st.occlusion.distance = 0.1;
    std::string stage;
    auto t_stage = std::chrono::steady_clock::now();
    st.progress = [&](std::string_view what_view, double) {
      const std::string what(what_view);
      if (what == stage) return;
      double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_stage).count();
      std::printf("  %-22s RSS %9s  peak so far %9s  (%.1f s after the previous stage began)\n", what.c_str(),
                  mib(status_kb("VmRSS")).c_str(), mib(status_kb("VmHWM")).c_str(), s);
      std::fflush(stdout);
      stage = what;
      t_stage = std::chrono::steady_clock::now();
    };
    auto tb = std::chrono::steady_clock::now();
    BakeResult r = bake(low, st);
    double bake_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - tb).count();
    std::printf("after bake: RSS %s (the result's images)\n", mib(status_kb("VmRSS")).c_str());
    for (const MapStats& m : r.stats)
      std::printf("  %-12s %.1f s, %zu rays, %.2f Mrays/s\n", m.name.c_str(), m.seconds, m.rays, m.rays_per_second * 1e-6);
    std::printf("raster %.1f s, scene %.1f s, primary %.1f s, maps %.1f s; missed texels %zu\n", r.seconds_raster,
                r.seconds_scene, r.seconds_primary, r.seconds_maps, r.missed_texels);
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("peak RSS %.2f GiB (ru_maxrss %ld kB); bake %.1f s wall; whole run %.1f s wall, %.1f s CPU; target <= 8 GiB: %s\n",
                u.ru_maxrss / 1048576.0, u.ru_maxrss, bake_s, wall, cpu_now() - c0,
                u.ru_maxrss <= 8L * 1024 * 1024 ? "met" : "NOT met");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "memory_2m: %s\n", e.what());
    return 1;
  }
  return 0;
}
