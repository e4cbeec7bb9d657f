// Topology by position: which vertices of an object are one point of its surface.
//
// Exporters split a vertex wherever an attribute differs across it (glTF at UV seams and hard
// edges, STL at every corner), so one position appears as several vertices. Everything that asks
// how triangles connect must see those copies as one vertex, and all of it welds through this one
// function: boundary and manifold checks (validate.h), computed vertex normals (normals.h), the
// STL reader, curvature (bake), segmentation, chart growth and merging and the seam metric of the
// atlas (param), UV seam stitching (raster/seams.h).
//
// Welding is by exact equality of all three coordinates (+0 and -0 are equal), never by a
// tolerance. The split copies of one vertex carry the same float, since the exporter writes one
// value several times, so exact equality finds every one of them. A tolerance would also merge
// vertices that are genuinely separate but close: the two sides of a thin shell, a lid resting on
// its box, a crack the modeller left open. kiln must keep those apart (a chart, a curvature ring,
// a smoothed normal or a seam pair would otherwise run across the gap), and exactness does unless
// they share the very same coordinates. Surfaces that do (a double-sided card stored as two
// copies) become non-manifold edges of the welded surface; each consumer that builds adjacency
// says what it does with those.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/mesh/math.h"

namespace kiln {

// Per position, its welded vertex: positions equal in all three coordinates share one index.
// Indices are dense, 0..count-1, numbered in order of first appearance (the lowest position index
// of a group gets the next unused one), so welded[v] <= v and positions[first of id k] is the
// welded vertex k's position. Deterministic (no hashing, no threads), O(n log n). Loaders refuse
// NaN coordinates, but for safety a position with a NaN coordinate equals nothing and keeps a
// vertex of its own. `count`, when given, receives the number of welded vertices.
std::vector<uint32_t> weld_positions(const std::vector<Vec3>& positions, uint32_t* count = nullptr);

}  // namespace kiln
