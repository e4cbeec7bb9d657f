// Sample positions inside a texel for supersampled rasterization.
#pragma once

#include <vector>

#include "kiln/mesh/math.h"

namespace kiln {

// The N sample offsets of every texel, in texel units within (0,1)^2, x right, y down, snapped
// to the rasterizer's 1/4096-texel grid (so the doubles are exact).
//
// N = 1: the texel center (1/2, 1/2) exactly.
// N > 1: a shifted rank-1 lattice (Korobov lattice with a Cranley-Patterson shift on the grid)
//   x_i = (i + 1/2) / N,   y_i = (((g i + c) mod N) + 1/2 + s_i / 4) / N,   s_i = +1 (i even), -1 (i odd)
// - N-rooks: every column stratum [i/N, (i+1)/N) and every row stratum holds exactly one sample,
//   so an axis-aligned edge anywhere is resolved to 1/N of a texel, and one on a texel border
//   exactly.
// - The quarter-stratum offset s_i/4 puts no sample on either texel diagonal (x = y needs
//   integer = integer +- 1/4), so a 45-degree edge through texel corners (the diagonal of a quad
//   split in two, the most common edge of real UV layouts) never lands on a sample and the fill
//   rule cannot bias it.
// - g is the integer coprime to N nearest N / golden ratio (a Fibonacci lattice when N is a
//   Fibonacci number: well spread in 2D for any N). The shift c in [0, N) is the smallest that
//   splits the samples most evenly across both diagonals: exactly N/2 on each side for even N,
//   (N +- 1)/2 for odd N (checked for every N in [2, 256] by the tests). A 45-degree edge
//   through texel corners is then resolved exactly for even N and to 1/(2N) for odd N.
// Throws kiln::Error for N outside [1, 256].
std::vector<Vec2> texel_sample_pattern(int n);

}  // namespace kiln
