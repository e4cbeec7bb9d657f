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

#include <cmath>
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
// The seed of the second half of a bake in two halves (--denoise, --target-rmse); the first
// half is the bake's own sequence.
inline uint32_t second_half_seed(uint32_t seed) { return hash32(seed ^ 0xB5297A4DU); }

// Sample `index` of the Owen-scrambled 2D Sobol sequence for `seed`, in [0,1)^2.
Vec2 sobol_owen_2d(uint32_t index, uint32_t seed);
// The same with the seed's three scrambling seeds derived once, for many indices of one seed.
struct OwenSeeds {
  explicit OwenSeeds(uint32_t seed);
  uint32_t index, x, y;
};
Vec2 sobol_owen_2d(uint32_t index, const OwenSeeds& seeds);
// The same point as 32-bit fixed point (coordinate = bits / 2^32), inline for ray generators.
__attribute__((always_inline)) inline void sobol_owen_2d_bits(uint32_t index, const OwenSeeds& seeds, uint32_t& x,
                                                              uint32_t& y);

// A unit direction, cosine-distributed about +z, from a point of [0,1)^2.
Vec3 cosine_hemisphere(Vec2 u);
// The same map in float for a point given in 32-bit fixed point, without library trigonometry
// (polynomials on [-pi/4, pi/4], error below 4e-7) and without branches, so that a packet's
// lanes vectorize. Directions agree with cosine_hemisphere to 1e-6 away from the horizon (z
// within 1.4e-5 at z = 0.01: the 24-bit coordinates move r by 1e-7 there).
inline void cosine_hemisphere(uint32_t ux, uint32_t uy, float& x, float& y, float& z);

// The order of count points (32-bit fixed point) by the Morton code of the top four bits of each
// coordinate (a counting sort over 256 cells; two bits for fewer than 256 points; none up to
// 32): consecutive points in it lie close together. A run of consecutive Sobol points is spread
// over the whole square, so a packet of them points all over the hemisphere; in this order a
// packet looks into one patch of it. Up to 32 points (an AO pilot) the sort cost more than the
// coherence saved: on the golden AO rays at 32 per texel, kiln's overhead over raw Embree on one
// core was 19-25 % without it against 25-33 % with it (two threads: no difference).
void morton_order(const uint32_t* ux, const uint32_t* uy, int count, uint32_t* order);

// An orthonormal frame (t, b, n) about unit n (Duff et al. 2017, "Building an Orthonormal Basis,
// Revisited").
void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b);

// Inline definitions.

inline uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555U) | ((x & 0x55555555U) << 1);
  x = ((x >> 2) & 0x33333333U) | ((x & 0x33333333U) << 2);
  x = ((x >> 4) & 0x0F0F0F0FU) | ((x & 0x0F0F0F0FU) << 4);
  return __builtin_bswap32(x);
}

// Burley's approximation of Laine and Karras' hash: on bit-reversed input every output bit
// depends only on the bits above it, which is what a nested uniform (Owen) scramble requires.
inline uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cU;
  x ^= x * 0xb82f1e52U;
  x ^= x * 0xc7afe638U;
  x ^= x * 0x8d22f6e6U;
  return x;
}

// reverse_bits of Sobol dimension 1 (polynomial x + 1, all m_k = 1: column v_0 = 2^31,
// v_k = v_{k-1} ^ (v_{k-1} >> 1)). The point is the XOR of the columns of the index's set bits,
// linear over GF(2), so it is tabulated per index byte: four lookups, no branches (scrambled
// indices have random bits, and a loop over them mispredicts).
struct SobolDim1Tables {
  uint32_t byte[4][256];
  constexpr SobolDim1Tables() : byte{} {
    uint32_t v[32]{};
    v[0] = 1U << 31;
    for (int k = 1; k < 32; ++k) v[k] = v[k - 1] ^ (v[k - 1] >> 1);
    for (int b = 0; b < 4; ++b)
      for (int x = 0; x < 256; ++x) {
        uint32_t r = 0;
        for (int k = 0; k < 8; ++k)
          if (x & (1 << k)) r ^= v[8 * b + k];
        uint32_t rev = 0;
        for (int k = 0; k < 32; ++k) rev |= ((r >> k) & 1U) << (31 - k);
        byte[b][x] = rev;
      }
  }
};
inline constexpr SobolDim1Tables kSobolDim1Reversed;

// Always inlined: the ray generators' AVX2 clones (occlusion_maps.cpp) vectorize their loops
// over it only with its body in them; left to itself GCC 12 called an out-of-line copy there,
// one point at a time.
__attribute__((always_inline)) inline void sobol_owen_2d_bits(uint32_t index, const OwenSeeds& seeds, uint32_t& x,
                                                              uint32_t& y) {
  // The nested uniform scramble of v is reverse(LK(reverse(v))). The shuffled index is
  // i = scramble(index); dimension 0 is reverse(i), so its own scramble is reverse(LK(i)), and
  // dimension 1 is tabulated already reversed: four bit reversals where the plain composition
  // takes seven.
  const uint32_t i = reverse_bits(laine_karras_permutation(reverse_bits(index), seeds.index));
  const auto& t = kSobolDim1Reversed.byte;
  const uint32_t y_rev = t[0][i & 255] ^ t[1][(i >> 8) & 255] ^ t[2][(i >> 16) & 255] ^ t[3][i >> 24];
  x = reverse_bits(laine_karras_permutation(i, seeds.x));
  y = reverse_bits(laine_karras_permutation(y_rev, seeds.y));
}

inline void cosine_hemisphere(uint32_t ux, uint32_t uy, float& x, float& y, float& z) {
  // The top 24 bits, so that the point stays inside [0, 1) in float.
  const float a = float(int32_t(ux >> 8)) * (2.0f / 16777216.0f) - 1.0f;
  const float b = float(int32_t(uy >> 8)) * (2.0f / 16777216.0f) - 1.0f;
  // Concentric map (Shirley & Chiu 1997): r = a, phi = pi/4 b/a where |a| > |b|; else r = b,
  // phi = pi/2 - t with t = pi/4 a/b, whose cosine and sine are t's sine and cosine.
  const bool wide = std::abs(a) > std::abs(b);
  const float r = wide ? a : b, q = wide ? b : a;
  const float t = 0.78539816f * q / (r != 0.0f ? r : 1.0f), t2 = t * t;  // r = 0: q = 0 too
  const float sn = t * (1.0f + t2 * (-1.0f / 6 + t2 * (1.0f / 120 + t2 * (-1.0f / 5040))));
  const float cs = 1.0f + t2 * (-0.5f + t2 * (1.0f / 24 + t2 * (-1.0f / 720 + t2 * (1.0f / 40320))));
  x = r * (wide ? cs : sn);
  y = r * (wide ? sn : cs);
  const float z2 = (1.0f - r) * (1.0f + r);  // 1 - r is exact where r is near 1
  z = std::sqrt(z2 > 0.0f ? z2 : 0.0f);
}

}  // namespace kiln::detail
