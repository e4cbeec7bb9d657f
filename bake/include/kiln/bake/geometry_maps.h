// Maps computed from the low mesh's own attributes through the G-buffer (no rays).
#pragma once

#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

// A baked map and how it is meant to be stored.
struct BakedMap {
  std::string name;       // the map name of --maps ("position", "normal-object", ...)
  Image image;
  PixelType type;         // default file pixel type
  std::string extension;  // default file extension, with the dot
  bool pad = true;        // padding applies (false for coverage, id masks)
  std::vector<std::string> warnings;
};

// position: object-space position (xyz, float EXR); texel value = mean over covered samples.
BakedMap bake_position(const Model& low, const GBuffer& gbuffer);
// normal-object: unit interpolated normal, encoded n * 0.5 + 0.5 (16-bit PNG).
BakedMap bake_normal_object(const Model& low, const GBuffer& gbuffer);
// coverage: fraction of the texel's samples covered (float EXR, 1 channel). Never padded.
BakedMap bake_coverage(const GBuffer& gbuffer);
// color: interpolated vertex color, RGBA (sRGB PNG). Objects without colors bake white, with a warning.
BakedMap bake_vertex_color(const Model& low, const GBuffer& gbuffer);

}  // namespace kiln
