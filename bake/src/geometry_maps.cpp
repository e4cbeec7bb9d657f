// Maps read straight off the low mesh through the G-buffer: each texel is the mean of its
// covered samples' interpolated attribute, so chart borders never mix in background.
#include "kiln/bake/geometry_maps.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <atomic>

namespace kiln {

namespace {

// Evaluates `value(object, triangle, b0, b1, b2, out)` at every covered sample and averages per
// texel. `finish(out)` post-processes a texel's mean (renormalizing normals, encoding).
template <class Value, class Finish>
Image average_samples(const GBuffer& g, int channels, const Value& value, const Finish& finish) {
  Image image(g.width, g.height, channels);
  tbb::parallel_for(tbb::blocked_range<int>(0, g.height), [&](const tbb::blocked_range<int>& rows) {
    double sum[4], v[4];
    for (int y = rows.begin(); y < rows.end(); ++y)
      for (int x = 0; x < g.width; ++x) {
        int n = 0;
        std::fill(sum, sum + 4, 0.0);
        for (int s = 0; s < g.samples_per_texel; ++s) {
          const TexelSample& ts = g.sample(x, y, s);
          if (!ts.covered()) continue;
          value(ts.object, ts.triangle, double(ts.b0()), double(ts.b1), double(ts.b2), v);
          for (int c = 0; c < channels; ++c) sum[c] += v[c];
          ++n;
        }
        if (n == 0) continue;
        for (int c = 0; c < channels; ++c) sum[c] /= n;
        finish(sum);
        float* out = image.at(x, y);
        for (int c = 0; c < channels; ++c) out[c] = float(sum[c]);
      }
  });
  return image;
}

template <class T>
T interpolate(const T& a, const T& b, const T& c, double b0, double b1, double b2) {
  return a * b0 + b * b1 + c * b2;
}

void no_finish(double*) {}

}  // namespace

BakedMap bake_position(const Model& low, const GBuffer& g) {
  auto value = [&](uint32_t o, uint32_t t, double b0, double b1, double b2, double* out) {
    const Object& obj = low.objects[o];
    Vec3 p = interpolate(obj.corner_position(t, 0), obj.corner_position(t, 1), obj.corner_position(t, 2), b0, b1, b2);
    out[0] = p.x, out[1] = p.y, out[2] = p.z;
  };
  return {"position", average_samples(g, 3, value, no_finish), PixelType::Float, ".exr", true, {}};
}

BakedMap bake_normal_object(const Model& low, const GBuffer& g) {
  auto value = [&](uint32_t o, uint32_t t, double b0, double b1, double b2, double* out) {
    const Object& obj = low.objects[o];
    Vec3 n;
    if (obj.normals.empty()) {
      n = cross(obj.corner_position(t, 1) - obj.corner_position(t, 0), obj.corner_position(t, 2) - obj.corner_position(t, 0));
    } else {
      n = interpolate(obj.normals.at(t, 0), obj.normals.at(t, 1), obj.normals.at(t, 2), b0, b1, b2);
    }
    n = normalize(n);
    out[0] = n.x, out[1] = n.y, out[2] = n.z;
  };
  auto encode = [](double* v) {
    Vec3 n = normalize(Vec3{v[0], v[1], v[2]});
    if (n == Vec3{}) n = {0, 0, 1};  // opposite sample normals cancelled: keep a valid encoding
    v[0] = n.x * 0.5 + 0.5, v[1] = n.y * 0.5 + 0.5, v[2] = n.z * 0.5 + 0.5;
  };
  return {"normal-object", average_samples(g, 3, value, encode), PixelType::UInt16, ".png", true, {}};
}

BakedMap bake_coverage(const GBuffer& g) {
  Image image(g.width, g.height, 1);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) *image.at(x, y) = g.coverage(x, y);
  });
  return {"coverage", std::move(image), PixelType::Float, ".exr", false, {}};
}

BakedMap bake_vertex_color(const Model& low, const GBuffer& g) {
  BakedMap map{"color", {}, PixelType::UInt8, ".png", true, {}};
  for (const Object& o : low.objects)
    if (o.colors.empty() && o.has_uvs())
      map.warnings.push_back("object '" + o.name + "' has no vertex colors: baked as white");
  auto value = [&](uint32_t o, uint32_t t, double b0, double b1, double b2, double* out) {
    const Object& obj = low.objects[o];
    Vec4 c{1, 1, 1, 1};
    if (!obj.colors.empty()) {
      const Vec4 &c0 = obj.colors.at(t, 0), &c1 = obj.colors.at(t, 1), &c2 = obj.colors.at(t, 2);
      c = {c0.x * b0 + c1.x * b1 + c2.x * b2, c0.y * b0 + c1.y * b1 + c2.y * b2, c0.z * b0 + c1.z * b1 + c2.z * b2,
           c0.w * b0 + c1.w * b1 + c2.w * b2};
    }
    out[0] = c.x, out[1] = c.y, out[2] = c.z, out[3] = c.w;
  };
  map.image = average_samples(g, 4, value, no_finish);
  map.image.color_space = ColorSpace::sRGB;
  return map;
}

}  // namespace kiln
