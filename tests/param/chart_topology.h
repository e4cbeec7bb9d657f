// Topology of every chart of an atlas, from its UV indices (a chart's corners share UV values).
#pragma once

#include <map>
#include <set>
#include <utility>
#include <vector>

#include "kiln/mesh/model.h"

namespace kiln::test {

struct ChartTopology {
  int euler = 0;           // V - E + F: 1 for a disk
  int loops = 0;           // boundary loops: 1 for a disk
  int pinched = 0;         // UV vertices with more than one outgoing boundary edge (a one-vertex bridge)
  int repeated_edges = 0;  // directed UV edges used by two triangles (a fold)
};

inline std::map<int, ChartTopology> chart_topology(const Object& o, const std::vector<int>& chart_of) {
  std::map<int, std::vector<size_t>> tris;
  for (size_t t = 0; t < chart_of.size(); ++t)
    if (chart_of[t] >= 0) tris[chart_of[t]].push_back(t);
  std::map<int, ChartTopology> out;
  for (const auto& [chart, list] : tris) {
    std::set<uint32_t> vertices;
    std::map<std::pair<uint32_t, uint32_t>, int> directed;
    for (size_t t : list)
      for (int c = 0; c < 3; ++c) {
        uint32_t a = o.uvs[0].index[3 * t + c], b = o.uvs[0].index[3 * t + (c + 1) % 3];
        vertices.insert(a);
        directed[{a, b}]++;
      }
    ChartTopology top;
    std::set<std::pair<uint32_t, uint32_t>> undirected;
    std::map<uint32_t, std::vector<uint32_t>> next;  // boundary edges out of each vertex
    for (const auto& [e, n] : directed) {
      if (n > 1) ++top.repeated_edges;
      undirected.insert({std::min(e.first, e.second), std::max(e.first, e.second)});
      if (!directed.count({e.second, e.first})) next[e.first].push_back(e.second);
    }
    top.euler = int(vertices.size()) - int(undirected.size()) + int(list.size());
    std::set<uint32_t> seen;
    for (const auto& [v, w] : next) {
      if (w.size() > 1) ++top.pinched;
      if (seen.count(v)) continue;
      ++top.loops;
      for (uint32_t x = v; !seen.count(x) && next.count(x); x = next[x][0]) seen.insert(x);
    }
    out[chart] = top;
  }
  return out;
}

}  // namespace kiln::test
