// Texel sample pattern: shifted rank-1 lattice with a diagonal-avoiding offset (see the header).
// Lattice rules: Korobov, "Number-theoretic methods in approximate analysis", 1963; Fibonacci
// generators as in Niederreiter, "Random Number Generation and Quasi-Monte Carlo Methods", 1992,
// ch. 5. The diagonal balance criterion is kiln's own: it exists so that quad diagonals, which
// pass through texel corners, get unbiased coverage.
#include "kiln/raster/sample_pattern.h"

#include <cmath>
#include <cstdlib>
#include <numeric>
#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

constexpr double kSubTexel = 4096;  // the rasterizer's fixed-point steps per texel

int generator(int n) {
  const double target = n / 1.6180339887498949;
  int best = 1;
  double best_dist = INFINITY;
  for (int g = 1; g < n; ++g) {
    if (std::gcd(g, n) != 1) continue;
    double d = std::abs(g - target);
    if (d < best_dist) best = g, best_dist = d;
  }
  return best;
}

// |2 * (samples below the main diagonal) - N| + |2 * (samples below the anti-diagonal) - N|
// for shift c, in exact integer terms (y_i > x_i iff row > i, or row == i and s_i = +1).
int diagonal_imbalance(int n, int g, int c) {
  int main_side = 0, anti_side = 0;
  for (int i = 0; i < n; ++i) {
    const int row = int((int64_t(g) * i + c) % n);
    const bool up = i % 2 == 0;
    if (row > i || (row == i && up)) ++main_side;
    if (row + i > n - 1 || (row + i == n - 1 && up)) ++anti_side;
  }
  return std::abs(2 * main_side - n) + std::abs(2 * anti_side - n);
}

}  // namespace

std::vector<Vec2> texel_sample_pattern(int n) {
  if (n < 1 || n > 256) throw Error("sample pattern: " + std::to_string(n) + " samples per texel outside [1, 256]");
  if (n == 1) return {{0.5, 0.5}};
  const int g = generator(n);
  int best_c = 0, best = diagonal_imbalance(n, g, 0);
  for (int c = 1; c < n && best > n % 2 * 2; ++c) {
    int d = diagonal_imbalance(n, g, c);
    if (d < best) best = d, best_c = c;
  }
  std::vector<Vec2> out(n);
  for (int i = 0; i < n; ++i) {
    const int row = int((int64_t(g) * i + best_c) % n);
    const double s = i % 2 == 0 ? 0.25 : -0.25;
    // Snapping keeps the diagonal property: |x - y| >= 1/(4N) >= 4 fixed-point steps.
    out[i] = {std::round((i + 0.5) / n * kSubTexel) / kSubTexel, std::round((row + 0.5 + s) / n * kSubTexel) / kSubTexel};
  }
  return out;
}

}  // namespace kiln
