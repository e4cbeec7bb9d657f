// The benchmarks' big generated mesh: a displaced UV sphere (memory_2m, tile_bench).
#pragma once

#include <cmath>

#include "kiln/mesh/model.h"

namespace kiln::bench {

// A UV-sphere tessellation (poles on z) of `rings` x 2*rings quads, radius displaced by
// 1 + amp * sin(5 theta) sin(4 phi) cos(3 phi) (smooth, so normals are well defined), with
// per-vertex normals from the triangles.
inline Model sphere(int rings, int segments, double amp) {
  Object o;
  o.name = "sphere";
  auto radius = [&](double theta, double phi) {
    return 1.0 + amp * std::sin(5 * theta) * std::sin(4 * phi) * std::cos(3 * phi);
  };
  o.positions.push_back({0, 0, radius(0, M_PI / 2)});
  for (int r = 1; r < rings; ++r) {
    double phi = M_PI / 2 - M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      double theta = -M_PI + 2 * M_PI * s / segments, rad = radius(theta, phi);
      o.positions.push_back({rad * std::cos(phi) * std::cos(theta), rad * std::cos(phi) * std::sin(theta),
                             rad * std::sin(phi)});
    }
  }
  o.positions.push_back({0, 0, -radius(0, -M_PI / 2)});
  auto ring = [&](int r, int s) { return uint32_t(1 + (r - 1) * segments + (s % segments)); };
  const uint32_t south = uint32_t(o.positions.size() - 1);
  o.triangles.reserve(size_t(2) * rings * segments);
  for (int s = 0; s < segments; ++s) o.triangles.push_back({0, ring(1, s), ring(1, s + 1)});
  for (int r = 1; r < rings - 1; ++r)
    for (int s = 0; s < segments; ++s) {
      o.triangles.push_back({ring(r, s), ring(r + 1, s), ring(r + 1, s + 1)});
      o.triangles.push_back({ring(r, s), ring(r + 1, s + 1), ring(r, s + 1)});
    }
  for (int s = 0; s < segments; ++s) o.triangles.push_back({ring(rings - 1, s), south, ring(rings - 1, s + 1)});
  // Area-weighted vertex normals, shared by the corners.
  o.normals.values.assign(o.positions.size(), Vec3{});
  for (const auto& t : o.triangles) {
    Vec3 n = cross(o.positions[t[1]] - o.positions[t[0]], o.positions[t[2]] - o.positions[t[0]]);
    for (uint32_t v : t) o.normals.values[v] += n;
  }
  for (Vec3& n : o.normals.values) n = normalize(n);
  o.normals.index.reserve(o.triangles.size() * 3);
  for (const auto& t : o.triangles)
    for (uint32_t v : t) o.normals.index.push_back(v);
  o.source_faces = o.triangles.size();
  Model m;
  m.objects.push_back(std::move(o));
  return m;
}

}  // namespace kiln::bench
