// Padding: grows baked values outward into empty texels so bilinear filtering and mipmapping
// near chart borders read chart values, not background.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/raster/image.h"

namespace kiln {

// Iterative nearest-texel flood: `radius` passes; in each, every empty texel with a filled
// 8-neighbour takes the mean of its filled 4-neighbours (or, when it has none, of its filled
// diagonal neighbours) and becomes filled. `filled` has width*height entries (1 = has a value)
// and is updated. radius 0 does nothing. Deterministic.
void dilate(Image& image, std::vector<uint8_t>& filled, int radius);

}  // namespace kiln
