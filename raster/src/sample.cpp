// Texture lookups: nearest, bilinear, trilinear (Williams, "Pyramidal Parametrics", SIGGRAPH
// 1983), with the texel-center and wrap conventions of the OpenGL 4.6 specification, 8.14.
#include "kiln/raster/sample.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// floor() that stays an int for any finite input (far-off UVs wrap, they do not overflow).
int floor_index(double s, int size, Wrap wrap) {
  if (!std::isfinite(s)) return 0;
  // Repeat and Mirror are periodic in 2 * size: reduce first so the int conversion is safe.
  if (wrap != Wrap::Clamp) s -= 2.0 * size * std::floor(s / (2.0 * size));
  s = std::clamp(s, -2.0 * size - 2, 4.0 * size + 2);
  return int(std::floor(s));
}

}  // namespace

int wrap_index(int i, int size, Wrap wrap) {
  switch (wrap) {
    case Wrap::Clamp:
      return std::clamp(i, 0, size - 1);
    case Wrap::Mirror: {
      int m = i % (2 * size);
      if (m < 0) m += 2 * size;
      return m < size ? m : 2 * size - 1 - m;
    }
    case Wrap::Repeat:
    default: {
      int m = i % size;
      return m < 0 ? m + size : m;
    }
  }
}

void sample_nearest(const Image& image, Vec2 uv, Wrap wrap_u, Wrap wrap_v, float* out) {
  const int w = image.width, h = image.height;
  const int x = wrap_index(floor_index(uv.x * w, w, wrap_u), w, wrap_u);
  const int y = wrap_index(floor_index((1.0 - uv.y) * h, h, wrap_v), h, wrap_v);
  std::copy_n(image.at(x, y), image.channels, out);
}

void sample_bilinear(const Image& image, Vec2 uv, Wrap wrap_u, Wrap wrap_v, float* out) {
  const int w = image.width, h = image.height, c = image.channels;
  double s = uv.x * w - 0.5, t = (1.0 - uv.y) * h - 0.5;
  if (!std::isfinite(s) || !std::isfinite(t)) s = t = 0;
  const int i = floor_index(s, w, wrap_u), j = floor_index(t, h, wrap_v);
  // The fraction from the unreduced coordinate: reduction by whole periods keeps it exact.
  const double f = s - std::floor(s), g = t - std::floor(t);
  const int x0 = wrap_index(i, w, wrap_u), x1 = wrap_index(i + 1, w, wrap_u);
  const int y0 = wrap_index(j, h, wrap_v), y1 = wrap_index(j + 1, h, wrap_v);
  const float *p00 = image.at(x0, y0), *p10 = image.at(x1, y0), *p01 = image.at(x0, y1), *p11 = image.at(x1, y1);
  for (int k = 0; k < c; ++k) {
    const double top = p00[k] + f * (double(p10[k]) - p00[k]);
    const double bottom = p01[k] + f * (double(p11[k]) - p01[k]);
    out[k] = float(top + g * (bottom - top));
  }
}

void sample_lod(const std::vector<Image>& levels, Vec2 uv, double lod, Wrap wrap_u, Wrap wrap_v, float* out) {
  if (levels.empty() || levels[0].empty()) throw Error("sample: empty mip chain");
  const int last = int(levels.size()) - 1;
  if (!(lod > 0)) lod = 0;  // also NaN and -inf
  lod = std::min(lod, double(last));
  const int l0 = int(std::floor(lod));
  const double f = lod - l0;
  sample_bilinear(levels[l0], uv, wrap_u, wrap_v, out);
  if (f == 0 || l0 == last) return;
  const int c = levels[0].channels;
  std::vector<float> upper(c);
  sample_bilinear(levels[l0 + 1], uv, wrap_u, wrap_v, upper.data());
  for (int k = 0; k < c; ++k) out[k] = float(out[k] + f * (double(upper[k]) - out[k]));
}

double lod_from_derivatives(Vec2 duv_dx, Vec2 duv_dy, int width, int height) {
  const double ax = std::hypot(duv_dx.x * width, duv_dx.y * height);
  const double ay = std::hypot(duv_dy.x * width, duv_dy.y * height);
  const double rho = std::max(ax, ay);
  return rho > 0 && std::isfinite(rho) ? std::log2(rho) : -INFINITY;
}

void sample_trilinear(const std::vector<Image>& levels, Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, Wrap wrap_u, Wrap wrap_v,
                      float* out) {
  if (levels.empty() || levels[0].empty()) throw Error("sample: empty mip chain");
  sample_lod(levels, uv, lod_from_derivatives(duv_dx, duv_dy, levels[0].width, levels[0].height), wrap_u, wrap_v, out);
}

void sample(const std::vector<Image>& levels, Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, const SampleOptions& options,
            float* out) {
  if (levels.empty() || levels[0].empty()) throw Error("sample: empty image");
  if (!options.transform.identity()) {
    uv = options.transform.apply(uv);
    duv_dx = options.transform.apply_linear(duv_dx);
    duv_dy = options.transform.apply_linear(duv_dy);
  }
  switch (options.filter) {
    case Filter::Nearest:
      return sample_nearest(levels[0], uv, options.wrap_u, options.wrap_v, out);
    case Filter::Trilinear:
      return sample_trilinear(levels, uv, duv_dx, duv_dy, options.wrap_u, options.wrap_v, out);
    case Filter::Bilinear:
    default:
      return sample_bilinear(levels[0], uv, options.wrap_u, options.wrap_v, out);
  }
}

}  // namespace kiln
