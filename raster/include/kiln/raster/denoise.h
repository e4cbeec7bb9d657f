// Edge-aware denoising in texel space: the à-trous wavelet filter of Dammertz, Sewtz, Hanika &
// Lensch 2010 ("Edge-avoiding À-Trous wavelet transform for fast global illumination
// filtering"), with the variance-guided value weight of Schied et al. 2017 (SVGF). Levels
// 1, 2, 4, 8, ... texels apart filter with a 5x5 B3-spline kernel, each tap weighted by what
// the G-buffer knows of the two texels: their surface positions (a texel of another chart packed
// next to this one lies elsewhere on the surface, so it never mixes in unless the two meet in
// 3D), their normals (a crease stops the filter), their object, and their values against the
// noise the two estimates carry (a shadow edge stops it). Texels on either side of a UV seam,
// apart in the texture but side by side on the surface, filter together.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln {

struct DenoiseGuide {
  int width = 0, height = 0;
  std::vector<Vec3> position;    // per texel, world space (covered texels)
  std::vector<Vec3> normal;      // per texel, unit
  std::vector<int32_t> object;   // per texel; -1: not covered (neither filtered nor a neighbour)
  std::vector<float> variance;   // per texel, the variance of its luminance estimate; empty: no value weight
};

struct DenoiseOptions {
  int levels = 5;                // steps 1, 2, 4, 8, 16 texels
  double position_sigma = 1.0;   // in texel sizes per step: neighbours this far in 3D weigh e^-1/2
  double normal_power = 64;      // weight max(0, n.n')^p
  double value_sigma = 4.0;      // in standard deviations of the two values' difference
  // Texels that meet across a UV seam filter together: at the first level a border texel also
  // takes the texels of the same object within 1.5 texel sizes of it on the surface that lie
  // outside its 5x5 neighbourhood (the other chart's border; at most four), weighted as a tap
  // beside the centre with the same position, normal and value terms. Coarser levels then
  // carry what crossed.
  bool seams = true;
};

// The world size of one texel: the median distance between horizontally adjacent covered
// texels of one object (0 when there are none).
double texel_world_size(const DenoiseGuide& guide);

// A 3x3 box blur of per-texel values over covered neighbours of the same object: a noise
// estimate from one pair of bakes is one degree of freedom per texel, too noisy to weigh
// neighbours by alone (DenoiseGuide::variance is usually this of the pair's difference).
std::vector<float> blur_within_objects(const std::vector<float>& values, const DenoiseGuide& guide);

// Filters `values` (channels floats per texel, width x height) at covered texels; uncovered
// ones are copied. The weights come from `luminance` (one float per texel, the value the
// value term compares) and the guide, so several arrays (per light, irradiance and lightmap)
// filter with the same weights when given the same luminance. Deterministic for any thread
// count. Throws kiln::Error when the sizes disagree.
std::vector<float> denoise(const std::vector<float>& values, int channels, const std::vector<float>& luminance,
                           const DenoiseGuide& guide, const DenoiseOptions& options = {});

// One array to filter: `channels` floats per texel, the luminance its weights compare and that
// luminance's variance (null or empty: no value weight). The guide's own variance is not used.
struct DenoiseSignal {
  const std::vector<float>* values = nullptr;
  int channels = 1;
  const std::vector<float>* luminance = nullptr;
  const std::vector<float>* variance = nullptr;
};

// Several signals over one guide, each filtered exactly as denoise() would filter it alone:
// the guide's part of each tap's weight (positions, normals, objects) is computed once for all
// of them, which is most of the filter's work (a map and its two halves, say).
std::vector<std::vector<float>> denoise_signals(const std::vector<DenoiseSignal>& signals, const DenoiseGuide& guide,
                                                const DenoiseOptions& options = {});

}  // namespace kiln
