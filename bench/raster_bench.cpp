// Rasterization throughput: texels/s and triangles/s at 1k^2, 4k^2 and 8k^2 for a generated
// 10k- and 1M-triangle mesh, with the G-buffer's bytes per texel and each run's peak RSS.
// Plain main (no Google Benchmark registration): each configuration runs in a forked child so
// its peak RSS (getrusage ru_maxrss) is its own. Usage: raster_bench [supersample]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "kiln/raster/rasterize.h"

namespace {

// A jittered grid of quads over the unit square split along random diagonals: `triangles`
// triangles (rounded to a grid), covering every texel once, like a dense packed atlas.
kiln::Model grid_mesh(size_t triangles) {
  const int n = int(std::sqrt(double(triangles) / 2));
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  kiln::Object o;
  kiln::CornerAttribute<kiln::Vec2> uv;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      double u = double(i) / n, v = double(j) / n;
      if (i > 0 && i < n) u += jitter(rng) / n;
      if (j > 0 && j < n) v += jitter(rng) / n;
      uv.values.push_back({u, v});
      o.positions.push_back({u, v, 0});
    }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n) + 2, d = a + uint32_t(n) + 1;
      if (rng() & 1) {
        o.triangles.push_back({a, b, c});
        o.triangles.push_back({a, c, d});
      } else {
        o.triangles.push_back({a, b, d});
        o.triangles.push_back({b, c, d});
      }
    }
  for (const auto& t : o.triangles)
    for (uint32_t v : t) uv.index.push_back(v);
  o.uvs.push_back(uv);
  kiln::Model m;
  m.objects.push_back(std::move(o));
  return m;
}

void run(size_t triangles, int size, int supersample) {
  const kiln::Model m = grid_mesh(triangles);
  kiln::RasterOptions opt;
  opt.width = opt.height = size;
  opt.supersample = supersample;
  const auto t0 = std::chrono::steady_clock::now();
  const kiln::GBuffer g = kiln::rasterize(m, opt);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double texels = double(size) * size;
  std::printf("%9zu %6d %3d %9.3f %12.3g %12.3g %10zu %10.1f %12.1f\n", m.triangle_count(), size, supersample, s,
              texels / s, double(m.triangle_count()) / s, sizeof(kiln::TexelSample) * size_t(supersample),
              double(ru.ru_maxrss) / 1024.0, double(ru.ru_maxrss) * 1024.0 / texels);
  std::fflush(stdout);
  if (g.stats.covered_texels != size_t(size) * size) std::printf("  (covered %zu texels)\n", g.stats.covered_texels);
}

}  // namespace

int main(int argc, char** argv) {
  const int supersample = argc > 1 ? std::atoi(argv[1]) : 1;
  if (argc > 2 || supersample < 1 || supersample > 256) {
    std::fprintf(stderr, "usage: raster_bench [supersample in 1..256]\n");
    return 2;
  }
  std::printf("%9s %6s %3s %9s %12s %12s %10s %10s %12s\n", "triangles", "size", "N", "seconds", "texels/s",
              "triangles/s", "GB B/texel", "peak MiB", "peak B/texel");
  std::fflush(stdout);
  for (size_t tris : {size_t(10000), size_t(1000000)})
    for (int size : {1024, 4096, 8192}) {
      const pid_t pid = fork();
      if (pid == 0) {
        run(tris, size, supersample);
        std::_Exit(0);
      }
      int status = 0;
      waitpid(pid, &status, 0);
      if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::printf("%9zu %6d failed\n", tris, size);
    }
  return 0;
}
