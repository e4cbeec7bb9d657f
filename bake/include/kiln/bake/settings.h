// What geometry bakes (kiln/bake/bake.h) and light bakes (kiln/bake/plan.h) share: the image,
// its sampling, padding and seams, the UV set, threads and progress.
#pragma once

#include "kiln/mesh/progress.h"
#include "kiln/raster/padding.h"

namespace kiln {

struct TexelSettings {
  int width = 1024, height = 1024;
  int supersample = 1;            // samples per texel (raster/rasterize.h)
  int padding = kDefaultPadding;  // texels grown into empty space; 0 = none (raster/padding.h: 4 keeps MIP levels 0..2 clean)
  PaddingMode padding_mode = PaddingMode::Flood;
  // Iterations of the seam stitching pass (raster/seams.h) after padding; 0 = off. Applied to
  // maps whose values do not depend on the chart's frame (not the tangent-space normal map).
  int stitch_seams = 0;
  int uv_set = 0;                 // the UV set to bake into (light bakes: -1 chooses, see plan.h)
  int threads = 0;                // worker threads for this run; 0 = all cores
  // A band of image rows [begin, end) for a tiled bake (kiln/pipeline/tiles.h); begin == end:
  // the whole image. Only the band's texels are traced, each with the random sequence of its
  // place in the whole image, and the maps come back unfinished: geometry bakes rasterize and
  // hold only the band's rows (BakeResult::unfinished is band-sized; finish_bake pads and
  // stitches the assembled image), light bakes the band's texel sums (LightBakeResult::bands).
  struct Rows {
    int begin = 0, end = 0;
    bool whole() const { return end <= begin; }
  } rows;
  // Called with (stage, fraction in [0, 1]); a callback made with cancellable() (progress.h)
  // stops the run by throwing kiln::Cancelled.
  ProgressFn progress;
};

}  // namespace kiln
