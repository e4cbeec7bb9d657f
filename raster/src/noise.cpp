// Improved gradient noise (kiln/raster/noise.h), implemented from Perlin's 2002 paper: no library
// Debian packages offers seeded, thread-safe improved noise with a lattice period. Moved here from
// bake's solid textures so that raster's 2D synthesis shares it; bake's solid maps are unchanged
// bit for bit (the period 256 wraps exactly as the old `& 255`).
#include "kiln/raster/noise.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// The integer mixer bake uses for its seeds (detail::hash32 in bake/src/sampling.h, which raster
// cannot include): the same function, so the permutation of a seed, and every solid map baked
// with it, stays what it was before the noise moved here.
uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// The lattice hash of one seed: Perlin's permutation of 0..255, shuffled by the seed.
struct Permutation {
  std::array<uint8_t, 512> p;
  explicit Permutation(uint32_t seed) {
    std::array<uint8_t, 256> q;
    for (int i = 0; i < 256; ++i) q[i] = uint8_t(i);
    uint32_t h = mix32(seed ^ 0x2545f491U);
    for (int i = 255; i > 0; --i) {  // Fisher-Yates
      h = mix32(h + uint32_t(i));
      std::swap(q[i], q[h % uint32_t(i + 1)]);
    }
    for (int i = 0; i < 512; ++i) p[i] = q[i & 255];
  }
};

const Permutation& permutation(uint32_t seed) {
  // One table per thread and seed: a bake or a texture uses one seed, so this is built once per thread.
  thread_local uint32_t cached_seed = 0;
  thread_local Permutation table(0);
  if (seed != cached_seed) table = Permutation(seed), cached_seed = seed;
  return table;
}

double fade(double t) { return t * t * t * (t * (t * 6 - 15) + 10); }
double lerp(double t, double a, double b) { return a + t * (b - a); }

// The dot product of the offset (x, y, z) with one of the 12 cube-edge gradients (Perlin 2002).
double grad(int hash, double x, double y, double z) {
  const int h = hash & 15;
  const double u = h < 8 ? x : y;
  const double v = h < 4 ? y : h == 12 || h == 14 ? x : z;
  return ((h & 1) ? -u : u) + ((h & 2) ? -v : v);
}

// floor(f) mod period, in 0..period-1 for any sign.
int wrap(double f, int period) {
  const int64_t m = int64_t(f) % period;
  return int(m < 0 ? m + period : m);
}

}  // namespace

double gradient_noise(Vec3 pos, uint32_t seed, int period) {
  if (period < 1 || period > 256) throw Error("gradient noise: period " + std::to_string(period) + " is outside 1..256");
  const auto& P = permutation(seed).p;
  const double fx = std::floor(pos.x), fy = std::floor(pos.y), fz = std::floor(pos.z);
  const int X = wrap(fx, period), Y = wrap(fy, period), Z = wrap(fz, period);
  // The next lattice point wraps too. For period 256 this indexes the same entries as Perlin's
  // P[X + 1] (the table repeats after 256), so solid maps did not change when the period came in.
  const int X1 = (X + 1) % period, Y1 = (Y + 1) % period, Z1 = (Z + 1) % period;
  const double x = pos.x - fx, y = pos.y - fy, z = pos.z - fz;
  const double u = fade(x), v = fade(y), w = fade(z);
  const int A = P[X] + Y, AA = P[A] + Z, AB = P[P[X] + Y1] + Z;
  const int B = P[X1] + Y, BA = P[B] + Z, BB = P[P[X1] + Y1] + Z;
  const int AA1 = P[A] + Z1, BA1 = P[B] + Z1, AB1 = P[P[X] + Y1] + Z1, BB1 = P[P[X1] + Y1] + Z1;
  const double n = lerp(w,
                        lerp(v, lerp(u, grad(P[AA], x, y, z), grad(P[BA], x - 1, y, z)),
                             lerp(u, grad(P[AB], x, y - 1, z), grad(P[BB], x - 1, y - 1, z))),
                        lerp(v, lerp(u, grad(P[AA1], x, y, z - 1), grad(P[BA1], x - 1, y, z - 1)),
                             lerp(u, grad(P[AB1], x, y - 1, z - 1), grad(P[BB1], x - 1, y - 1, z - 1))));
  return std::clamp(n, -1.0, 1.0);
}

}  // namespace kiln
