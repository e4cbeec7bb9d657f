// What the 2D generators (synth.cpp, synth_exemplar.cpp) share.
#pragma once

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <cstdint>

namespace kiln::detail {

// A uniform number in [0, 1) from a seed and an index: a splitmix64-style mixer, `stream`
// keeping one generator's numbers apart from another's for the same seed.
inline double hash_unit(uint32_t seed, uint64_t index, uint64_t stream) {
  uint64_t x = index * 0x9e3779b97f4a7c15ULL + (uint64_t(seed) << 1 | 1) * stream;
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ULL;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebULL;
  x ^= x >> 31;
  return double(x >> 11) * (1.0 / 9007199254740992.0);
}

// body(y) for every row, rows in parallel.
template <class Body>
void for_rows(int rows, const Body& body) {
  tbb::parallel_for(tbb::blocked_range<int>(0, rows), [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) body(y);
  });
}

}  // namespace kiln::detail
