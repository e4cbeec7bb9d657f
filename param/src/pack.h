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
  // The chart's boundary edges (vertex pairs): its footprint is the region they enclose, so the
  // masks cost the boundary's length, not the triangle count. Empty: rasterize the triangles.
  std::vector<std::array<uint32_t, 2>> boundary;
};

enum class PackRotation { Free, Quarter, None };

struct PackOptions {
  int width = 1024, height = 1024;  // the atlas, when texels_per_unit is 0
  double texels_per_unit = 0;       // > 0: fixed density; the packer picks the smallest atlas
  int padding = 4;                  // empty texels between any two charts' footprints
  int max_size = 16384;
  double initial_scale = 0;         // fixed size: first scale tried (0 = from the chart area)
  PackRotation rotation = PackRotation::Free;
  int effort = 8;                   // placement orders tried (1 = largest first only; see AtlasOptions)
  // Fixed size: ruin-and-recreate steps per 0.4 % of scale tried after the promotions (0: none;
  // pack.cpp, Refiner).
  int refine_steps = 0;
  // Fixed size: placement rules tried, each with `effort` orders and its promotions (1: the
  // plain order; more: look-ahead rules, pack.cpp, Lookahead), before any refinement.
  int lookahead_runs = 1;
};

// Chart i's UV: (R(angle[i]) p * scale + offset[i]) / (width, height).
struct PackResult {
  bool ok = false;
  int width = 0, height = 0;
  double scale = 0;  // texels per unit of the chart coordinates
  double greedy_scale = 0;  // the scale before refinement (PackOptions::refine_steps)
  std::vector<double> angle;
  std::vector<Vec2> offset;  // in texels
  // Fixed size: after order k (0 = largest first), the best scale so far as the fraction of the
  // square the charts' area covers at it (conservative footprints aside); entry effort - 1 is
  // after the promotion search that follows the orders too, and one entry follows per further
  // placement rule (lookahead_runs); the last is the final scale, after any refinement.
  std::vector<double> fill_by_effort;
};

// Every chart is rasterized conservatively (every texel it touches) at each orientation the
// rotation mode allows (64 turns for Free, 4 for Quarter, as given for None), and placed in an
// order (largest first, then effort - 1 perturbed orders, then 5 x effort promotions of the
// chart that found no room; all of it again for each further placement rule of
// lookahead_runs; then refine_steps of ruin and recreate per scale step) at the orientation and
// position of lowest gravity (see pack.cpp); no two footprints come closer than `padding`
// texels, and charts nest into each other's concavities and holes. With a fixed atlas size the scale is the
// largest found (to about 0.5 %) at which everything fits. Deterministic.
PackResult pack_charts(const std::vector<PackChart>& charts, const PackOptions& options);

// Angle turning the chart's minimum-area bounding rectangle axis-aligned, wider than tall.
double best_orientation(const std::vector<Vec2>& points);

}  // namespace kiln::detail
