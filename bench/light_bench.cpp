// What accuracy costs: kiln's irradiance bake of the lit benchmark scene (bench/data, made by
// scripts/blender/make_light_scene.py) at increasing --samples, --target-error and
// --target-rmse, against kiln's own high-sample reference and against Blender 3.4's Cycles
// DIFFUSE bake of the same scene (scripts/blender/bake_light_scene.py), with Blender's own curve
// beside it.
//
//   light_bench [--scene bench/data/light_scene.json] [--blender DIR] [--size 1024]
//               [--samples 16,64,256,1024] [--targets 0.05,0.02,0.01] [--rmse-targets 0.01,0.005]
//               [--ref-samples 4096]
//               [--ref FILE.exr] [--bounces 4] [--threads 2] [--leaks move|off|discard]
//               [--footprint W] [--denoise] [--out DIR]
// --footprint: LightBakeSettings::footprint (0.5 gathers each texel over half a texel, as Cycles).
// --denoise: the runs (not the reference) denoised (LightBakeSettings::denoise), their error
// against the reference then includes the filter's bias.
//
// DIR (--blender) holds blender_diffuse_<N>spp.exr and blender_times.csv; the largest N is
// Blender's reference. Blender stores E/π, kiln E (lux): Blender's values are multiplied by π.
// Texels compared: those whose center kiln covers (raster, texel centers) and Blender baked
// (alpha 1, margin 0); for Blender's own curve, those Blender baked.
//
// Measures, over the RGB values of the compared texels:
//   rmse       sqrt(mean (x - r)^2), lux;  rel_rmse = rmse / mean r
//   rel_l1     Σ|x - r| / Σ r                      (the mean relative difference of the map)
//   texel_rel  mean over texels of |Y(x) - Y(r)| / Y(r), luminance, texels with Y(r) >= 5% of the
//              mean (fully shadowed texels have no meaningful relative difference)
//   bias       Σx / Σr - 1
//   interior   rel_rmse over interior texels only: compared texels whose 8 neighbours are all
//              compared (away from chart borders)
//   off10      the share of texels with Y(r) >= 5% of the mean whose |Y(x) - Y(r)| > 0.1 Y(r)
//   *_valid    interior and off10 against Blender over the valid texels only: without the texels
//              kiln finds inside or under geometry (the floor under a box), which it moves out
//              (--leaks move) where Cycles leaves them dark. They are found by a bake with
//              --leaks discard, padding 0 and 16 samples: the texels it leaves at exactly 0.
// kiln's reference is baked with seed 1 and the runs with seed 0, so its noise is independent of
// theirs (a run's RMSE against it is sqrt(σ_run² + σ_ref²)); bake Blender's reference with
// --seed 1 for the same reason.
// Writes OUT/light_curve.csv, OUT/light_curve.svg (relative RMSE against CPU seconds, log-log),
// OUT/kiln_ref_<N>spp.exr (reused by --ref), and prints per-object biases against Blender.
#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"

using namespace kiln;

namespace {

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a;
  f >> a;
  return a;
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  write_atomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f << text;
    if (!f.flush()) throw Error(tmp.string() + ": cannot write");
  });
}

double lum(const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

struct Metrics {
  double rmse = 0, rel_rmse = 0, rel_l1 = 0, texel_rel = 0, bias = 0, interior = 0, off10 = 0;
  size_t texels = 0;
};

// x and r: RGB(A) images of one size; mask: texels to compare.
Metrics compare(const Image& x, const Image& r, const std::vector<uint8_t>& mask) {
  Metrics m;
  double se = 0, ad = 0, sx = 0, sr = 0, lsum = 0;
  std::vector<std::pair<double, double>> lums;
  for (size_t t = 0; t < mask.size(); ++t) {
    if (!mask[t]) continue;
    const float* a = x.pixels.data() + t * size_t(x.channels);
    const float* b = r.pixels.data() + t * size_t(r.channels);
    for (int c = 0; c < 3; ++c) {
      double d = double(a[c]) - b[c];
      se += d * d, ad += std::abs(d), sx += a[c], sr += b[c];
    }
    lums.push_back({lum(a), lum(b)});
    lsum += lum(b);
    ++m.texels;
  }
  if (!m.texels || sr <= 0) return m;
  double mean = sr / (3.0 * double(m.texels));
  m.rmse = std::sqrt(se / (3.0 * double(m.texels)));
  m.rel_rmse = m.rmse / mean;
  m.rel_l1 = ad / sr;
  m.bias = sx / sr - 1;
  double floor = 0.05 * lsum / double(m.texels), rel = 0;
  size_t n = 0, off = 0;
  for (auto [a, b] : lums)
    if (b >= floor) rel += std::abs(a - b) / b, off += std::abs(a - b) > 0.1 * b, ++n;
  m.texel_rel = n ? rel / double(n) : 0;
  m.off10 = n ? double(off) / double(n) : 0;
  // Interior texels: the same RMSE over mean, away from chart borders.
  const int w = x.width, h = x.height;
  double ise = 0, isr = 0;
  size_t in = 0;
  for (int y = 1; y + 1 < h; ++y)
    for (int xx = 1; xx + 1 < w; ++xx) {
      const size_t t = size_t(y) * w + xx;
      bool inner = mask[t];
      for (int dy = -1; dy <= 1 && inner; ++dy)
        for (int dx = -1; dx <= 1 && inner; ++dx) inner = mask[size_t(y + dy) * w + xx + dx];
      if (!inner) continue;
      const float* a = x.pixels.data() + t * size_t(x.channels);
      const float* b = r.pixels.data() + t * size_t(r.channels);
      for (int c = 0; c < 3; ++c) ise += (double(a[c]) - b[c]) * (double(a[c]) - b[c]), isr += b[c];
      ++in;
    }
  if (in && isr > 0) m.interior = std::sqrt(ise / (3.0 * double(in))) / (isr / (3.0 * double(in)));
  return m;
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

struct Row {
  std::string tool;
  int samples = 0;
  double target = 0, wall = 0, cpu = 0, samples_mean = 0, est_error = -1;
  size_t rays = 0;
  Metrics own, vs_blender, vs_blender_valid;
  bool has_blender = false;
  std::string load;
};

struct BlenderRun {
  int samples = 0;
  double wall = 0, cpu = 0;
  std::string load;
  Image image;  // ×π: lux
};

std::vector<BlenderRun> read_blender(const std::filesystem::path& dir) {
  std::vector<BlenderRun> runs;
  std::ifstream f(dir / "blender_times.csv");
  if (!f) throw Error((dir / "blender_times.csv").string() + ": cannot open (run scripts/blender/bake_light_scene.py)");
  std::string line;
  std::getline(f, line);  // header: samples,size,threads,bounces,bake_wall_s,bake_cpu_s,process_s,loadavg
  std::map<int, BlenderRun> latest;
  while (std::getline(f, line)) {
    auto v = split(line);
    if (v.size() < 8) continue;
    BlenderRun r;
    r.samples = std::stoi(v[0]);
    r.wall = std::stod(v[4]);
    r.cpu = std::stod(v[5]);
    r.load = v[7];
    latest[r.samples] = r;  // the last run of each count is the one whose image is on disk
  }
  for (auto& [n, r] : latest) {
    r.image = read_image(dir / ("blender_diffuse_" + std::to_string(n) + "spp.exr"));
    if (r.image.channels != 4) throw Error("blender_diffuse_" + std::to_string(n) + "spp.exr: expected RGBA");
    for (size_t t = 0; t < r.image.pixels.size(); t += 4)
      for (int c = 0; c < 3; ++c) r.image.pixels[t + size_t(c)] *= float(M_PI);
    runs.push_back(std::move(r));
  }
  return runs;
}

// The plot: relative RMSE against the bake's CPU seconds, log-log, one polyline per tool.
void write_svg(const std::vector<Row>& rows, const std::filesystem::path& path) {
  const double W = 640, H = 420, L = 70, R = 20, T = 30, B = 50;
  double x0 = 1e300, x1 = 0, y0 = 1e300, y1 = 0;
  for (const Row& r : rows)
    if (r.cpu > 0 && r.own.rel_rmse > 0) {
      x0 = std::min(x0, r.cpu), x1 = std::max(x1, r.cpu);
      y0 = std::min(y0, r.own.rel_rmse), y1 = std::max(y1, r.own.rel_rmse);
    }
  if (x1 <= 0) return;
  x0 = std::pow(10, std::floor(std::log10(x0))), x1 = std::pow(10, std::ceil(std::log10(x1)));
  y0 = std::pow(10, std::floor(std::log10(y0))), y1 = std::pow(10, std::ceil(std::log10(y1)));
  auto px = [&](double x) { return L + (std::log10(x) - std::log10(x0)) / (std::log10(x1) - std::log10(x0)) * (W - L - R); };
  auto py = [&](double y) { return H - B - (std::log10(y) - std::log10(y0)) / (std::log10(y1) - std::log10(y0)) * (H - T - B); };
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << W << "' height='" << H << "' font-family='sans-serif' font-size='12'>\n";
  s << "<rect width='100%' height='100%' fill='white'/>\n";
  s << "<text x='" << W / 2 << "' y='18' text-anchor='middle'>Irradiance bake, relative RMSE against each tool's own reference</text>\n";
  for (double d = x0; d <= x1 * 1.001; d *= 10) {
    s << "<line x1='" << px(d) << "' y1='" << T << "' x2='" << px(d) << "' y2='" << H - B << "' stroke='#ddd'/>";
    s << "<text x='" << px(d) << "' y='" << H - B + 16 << "' text-anchor='middle'>" << d << "</text>\n";
  }
  for (double d = y0; d <= y1 * 1.001; d *= 10) {
    s << "<line x1='" << L << "' y1='" << py(d) << "' x2='" << W - R << "' y2='" << py(d) << "' stroke='#ddd'/>";
    s << "<text x='" << L - 6 << "' y='" << py(d) + 4 << "' text-anchor='end'>" << d << "</text>\n";
  }
  s << "<text x='" << (L + W - R) / 2 << "' y='" << H - 12 << "' text-anchor='middle'>bake CPU seconds (2 threads)</text>\n";
  s << "<text transform='translate(16," << (T + H - B) / 2 << ") rotate(-90)' text-anchor='middle'>relative RMSE</text>\n";
  struct Series { std::string tool, label, color; };
  const Series series[] = {{"kiln", "kiln --samples", "#c0392b"}, {"kiln-adaptive", "kiln --target-error", "#e67e22"},
                           {"kiln-rmse", "kiln --target-rmse", "#27ae60"}, {"blender", "Blender 3.4 Cycles", "#2c3e50"}};
  int k = 0;
  for (const Series& se : series) {
    std::vector<const Row*> pts;
    for (const Row& r : rows)
      if (r.tool == se.tool && r.cpu > 0 && r.own.rel_rmse > 0) pts.push_back(&r);
    if (pts.empty()) continue;
    std::sort(pts.begin(), pts.end(), [](const Row* a, const Row* b) { return a->cpu < b->cpu; });
    s << "<polyline fill='none' stroke='" << se.color << "' stroke-width='2' points='";
    for (const Row* r : pts) s << px(r->cpu) << "," << py(r->own.rel_rmse) << " ";
    s << "'/>\n";
    for (const Row* r : pts) {
      s << "<circle cx='" << px(r->cpu) << "' cy='" << py(r->own.rel_rmse) << "' r='3.5' fill='" << se.color << "'/>";
      char lab[32];
      if (r->target > 0) std::snprintf(lab, sizeof lab, "%s%g", r->tool == "kiln-rmse" ? "r" : "e", r->target);
      else std::snprintf(lab, sizeof lab, "%d", r->samples);
      s << "<text x='" << px(r->cpu) + 5 << "' y='" << py(r->own.rel_rmse) - 5 << "' font-size='10' fill='" << se.color << "'>" << lab << "</text>\n";
    }
    s << "<line x1='" << W - R - 170 << "' y1='" << T + 14 + 16 * k << "' x2='" << W - R - 150 << "' y2='" << T + 14 + 16 * k
      << "' stroke='" << se.color << "' stroke-width='2'/><text x='" << W - R - 145 << "' y='" << T + 18 + 16 * k << "'>"
      << se.label << "</text>\n";
    ++k;
  }
  s << "</svg>\n";
  std::string text = s.str();
  write_text(path, text);
}

}  // namespace

int main(int argc, char** argv) {
  std::filesystem::path scene_file = std::filesystem::path(KILN_TEST_DATA) / "../../bench/data/light_scene.json";
  std::filesystem::path blender_dir, out_dir = "bench/results", ref_file;
  int size = 1024, ref_samples = 4096, bounces = 4, threads = 2;
  LeakMode leaks = LightBakeSettings{}.leaks;  // kiln's default (move)
  double footprint = LightBakeSettings{}.footprint;
  bool denoise = false;
  std::string samples_list = "16,64,256,1024", targets_list = "0.05,0.02,0.01", rmse_list;
  for (int i = 1; i < argc; i += 2) {
    if (std::string(argv[i]) == "--denoise") {  // the one flag without a value
      denoise = true, --i;
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "light_bench: %s needs a value\n", argv[i]);
      return 2;
    }
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--scene") scene_file = v;
    else if (a == "--blender") blender_dir = v;
    else if (a == "--size") size = std::stoi(v);
    else if (a == "--samples") samples_list = v;
    else if (a == "--targets") targets_list = v == "none" ? "" : v;
    else if (a == "--rmse-targets") rmse_list = v;
    else if (a == "--ref-samples") ref_samples = std::stoi(v);
    else if (a == "--ref") ref_file = v;
    else if (a == "--bounces") bounces = std::stoi(v);
    else if (a == "--threads") threads = std::stoi(v);
    else if (a == "--out") out_dir = v;
    else if (a == "--footprint") footprint = std::stod(v);
    else if (a == "--leaks" && (v == "move" || v == "off" || v == "discard"))
      leaks = v == "move" ? LeakMode::Move : v == "off" ? LeakMode::Off : LeakMode::Discard;
    else {
      std::fprintf(stderr, "light_bench: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  try {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    std::filesystem::create_directories(out_dir);
    Scene scene = load_scene(scene_file);
    LightBakeSettings base;
    base.width = base.height = size;
    base.padding = 0;
    base.bounces = bounces;
    base.leaks = leaks;
    base.footprint = footprint;

    // Texels whose center kiln covers, and which object owns them.
    RasterOptions ro;
    ro.width = ro.height = size;
    ro.uv_set = 1;
    GBuffer g = rasterize(scene.model, ro);
    const size_t texels = size_t(size) * size;
    std::vector<uint8_t> kiln_mask(texels, 0);
    std::vector<uint32_t> object(texels, kNoTriangle);
    for (size_t t = 0; t < texels; ++t)
      if (g.samples[t].covered()) kiln_mask[t] = 1, object[t] = g.samples[t].object;

    // target: --target-error, or with rmse --target-rmse.
    auto run = [&](int samples, double target, const char* tool, uint32_t seed, bool rmse = false) {
      LightBakeSettings s = base;
      s.seed = seed;
      s.samples = samples;
      (rmse ? s.target_rmse : s.target_error) = target;
      if (target > 0) s.max_samples = 4096;
      s.denoise = denoise && (rmse || target <= 0) && std::string(tool) != "kiln-ref";
      std::string load = loadavg();
      double c0 = cpu_seconds();
      auto w0 = std::chrono::steady_clock::now();
      LightBakeResult r = bake_lighting(scene, s);
      Row row;
      row.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      row.cpu = cpu_seconds() - c0;
      row.tool = tool, row.samples = samples, row.target = target, row.load = load;
      row.rays = r.rays, row.samples_mean = r.samples_mean, row.est_error = r.rms_relative_error;
      std::printf("kiln %s %d target %g: %.2f s wall, %.2f s CPU, %zu rays, %.1f samples/texel, est. rel. error %.4f (load %s)\n",
                  tool, samples, target, row.wall, row.cpu, r.rays, r.samples_mean, r.rms_relative_error, load.c_str());
      std::fflush(stdout);
      return std::make_pair(row, std::move(r.maps.at(0).image));
    };

    // kiln's reference.
    Image ref;
    if (!ref_file.empty()) {
      ref = read_image(ref_file);
    } else {
      auto [row, image] = run(ref_samples, 0, "kiln-ref", 1);  // its own seed: independent of the runs
      ref = std::move(image);
      write_image(ref, out_dir / ("kiln_ref_" + std::to_string(ref_samples) + "spp.exr"));
    }
    if (ref.width != size || ref.height != size) throw Error("kiln reference: size differs from --size");

    std::vector<BlenderRun> blender;
    if (!blender_dir.empty()) blender = read_blender(blender_dir);
    const BlenderRun* bref = blender.empty() ? nullptr : &blender.back();
    std::vector<uint8_t> both(texels, 0), bmask(texels, 0);
    if (bref) {
      if (bref->image.width != size || bref->image.height != size) throw Error("Blender bakes: size differs from --size");
      size_t only_k = 0, only_b = 0;
      for (size_t t = 0; t < texels; ++t) {
        bmask[t] = bref->image.pixels[t * 4 + 3] > 0.5f;
        both[t] = bmask[t] && kiln_mask[t];
        only_k += kiln_mask[t] && !bmask[t], only_b += bmask[t] && !kiln_mask[t];
      }
      std::printf("texels: kiln covers %zu, Blender %zu, both %zu (kiln only %zu, Blender only %zu)\n",
                  size_t(std::count(kiln_mask.begin(), kiln_mask.end(), 1)), size_t(std::count(bmask.begin(), bmask.end(), 1)),
                  size_t(std::count(both.begin(), both.end(), 1)), only_k, only_b);
    }

    // The valid texels of `both` (see *_valid above).
    std::vector<uint8_t> valid = both;
    if (bref && leaks != LeakMode::Off) {
      LightBakeSettings s = base;
      s.leaks = LeakMode::Discard;
      s.samples = 16;
      const Image d = bake_lighting(scene, s).maps.at(0).image;
      size_t invalid = 0;
      for (size_t t = 0; t < texels; ++t)
        if (both[t] && d.pixels[t * 3] == 0 && d.pixels[t * 3 + 1] == 0 && d.pixels[t * 3 + 2] == 0)
          valid[t] = 0, ++invalid;
      std::printf("texels inside geometry (left out of *_valid): %zu\n", invalid);
    }
    std::vector<Row> rows;
    auto against_blender = [&](Row& row, const Image& image) {
      row.vs_blender = compare(image, bref->image, both);
      row.vs_blender_valid = compare(image, bref->image, valid);
      row.has_blender = true;
    };
    auto finish = [&](Row row, const Image& image) {
      row.own = compare(image, ref, kiln_mask);
      if (bref) against_blender(row, image);
      rows.push_back(row);
    };
    for (const std::string& n : split(samples_list)) {
      auto [row, image] = run(std::stoi(n), 0, "kiln", 0);
      finish(row, image);
    }
    for (const std::string& e : split(targets_list)) {
      auto [row, image] = run(16, std::stod(e), "kiln-adaptive", 0);
      finish(row, image);
    }
    for (const std::string& e : split(rmse_list)) {
      auto [row, image] = run(16, std::stod(e), "kiln-rmse", 0, true);
      finish(row, image);
    }
    {  // kiln's reference against Blender's.
      Row row;
      row.tool = "kiln-ref", row.samples = ref_samples;
      row.own = compare(ref, ref, kiln_mask);
      if (bref) against_blender(row, ref);
      rows.push_back(row);
    }
    for (const BlenderRun& b : blender) {
      Row row;
      row.tool = &b == bref ? "blender-ref" : "blender";
      row.samples = b.samples, row.wall = b.wall, row.cpu = b.cpu, row.load = b.load;
      row.own = compare(b.image, bref->image, bmask);
      row.vs_blender = compare(b.image, ref, both);  // here: against kiln's reference
      row.vs_blender_valid = compare(b.image, ref, valid);
      row.has_blender = true;
      rows.push_back(row);
    }

    // Per object: where a systematic difference lives.
    if (bref) {
      std::printf("per object, kiln reference (%d spp) against Blender (%d spp), texels both cover:\n", ref_samples, bref->samples);
      for (uint32_t o = 0; o < scene.model.objects.size(); ++o) {
        std::vector<uint8_t> m(texels, 0);
        for (size_t t = 0; t < texels; ++t) m[t] = both[t] && object[t] == o;
        Metrics k = compare(ref, bref->image, m);
        std::printf("  %-10s %7zu texels  bias %+7.3f%%  rel_l1 %6.3f%%  texel_rel %6.3f%%\n",
                    scene.model.objects[o].name.c_str(), k.texels, 100 * k.bias, 100 * k.rel_l1, 100 * k.texel_rel);
      }
    }

    std::ostringstream csv;
    csv << "tool,samples,target_error,wall_s,cpu_s,rays,samples_mean,est_rel_error,rmse_own,rel_rmse_own,rel_l1_own,"
           "rmse_other,rel_rmse_other,rel_l1_other,texel_rel_other,bias_other,texels_other,loadavg,"
           "interior_own,off10_own,interior_other,off10_other,interior_valid_other,off10_valid_other\n";
    for (const Row& r : rows) {
      char line[512];
      std::snprintf(line, sizeof line,
                    "%s,%d,%g,%.3f,%.3f,%zu,%.2f,%.5f,%.6g,%.5f,%.5f,%.6g,%.5f,%.5f,%.5f,%+.5f,%zu,%s,%.5f,%.5f,%.5f,%.5f,%.5f,"
                    "%.5f\n",
                    r.tool.c_str(), r.samples, r.target, r.wall, r.cpu, r.rays, r.samples_mean, r.est_error, r.own.rmse,
                    r.own.rel_rmse, r.own.rel_l1, r.vs_blender.rmse, r.vs_blender.rel_rmse, r.vs_blender.rel_l1, r.vs_blender.texel_rel,
                    r.vs_blender.bias, r.vs_blender.texels, r.load.c_str(), r.own.interior, r.own.off10,
                    r.vs_blender.interior, r.vs_blender.off10, r.vs_blender_valid.interior, r.vs_blender_valid.off10);
      csv << line;
    }
    std::string text = csv.str();
    write_text(out_dir / "light_curve.csv", text);
    std::fputs(text.c_str(), stdout);
    write_svg(rows, out_dir / "light_curve.svg");
    std::printf("wrote %s, %s\n", (out_dir / "light_curve.csv").c_str(), (out_dir / "light_curve.svg").c_str());
    std::printf("columns *_own: against the tool's own reference; *_other: kiln rows against Blender's %d-sample bake, "
                "Blender rows against kiln's reference\n", bref ? bref->samples : 0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "light_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
