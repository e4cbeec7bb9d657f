// Atlas packing of flattened charts on their rasterized footprints. Private to kiln_param.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln::detail {

struct PackChart {
  const std::vector<Vec2>* uv = nullptr;                   // chart vertices, at the common density
  const std::vector<std::array<uint32_t, 3>>* tris = nullptr;
};

struct PackOptions {
  int width = 1024, height = 1024;  // the atlas, when texels_per_unit is 0
  double texels_per_unit = 0;       // > 0: fixed density; the packer picks the smallest atlas
  int padding = 4;                  // empty texels between any two charts' footprints
  int max_size = 16384;
  double initial_scale = 0;         // fixed size: first scale tried (0 = from the chart area)
};

// Chart i's UV: (R(angle[i]) p * scale + offset[i]) / (width, height).
struct PackResult {
  bool ok = false;
  int width = 0, height = 0;
  double scale = 0;  // texels per unit of the chart coordinates
  std::vector<double> angle;
  std::vector<Vec2> offset;  // in texels
};

// Every chart is rasterized conservatively (every texel its triangles touch), dilated by the
// padding, and placed first-fit in scan order at the best of four orientations, largest chart
// first; no two footprints come closer than `padding` texels. With a fixed atlas size the scale
// is the largest (to 1/256) at which everything fits. Deterministic.
PackResult pack_charts(const std::vector<PackChart>& charts, const PackOptions& options);

// Angle turning the chart's minimum-area bounding rectangle axis-aligned, wider than tall.
double best_orientation(const std::vector<Vec2>& points);

}  // namespace kiln::detail
