// Padding by iterative flood: ring growth, the neighbour rules, determinism.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cstdlib>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/dilate.h"

namespace kiln {
namespace {

TEST(Dilate, SingleTexelGrowsExactlyRadiusChebyshevRings) {
  const int w = 21, h = 17, cx = 9, cy = 8;
  for (int radius : {0, 1, 3, 5}) {
    Image img(w, h, 2);
    std::vector<uint8_t> filled(size_t(w) * h, 0);
    img.at(cx, cy)[0] = 0.75f;
    img.at(cx, cy)[1] = -2.0f;
    filled[size_t(cy) * w + cx] = 1;
    dilate(img, filled, radius);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        bool inside = std::max(std::abs(x - cx), std::abs(y - cy)) <= radius;
        EXPECT_EQ(filled[size_t(y) * w + x], inside ? 1 : 0) << x << "," << y << " radius " << radius;
        EXPECT_EQ(img.at(x, y)[0], inside ? 0.75f : 0.0f) << x << "," << y << " radius " << radius;
        EXPECT_EQ(img.at(x, y)[1], inside ? -2.0f : 0.0f);
      }
  }
}

TEST(Dilate, TakesMeanOfEdgeNeighboursBeforeDiagonals) {
  // Row of three: ends filled with 1 and 3, the middle gets their mean.
  Image row(3, 1, 1);
  std::vector<uint8_t> row_mask = {1, 0, 1};
  row.at(0, 0)[0] = 1;
  row.at(2, 0)[0] = 3;
  dilate(row, row_mask, 1);
  EXPECT_EQ(row.at(1, 0)[0], 2.0f);

  // 2x2 with the top row filled (1, 5): each bottom texel has one edge neighbour and one
  // diagonal one, and takes the edge neighbour alone.
  Image sq(2, 2, 1);
  std::vector<uint8_t> sq_mask = {1, 1, 0, 0};
  sq.at(0, 0)[0] = 1;
  sq.at(1, 0)[0] = 5;
  dilate(sq, sq_mask, 1);
  EXPECT_EQ(sq.at(0, 1)[0], 1.0f);
  EXPECT_EQ(sq.at(1, 1)[0], 5.0f);

  // Only a diagonal neighbour: its value. And the pass reads the previous state only: the
  // texel reached in pass 1 at (1,0) must not feed (2,0) in the same pass.
  Image d(3, 2, 1);
  std::vector<uint8_t> d_mask = {0, 0, 0, 1, 0, 0};
  d.at(0, 1)[0] = 4;
  dilate(d, d_mask, 1);
  EXPECT_EQ(d.at(1, 0)[0], 4.0f);  // diagonal of (0,1)
  EXPECT_EQ(d.at(0, 0)[0], 4.0f);
  EXPECT_EQ(d_mask[2], 0);
  EXPECT_EQ(d.at(2, 0)[0], 0.0f);
}

TEST(Dilate, SameResultForOneAndTwoThreads) {
  const int w = 200, h = 150;
  std::mt19937 rng(3);
  Image src(w, h, 3);
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  for (int k = 0; k < 60; ++k) {
    int x = int(rng() % w), y = int(rng() % h);
    mask[size_t(y) * w + x] = 1;
    for (int c = 0; c < 3; ++c) src.at(x, y)[c] = float(rng() % 1000) / 7.0f;
  }
  Image a = src, b = src;
  std::vector<uint8_t> ma = mask, mb = mask;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    dilate(a, ma, 8);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    dilate(b, mb, 8);
  }
  EXPECT_EQ(ma, mb);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_GT(std::count(ma.begin(), ma.end(), 1), 60);
}

TEST(Dilate, RejectsMaskOfWrongSize) {
  Image img(4, 4, 1);
  std::vector<uint8_t> mask(15, 0);
  EXPECT_THROW(dilate(img, mask, 2), Error);
}

}  // namespace
}  // namespace kiln
