// What computed textures cost (issue: "Designing textures"):
//
// 1. Each kiln synth generator's wall time against the output size (the rock albedo Blender
//    packed, 128^2, is the exemplar), best of `--repeats` runs.
// 2. What antialiasing a solid texture costs against the error it leaves. A high-frequency fBm
//    (--frequencies cycles per unit, 8 octaves) on the unit plane z = 0, one texel = 1/N units, as
//    bake_solid evaluates it (solid_value at the texel's sample points, the footprint 1/N):
//    frequency clamping at 1, 4, 16, 64 samples per texel, and no clamping at the same counts
//    (supersampling alone). The reference is each texel's box average of the unclamped texture
//    over 32 x 32 points; the error is the RMS difference from it over the map, in [0, 1] units.
//
//   synth_bench [--sizes 128,256,512,1024] [--rd-max 512] [--repeats 3] [--texels 128]
//               [--frequencies 10,40,200] [--out DIR]
//
// Prints both tables and writes them as DIR/synth_cost.csv and DIR/solid_antialias.csv.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "kiln/bake/solid.h"
#include "kiln/raster/image.h"
#include "kiln/raster/synth.h"

using namespace kiln;

namespace {

double seconds_of(const std::function<void()>& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<int> int_list(const char* text) {
  std::vector<int> v;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) v.push_back(std::atoi(item.c_str()));
  return v;
}

void generator_costs(const std::vector<int>& sizes, int rd_max, int repeats, std::ofstream& csv) {
  const Image rock = read_image(std::string(KILN_TEST_DATA) + "/blender/rock_albedo.png");
  struct Generator {
    const char* name;
    std::function<void(int)> run;
    int max_size;
  };
  const std::vector<Generator> generators{
      {"perlin", [](int n) { synthesize_perlin({n, 6, 4, 1}); }, 1 << 30},
      {"fourier", [](int n) { synthesize_fourier({n, 2.0, 1}); }, 1 << 30},
      {"reaction-diffusion", [](int n) { synthesize_reaction_diffusion({n, 0.037, 0.06, 2.0, 10000, 1}); }, rd_max},
      {"exemplar", [&](int n) {
         ExemplarSynthSettings s;
         s.size = n, s.seed = 1;
         synthesize_exemplar(rock, s);
       }, 1 << 30},
  };
  std::printf("generator,size,seconds,megapixels_per_second\n");
  csv << "generator,size,seconds,megapixels_per_second\n";
  for (const Generator& g : generators)
    for (int n : sizes) {
      if (n > g.max_size) continue;
      double best = 1e300;
      for (int r = 0; r < repeats; ++r) best = std::min(best, seconds_of([&] { g.run(n); }));
      const double mps = double(n) * n / best / 1e6;
      std::printf("%s,%d,%.4f,%.2f\n", g.name, n, best, mps);
      csv << g.name << ',' << n << ',' << best << ',' << mps << '\n';
    }
}

// The map of the unit plane at n x n texels, k x k stratified points per texel (cell centres).
std::vector<double> solid_map(int n, int k, const SolidSettings& s, bool clamp) {
  std::vector<double> out(size_t(n) * n);
  const double footprint = clamp ? 1.0 / n : 0.0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      double sum = 0;
      for (int j = 0; j < k; ++j)
        for (int i = 0; i < k; ++i) {
          const Vec3 p{(x + (i + 0.5) / k) / n, (y + (j + 0.5) / k) / n, 0};
          sum += solid_value(p, s, footprint);
        }
      out[size_t(y) * n + x] = sum / (k * k);
    }
  return out;
}

double rms(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return std::sqrt(s / double(a.size()));
}

void antialias_costs(int n, double frequency, std::ofstream& csv) {
  SolidSettings s;
  s.pattern = SolidPattern::Fbm;
  s.frequency = frequency;
  s.octaves = 8;
  s.seed = 3;
  const std::vector<double> reference = solid_map(n, 32, s, false);
  double octaves_used = 0;
  solid_value({0.5, 0.5, 0}, s, 1.0 / n, &octaves_used);
  std::printf("\nfbm, %g cycles/unit, 8 octaves, %dx%d texels of 1/%d: clamping keeps %.2f octaves\n", frequency, n, n,
              n, octaves_used);
  std::printf("frequency,clamping,samples_per_texel,seconds,rms_error\n");
  for (bool clamp : {true, false})
    for (int k : {1, 2, 4, 8}) {
      std::vector<double> map;
      const double t = seconds_of([&] { map = solid_map(n, k, s, clamp); });
      const double e = rms(map, reference);
      std::printf("%g,%s,%d,%.4f,%.5f\n", frequency, clamp ? "on" : "off", k * k, t, e);
      csv << frequency << ',' << (clamp ? "on" : "off") << ',' << k * k << ',' << t << ',' << e << '\n';
    }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{128, 256, 512, 1024};
  int rd_max = 512, repeats = 3, texels = 128;
  std::vector<int> frequencies{10, 40, 200};
  std::filesystem::path out = "bench/results";
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--sizes") sizes = int_list(argv[i + 1]);
    else if (a == "--rd-max") rd_max = std::atoi(argv[i + 1]);
    else if (a == "--repeats") repeats = std::max(1, std::atoi(argv[i + 1]));
    else if (a == "--texels") texels = std::atoi(argv[i + 1]);
    else if (a == "--frequencies") frequencies = int_list(argv[i + 1]);
    else if (a == "--out") out = argv[i + 1];
    else {
      std::fprintf(stderr, "synth_bench: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  std::filesystem::create_directories(out);
  std::ofstream cost(out / "synth_cost.csv"), aa(out / "solid_antialias.csv");
  generator_costs(sizes, rd_max, repeats, cost);
  aa << "frequency,clamping,samples_per_texel,seconds,rms_error\n";
  for (int f : frequencies) antialias_costs(texels, f, aa);
  std::printf("\nwrote %s and %s\n", (out / "synth_cost.csv").c_str(), (out / "solid_antialias.csv").c_str());
  return 0;
}
