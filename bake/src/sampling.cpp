// Owen-scrambled Sobol points and cosine-weighted directions; see sampling.h for the sources.
#include "sampling.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace kiln::detail {

OwenSeeds::OwenSeeds(uint32_t seed)
    : index(seed), x(hash_combine(seed, 0xa511e9b3U)), y(hash_combine(seed, 0x63d83595U)) {}

Vec2 sobol_owen_2d(uint32_t index, const OwenSeeds& seeds) {
  uint32_t x, y;
  sobol_owen_2d_bits(index, seeds, x, y);
  return {double(x) * (1.0 / 4294967296.0), double(y) * (1.0 / 4294967296.0)};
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

void morton_order(const uint32_t* ux, const uint32_t* uy, int count, uint32_t* order) {
  // Up to 32 points stay in sequence order (see sampling.h); up to 255, 16 cells (two bits each)
  // suffice.
  if (count <= 32) {
    for (int k = 0; k < count; ++k) order[k] = uint32_t(k);
    return;
  }
  const int bits = count < 256 ? 2 : 4, cells = 1 << (2 * bits);
  auto spread = [](uint32_t v) {  // 4 bits to the even bits of a byte
    v = (v | (v << 2)) & 0x33U;
    return (v | (v << 1)) & 0x55U;
  };
  uint32_t start[257];
  std::fill(start, start + cells + 1, 0u);  // only the cells in use: 17 of them below 256 points
  thread_local std::vector<uint8_t> key;
  key.resize(size_t(count));
  for (int k = 0; k < count; ++k) {
    key[k] = uint8_t(spread(ux[k] >> (32 - bits)) | (spread(uy[k] >> (32 - bits)) << 1));
    ++start[key[k] + 1];
  }
  for (int c = 0; c < cells; ++c) start[c + 1] += start[c];
  for (int k = 0; k < count; ++k) order[start[key[k]]++] = uint32_t(k);
}

void orthonormal_basis(Vec3 n, Vec3& t, Vec3& b) {
  double sign = std::copysign(1.0, n.z);
  double a = -1.0 / (sign + n.z);
  double c = n.x * n.y * a;
  t = {1 + sign * n.x * n.x * a, sign * c, -sign * n.x};
  b = {c, sign + n.y * n.y * a, -n.y};
}

}  // namespace kiln::detail
