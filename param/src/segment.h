// Segmentation of an atlas mesh into charts. Private to kiln_param.
#pragma once

#include <cstdint>
#include <vector>

#include "atlas_mesh.h"

namespace kiln::detail {

struct SegmentOptions {
  double cone_degrees = 40;         // half-angle of a chart's normal cone while growing
  double merge_cone_degrees = 50;   // ... when merging neighbouring charts
  int relax_iterations = 2;         // Lloyd re-seeding passes
  double small_chart_fraction = 0.002;  // charts below this fraction of the area merge more eagerly
  bool smooth_boundaries = true;    // move saw teeth to the chart they poke into (segment.cpp)
  bool straighten_boundaries = true;  // ... and first a majority filter over vertex rings (segment.cpp)
  int boundary_rings = 6;           // then shortest paths within this many face rings (0: off)
};

// Charts as lists of atlas faces, each connected over mesh.neighbor. Degenerate faces are in no
// chart. Deterministic.
std::vector<std::vector<uint32_t>> segment(const AtlasMesh& mesh, const SegmentOptions& options);

}  // namespace kiln::detail
