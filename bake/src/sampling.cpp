// Owen-scrambled Sobol points and cosine-weighted directions; see sampling.h for the sources.
#include "sampling.h"

#include <cmath>

namespace kiln::detail {

namespace {

uint32_t reverse_bits(uint32_t x) {
  x = ((x >> 1) & 0x55555555U) | ((x & 0x55555555U) << 1);
  x = ((x >> 2) & 0x33333333U) | ((x & 0x33333333U) << 2);
  x = ((x >> 4) & 0x0F0F0F0FU) | ((x & 0x0F0F0F0FU) << 4);
  x = ((x >> 8) & 0x00FF00FFU) | ((x & 0x00FF00FFU) << 8);
  return (x >> 16) | (x << 16);
}

// Burley's approximation of Laine and Karras' hash: on bit-reversed input every output bit
// depends only on the bits above it, which is what a nested uniform (Owen) scramble requires.
uint32_t laine_karras_permutation(uint32_t x, uint32_t seed) {
  x += seed;
  x ^= x * 0x6c50b47cU;
  x ^= x * 0xb82f1e52U;
  x ^= x * 0xc7afe638U;
  x ^= x * 0x8d22f6e6U;
  return x;
}

uint32_t nested_uniform_scramble(uint32_t x, uint32_t seed) {
  return reverse_bits(laine_karras_permutation(reverse_bits(x), seed));
}

// Generator matrix columns of Sobol dimension 1 (polynomial x + 1, all m_k = 1):
// v_0 = 2^31, v_k = v_{k-1} ^ (v_{k-1} >> 1). The point is the XOR of the columns of the index's
// set bits; it is linear over GF(2), so it is tabulated per index byte (4 lookups, no branches:
// the scrambled indices have random bits, and a loop over them mispredicts).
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
        byte[b][x] = r;
      }
  }
};
constexpr SobolDim1Tables kDim1;

uint32_t sobol_dim1(uint32_t i) {
  return kDim1.byte[0][i & 255] ^ kDim1.byte[1][(i >> 8) & 255] ^ kDim1.byte[2][(i >> 16) & 255] ^ kDim1.byte[3][i >> 24];
}

double to_unit(uint32_t x) { return double(x) * (1.0 / 4294967296.0); }

}  // namespace

OwenSeeds::OwenSeeds(uint32_t seed)
    : index(seed), x(hash_combine(seed, 0xa511e9b3U)), y(hash_combine(seed, 0x63d83595U)) {}

Vec2 sobol_owen_2d(uint32_t index, const OwenSeeds& seeds) {
  uint32_t i = nested_uniform_scramble(index, seeds.index);
  uint32_t x = reverse_bits(i);  // dimension 0: van der Corput
  uint32_t y = sobol_dim1(i);
  x = nested_uniform_scramble(x, seeds.x);
  y = nested_uniform_scramble(y, seeds.y);
  return {to_unit(x), to_unit(y)};
}

Vec2 sobol_owen_2d(uint32_t index, uint32_t seed) { return sobol_owen_2d(index, OwenSeeds(seed)); }

Vec3 cosine_hemisphere(Vec2 u) {
  // Concentric map of the square onto the unit disk, then lift to the hemisphere.
  double a = 2 * u.x - 1, b = 2 * u.y - 1;
  double r, phi;
  if (a == 0 && b == 0) return {0, 0, 1};
  if (std::abs(a) > std::abs(b)) {
    r = a;
    phi = (M_PI / 4) * (b / a);
  } else {
    r = b;
    phi = M_PI / 2 - (M_PI / 4) * (a / b);
  }
  // Float trigonometry: directions become float rays anyway, and it halves the cost.
  double x = r * double(std::cos(float(phi))), y = r * double(std::sin(float(phi)));
  double z = std::sqrt(std::fmax(0.0, 1 - x * x - y * y));
  return {x, y, z};
}

void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b) {
  double sign = std::copysign(1.0, n.z);
  double a = -1.0 / (sign + n.z);
  double c = n.x * n.y * a;
  t = {1 + sign * n.x * n.x * a, sign * c, -sign * n.x};
  b = {c, sign + n.y * n.y * a, -n.y};
}

}  // namespace kiln::detail
