// A chart: a set of atlas faces flattened together, with its own vertices (a mesh vertex the
// chart touches through several separate fans gets one chart vertex per fan, so the chart is
// always a manifold surface). Private to kiln_param.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "atlas_mesh.h"
#include "cgal_parametrize.h"

namespace kiln::detail {

struct Chart {
  std::vector<uint32_t> faces;                 // atlas faces
  std::vector<uint32_t> vertex;                // chart vertex -> atlas position
  std::vector<std::array<uint32_t, 3>> tris;   // per face, its chart vertices
  std::vector<std::array<uint8_t, 3>> linked;  // per face: edge c joins another face of the chart
  std::vector<Vec2> uv;                        // per chart vertex
  size_t boundary_loops = 0;
  bool connected = false;
  int euler = 0;  // V - E + F

  bool is_disk() const { return connected && boundary_loops == 1 && euler == 1; }
};

// Builds vertices, triangles and topology of a chart from its faces. `owner` maps every atlas
// face to its chart id and `id` is this chart's id: only edges between faces of one chart join.
Chart make_chart(const AtlasMesh& mesh, std::vector<uint32_t> faces, const std::vector<uint32_t>& owner, uint32_t id);

// Splits faces into two connected halves grown from two far-apart seeds (geodesic distance over
// the chart's adjacency), or into its connected components when it has several.
std::vector<std::vector<uint32_t>> split_faces(const AtlasMesh& mesh, const std::vector<uint32_t>& faces,
                                               const std::vector<uint32_t>& owner, uint32_t id);

struct ChartCheck {
  bool ok = false;
  std::string why;
};

// Flattens a disk chart (chart.uv), turning it counter-clockwise, and checks it: no triangle
// flipped or collapsed, no point covered twice (a simple boundary and winding number one
// around every vertex), per-triangle stretch at most max_stretch times the chart's mean.
ChartCheck parametrize_chart(const AtlasMesh& mesh, Chart& chart, SolverMethod method, double max_stretch);

// The same from a guess (one UV per chart vertex, counter-clockwise): LSCM by conjugate
// gradients from it, in linear time (lscm.h); used for the union of two flattened charts.
ChartCheck parametrize_chart_from(const AtlasMesh& mesh, Chart& chart, const std::vector<Vec2>& guess, int iterations,
                                  double max_stretch);

// A guess for `merged`, the union of flattened charts a and b: a's UVs, and b's moved by the
// similarity that best lays its side of their shared vertices onto a's (least squares). False
// when they share fewer than two vertices.
bool union_guess(const Chart& a, const Chart& b, const Chart& merged, std::vector<Vec2>& guess);

// Checks an already flattened chart the same way (used for projections).
ChartCheck check_chart(const AtlasMesh& mesh, const Chart& chart, double max_stretch);

}  // namespace kiln::detail
