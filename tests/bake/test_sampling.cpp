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

#include "../../bake/src/sample_allocation.h"
#include "../../bake/src/texel_footprint.h"

namespace kiln::detail {
namespace {

// Where the error falls as c n^-a, the rounds of --target-rmse --denoise reach the target by the
// third (the first two measure a), without overshooting it by much.
TEST(SampleAllocation, RoundsPredictAPowerLawError) {
  for (double a : {0.25, 0.35, 0.5, 0.8}) {
    auto error = [a](int n) { return 0.02 * std::pow(double(n), -a); };
    const double target = error(1000);
    std::vector<std::pair<int, double>> rounds{{16, error(16)}};
    while (rounds.back().second > target && rounds.size() < 10) {
      const int n = next_round_samples(rounds, target, 1 << 20);
      EXPECT_EQ(n % 2, 0);
      EXPECT_GE(n, 1.25 * rounds.back().first);
      rounds.push_back({n, error(n)});
    }
    EXPECT_LE(rounds.back().second, target) << a;
    EXPECT_LE(rounds.size(), 3u) << a;
    EXPECT_LT(rounds.back().first, 1.25 * 1000) << a;  // 10 % beyond what is needed, and rounding
  }
  // At max_n it stops growing.
  EXPECT_EQ(next_round_samples({{16, 1.0}}, 1e-9, 100), 100);
}

// Neyman allocation: twice the standard deviation, twice the samples; texels without variance
// keep min_n; the map's error sqrt(mean(var / n)) meets the target.
TEST(SampleAllocation, MapErrorCountsFollowTheStandardDeviation) {
  const std::vector<float> var = {0.0f, 1.0f, 4.0f, 16.0f};
  const std::vector<uint8_t> has(4, 1);
  const std::vector<int> n = rays_for_map_error(var, has, 0.05, 16, 1 << 20);
  EXPECT_EQ(n[0], 16);
  EXPECT_NEAR(double(n[2]) / n[1], 2.0, 0.1);
  EXPECT_NEAR(double(n[3]) / n[2], 2.0, 0.1);
  double mse = 0;
  for (size_t i = 0; i < 4; ++i) mse += var[i] / n[i] / 4;
  EXPECT_LE(std::sqrt(mse), 0.05);
  // A floor keeps what a texel has; judged by other variances the same shape scales.
  const std::vector<int> floor = {64, 64, 64, 64};
  const std::vector<float> judged = {0.0f, 0.25f, 1.0f, 4.0f};
  const std::vector<int> m = rays_for_map_error(var, has, 0.05, 16, 1 << 20, &floor, &judged);
  for (size_t i = 0; i < 4; ++i) EXPECT_GE(m[i], 64);
  EXPECT_LT(m[3], n[3]);
}

// The footprint's two orders hold the same points; in Prefixes order the first 4^k of them form
// a 2^k x 2^k subgrid over the whole footprint.
TEST(TexelFootprint, PrefixOrderSpreadsEveryPrefixOverTheTexel) {
  const std::array<Vec3, 3> v{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}};
  const Vec3 dx{0.01, 0, 0}, dy{0, 0.01, 0};
  std::vector<std::array<float, 2>> rows, prefixes;
  ASSERT_TRUE(footprint_barycentrics(v, 0.3, 0.3, dx, dy, nullptr, 1.0, 8, GridOrder::Rows, rows));
  ASSERT_TRUE(footprint_barycentrics(v, 0.3, 0.3, dx, dy, nullptr, 1.0, 8, GridOrder::Prefixes, prefixes));
  ASSERT_EQ(rows.size(), 64u);
  ASSERT_EQ(prefixes.size(), 64u);
  auto sorted = [](std::vector<std::array<float, 2>> p) {
    std::sort(p.begin(), p.end());
    return p;
  };
  EXPECT_EQ(sorted(rows), sorted(prefixes));
  // Cell of a point (b1 along x, b2 along y; the footprint spans 0.3 +- 0.005).
  auto cell = [](const std::array<float, 2>& b, int side) {
    const int i = int((b[0] - 0.295) / 0.01 * side), j = int((b[1] - 0.295) / 0.01 * side);
    return std::pair{std::clamp(i, 0, side - 1), std::clamp(j, 0, side - 1)};
  };
  for (int side : {1, 2, 4, 8}) {
    std::vector<std::pair<int, int>> cells;
    for (int k = 0; k < side * side; ++k) cells.push_back(cell(prefixes[size_t(k)], side));
    std::sort(cells.begin(), cells.end());
    EXPECT_EQ(std::unique(cells.begin(), cells.end()), cells.end()) << side;  // one point per cell
  }
  // Only the points asked for are computed.
  std::vector<std::array<float, 2>> part;
  ASSERT_TRUE(footprint_barycentrics(v, 0.3, 0.3, dx, dy, nullptr, 1.0, 8, GridOrder::Prefixes, part, 16, 32));
  ASSERT_EQ(part.size(), 32u);
  for (size_t k = 16; k < 32; ++k) EXPECT_EQ(part[k], prefixes[k]);
}

}  // namespace
}  // namespace kiln::detail
