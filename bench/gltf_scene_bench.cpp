// A glTF scene end to end, as users bring them: a high of several hundred thousand triangles in
// tens of objects, each with a material whose baseColor image is embedded in the .glb, baked onto
// a low whose objects share one atlas (base-color, normal, ao), then written as maps and a .glb.
//
//   gltf_scene_bench [--objects 40] [--rings 72] [--size 2048] [--ao-samples 16] [--dir DIR]
//
// Prints the seconds of each stage (generate and write the inputs, load, bake, write) and the
// peak resident set (getrusage ru_maxrss; VmHWM after each stage).
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>

#include "kiln/mesh/file.h"
#include "kiln/mesh/io.h"
#include "kiln/pipeline/geometry_bake.h"
#include "kiln/raster/image.h"
#include "process_stats.h"

using namespace kiln;
using kiln::bench::status_kb;

namespace {

// A bumpy UV sphere (poles on z) of `rings` x 2 rings quads, UVs (theta, phi) mapped into cell
// `cell` of a grid x grid atlas, placed at `center`.
Object rock(int rings, double amp, int seed, Vec3 center, int cell, int grid) {
  Object o;
  o.name = "rock" + std::to_string(seed);
  const int segments = 2 * rings;
  auto radius = [&](double theta, double phi) {
    return 1.0 + amp * std::sin(5 * theta + seed) * std::sin(4 * phi) * std::cos(3 * phi + seed);
  };
  const double cu = cell % grid, cv = cell / grid, inset = 0.02;
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s <= segments; ++s) {
      const double phi = M_PI / 2 - M_PI * r / rings, theta = -M_PI + 2 * M_PI * s / segments;
      const double rad = radius(theta, phi);
      o.positions.push_back(center + Vec3{rad * std::cos(phi) * std::cos(theta), rad * std::cos(phi) * std::sin(theta),
                                          rad * std::sin(phi)});
      const double u = double(s) / segments, v = 1.0 - double(r) / rings;
      o.uvs.resize(1);
      o.uvs[0].values.push_back({(cu + inset + (1 - 2 * inset) * u) / grid, (cv + inset + (1 - 2 * inset) * v) / grid});
    }
  auto at = [&](int r, int s) { return uint32_t(r * (segments + 1) + s); };
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      if (r > 0) o.triangles.push_back({at(r, s), at(r + 1, s), at(r + 1, s + 1)});
      if (r + 1 < rings) o.triangles.push_back({at(r, s), at(r + 1, s + 1), at(r, s + 1)});
    }
  for (const auto& t : o.triangles)
    for (uint32_t v : t) o.uvs[0].index.push_back(v);
  o.source_faces = o.triangles.size();
  return o;
}

// A 256^2 sRGB image, different per material, PNG-encoded (the bytes a .glb embeds).
std::vector<uint8_t> albedo_png(int k, const std::filesystem::path& dir) {
  Image img(256, 256, 3);
  img.color_space = ColorSpace::sRGB;
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x) {
      float* p = img.at(x, y);
      p[0] = float(0.5 + 0.5 * std::sin(0.05 * x + k)), p[1] = float(0.5 + 0.5 * std::cos(0.07 * y + 2 * k));
      p[2] = float(((x / 32 + y / 32 + k) % 2) ? 0.8 : 0.2);
    }
  const auto path = dir / ("albedo" + std::to_string(k) + ".png");
  write_image(img, path, {PixelType::UInt8});
  std::string bytes = read_file(path);
  std::filesystem::remove(path);
  return {bytes.begin(), bytes.end()};
}

}  // namespace

int main(int argc, char** argv) {
  int objects = 40, rings = 72, size = 2048, ao_samples = 16;  // 40 x 72 x 144 x 2: ~0.83M triangles
  std::filesystem::path dir = std::filesystem::temp_directory_path() / "kiln_gltf_scene_bench";
  for (int i = 1; i + 1 < argc; i += 2) {
    std::string a = argv[i], v = argv[i + 1];
    if (a == "--objects") objects = std::atoi(v.c_str());
    else if (a == "--rings") rings = std::atoi(v.c_str());
    else if (a == "--size") size = std::atoi(v.c_str());
    else if (a == "--ao-samples") ao_samples = std::atoi(v.c_str());
    else if (a == "--dir") dir = v;
    else {
      std::fprintf(stderr, "gltf_scene_bench: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  try {
    std::filesystem::create_directories(dir);
    using clock = std::chrono::steady_clock;
    auto seconds = [](clock::time_point a) { return std::chrono::duration<double>(clock::now() - a).count(); };
    auto stage = [&](const char* what, double s) {
      std::printf("%-28s %8.2f s   VmHWM %6.0f MiB\n", what, s, status_kb("VmHWM") / 1024.0);
    };

    auto t = clock::now();
    int grid = 1;
    while (grid * grid < objects) ++grid;
    Model high, low;
    for (int k = 0; k < objects; ++k) {
      const Vec3 c{3.0 * (k % grid), 3.0 * (k / grid), 0};
      high.objects.push_back(rock(rings, 0.05, k, c, k, grid));
      low.objects.push_back(rock(12, 0.0, k, c, k, grid));
      high.objects.back().materials.assign(high.objects.back().triangle_count(), k);
      Material m;
      m.name = "rock" + std::to_string(k);
      m.base_color_texture.embedded = k;
      high.materials.push_back(m);
      high.images.push_back({m.name, "image/png", albedo_png(k, dir)});
    }
    save_gltf(high, dir / "high.glb");
    save_gltf(low, dir / "low.glb");
    std::printf("high: %zu triangles, %d materials with embedded 256^2 PNGs, %.1f MB; low: %zu triangles\n",
                high.triangle_count(), objects, std::filesystem::file_size(dir / "high.glb") / 1e6,
                low.triangle_count());
    stage("generate + write inputs", seconds(t));
    high = {}, low = {};

    t = clock::now();
    auto hi = std::make_shared<const Model>(load_mesh(dir / "high.glb"));
    auto lo = std::make_shared<const Model>(load_mesh(dir / "low.glb"));
    stage("load (both .glb)", seconds(t));

    t = clock::now();
    BakeSettings s;
    s.maps = {MapKind::BaseColor, MapKind::Normal, MapKind::Ao};
    s.width = s.height = size;
    s.occlusion.samples = ao_samples;
    GeometryBake baked = bake_geometry(lo, hi, nullptr, s);
    stage("bake base-color, normal, ao", seconds(t));

    t = clock::now();
    OutputOptions out;
    out.dir = dir / "maps";
    out.gltf = dir / "baked.glb";
    write_outputs(baked, out);
    stage("write maps + baked.glb", seconds(t));

    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    std::printf("peak RSS %.0f MiB\n", u.ru_maxrss / 1024.0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "gltf_scene_bench: %s\n", e.what());
    return 1;
  }
  return 0;
}
