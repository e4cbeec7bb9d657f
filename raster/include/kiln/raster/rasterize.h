// UV-space rasterization into the texel G-buffer.
//
// Texel conventions: texel (x, y), with row y counted from the top of the image, has its center
// at u = (x + 1/2) / W and, since kiln's UVs are OBJ-style (v up, see mesh/model.h),
// v = 1 - (y + 1/2) / H. (glTF's v points down, so in glTF's terms v = (y + 1/2) / H; the
// loaders flip v so one convention holds inside kiln.)
//
// Coverage is exact: edge functions are evaluated in 64-bit fixed point on UVs snapped to
// 1/4096 texel, with a top-left fill rule, so a sample point on an edge shared by two
// triangles belongs to exactly one of them, and a point on a shared vertex to exactly one.
//
// The texture is treated as periodic (repeat wrapping): a triangle reaching past the unit square
// is rasterized at each integer UV translate that overlaps it. Projections that unwrap a seam
// (param/projection.h) rely on this: a triangle spanning s in [0.98, 1.02] lands on both edges
// of the image, and every texel is covered once.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"

namespace kiln {

inline constexpr uint32_t kNoTriangle = std::numeric_limits<uint32_t>::max();

// What one sample point of one texel sees. 16 bytes.
struct TexelSample {
  uint32_t object = kNoTriangle;    // index into Model::objects, kNoTriangle when uncovered
  uint32_t triangle = kNoTriangle;  // index into that object's triangles
  // Barycentrics of corners 1 and 2 at the sample (b0 = 1 - b1 - b2), from the unsnapped UVs:
  // they interpolate the corner UVs to sample_uv (plus whole periods for a wrapped triangle),
  // and may lie outside [0,1] by the fixed-point snap (1/4096 texel relative to the triangle).
  float b1 = 0, b2 = 0;

  bool covered() const { return triangle != kNoTriangle; }
  float b0() const { return 1.0f - b1 - b2; }
};

struct RasterOptions {
  int width = 1024, height = 1024;
  // Samples per texel. 1 = the texel center exactly. N > 1: the shifted rank-1 lattice of
  // sample_pattern.h (N-rooks, so axis-aligned edges are resolved to 1/N of a texel; no sample
  // on either texel diagonal and the samples split evenly across both, so 45-degree edges
  // through texel corners are unbiased). Positions lie on the 1/4096-texel grid, so
  // GBuffer::sample_offsets gives them exactly.
  int supersample = 1;
  int uv_set = 0;
  // Conservative coverage: after the exact pass, every still uncovered sample of every texel
  // whose open square a triangle's interior overlaps is given to that triangle (first in
  // (object, triangle) order), with the barycentrics of the triangle's point nearest the
  // sample (so they lie in [0,1]). Exact claims are never changed, so conservative is a
  // superset of exact, and a triangle smaller than a texel still owns the texels it touches
  // (unless its UVs snap to zero area on the 1/4096-texel grid: counted as degenerate).
  bool conservative = false;
  // Only the image rows [row_begin, row_end) are stored (a band of a tiled bake; its memory is
  // the band's); the coverage and sample points are those of the whole image's rows.
  // row_end <= row_begin: every row.
  int row_begin = 0, row_end = 0;
};

struct RasterStats {
  size_t triangles = 0;            // considered
  size_t degenerate_uv = 0;        // zero UV area (or non-finite UVs): cover nothing
  size_t wrapped = 0;              // rasterized at more than one integer translate
  size_t too_large = 0;            // UVs spanning more than 2 texture periods: skipped
  size_t covered_texels = 0;       // texels with at least one covered sample
  size_t overlapping_samples = 0;  // samples claimed by more than one triangle (overlapping UVs); first wins by (object, triangle) order
  size_t conservative_samples = 0;  // samples covered only by the conservative pass
};

struct GBuffer {
  // The rows held: height rows of the image, from image row first_row of image_height.
  // Everything indexed by (x, y) counts y from first_row (0 unless RasterOptions::row_begin).
  int width = 0, height = 0, samples_per_texel = 1;
  int first_row = 0, image_height = 0;
  std::vector<TexelSample> samples;  // samples[(y * width + x) * samples_per_texel + s]
  // Bit i % 64 of covered_bits[i / 64]: samples[i].covered(), as rasterize left them, so that
  // passes over covered samples need not read the whole G-buffer to find them. Code that edits
  // samples keeps it in step (or clears it: readers then look at the samples).
  std::vector<uint64_t> covered_bits;
  std::vector<Vec2> sample_offsets;  // per s, in texel units within [0,1)^2, y down
  RasterStats stats;

  const TexelSample& sample(int x, int y, int s) const {
    return samples[(size_t(y) * width + x) * samples_per_texel + s];
  }
  // Fraction of the texel's samples that are covered.
  float coverage(int x, int y) const;
  // The UV (kiln convention, v up) of sample s of texel (x, y).
  Vec2 sample_uv(int x, int y, int s) const;
  // Texel (x, y)'s index in the whole image, whatever band is held: what per-texel random
  // sequences are keyed by, so a band samples each texel as the whole image does.
  size_t image_texel(int x, int y) const { return size_t(first_row + y) * width + x; }
};

// Rasterizes every object of `model` that has UV set options.uv_set (objects without it are
// skipped and counted by the caller). Deterministic for any thread count.
// Throws kiln::Error for width/height outside [1, 16384] or supersample outside [1, 256].
GBuffer rasterize(const Model& model, const RasterOptions& options, const ProgressFn& progress = {});

}  // namespace kiln
