// A bake run: rasterize the low mesh once, evaluate every requested map over the shared
// G-buffer, pad, and hand back images for the caller to write.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kiln/bake/geometry_maps.h"
#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

struct BakeSettings {
  std::vector<std::string> maps;  // names from known_maps(), in output order
  int width = 1024, height = 1024;
  int supersample = 1;            // samples per texel (raster/rasterize.h)
  int padding = 4;                // texels of dilation into empty space; 0 = none
  int uv_set = 0;                 // the low mesh's UV set to bake into
  ProgressFn progress;
};

struct BakeResult {
  std::vector<BakedMap> maps;
  RasterStats raster;
  size_t objects_without_uvs = 0;  // skipped: they have no UV set `uv_set`
  double seconds_raster = 0, seconds_maps = 0;
};

// The map names `kiln bake --maps` accepts.
const std::vector<std::string>& known_maps();
bool is_known_map(const std::string& name);

// Throws kiln::Error when no object of `low` has the UV set, or for an unknown map name.
BakeResult bake(const Model& low, const BakeSettings& settings);

// Writes `map` to dir/<name><ext>, where ext is the map's default or `format` ("png", "exr",
// "tif"). Atomic. Returns the path written.
std::filesystem::path write_map(const BakedMap& map, const std::filesystem::path& dir,
                                const std::optional<std::string>& format = std::nullopt);

}  // namespace kiln
