// Inspection of a loaded model: what is wrong with it, counted, never fatal. (What is fatal -
// NaN coordinates, out-of-range indices - is refused by the loaders.)
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln {

struct MeshProblems {
  size_t zero_area_triangles = 0;    // area <= 1e-12 * bbox diagonal^2 (collinear, repeated vertex)
  size_t duplicate_triangles = 0;    // same three positions as an earlier triangle, any rotation or winding
  size_t nonmanifold_edges = 0;      // undirected edges shared by more than two triangles
  // Edges are those of the welded surface (kiln/mesh/weld.h): positions equal in all coordinates
  // are one vertex, so vertices split only because their attributes differ (glTF exporters, UV
  // seams) make no hole.
  size_t boundary_edges = 0;         // edges of exactly one triangle (holes, open meshes)
  // Edges of two triangles whose UV set 0 values differ at the edge's ends: where the surface is
  // cut into charts. Not a problem (not in total()), but what seam stitching works on.
  size_t uv_seam_edges = 0;
  size_t unreferenced_vertices = 0;  // positions no triangle uses
  size_t zero_area_uv_triangles = 0; // in UV set 0, for objects that have it
  // In UV set 0: negative signed UV area (clockwise in UV while the triangle is counter-clockwise
  // about its normal), i.e. mirrored. Legitimate for mirrored halves of symmetric models, so not
  // in total(), but reported: a mirrored triangle flips its tangent frame's sign.
  size_t flipped_uv_triangles = 0;
  size_t objects_with_computed_normals = 0;  // set by load_mesh
  size_t total() const {
    return zero_area_triangles + duplicate_triangles + nonmanifold_edges + unreferenced_vertices +
           zero_area_uv_triangles;
  }
};

MeshProblems inspect(const Model& model);
MeshProblems inspect(const Object& object);

// One line per non-zero count, e.g. "12 zero-area triangles", for `kiln info` and warnings.
std::vector<std::string> describe(const MeshProblems& problems);

}  // namespace kiln
