// Exemplar synthesis (synthesize_exemplar): faithful windows, no large copied region, tiling,
// determinism, colour spaces and channels, bad settings.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "kiln/mesh/error.h"
#include "kiln/raster/synth.h"

namespace kiln {
namespace {

constexpr int kWindow = 7;

// Bricks (13 x 7 with one pixel of mortar, rows staggered), each its own colour, with per-pixel
// noise; 13 and 7 do not divide the size, so the exemplar itself does not tile. A last tag of
// the pixel's index in blue, below any difference that matters, makes every pixel distinct, so
// an output pixel tells which exemplar pixel it copies.
Image brick_exemplar(int size) {
  Image e(size, size, 3);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  std::vector<float> brick_tone(64);
  for (float& t : brick_tone) t = 0.35f + 0.3f * u(rng);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const int row = y / 7, shifted = x + (row % 2) * 6;
      const bool mortar = y % 7 == 6 || shifted % 13 == 12;
      const float tone = brick_tone[(row * 5 + shifted / 13) % 64];
      const float noise = 0.05f * u(rng);
      float* p = e.at(x, y);
      p[0] = mortar ? 0.8f + noise : tone + noise;
      p[1] = mortar ? 0.8f + noise : 0.4f * tone + noise;
      p[2] = mortar ? 0.75f + noise : 0.2f * tone + noise + float(y * size + x) * 0x1p-20f;
    }
  return e;
}

// The rock's albedo Blender packed (tests/data/blender/README.md): 8-bit sRGB, every texel distinct.
Image rock_exemplar() { return read_image(std::string(KILN_TEST_DATA) + "/blender/rock_albedo.png"); }

using Pixel = std::vector<float>;
Pixel pixel(const Image& img, int x, int y) { return Pixel(img.at(x, y), img.at(x, y) + img.channels); }

// Output pixel -> the exemplar coordinate holding its exact value (-1 when none does).
std::vector<std::pair<int, int>> source_map(const Image& out, const Image& exemplar) {
  std::map<Pixel, std::pair<int, int>> where;
  for (int y = 0; y < exemplar.height; ++y)
    for (int x = 0; x < exemplar.width; ++x) where[pixel(exemplar, x, y)] = {x, y};
  EXPECT_EQ(where.size(), size_t(exemplar.width) * exemplar.height) << "exemplar pixels are not distinct";
  std::vector<std::pair<int, int>> s(size_t(out.width) * out.height, {-1, -1});
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      auto it = where.find(pixel(out, x, y));
      if (it != where.end()) s[size_t(y) * out.width + x] = it->second;
    }
  return s;
}

// Mean over the window's pixels of the squared colour difference between the output window
// centred at (ox, oy) (wrapping) and the exemplar window with corner (ex, ey); stops early
// once past `bound`.
double window_distance(const Image& out, int ox, int oy, const Image& e, int ex, int ey, double bound) {
  const int r = kWindow / 2;
  double sum = 0;
  const double stop = bound * kWindow * kWindow;
  for (int dy = 0; dy < kWindow; ++dy) {
    for (int dx = 0; dx < kWindow; ++dx) {
      const float* a = out.at((ox + dx - r + out.width) % out.width, (oy + dy - r + out.height) % out.height);
      const float* b = e.at(ex + dx, ey + dy);
      for (int c = 0; c < e.channels; ++c) sum += double(a[c] - b[c]) * (a[c] - b[c]);
    }
    if (sum > stop) return INFINITY;
  }
  return sum / (kWindow * kWindow);
}

// For every output window, the distance to its nearest exemplar window (every one inside the
// exemplar, exhaustively).
std::vector<double> nearest_window_distances(const Image& out, const Image& e) {
  std::vector<double> nearest;
  for (int oy = 0; oy < out.height; ++oy)
    for (int ox = 0; ox < out.width; ++ox) {
      double best = INFINITY;
      for (int ey = 0; ey + kWindow <= e.height; ++ey)
        for (int ex = 0; ex + kWindow <= e.width; ++ex) best = std::min(best, window_distance(out, ox, oy, e, ex, ey, best));
      nearest.push_back(best);
    }
  return nearest;
}

// The typical distance between two distinct exemplar windows: the median over pairs of
// non-overlapping windows on a grid.
double typical_window_distance(const Image& e) {
  std::vector<std::pair<int, int>> corners;
  for (int y = 0; y + kWindow <= e.height; y += 3)
    for (int x = 0; x + kWindow <= e.width; x += 3) corners.emplace_back(x, y);
  Image as_out(kWindow, kWindow, e.channels);
  std::vector<double> d;
  for (auto [ax, ay] : corners) {
    for (int y = 0; y < kWindow; ++y)
      for (int x = 0; x < kWindow; ++x) std::copy_n(e.at(ax + x, ay + y), e.channels, as_out.at(x, y));
    for (auto [bx, by] : corners)
      if (std::abs(ax - bx) >= kWindow || std::abs(ay - by) >= kWindow)
        d.push_back(window_distance(as_out, kWindow / 2, kWindow / 2, e, bx, by, INFINITY));
  }
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  return d[d.size() / 2];
}

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * v.size()))];
}

// The largest set of output pixels connected (4-neighbours, across the wrap too) where each
// step to a neighbour is the same step in the exemplar: one copied region. Pixels without a
// source count alone.
size_t largest_copied_region(const std::vector<std::pair<int, int>>& s, int n) {
  std::vector<int> parent(s.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int i = y * n + x;
      const int right = y * n + (x + 1) % n, down = ((y + 1) % n) * n + x;
      if (s[i].first < 0) continue;
      if (s[right] == std::pair{s[i].first + 1, s[i].second}) parent[find(right)] = find(i);
      if (s[down] == std::pair{s[i].first, s[i].second + 1}) parent[find(down)] = find(i);
    }
  std::vector<size_t> count(s.size());
  size_t largest = 0;
  for (size_t i = 0; i < s.size(); ++i) largest = std::max(largest, ++count[find(int(i))]);
  return largest;
}

// Mean absolute difference (summed over channels) between columns x and x+1 (wrapping), for
// every x: the last one is across the wrap edge.
std::vector<double> column_steps(const Image& img) {
  std::vector<double> steps(img.width);
  for (int x = 0; x < img.width; ++x) {
    double s = 0;
    for (int y = 0; y < img.height; ++y)
      for (int c = 0; c < img.channels; ++c) s += std::abs(img.at((x + 1) % img.width, y)[c] - img.at(x, y)[c]);
    steps[x] = s / img.height;
  }
  return steps;
}

Image transposed(const Image& img) {
  Image t(img.height, img.width, img.channels);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) std::copy_n(img.at(x, y), img.channels, t.at(y, x));
  return t;
}

// The wrap edge's step in units of the interior steps' spread: (wrap - mean) / standard deviation.
double wrap_step_score(const Image& img) {
  std::vector<double> steps = column_steps(img);
  const double wrap = steps.back();
  steps.pop_back();
  const double mean = std::accumulate(steps.begin(), steps.end(), 0.0) / steps.size();
  double var = 0;
  for (double s : steps) var += (s - mean) * (s - mean);
  return (wrap - mean) / std::sqrt(var / (steps.size() - 1));
}

ExemplarSynthSettings settings(int size, uint32_t seed) {
  ExemplarSynthSettings s;
  s.size = size;
  s.seed = seed;
  return s;
}

// Faithful: every 7x7 window of the output is near some exemplar window, far nearer than two
// distinct exemplar windows are to each other (the lecture's "pick a matching window in the
// sample"). New: no copied region covers a quarter of the output. Both exemplars: the synthetic
// bricks and the rock Blender packed.
TEST(SynthExemplar, EveryWindowHasACloseMatchAndNoCopiedRegionCoversAQuarter) {
  struct Case {
    const char* name;
    Image exemplar;
    int size;
  } cases[] = {{"bricks", brick_exemplar(48), 64}, {"rock", rock_exemplar(), 96}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const Image out = synthesize_exemplar(c.exemplar, settings(c.size, 1));
    ASSERT_EQ(out.width, c.size);
    ASSERT_EQ(out.channels, c.exemplar.channels);
    EXPECT_EQ(out.color_space, c.exemplar.color_space);
    const std::vector<std::pair<int, int>> s = source_map(out, c.exemplar);
    // The output only copies exemplar pixels.
    EXPECT_EQ(std::count(s.begin(), s.end(), std::pair{-1, -1}), 0);
    const std::vector<double> nearest = nearest_window_distances(out, c.exemplar);
    const double typical = typical_window_distance(c.exemplar);
    EXPECT_LT(percentile(nearest, 0.95), 0.5 * typical);
    EXPECT_LT(percentile(nearest, 1.0), 0.75 * typical);
    EXPECT_LT(largest_copied_region(s, c.size), size_t(c.size) * c.size / 4);
  }
}

// Tiles: the wrap edge's step is one more draw of the interior steps (within 3 standard
// deviations), where the rock exemplar itself, which does not tile, shows its seam.
TEST(SynthExemplar, OutputTilesWhereTheExemplarDoesNot) {
  const Image rock = rock_exemplar();
  EXPECT_GT(wrap_step_score(rock), 3.0);
  EXPECT_GT(wrap_step_score(transposed(rock)), 3.0);
  for (uint32_t seed : {1u, 2u, 3u}) {
    const Image out = synthesize_exemplar(rock, settings(96, seed));
    EXPECT_LT(std::abs(wrap_step_score(out)), 3.0) << "seed " << seed;
    EXPECT_LT(std::abs(wrap_step_score(transposed(out))), 3.0) << "seed " << seed;
  }
}

TEST(SynthExemplar, DeterministicForASeedAndAnyThreadCount) {
  const Image e = brick_exemplar(40);
  Image one;
  {
    tbb::global_control serial(tbb::global_control::max_allowed_parallelism, 1);
    one = synthesize_exemplar(e, settings(48, 5));
  }
  const Image many = synthesize_exemplar(e, settings(48, 5));
  EXPECT_TRUE(one.pixels == many.pixels);
  EXPECT_FALSE(synthesize_exemplar(e, settings(48, 6)).pixels == many.pixels);
}

TEST(SynthExemplar, BadSettingsAreRefused) {
  const Image e = brick_exemplar(32);
  ExemplarSynthSettings s = settings(32, 1);
  s.neighborhood = 4;  // even
  EXPECT_THROW(synthesize_exemplar(e, s), Error);
  s = settings(0, 1);
  EXPECT_THROW(synthesize_exemplar(e, s), Error);
  s = settings(32, 1);
  s.neighborhood = 25;  // wider than the exemplar
  EXPECT_THROW(synthesize_exemplar(brick_exemplar(24), s), Error);
  EXPECT_THROW(synthesize_exemplar(Image(), settings(32, 1)), Error);
}

}  // namespace
}  // namespace kiln
