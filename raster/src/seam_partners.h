// Texels that meet across a UV seam, for the denoiser (kiln/raster/denoise.h). Private to
// kiln_raster.
//
// Two charts that share an edge on the surface lie apart in the texture, so a filter over
// texel neighbourhoods sees each side of the seam alone and leaves both borders noisier than
// the inside. A texel's seam partners are the covered texels of the same object that lie
// within 1.5 texel sizes of it on the surface but outside its 5x5 texel neighbourhood (the
// filter's first level sees those already); each border texel keeps its four nearest.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/raster/denoise.h"

namespace kiln::detail {

struct SeamPartners {
  // Partners of texel i: index[start[i] .. start[i + 1]); start is empty when no texel has any.
  std::vector<uint32_t> start;
  std::vector<uint32_t> index;
  bool empty() const { return index.empty(); }
};

// `texel` is the world size of one texel (texel_world_size). Deterministic for any thread
// count.
SeamPartners seam_partners(const DenoiseGuide& guide, double texel);

}  // namespace kiln::detail
