// Automatic UV atlases: segmentation into disk-shaped charts, per-chart parametrization with
// CGAL, validation, and packing into one texture at one texel density (param/src/*.cpp cite
// the algorithms). Also box (triplanar) projection, whose charts are packed the same way.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"
#include "kiln/param/metrics.h"

namespace kiln {

enum class AtlasMethod {
  LSCM,               // least squares conformal maps (default)
  ARAP,               // as-rigid-as-possible
  Conformal,          // discrete conformal map, boundary fixed on a circle
  Authalic,           // discrete authalic, boundary fixed on a circle
  MeanValue,          // mean value coordinates (Tutte-like), boundary fixed on a circle
  Box,                // each triangle projected onto the cube face its normal points at
};

// Turns the packer may give a chart (`--pack-rotate free|90|none`): any of 64 evenly spaced
// ones, the four quarter turns, or none (charts keep the orientation their solve gave them).
enum class PackRotate { Free, Quarter, None };

struct AtlasOptions {
  AtlasMethod method = AtlasMethod::LSCM;
  int uv_set = 0;                 // written here; lower sets are created empty if absent
  int width = 1024, height = 1024;
  double texels_per_unit = 0;     // > 0: this density (world units), the atlas size is chosen
  int padding = 4;                // texels between charts
  double max_stretch = 4.0;       // charts whose L-inf stretch (relative to the chart) exceeds this are split
  bool reparam = false;           // false: objects that already have UV set uv_set keep it
  double cone_degrees = 40;       // segmentation normal cone half-angle
  double merge_tolerance = 0.004; // neighbours merge while the union's L2 stretch stays below 1 + this
  PackRotate pack_rotate = PackRotate::Free;
  // Packing effort (1..64); more is denser and slower. Up to 8 it is the placement orders
  // tried (mean utilization on the reference meshes 0.722 at 4, 0.731 at 8, for 1.7 times the
  // packing time); above 8 the orders stay 8, two look-ahead placement rules are tried after the
  // plain one (from 8 on with PackRotate::None or Quarter, whose packings cost far less), and
  // each step adds 100 ruin-and-recreate steps per scale step tried
  // (bench/results/2026-12-25-atlas-session14.md).
  int pack_effort = 8;
};

struct AtlasReport {
  size_t charts = 0;
  int width = 0, height = 0;
  UvMetrics metrics;               // of the objects that were parametrized, at width x height
  size_t objects_parametrized = 0;
  size_t objects_kept = 0;         // had UVs and --reparam was not given
  size_t degenerate_triangles = 0; // too thin to flatten: given a zero-area UV
  // Edges of the welded surface (kiln/mesh/weld.h) with more than two sides: cut (their triangles
  // go to different charts), except between two sides that share the edge by position index.
  size_t nonmanifold_edges = 0;
  size_t split_charts = 0;         // charts split after a failed, flipped or stretched solve
  size_t merged_charts = 0;        // merges accepted after flattening
  // Fixed size: the charts' UV area over the atlas area reached after each placement order
  // (min(pack_effort, 8) entries), then after each look-ahead rule (2 more, when pack_effort
  // runs them); the last is the layout kept, after the promotion search and any refinement.
  std::vector<double> utilization_by_effort;
  double seconds_segment = 0, seconds_parametrize = 0, seconds_pack = 0, seconds_total = 0;
  // Per parametrized object (model.objects order), per triangle: its chart, -1 for degenerate
  // triangles; empty for objects that were kept. For previews.
  std::vector<std::vector<int>> chart_of_triangle;
};

// Builds the atlas into UV set options.uv_set of every object (all objects share one atlas,
// which is what lightmaps need). Deterministic for any thread count. Throws kiln::Error for bad
// options (size outside 1..16384, negative padding, max_stretch < 1, pack_effort
// outside 1..64).
AtlasReport build_atlas(Model& model, const AtlasOptions& options, const ProgressFn& progress = {});

}  // namespace kiln
