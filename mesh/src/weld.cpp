// Welding by exact position (see weld.h): sort the positions, then number the runs of equal ones
// by their first appearance.
#include "kiln/mesh/weld.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>

#include "kiln/mesh/memory.h"

namespace kiln {

std::vector<uint32_t> weld_positions(const std::vector<Vec3>& positions, uint32_t* count) {
  const size_t n = positions.size();
  // Sorted by value, ties by index: each run of equal positions starts with its lowest index.
  // The coordinates are copied next to the index so the sort reads memory in order.
  struct Key {
    double x, y, z;
    uint32_t index;
  };
  std::vector<Key> keys;
  reserve_touched(keys, n);
  for (uint32_t v = 0; v < n; ++v) {
    const Vec3& p = positions[v];
    if (!std::isnan(p.x) && !std::isnan(p.y) && !std::isnan(p.z)) keys.push_back({p.x, p.y, p.z, v});
  }
  // Indices are unique, so the order is total and the parallel sort's result is the sequential one.
  tbb::parallel_sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
    if (a.x != b.x) return a.x < b.x;
    if (a.y != b.y) return a.y < b.y;
    if (a.z != b.z) return a.z < b.z;
    return a.index < b.index;
  });
  // first[v]: the lowest index with v's position (v itself for a NaN position).
  std::vector<uint32_t> id;
  assign_large(id, n);
  for (uint32_t v = 0; v < n; ++v) id[v] = v;
  for (size_t k = 1; k < keys.size(); ++k) {
    const Key &a = keys[k - 1], &b = keys[k];
    if (a.x == b.x && a.y == b.y && a.z == b.z) id[b.index] = id[a.index];
  }
  // Dense numbering in order of first appearance: first[v] <= v is numbered before v.
  uint32_t next = 0;
  for (uint32_t v = 0; v < n; ++v) id[v] = id[v] == v ? next++ : id[id[v]];
  if (count) *count = next;
  return id;
}

}  // namespace kiln
