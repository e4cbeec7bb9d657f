// The triangles an atlas is built for, gathered across objects into one space, with the face
// adjacency the segmentation may grow across. Private to kiln_param.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::detail {

inline constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

struct AtlasMesh {
  std::vector<Vec3> positions;                     // world space; object k's positions at offset[k]
  std::vector<std::array<uint32_t, 3>> triangles;  // into positions
  std::vector<uint32_t> object;                    // source object of each triangle
  std::vector<uint32_t> source_triangle;           // its index in that object
  std::vector<Vec3> normal;                        // unit face normal; zero when degenerate
  std::vector<Vec3> centroid;
  std::vector<double> area;
  std::vector<uint8_t> degenerate;                 // too thin to parametrize (see build_atlas_mesh)
  // neighbor[f][c]: the face across edge (corner c -> c+1), kNone where the segmentation must
  // cut: mesh boundary, non-manifold or inconsistently oriented edge, hard edge (normals differ),
  // material boundary, degenerate face. neighbor_edge[f][c]: that edge's index in the neighbor.
  std::vector<std::array<uint32_t, 3>> neighbor;
  std::vector<std::array<uint8_t, 3>> neighbor_edge;
  std::vector<uint8_t> forced_cut_edges;           // per face: bit c set = edge c is a hard/material cut
  size_t nonmanifold_edges = 0;
  size_t degenerate_faces = 0;

  size_t face_count() const { return triangles.size(); }
  double edge_length(uint32_t f, int c) const {
    return length(positions[triangles[f][(c + 1) % 3]] - positions[triangles[f][c]]);
  }
};

// Gathers the triangles of `objects` (indices into model.objects). A face is degenerate when its
// area is below 1e-10 of its longest edge squared (a needle or a repeated vertex): no solver can
// flatten it stably, so it gets a zero-area UV later.
AtlasMesh build_atlas_mesh(const Model& model, const std::vector<uint32_t>& objects);

}  // namespace kiln::detail
