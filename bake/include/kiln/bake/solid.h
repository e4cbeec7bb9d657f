// Solid (3D) textures, looked up by position on the surface (Perlin 1985, "An Image Synthesizer";
// the lecture's "How do you design textures?"): a map computed on the surface itself has no UV
// seams and no UV stretch.
//
// Noise is gradient noise (kiln/raster/noise.h): Perlin's improved noise (Perlin 2002, "Improving Noise"): a hashed
// permutation of the lattice picks one of the 12 cube-edge gradients at each lattice point, and
// the quintic fade 6t^5 - 15t^4 + 10t^3 blends the corners' dot products, so the noise has
// continuous second derivatives. It is 0 at every lattice point and lies in [-1, 1].
//   noise       0.5 + 0.5 n(F p)
//   fbm         0.5 + 0.5 sum_k g^k n(F L^k p) / sum_k g^k         (fractal Brownian motion)
//   turbulence  sum_k g^k |n(F L^k p)| / sum_k g^k                  (Perlin 1985)
//   marble      0.5 + 0.5 sin(2 pi F (p . a) + 2 pi turbulence(p))  (veins across the axis a)
//   wood        frac(F r + 0.25 (2 fbm(p) - 1)), r the distance of p to the axis a through the origin
//   cells       F1 of Worley 1996 ("A Cellular Texture Basis Function"): the distance to the
//               nearest of one hashed feature point per cell of size 1/F, clamped to [0, 1]
// with F the frequency (cycles per world unit), L the lacunarity, g the gain.
//
// Antialiasing (frequency clamping): an octave whose wavelength 1/(F L^k) is below two texel
// footprints (the texel's world-space size) cannot be represented; it fades out between four and
// two footprints and is replaced by its mean (0 for n, E|n| for |n|), so a texture too fine for
// the map bakes to its average grey instead of aliasing. The effective octave count (faded
// octaves counted by their weight) is reported.
#pragma once

#include <cstdint>
#include <string>

#include "kiln/mesh/math.h"
#include "kiln/raster/noise.h"  // gradient_noise

namespace kiln {

enum class SolidPattern { Noise, Fbm, Turbulence, Marble, Wood, Cells };

struct SolidSettings {
  SolidPattern pattern = SolidPattern::Fbm;
  double frequency = 4;      // cycles per world unit
  int octaves = 5;           // fbm, turbulence, marble, wood
  double lacunarity = 2;     // frequency ratio of successive octaves
  double gain = 0.5;         // amplitude ratio of successive octaves
  uint32_t seed = 0;         // another seed, another texture
  Vec3 color_a{0.05, 0.05, 0.05}, color_b{0.95, 0.95, 0.95};  // linear RGB at 0 and 1 of the ramp
  Vec3 axis{0, 0, 1};        // marble veins, wood rings
};

// "noise" | "fbm" | "turbulence" | "marble" | "wood" | "cells"; throws kiln::Error otherwise.
SolidPattern parse_solid_pattern(const std::string& name);

// The pattern's value in [0, 1] at object-space point p, antialiased for a texel footprint of
// `footprint` world units (0: no clamping). `octaves_used` receives the effective octave count.
double solid_value(Vec3 p, const SolidSettings& settings, double footprint, double* octaves_used = nullptr);

}  // namespace kiln
