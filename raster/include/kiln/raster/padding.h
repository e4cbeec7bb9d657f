// Padding modes beside the iterative flood of dilate.h, and the default padding's guarantee.
//
// - Flood (dilate.h): `radius` one-ring passes, each new texel the mean of its filled
//   neighbours. O(radius * texels).
// - Jump: jump flooding (Rong & Tan, "Jump Flooding in GPU with Applications to Voronoi Diagram
//   and Distance Transform", I3D 2006) with the Chebyshev metric: every empty texel within
//   `radius` (Chebyshev) of a filled one copies the value of its nearest filled texel (ties: the
//   Euclidean-nearer, then the first in row order). O(log radius * texels): for large radii.
//   The filled set is exactly the flood's (the Chebyshev dilation by radius).
// - PushPull: pull-push interpolation (Gortler et al., "The Lumigraph", SIGGRAPH 1996, 3.4):
//   a weighted pyramid is pulled up and pushed back down, so every empty texel, however far,
//   gets a smooth blend of the nearby filled values. `radius` is ignored; every texel ends
//   filled (unless none was).
// Filled texels keep their values in every mode.
//
// MIP protection: a texel of MIP level l (box filter, sizes divisible by 2^l) averages a block
// of 2^l x 2^l level-0 texels. If a chart covers any texel of a block, every texel of that
// block is within Chebyshev distance 2^l - 1 of the chart, so padding of radius
// padding_for_mip_level(L) = 2^L - 1 in any mode leaves no background in any level-l texel a
// chart touches, for every l <= L, whatever the spacing of the charts (closer charts fill their
// gaps with each other's values instead; charts at least 2 * (2^L - 1) texels apart stay clear
// of each other's values at those levels too, for the flood and jump modes). kDefaultPadding =
// 4 (`kiln bake`'s default) protects levels 0..2 (blocks of 4x4 texels), with one texel of slack
// for the bilinear footprint at level 0; --padding 8 protects levels 0..3. (A bilinear lookup at level l near a chart border also reads the
// neighbouring level-l texel: protect L + 1 for that.)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln {

enum class PaddingMode { Flood, Jump, PushPull };

inline constexpr int kDefaultPadding = 4;
inline constexpr int kDefaultProtectedMipLevel = 2;

// 2^level - 1: the padding that keeps MIP levels 0..level free of background.
constexpr int padding_for_mip_level(int level) { return (1 << level) - 1; }
// The deepest level a padding radius protects: the largest L with 2^L - 1 <= radius.
int protected_mip_level(int radius);

// "flood" | "jump" | "push-pull"; throws kiln::Error otherwise.
PaddingMode parse_padding_mode(const std::string& name);

// Pads `image` by `mode` (see above). `filled` has width*height entries (1 = has a value) and
// is updated. Throws kiln::Error for a mask of the wrong size. Deterministic for any thread count.
void pad(Image& image, std::vector<uint8_t>& filled, int radius, PaddingMode mode);

void dilate_jump_flood(Image& image, std::vector<uint8_t>& filled, int radius);
void push_pull(Image& image, std::vector<uint8_t>& filled);

}  // namespace kiln
