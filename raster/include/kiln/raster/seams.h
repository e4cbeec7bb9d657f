// UV seams: edges of the surface that appear twice in the texture, once in each chart.
//
// A seam edge is a 3D edge (corners welded by exact position, kiln/mesh/weld.h) shared by exactly
// two triangles of an object whose UVs differ at either end. Along it, the two sides' bilinear lookups should
// agree; they differ when the charts were baked or painted independently, and the renderer
// shows that as a visible line. measure_seams samples both sides at matching points (two per
// texel of the longer side) and reports the difference (the largest over channels of
// |side A - side B|). stitch_seams reduces it by least squares on the texels the lookups read:
// each iteration moves both sides' bilinear footprints halfway toward each other, weighted by
// their bilinear weights (a Jacobi iteration of the seam-matching least-squares problem of
// Liu, Ferguson, Jacobson & Gingold, "Seamless: Seam erasure and seam-aware decoupling of shape
// from mesh resolution", SIGGRAPH Asia 2017, without its smoothness term); only texels read by
// some seam lookup change.
// Lookups use clamp-to-edge wrapping (sample.h conventions).
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"

namespace kiln {

struct SeamEdge {
  uint32_t object = 0;
  Vec2 a0, a1;  // UVs of the edge's ends in chart A
  Vec2 b0, b1;  // in chart B; a0 and b0 are the same 3D point
};

// Per object, in order of each edge's first use (triangle, corner), side A that first use's
// triangle, a0 the edge's start there: the result depends on the surface, not on how the file
// numbers (or splits) its vertices.
std::vector<SeamEdge> find_seams(const Model& model, int uv_set = 0);

struct SeamStats {
  size_t edges = 0, samples = 0;
  double mean = 0, max = 0;  // of the per-sample difference
};

SeamStats measure_seams(const Image& image, const std::vector<SeamEdge>& seams);

// Runs `iterations` stitching iterations and returns the stats after them.
SeamStats stitch_seams(Image& image, const std::vector<SeamEdge>& seams, int iterations = 30);

}  // namespace kiln
