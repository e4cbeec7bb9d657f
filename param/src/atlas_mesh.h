// The triangles an atlas is built for, gathered across objects into one space, with the face
// adjacency the segmentation may grow across. Private to kiln_param.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::detail {

inline constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();

struct AtlasMesh {
  std::vector<Vec3> positions;                     // world space; object k's positions at offset[k]
  std::vector<std::array<uint32_t, 3>> triangles;  // into positions
  // welded[v]: the vertex of the surface position v belongs to (kiln/mesh/weld.h, per object:
  // positions of one object equal in all coordinates share it; objects never share one).
  // Adjacency is built on these, so a file split at UV seams or hard edges stays connected.
  std::vector<uint32_t> welded;
  uint32_t welded_count = 0;
  std::vector<uint32_t> object;                    // source object of each triangle
  std::vector<uint32_t> source_triangle;           // its index in that object
  std::vector<Vec3> normal;                        // unit face normal; zero when degenerate
  std::vector<Vec3> centroid;
  std::vector<double> area;
  std::vector<uint8_t> degenerate;                 // too thin to parametrize (see build_atlas_mesh)
  // neighbor[f][c]: the face across edge (corner c -> c+1) of the welded surface, kNone where the
  // segmentation must cut: mesh boundary, non-manifold or inconsistently oriented edge, hard edge
  // (normals differ), material boundary, degenerate face. A non-manifold edge of the welded
  // surface still joins two faces that share it by position index, as two copies of one surface
  // do (a double-sided card stored twice). neighbor_edge[f][c]: that edge's index in the neighbor.
  std::vector<std::array<uint32_t, 3>> neighbor;
  std::vector<std::array<uint8_t, 3>> neighbor_edge;
  std::vector<uint8_t> forced_cut_edges;           // per face: bit c set = edge c is a hard/material cut
  size_t nonmanifold_edges = 0;                    // of the welded surface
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

// Each chart's area-weighted mean face normal (unit; zero for an empty chart); label[f] is face
// f's chart among `charts`, or kNone.
std::vector<Vec3> mean_normals(const AtlasMesh& mesh, const std::vector<uint32_t>& label, size_t charts);

// Two neighbouring charts, scored by their shared boundary length over the smaller of their
// perimeters: the merge candidates of segmentation and of the atlas's merge rounds.
struct ChartPair {
  double score;
  uint32_t a, b;  // a < b
};

// All neighbouring chart pairs, best score first (ties by (a, b), so the order is deterministic).
// chart_of(face) gives a face's chart or kNone; perimeters are summed over the faces for which
// counts(face) holds, among `charts` charts.
template <class ChartOf, class Counts>
std::vector<ChartPair> neighbouring_chart_pairs(const AtlasMesh& mesh, size_t charts, const ChartOf& chart_of,
                                                const Counts& counts) {
  std::map<std::pair<uint32_t, uint32_t>, double> shared;
  std::vector<double> perimeter(charts, 0);
  for (uint32_t f = 0; f < mesh.face_count(); ++f) {
    if (!counts(f)) continue;
    uint32_t a = chart_of(f);
    if (a == kNone) continue;
    for (int c = 0; c < 3; ++c) {
      uint32_t g = mesh.neighbor[f][c];
      uint32_t b = g == kNone ? kNone : chart_of(g);
      if (b == a) continue;
      double len = mesh.edge_length(f, c);
      perimeter[a] += len;
      if (b != kNone && a < b) shared[{a, b}] += len;
    }
  }
  std::vector<ChartPair> pairs;
  for (const auto& [key, len] : shared)
    pairs.push_back({len / std::max(std::min(perimeter[key.first], perimeter[key.second]), 1e-300), key.first,
                     key.second});
  std::sort(pairs.begin(), pairs.end(), [](const ChartPair& x, const ChartPair& y) {
    return x.score != y.score ? x.score > y.score : std::make_pair(x.a, x.b) < std::make_pair(y.a, y.b);
  });
  return pairs;
}

}  // namespace kiln::detail
