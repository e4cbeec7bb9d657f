// --denoise for light bakes (LightBakeSettings::denoise): the two halves of every texel's
// samples combined, and the mean denoised with the G-buffer as guide. Private to kiln_bake.
#pragma once

#include "kiln/bake/lighting.h"
#include "kiln/raster/denoise.h"
#include "light_texels.h"

namespace kiln::detail {

// `a` and `b` hold the same texels (same exact terms) with their stochastic samples under
// independent seeds. Replaces a's irradiance, lightmap and SH by the sample-weighted mean, its
// errors by the mean's, then its irradiance and lightmap by their denoised values (every group
// with the weights of the total's luminance). The guide's variance is filled here from the
// halves' difference. Fills the stats' errors and seconds.
void denoise_halves(ImageTexels& a, const ImageTexels& b, DenoiseGuide guide, DenoiseStats& stats);

// The RMS error of `mean` (the sample-weighted mean of halves a and b) over its mean luminance,
// from the halves' difference: luminance (A - B) / 2 over covered texels.
double halves_normalized_error(const ImageTexels& a, const ImageTexels& b, const ImageTexels& mean);

}  // namespace kiln::detail
