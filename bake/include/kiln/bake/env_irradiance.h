// Environment irradiance by spherical harmonics (Ramamoorthi & Hanrahan 2001, "An Efficient
// Representation for Irradiance Environment Maps"): the radiance of an equirect environment is
// projected onto the 9 real SH basis functions of bands l <= 2, L_lm = ∫ L(ω) Y_lm(ω) dω (each
// texel weighted by its exact solid angle), and irradiance is E(n) = Σ Â_l L_lm Y_lm(n) with
// Â_0 = π, Â_1 = 2π/3, Â_2 = π/4 (the clamped-cosine kernel's coefficients; the truncation
// error is below 3% for any lighting, R&H §3).
//
// Basis, in kiln's world coordinates of the direction (x, y, z) (+Y up; map convention as in
// kiln/bake/scene.h), in this order: Y00 = 0.282095; Y1-1 = 0.488603 y; Y10 = 0.488603 z;
// Y11 = 0.488603 x; Y2-2 = 1.092548 xy; Y2-1 = 1.092548 yz; Y20 = 0.315392 (3z² - 1);
// Y21 = 1.092548 xz; Y22 = 0.546274 (x² - y²).
#pragma once

#include <array>
#include <string>

#include "kiln/bake/scene.h"

namespace kiln {

struct ShIrradiance {
  std::array<Vec3, 9> radiance;    // L_lm (RGB)
  std::array<Vec3, 9> irradiance;  // E_lm = Â_l L_lm
  Vec3 evaluate(Vec3 n) const;     // E(n), lux
};

// Throws kiln::Error (check_environment_image) for bad images. Rotation and intensity from env.
ShIrradiance sh_irradiance(const Environment& env);
// The prefiltered irradiance E(n) as an equirect image of width x height (RGB, lux).
Image sh_irradiance_map(const ShIrradiance& sh, int width, int height, double rotation_deg = 0);
// {"basis": ..., "radiance": [[r,g,b] x9], "irradiance": [[r,g,b] x9]}.
std::string sh_json(const ShIrradiance& sh);

}  // namespace kiln
