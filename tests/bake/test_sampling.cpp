// The AO ray generator's building blocks (bake/src/sampling.h, private to kiln_bake): the
// Owen-scrambled Sobol points stay a (0, m, 2)-net, and the Morton order is a permutation that
// groups points by cell.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

#include "../../bake/src/sampling.h"

namespace kiln::detail {
namespace {

// Every prefix of 2^m points of a texel's sequence puts exactly one point in each elementary
// interval of area 2^-m (all 2^a x 2^(m-a) grids): the stratification the AO estimator and the
// power-of-two ray counts of --target-error rely on.
TEST(Sampling, ScrambledSobolPrefixesAreNets) {
  for (uint32_t seed : {1u, 0x5bd1e995u, 123456789u}) {
    const OwenSeeds seeds(seed);
    for (int m = 1; m <= 10; ++m) {
      const uint32_t n = 1u << m;
      std::vector<uint32_t> x(n), y(n);
      for (uint32_t i = 0; i < n; ++i) sobol_owen_2d_bits(i, seeds, x[i], y[i]);
      for (int a = 0; a <= m; ++a) {
        std::vector<int> count(n, 0);
        for (uint32_t i = 0; i < n; ++i) {
          const uint32_t cx = a ? x[i] >> (32 - a) : 0, cy = m - a ? y[i] >> (32 - (m - a)) : 0;
          ++count[(cx << (m - a)) | cy];
        }
        EXPECT_TRUE(std::all_of(count.begin(), count.end(), [](int c) { return c == 1; }))
            << "seed " << seed << ", 2^" << m << " points, " << (1 << a) << "x" << (1 << (m - a)) << " grid";
      }
    }
  }
}

TEST(Sampling, MortonOrderIsAPermutationGroupedByCell) {
  const OwenSeeds seeds(77);
  for (int count : {1, 16, 32, 33, 100, 255, 256, 1000}) {
    std::vector<uint32_t> x(count), y(count), order(count);
    for (int i = 0; i < count; ++i) sobol_owen_2d_bits(uint32_t(i), seeds, x[i], y[i]);
    morton_order(x.data(), y.data(), count, order.data());
    std::vector<uint32_t> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    std::vector<uint32_t> identity(count);
    std::iota(identity.begin(), identity.end(), 0u);
    ASSERT_EQ(sorted, identity) << count << " points";
    if (count <= 32) {
      EXPECT_EQ(order, identity) << "up to 32 points keep their sequence order";
      continue;
    }
    // Morton key of the top 2 (under 256 points) or 4 bits of each coordinate, non-decreasing
    // along the order; within a cell, sequence order.
    const int bits = count < 256 ? 2 : 4;
    auto key = [&](uint32_t i) {
      uint32_t k = 0;
      for (int b = bits - 1; b >= 0; --b) k = (k << 2) | ((y[i] >> (32 - bits + b)) & 1) << 1 | ((x[i] >> (32 - bits + b)) & 1);
      return k;
    };
    for (int j = 1; j < count; ++j) {
      const uint32_t a = key(order[j - 1]), b = key(order[j]);
      ASSERT_TRUE(a < b || (a == b && order[j - 1] < order[j])) << count << " points, position " << j;
    }
  }
}

}  // namespace
}  // namespace kiln::detail
