// Tiled bakes (kiln/pipeline/tiles.h) as a cluster runs them: every bake a `kiln` process of
// its own, its peak RSS and wall time read with wait4. The meshes are memory_2m's: a 2M-triangle
// displaced sphere (high, .glb) onto a coarse sphere with spherical UVs (low, .obj).
//
//   tile_bench [--kiln PATH] [--size 8192] [--tiles 16] [--merge-tiles 64] [--samples 4]
//              [--rings 708] [--maps normal,ao] [--dir DIR] [--no-untiled]
//
// 1. the untiled bake; 2. --tiles tiles, one process each, then `kiln merge`: each tile's peak
// RSS against the untiled bake's; 3. --merge-tiles tiles and their merge: the merge's wall time
// against the untiled bake's. The merged files are compared with the untiled bake's bytes.
// --kiln defaults to the kiln beside this executable. --no-untiled: for a bake larger than this
// machine's memory, only the tiles and their merge (nothing to compare them with).
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "kiln/mesh/io.h"
#include "kiln/param/projection.h"
#include "sphere_mesh.h"

extern char** environ;

using namespace kiln;
namespace fs = std::filesystem;

namespace {

struct ProcessRun {
  double seconds = 0;
  long peak_kb = 0;
};

// Runs argv to completion; exits the bench when it fails.
ProcessRun run(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) {
    std::fprintf(stderr, "tile_bench: cannot run %s\n", argv[0]);
    std::exit(1);
  }
  int status = 0;
  rusage u{};
  wait4(pid, &status, 0, &u);
  ProcessRun r{std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), u.ru_maxrss};
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string line;
    for (const std::string& a : args) line += a + " ";
    std::fprintf(stderr, "tile_bench: failed: %s\n", line.c_str());
    std::exit(1);
  }
  return r;
}

std::string bytes_of(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

// Every map file of `a` has the same bytes in `b`.
bool same_maps(const fs::path& a, const fs::path& b) {
  size_t n = 0;
  for (const auto& e : fs::directory_iterator(a))
    if (e.is_regular_file()) {
      ++n;
      if (bytes_of(e.path()) != bytes_of(b / e.path().filename())) return false;
    }
  return n > 0;
}

double gib(long kb) { return kb / 1048576.0; }

}  // namespace

int main(int argc, char** argv) {
  std::string kiln = (fs::path(argv[0]).parent_path() / "kiln").string();
  int size = 8192, tiles = 16, merge_tiles = 64, samples = 4, rings = 708;
  std::string maps = "normal,ao";
  fs::path dir = fs::temp_directory_path() / "kiln_tile_bench";
  bool untiled = true;
  for (int i = 1; i < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--no-untiled") {
      untiled = false, --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "tile_bench: %s needs a value\n", a.c_str());
      return 2;
    }
    const std::string v = argv[i + 1];
    if (a == "--kiln") kiln = v;
    else if (a == "--size") size = std::atoi(v.c_str());
    else if (a == "--tiles") tiles = std::atoi(v.c_str());
    else if (a == "--merge-tiles") merge_tiles = std::atoi(v.c_str());
    else if (a == "--samples") samples = std::atoi(v.c_str());
    else if (a == "--rings") rings = std::atoi(v.c_str());
    else if (a == "--maps") maps = v;
    else if (a == "--dir") dir = v;
    else {
      std::fprintf(stderr, "tile_bench: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path low = dir / "low.obj", high = dir / "high.glb";
  {
    Model h = bench::sphere(rings, 2 * rings, 0.02);
    Model l = bench::sphere(32, 64, 0.0);
    project(l, ProjectionOptions{});
    save_mesh(h, high);
    save_mesh(l, low);
    std::printf("high: %zu triangles; low: %zu triangles; %dx%d, maps %s, %d AO samples\n", h.triangle_count(),
                l.triangle_count(), size, size, maps.c_str(), samples);
  }
  auto bake_args = [&](const fs::path& out) {
    return std::vector<std::string>{kiln, "bake", "--low", low.string(), "--high", high.string(), "--maps", maps,
                                    "--size", std::to_string(size), "--samples", std::to_string(samples),
                                    "--ao-distance", "0.1", "--out", out.string(), "--quiet"};
  };
  ProcessRun whole;
  if (untiled) {
    whole = run(bake_args(dir / "whole"));
    std::printf("untiled bake: %.1f s wall, peak RSS %.2f GiB\n", whole.seconds, gib(whole.peak_kb));
  } else {
    std::printf("untiled bake: not run (--no-untiled)\n");
  }
  std::fflush(stdout);

  auto tiled = [&](int n, bool print_tiles) {
    const fs::path out = dir / ("tiles" + std::to_string(n));
    long peak = 0;
    double seconds = 0;
    for (int i = 0; i < n; ++i) {
      std::vector<std::string> a = bake_args(out);
      a.push_back("--tile");
      a.push_back(std::to_string(i) + "/" + std::to_string(n));
      const ProcessRun t = run(a);
      peak = std::max(peak, t.peak_kb), seconds += t.seconds;
      if (print_tiles) std::printf("  tile %2d/%d: %.1f s, peak RSS %.2f GiB\n", i, n, t.seconds, gib(t.peak_kb));
    }
    const ProcessRun merge = run({kiln, "merge", out.string(), "--quiet"});
    if (!untiled) {
      std::printf("%d tiles: %.1f s of tile processes, largest peak RSS %.2f GiB; merge %.1f s, peak RSS %.2f GiB\n", n,
                  seconds, gib(peak), merge.seconds, gib(merge.peak_kb));
      std::fflush(stdout);
      fs::remove_all(out);
      return;
    }
    std::printf("%d tiles: %.1f s of tile processes, largest peak RSS %.2f GiB (%.0f %% of the untiled bake's); "
                "merge %.1f s (%.1f %% of the untiled bake's time), peak RSS %.2f GiB; merged maps %s the untiled bytes\n",
                n, seconds, gib(peak), 100.0 * peak / whole.peak_kb, merge.seconds, 100.0 * merge.seconds / whole.seconds,
                gib(merge.peak_kb), same_maps(dir / "whole", out) ? "are" : "are NOT");
    std::fflush(stdout);
    fs::remove_all(out);
  };
  if (tiles > 0) tiled(tiles, true);
  if (merge_tiles > 0) tiled(merge_tiles, false);
  fs::remove_all(dir);
  return 0;
}
