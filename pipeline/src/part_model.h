// The low (or cage) as one part of a split bake (UDIM tile, texture set) sees it.
//
// Why a shifted copy of the model rather than a tile offset in the rasterizer: the copy makes a
// tile an ordinary [0,1]^2 bake for every stage that reads UVs (the rasterizer with its
// fixed-point grid and repeat wrapping, seam finding and stitching, tangent frames), so none of
// them needs to learn about tiles, and a tile bakes exactly what a bake of its charts moved into
// the unit square bakes (the shift by a whole number is exact in floating point for UVs in
// [k, k+1], k >= 1). A rasterizer offset would have had to reach the seams and every other UV
// reader as well.
#pragma once

#include <cstdint>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::detail {

// Per object, per triangle: 1 when the triangle belongs to the part.
using TriangleMask = std::vector<std::vector<uint8_t>>;

struct PartModel {
  Model model;
  // Objects of `model` without UV set `uv_set` that the source had it on (the triangles of other
  // parts): a bake counts them in objects_without_uvs.
  size_t hidden_objects = 0;
};

// `src` with every object at its index holding the triangles `mask` selects (in their order),
// their UV set `uv_set` shifted by -shift; the object's other triangles follow all objects as an
// object of the same name without UV set `uv_set`, so they are still geometry (the rays of maps
// of the low on itself hit them) but are not rasterized. An object whose triangles are all
// selected is copied whole, one with none loses UV set `uv_set`. Applied with the same mask to
// the low and its cage, it gives both the same topology.
PartModel part_model(const Model& src, const TriangleMask& mask, int uv_set, Vec2 shift);

// `low` with MikkTSpace tangents of UV set 0 on every object that has the set but no tangents,
// computed on the whole object (with vertex normals where it has none, which are not kept), so
// that each part's tangent-space normal map is baked in the frame of the whole mesh, the frame
// the glTF writer and other tools compute, rather than of the part's triangles alone (they differ
// where a chart runs on across a material border). bake() keeps an object's tangents of set 0.
Model with_object_tangents(const Model& low);

}  // namespace kiln::detail
