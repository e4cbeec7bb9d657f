// SH irradiance of an environment (Ramamoorthi & Hanrahan 2001; see kiln/bake/env_irradiance.h).
#include "kiln/bake/env_irradiance.h"

#include <nlohmann/json.hpp>

#include <cmath>

#include "env_sampler.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// The constants in full precision: 1/(2√π), √(3/4π), √(15/4π), √(5/16π), √(15/16π).
const double kY0 = 0.5 / std::sqrt(M_PI), kY1 = std::sqrt(3 / (4 * M_PI)), kY2 = std::sqrt(15 / (4 * M_PI)),
             kY20 = std::sqrt(5 / (16 * M_PI)), kY22 = std::sqrt(15 / (16 * M_PI));

std::array<double, 9> basis(Vec3 d) {
  const double x = d.x, y = d.y, z = d.z;
  return {kY0,    kY1 * y,     kY1 * z, kY1 * x, kY2 * x * y, kY2 * y * z, kY20 * (3 * z * z - 1),
          kY2 * x * z, kY22 * (x * x - y * y)};
}

constexpr double kBand[9] = {M_PI, 2 * M_PI / 3, 2 * M_PI / 3, 2 * M_PI / 3, M_PI / 4, M_PI / 4, M_PI / 4, M_PI / 4, M_PI / 4};

// Rotation of the environment about +Y (world = R local).
Vec3 rotate(Vec3 d, double deg) {
  double r = deg * M_PI / 180, c = std::cos(r), s = std::sin(r);
  return {c * d.x + s * d.z, d.y, -s * d.x + c * d.z};
}

}  // namespace

Vec3 ShIrradiance::evaluate(Vec3 n) const {
  auto y = basis(n);
  Vec3 e{};
  for (int i = 0; i < 9; ++i) e += irradiance[size_t(i)] * y[size_t(i)];
  return e;
}

ShIrradiance sh_irradiance(const Environment& env) {
  ShIrradiance sh{};
  if (env.uniform()) {
    // L(ω) = c: only L00 = c · 0.282095 · 4π.
    sh.radiance[0] = env.color * (env.intensity * kY0 * 4 * M_PI);
  } else {
    const Image& img = env.image;
    check_environment_image(img, env.file.string());
    const int w = img.width, h = img.height;
    // Sub-texel quadrature: a few points per texel in θ so narrow rows near the poles and
    // bright texels integrate accurately; the solid angle of a sub-cell is exact.
    const int sub = 4;
    for (int y = 0; y < h; ++y)
      for (int j = 0; j < sub; ++j) {
        double v0 = (y + double(j) / sub) / h, v1 = (y + double(j + 1) / sub) / h;
        double domega_row = (std::cos(M_PI * v0) - std::cos(M_PI * v1)) * (2 * M_PI / w) / sub;
        double vc = (v0 + v1) / 2;
        for (int x = 0; x < w; ++x) {
          const float* p = img.at(x, y);
          Vec3 L = (img.channels >= 3 ? Vec3{p[0], p[1], p[2]} : Vec3{p[0], p[0], p[0]}) * env.intensity;
          for (int i = 0; i < sub; ++i) {
            double u = (x + (i + 0.5) / sub) / w;
            Vec3 d = rotate(detail::EnvSampler::from_uv({u, vc}), env.rotation_deg);
            auto yb = basis(d);
            for (int k = 0; k < 9; ++k) sh.radiance[size_t(k)] += L * (yb[size_t(k)] * domega_row);
          }
        }
      }
  }
  for (int k = 0; k < 9; ++k) sh.irradiance[size_t(k)] = sh.radiance[size_t(k)] * kBand[k];
  return sh;
}

Image sh_irradiance_map(const ShIrradiance& sh, int width, int height, double rotation_deg) {
  if (width < 1 || height < 1 || width > 16384 || height > 16384) throw Error("irradiance map size must be 1..16384");
  Image out(width, height, 3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      Vec3 d = rotate(detail::EnvSampler::from_uv({(x + 0.5) / width, (y + 0.5) / height}), rotation_deg);
      Vec3 e = sh.evaluate(d);
      float* p = out.at(x, y);
      // The band-limited E can ring slightly below zero under a very bright small source.
      p[0] = float(std::fmax(0.0, e.x)), p[1] = float(std::fmax(0.0, e.y)), p[2] = float(std::fmax(0.0, e.z));
    }
  return out;
}

std::string sh_json(const ShIrradiance& sh) {
  nlohmann::ordered_json j;
  j["reference"] = "Ramamoorthi & Hanrahan 2001, bands l <= 2";
  j["basis"] = {"Y00 = 0.282095", "Y1-1 = 0.488603 y", "Y10 = 0.488603 z", "Y11 = 0.488603 x",
                "Y2-2 = 1.092548 xy", "Y2-1 = 1.092548 yz", "Y20 = 0.315392 (3z^2 - 1)",
                "Y21 = 1.092548 xz", "Y22 = 0.546274 (x^2 - y^2)"};
  j["coordinates"] = "world direction, +Y up; E(n) = sum irradiance[i] * Y_i(n) in lux";
  auto arr = [](const std::array<Vec3, 9>& a) {
    nlohmann::json out = nlohmann::json::array();
    for (const Vec3& v : a) out.push_back({v.x, v.y, v.z});
    return out;
  };
  j["radiance"] = arr(sh.radiance);
  j["irradiance"] = arr(sh.irradiance);
  return j.dump(2) + "\n";
}

}  // namespace kiln
