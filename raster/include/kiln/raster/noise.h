// Gradient noise: Perlin's improved noise (Perlin 2002, "Improving Noise"). A seeded permutation
// of 0..255 hashes each lattice point to one of the 12 cube-edge gradients, and the quintic fade
// 6t^5 - 15t^4 + 10t^3 blends the corners' dot products, so the noise has continuous second
// derivatives. It is 0 at every lattice point and lies in [-1, 1].
//
// The lattice wraps every `period` cells in each axis (1..256; Perlin's reference wraps at 256),
// so noise(p + period e_i) = noise(p): a 2D texture sampled over [0, period)^2 tiles. Used by
// bake's solid textures (period 256) and kiln synth's periodic fBm.
#pragma once

#include <cstdint>

#include "kiln/mesh/math.h"

namespace kiln {

// Improved gradient noise at p for a seed, in [-1, 1]; 0 on the integer lattice. Throws
// kiln::Error for a period outside 1..256.
double gradient_noise(Vec3 p, uint32_t seed, int period = 256);

}  // namespace kiln
