// AO error against time on the golden bunny pair (tests/data/golden: extrusion 0.005, max
// distance 0.01, AO distance 0.05, 1024^2): kiln at fixed sample counts and adaptive target
// errors (per texel, --target-error, and of the map, --target-rmse), each compared with Blender
// 3.4's 1024-sample bake and with a high-sample kiln bake.
// Prints CSV and writes it, plus a log-log plot (RMSE vs seconds, SVG) with Blender's own
// points from the golden README.
//
//   ao_curve [--quick] [--samples 16,32,...] [--targets 0.04,...] [--rmse-targets 0.02,...] [--ref-samples 4096]
//            [--ref-cache FILE] [--no-kiln-ref] [--size 1024] [--out DIR]
//
// --quick: samples 16,64,256, target 0.02 and map target 0.005 (a few minutes once the
// reference is cached).
// The kiln reference (default 4096 samples) is cached as float EXR in /tmp, keyed by size and
// sample count; delete it after changing the sampler. It uses the same per-texel scrambled Sobol
// sequence as the points it judges, so rmse_vs_kiln_reference is the distance of each estimate
// from its own converged value (its error, up to the reference's own, which is ~sqrt(N/4096)
// smaller).
// seconds: wall time of the whole bake() call (raster, scene, primary rays, AO); cpu_seconds:
// the process CPU time it took (fairer on a loaded machine).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "../tests/bake/golden_metrics.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/io.h"
#include "process_stats.h"

using namespace kiln;
using kiln::bench::cpu_now;

namespace {

struct Point {
  std::string mode;  // "samples" | "adaptive" | "map-rms" | "blender"
  double param = 0;  // samples or target error
  double samples_mean = 0, seconds = 0, cpu_seconds = 0, est_error = 0, rmse_blender = 0, rmse_ref = NAN;
  double bias_blender = NAN;  // mean of (kiln - Blender): a systematic offset, as opposed to noise
  size_t rays = 0;
};

std::vector<double> parse_list(const std::string& s) {
  std::vector<double> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(std::atof(item.c_str()));
  return out;
}

struct Run {
  Image ao;
  Point p;
};

Run bake_ao(const Model& low, const Model& high, int size, int samples, double target, double target_rmse = 0) {
  BakeSettings st;
  st.width = st.height = size;
  st.high = &high;
  st.rays.mode = RayMode::Extrusion;
  st.rays.extrusion = 0.005;
  st.rays.max_distance = 0.01;
  st.maps = {MapKind::Ao};
  st.occlusion.distance = 0.05;
  st.occlusion.samples = samples;
  st.occlusion.target_error = target;
  st.occlusion.target_rmse = target_rmse;
  st.occlusion.max_samples = 1024;
  double c0 = cpu_now();
  auto t0 = std::chrono::steady_clock::now();
  BakeResult r = bake(low, st);
  Run run;
  run.p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  run.p.cpu_seconds = cpu_now() - c0;
  run.p.samples_mean = r.stats[0].samples_mean;
  run.p.rays = r.stats[0].rays;
  run.p.est_error = r.stats[0].rms_error;
  run.ao = std::move(r.maps[0].image);
  return run;
}

// Log-log plot of RMSE vs Blender against seconds: kiln fixed, kiln adaptive, Blender.
std::string svg_plot(const std::vector<Point>& pts) {
  const double W = 720, H = 480, L = 80, R = 20, T = 30, B = 60;
  double xmin = 1e30, xmax = 0, ymin = 1e30, ymax = 0;
  for (const Point& p : pts) {
    if (!(p.seconds > 0 && p.rmse_blender > 0)) continue;
    xmin = std::min(xmin, p.seconds), xmax = std::max(xmax, p.seconds);
    ymin = std::min(ymin, p.rmse_blender), ymax = std::max(ymax, p.rmse_blender);
  }
  // Whole decades around the data.
  double lx0 = std::floor(std::log10(xmin)), lx1 = std::ceil(std::log10(xmax));
  double ly0 = std::floor(std::log10(ymin)), ly1 = std::ceil(std::log10(ymax));
  if (lx1 <= lx0) lx1 = lx0 + 1;
  if (ly1 <= ly0) ly1 = ly0 + 1;
  auto X = [&](double s) { return L + (std::log10(s) - lx0) / (lx1 - lx0) * (W - L - R); };
  auto Y = [&](double e) { return T + (ly1 - std::log10(e)) / (ly1 - ly0) * (H - T - B); };
  std::ostringstream o;
  char buf[256];
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  for (double d = lx0; d <= lx1; ++d)
    for (int m = 1; m < 10; ++m) {
      double v = std::pow(10.0, d) * m;
      if (std::log10(v) > lx1 + 1e-9) break;
      std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\"/>\n", X(v), T,
                    X(v), H - B, m == 1 ? "#bbb" : "#eee");
      o << buf;
      if (m == 1) {
        std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%g</text>\n", X(v), H - B + 18, v);
        o << buf;
      }
    }
  for (double d = ly0; d <= ly1; ++d)
    for (int m = 1; m < 10; ++m) {
      double v = std::pow(10.0, d) * m;
      if (std::log10(v) > ly1 + 1e-9) break;
      std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\"/>\n", L, Y(v),
                    W - R, Y(v), m == 1 ? "#bbb" : "#eee");
      o << buf;
      if (m == 1) {
        std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n", L - 6, Y(v) + 4, v);
        o << buf;
      }
    }
  o << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
    << "\" fill=\"none\" stroke=\"black\"/>\n";
  std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">seconds (bake, wall)</text>\n",
                (L + W - R) / 2, H - 15);
  o << buf;
  std::snprintf(buf, sizeof buf,
                "<text x=\"16\" y=\"%.1f\" text-anchor=\"middle\" transform=\"rotate(-90 16 %.1f)\">AO RMSE vs Blender "
                "1024 spp</text>\n",
                (T + H - B) / 2, (T + H - B) / 2);
  o << buf;
  o << "<text x=\"" << L << "\" y=\"20\">golden bunny, 1024&#178;, AO distance 0.05</text>\n";
  struct Series {
    const char* mode;
    const char* color;
    const char* label;
  } series[] = {{"samples", "#1f77b4", "kiln --samples N"},
                {"adaptive", "#2ca02c", "kiln --target-error E"},
                {"map-rms", "#ff7f0e", "kiln --target-rmse E"},
                {"blender", "#d62728", "Blender 3.4 (README)"}};
  int row = 0;
  for (const Series& s : series) {
    std::string line;
    for (const Point& p : pts) {
      if (p.mode != s.mode || !(p.seconds > 0 && p.rmse_blender > 0)) continue;
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", X(p.seconds), Y(p.rmse_blender));
      line += buf;
      std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\"/>\n", X(p.seconds),
                    Y(p.rmse_blender), s.color);
      o << buf;
      std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" font-size=\"10\" fill=\"%s\">%g</text>\n",
                    X(p.seconds) + 6, Y(p.rmse_blender) - 6, s.color, p.param);
      o << buf;
    }
    if (line.empty()) continue;
    o << "<polyline points=\"" << line << "\" fill=\"none\" stroke=\"" << s.color << "\"/>\n";
    std::snprintf(buf, sizeof buf,
                  "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\"/><text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
                  W - R - 190, T + 18 + 18.0 * row, s.color, W - R - 180, T + 22 + 18.0 * row, s.label);
    o << buf;
    ++row;
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> samples{16, 32, 64, 128, 256, 512}, targets{0.04, 0.02, 0.01}, rmse_targets{0.008, 0.005, 0.004};
  int ref_samples = 4096, size = 1024;
  bool kiln_ref = true;
  std::filesystem::path out_dir = std::filesystem::path(KILN_TEST_DATA) / "../../bench/results", ref_cache;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "ao_curve: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") samples = {16, 64, 256}, targets = {0.02}, rmse_targets = {0.005};
    else if (a == "--samples") samples = parse_list(next());
    else if (a == "--targets") targets = parse_list(next());
    else if (a == "--rmse-targets") rmse_targets = parse_list(next());
    else if (a == "--ref-samples") ref_samples = std::atoi(next().c_str());
    else if (a == "--ref-cache") ref_cache = next();
    else if (a == "--no-kiln-ref") kiln_ref = false;
    else if (a == "--size") size = std::atoi(next().c_str());
    else if (a == "--out") out_dir = next();
    else {
      std::fprintf(stderr, "ao_curve: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (ref_cache.empty())
    ref_cache = "/tmp/kiln_ao_ref_" + std::to_string(size) + "_" + std::to_string(ref_samples) + ".exr";
  const std::filesystem::path data = KILN_TEST_DATA;
  try {
    Model low = load_mesh(data / "golden/bunny_low.glb");
    Model high = load_mesh(data / "meshes/stanford-bunny.obj");
    Image mask = golden::raw_values(read_image(data / "golden/bunny_low_uvmask_1024.png"));
    Image blender = golden::raw_values(read_image(data / "golden/bunny_ao_high_to_low_1024spp_1024.png"));
    for (int s = 1024; s > size; s /= 2) mask = golden::downsample_mask2(mask), blender = golden::downsample2(blender);

    Image ref;
    if (kiln_ref) {
      if (std::filesystem::exists(ref_cache)) {
        ref = read_image(ref_cache);
        std::fprintf(stderr, "kiln reference: %s (cached)\n", ref_cache.c_str());
      } else {
        std::fprintf(stderr, "kiln reference: baking %d samples (slow; cached as %s)\n", ref_samples, ref_cache.c_str());
        Run r = bake_ao(low, high, size, ref_samples, 0);
        std::fprintf(stderr, "kiln reference: %.1f s wall, %.1f s cpu\n", r.p.seconds, r.p.cpu_seconds);
        write_image(r.ao, ref_cache);
        ref = std::move(r.ao);
      }
    }

    if (!ref.empty())
      std::fprintf(stderr, "kiln reference vs Blender 1024 spp: RMSE %.5f, mean difference %+.5f (the floor of rmse_vs_blender_1024)\n",
                   golden::rmse(ref, blender, mask), golden::mean_difference(ref, blender, mask));
    std::vector<Point> pts;
    auto run = [&](const std::string& mode, double param) {
      Run r = mode == "samples"   ? bake_ao(low, high, size, int(param), 0)
              : mode == "map-rms" ? bake_ao(low, high, size, 32, 0, param)
                                  : bake_ao(low, high, size, 32, param);
      r.p.mode = mode;
      r.p.param = param;
      r.p.rmse_blender = golden::rmse(r.ao, blender, mask);
      r.p.bias_blender = golden::mean_difference(r.ao, blender, mask);
      if (!ref.empty()) r.p.rmse_ref = golden::rmse(r.ao, ref, mask);
      std::fprintf(stderr, "%s %g: %.2f s, RMSE vs Blender %.5f\n", mode.c_str(), param, r.p.seconds, r.p.rmse_blender);
      pts.push_back(r.p);
    };
    for (double s : samples) run("samples", s);
    for (double t : targets) run("adaptive", t);
    for (double t : rmse_targets) run("map-rms", t);
    // Blender 3.4 on this machine (tests/data/golden/README.md): samples, seconds, RMSE vs its 1024-spp bake.
    const double blender_pts[4][3] = {{4, 1.3, 0.103}, {16, 3.1, 0.038}, {64, 21, 0.014}, {256, 78, 0.0054}};
    for (const auto& b : blender_pts) {
      Point p;
      p.mode = "blender", p.param = b[0], p.samples_mean = b[0], p.seconds = b[1], p.rmse_blender = b[2];
      pts.push_back(p);
    }

    std::ostringstream csv;
    csv << "mode,param,samples_mean,seconds,cpu_seconds,rays,estimated_rms_error,rmse_vs_blender_1024,rmse_vs_kiln_reference,"
           "mean_diff_vs_blender_1024\n";
    char line[512];
    for (const Point& p : pts) {
      bool b = p.mode == "blender";
      std::snprintf(line, sizeof line, "%s,%g,%.2f,%.3f,%s,%s,%s,%.5f,%s,%s\n", p.mode.c_str(), p.param, p.samples_mean,
                    p.seconds, b ? "" : std::to_string(p.cpu_seconds).c_str(), b ? "" : std::to_string(p.rays).c_str(),
                    b ? "" : std::to_string(p.est_error).c_str(), p.rmse_blender,
                    std::isnan(p.rmse_ref) ? "" : std::to_string(p.rmse_ref).c_str(),
                    std::isnan(p.bias_blender) ? "" : std::to_string(p.bias_blender).c_str());
      csv << line;
    }
    std::fputs(csv.str().c_str(), stdout);
    std::filesystem::create_directories(out_dir);
    auto write_text = [](const std::filesystem::path& path, const std::string& text) {
      write_atomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        if (!f) throw std::runtime_error("cannot write " + tmp.string());
      });
    };
    write_text(out_dir / "ao_curve.csv", csv.str());
    write_text(out_dir / "ao_curve.svg", svg_plot(pts));
    std::fprintf(stderr, "wrote %s and %s\n", (out_dir / "ao_curve.csv").c_str(), (out_dir / "ao_curve.svg").c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ao_curve: %s\n", e.what());
    return 1;
  }
  return 0;
}
