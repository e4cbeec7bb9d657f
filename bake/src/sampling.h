// Low-discrepancy hemisphere sampling for AO, bent normals and thickness.
//
// Points: the first two dimensions of the Sobol (0,2)-sequence (Sobol 1967; dimension 0 is the
// base-2 van der Corput radical inverse, dimension 1 uses the Pascal-matrix generator of the
// primitive polynomial x + 1), randomized per texel by hash-based Owen scrambling (Burley 2020,
// "Practical Hash-based Owen Scrambling", JCGT 9(4)): the index is shuffled by a nested uniform
// scramble and each dimension is Owen-scrambled with its own seed. Owen scrambling keeps the
// (0,2) stratification of every power-of-two prefix, so a texel's error falls faster than with
// independent random points (about N^-0.75 for visibility), and the estimator stays unbiased.
//
// Seeds come from a hash of (texel index, sample point within the texel, purpose), so a texel's
// samples are the same whichever thread evaluates it and in whatever order: bakes are
// deterministic for any thread count.
//
// Directions: Malley's method (cosine-weighted hemisphere from a concentric disk map, Shirley &
// Chiu 1997), so the AO estimate is the plain fraction of unoccluded rays.
#pragma once

#include <cstdint>

#include "kiln/mesh/math.h"

namespace kiln::detail {

// A well-mixed 32-bit hash (the "lowbias32" finalizer of Wellons' hash prospector).
inline uint32_t hash32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}
inline uint32_t hash_combine(uint32_t seed, uint32_t v) { return hash32(seed ^ (v + 0x9e3779b9U + (seed << 6) + (seed >> 2))); }

// Sample `index` of the Owen-scrambled 2D Sobol sequence for `seed`, in [0,1)^2.
Vec2 sobol_owen_2d(uint32_t index, uint32_t seed);
// The same with the seed's three scrambling seeds derived once, for many indices of one seed.
struct OwenSeeds {
  explicit OwenSeeds(uint32_t seed);
  uint32_t index, x, y;
};
Vec2 sobol_owen_2d(uint32_t index, const OwenSeeds& seeds);

// A unit direction, cosine-distributed about +z, from a point of [0,1)^2.
Vec3 cosine_hemisphere(Vec2 u);

// An orthonormal frame (t, b, n) about unit n (Duff et al. 2017, "Building an Orthonormal Basis,
// Revisited").
void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b);

}  // namespace kiln::detail
