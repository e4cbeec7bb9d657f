// What a light bake accumulates per texel before its maps are made (light_baker.cpp), and the
// bytes of a band of its rows: a tiled light bake (TexelSettings::rows) stores its band so that
// finish_lighting assembles the untiled bake's texels exactly (kiln/bake/lighting.h).
#pragma once

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "kiln/bake/lighting.h"
#include "kiln/mesh/math.h"

namespace kiln::detail {

// Accumulated L1 SH of cosine-weighted incident radiance (kiln/bake/lighting.h): a contribution
// v (an irradiance estimate) arriving from `dir` adds v Y(dir).
constexpr double kY00 = 0.28209479177387814, kY1 = 0.4886025119029199;
struct Sh {
  Vec3 c[4];
  void add(Vec3 v, Vec3 dir) {
    c[0] += v * kY00, c[1] += v * (kY1 * dir.x), c[2] += v * (kY1 * dir.y), c[3] += v * (kY1 * dir.z);
  }
  void add_scaled(const Sh& o, Vec3 s) {
    for (int k = 0; k < 4; ++k)
      c[k] += Vec3{o.c[k].x * s.x, o.c[k].y * s.y, o.c[k].z * s.z};
  }
};

// What one image accumulates, per texel (and per group: texel * groups + group) and per row.
struct ImageTexels {
  ImageTexels(int width, int rows, size_t G, bool directional)
      : width(width), groups(G), irr(size_t(width) * rows * std::max<size_t>(G, 1)), lit(irr.size()),
        error(size_t(width) * rows, 0.0f), rel_error2(error.size(), -1.0f), used(error.size(), 0),
        filled(error.size(), 0), sh_irr(directional ? error.size() : 0), sh_lit(sh_irr.size()),
        row_rays(size_t(rows), std::vector<size_t>(G + 1, 0)), row_shared(size_t(rows), std::vector<size_t>(G, 0)),
        row_leaks(size_t(rows)), row_conv_sum(size_t(rows)), row_conv_n(size_t(rows)) {}
  int width;
  size_t groups;
  std::vector<Vec3> irr, lit;  // irradiance and lightmap (RGB, double until the end)
  std::vector<float> error, rel_error2;  // standard error of the luminance; its square relative (-1: none)
  std::vector<int> used;  // samples taken
  std::vector<uint8_t> filled;
  std::vector<Sh> sh_irr, sh_lit;  // with directional maps
  std::vector<std::vector<size_t>> row_rays, row_shared;  // per row: Counters::rays and ::shared
  std::vector<LeakStats> row_leaks;
  std::vector<std::vector<double>> row_conv_sum;  // per row: TexelWork::conv_sum, ::conv_n
  std::vector<std::vector<size_t>> row_conv_n;
  // A bake in passes keeps each texel's exact terms (irradiance, lightmap, SH of the punctual
  // lights and other exact sources, per group) from its first pass, so that later passes add
  // samples without evaluating them again (keep_exact; empty otherwise).
  std::vector<Vec3> exact_irr, exact_lit;
  std::vector<Sh> exact_sh_irr, exact_sh_lit;
  void keep_exact() {
    exact_irr.assign(irr.size(), Vec3{}), exact_lit.assign(irr.size(), Vec3{});
    exact_sh_irr.assign(sh_irr.size(), Sh{}), exact_sh_lit.assign(sh_irr.size(), Sh{});
  }
  int rows() const { return int(row_rays.size()); }
};

// The luminance of texel i's irradiance summed over its groups.
double texel_luminance(const ImageTexels& t, size_t i);

// Samples per covered texel, on average.
double mean_samples(const ImageTexels& t);

// a's texels with b's samples added: b is a pass over the same texels and points (the same exact
// terms) that took b.used[i] more samples of texel i, from its own sequence or from an
// independent one. Irradiance, lightmap and SH become the sample-weighted means, the errors
// those of the pooled samples' mean; the rows' ray counters are summed, and of the leak probes
// only their rays (b probed a's points again).
void add_samples(ImageTexels& a, const ImageTexels& b);

// The texels of a band bake, `t` holding image rows [first_row, first_row + t.rows()) of an
// image `image_rows` high: every per-texel and per-row value, as bytes (host order: written and
// read by the same kiln build, which the tile manifest checks).
std::string band_bytes(const ImageTexels& t, int first_row, int image_rows);
// Copies a band written by band_bytes into its rows of the whole image's `t`; `claimed` (one
// byte per row) marks the rows read so far. Throws kiln::Error (naming `what`) for bytes of
// another image shape or groups, or rows claimed twice.
void read_band(const std::string& bytes, ImageTexels& t, std::vector<uint8_t>& claimed, const std::string& what);

}  // namespace kiln::detail
