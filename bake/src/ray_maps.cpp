// Maps read off the high mesh at the primary rays' hit points: each texel is the mean over its
// samples that hit. The tangent-space decode follows what tests/data/golden/README.md measured
// of Blender 3.4 (n_t = [T B N]^-1 n with unnormalised interpolated T and N).
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "ray_maps.h"

namespace kiln::detail {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

template <class T>
T lerp3(const T& a, const T& b, const T& c, double b0, double b1, double b2) {
  return a * b0 + b * b1 + c * b2;
}

// value(sample index, out): a hit sample's value. finish(sum): post-processes a texel's mean
// (renormalise, encode). A texel whose covered samples all missed stays 0 and unfilled.
template <class Value, class Finish>
RayMap average_hits(const GBuffer& g, const PrimaryTrace& tr, int channels, const Value& value, const Finish& finish) {
  auto t0 = std::chrono::steady_clock::now();
  RayMap rm;
  rm.map.image = Image(g.width, g.height, channels);
  rm.filled.assign(size_t(g.width) * g.height, 0);
  std::vector<size_t> row_misses(g.height, 0), row_covered(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    double sum[4], v[4] = {0, 0, 0, 0};
    for (int x = 0; x < g.width; ++x) {
      int n = 0;
      bool covered = false;
      std::fill(sum, sum + 4, 0.0);
      size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
      for (int s = 0; s < g.samples_per_texel; ++s) {
        if (!g.samples[base + s].covered()) continue;
        covered = true;
        if (!tr.hits[base + s].hit()) continue;
        value(base + s, v);
        for (int c = 0; c < channels; ++c) sum[c] += v[c];
        ++n;
      }
      if (!covered) continue;
      ++row_covered[y];
      if (n == 0) {
        ++row_misses[y];
        continue;
      }
      for (int c = 0; c < channels; ++c) sum[c] /= n;
      rm.filled[size_t(y) * g.width + x] = 1;
      finish(sum);
      float* out = rm.map.image.at(x, y);
      for (int c = 0; c < channels; ++c) out[c] = float(sum[c]);
    }
  });
  size_t texels = 0;
  for (int y = 0; y < g.height; ++y) rm.stats.misses += row_misses[y], texels += row_covered[y];
  rm.stats.rays = tr.rays;
  rm.stats.samples_mean = texels ? double(tr.rays) / texels : 0;
  rm.stats.samples_max = tr.covered_samples ? g.samples_per_texel * (tr.rays > tr.covered_samples ? 2 : 1) : 0;
  rm.stats.seconds = tr.seconds + seconds_since(t0);
  return rm;
}

void encode_unit(double* v) {
  Vec3 n = normalize(Vec3{v[0], v[1], v[2]});
  if (n == Vec3{}) n = {0, 0, 1};  // opposite sample normals cancelled: keep a valid encoding
  v[0] = n.x * 0.5 + 0.5, v[1] = n.y * 0.5 + 0.5, v[2] = n.z * 0.5 + 0.5;
}

void put(double* out, Vec3 v) { out[0] = v.x, out[1] = v.y, out[2] = v.z; }

Vec3 high_normal(const Model& high, const EmbreeScene& scene, const HitPoint& h) { return shading_normal(high, scene, h); }

}  // namespace

RayMap bake_tangent_normal(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                           const EmbreeScene& scene, bool y_down) {
  auto value = [&](size_t i, double* out) {
    const TexelSample& s = g.samples[i];
    const Object& o = low.objects[s.object];
    double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
    Vec3 n_obj = world_to_object_normal(o, high_normal(high, scene, tr.hits[i]));
    const Vec4 &t0 = o.tangents.at(s.triangle, 0), &t1 = o.tangents.at(s.triangle, 1), &t2 = o.tangents.at(s.triangle, 2);
    Vec3 T = lerp3(t0.xyz(), t1.xyz(), t2.xyz(), b0, b1, b2);
    Vec3 N = lerp3(o.normals.at(s.triangle, 0), o.normals.at(s.triangle, 1), o.normals.at(s.triangle, 2), b0, b1, b2);
    double sign = (t0.w * b0 + t1.w * b1 + t2.w * b2) < 0 ? -1.0 : 1.0;
    Vec3 B = cross(N, T) * sign;
    // Solve [T B N] x = n by Cramer's rule.
    double det = dot(T, cross(B, N));
    Vec3 x{0, 0, 1};
    if (std::abs(det) > 1e-12 && std::isfinite(det)) {
      x = {dot(n_obj, cross(B, N)) / det, dot(T, cross(n_obj, N)) / det, dot(T, cross(B, n_obj)) / det};
      x = normalize(x);
      if (x == Vec3{}) x = {0, 0, 1};
    }
    if (y_down) x.y = -x.y;
    put(out, x);
  };
  RayMap rm = average_hits(g, tr, 3, value, encode_unit);
  rm.map.name = "normal";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  return rm;
}

RayMap bake_high_normal_object(const Model& low, const GBuffer& g, const PrimaryTrace& tr, const Model& high,
                               const EmbreeScene& scene) {
  auto value = [&](size_t i, double* out) {
    put(out, world_to_object_normal(low.objects[g.samples[i].object], high_normal(high, scene, tr.hits[i])));
  };
  RayMap rm = average_hits(g, tr, 3, value, encode_unit);
  rm.map.name = "normal-object";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  return rm;
}

RayMap bake_height(const GBuffer& g, const PrimaryTrace& tr, std::optional<std::pair<double, double>> range) {
  if (!range) {
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < tr.hits.size(); ++i)
      if (tr.hits[i].hit()) {
        const double h = tr.hits.height(i);
        lo = std::min(lo, h), hi = std::max(hi, h);
      }
    if (!(lo <= hi)) lo = hi = 0;
    // A flat result still needs a non-empty range; keep 0 at mid-grey then.
    if (hi - lo < 1e-12) lo -= 1e-6, hi += 1e-6;
    range = std::pair{lo, hi};
  }
  const double lo = range->first, scale = 1.0 / (range->second - range->first);
  auto value = [&](size_t i, double* out) { out[0] = tr.hits.height(i); };
  auto finish = [&](double* v) { v[0] = std::clamp((v[0] - lo) * scale, 0.0, 1.0); };
  RayMap rm = average_hits(g, tr, 1, value, finish);
  rm.map.name = "height";
  rm.map.type = PixelType::UInt16;
  rm.map.extension = ".png";
  rm.stats.range = range;
  return rm;
}

RayMap bake_high_position(const GBuffer& g, const PrimaryTrace& tr, const EmbreeScene& scene) {
  auto value = [&](size_t i, double* out) { put(out, scene.point(tr.hits[i])); };
  RayMap rm = average_hits(g, tr, 3, value, [](double*) {});
  rm.map.name = "position";
  rm.map.type = PixelType::Float;
  rm.map.extension = ".exr";
  return rm;
}

RayMap bake_high_color(const GBuffer& g, const PrimaryTrace& tr, const Model& high) {
  auto value = [&](size_t i, double* out) {
    const HitPoint& h = tr.hits[i];
    const Object& o = high.objects[h.object];
    Vec4 c{1, 1, 1, 1};
    if (!o.colors.empty()) {
      double b0 = h.b0();
      const Vec4 &c0 = o.colors.at(h.triangle, 0), &c1 = o.colors.at(h.triangle, 1), &c2 = o.colors.at(h.triangle, 2);
      c = {c0.x * b0 + c1.x * h.b1 + c2.x * h.b2, c0.y * b0 + c1.y * h.b1 + c2.y * h.b2,
           c0.z * b0 + c1.z * h.b1 + c2.z * h.b2, c0.w * b0 + c1.w * h.b1 + c2.w * h.b2};
    }
    out[0] = c.x, out[1] = c.y, out[2] = c.z, out[3] = c.w;
  };
  RayMap rm = average_hits(g, tr, 4, value, [](double*) {});
  rm.map.name = "color";
  rm.map.type = PixelType::UInt8;
  rm.map.extension = ".png";
  rm.map.image.color_space = ColorSpace::sRGB;
  bool any = false;
  for (const Object& o : high.objects) any = any || !o.colors.empty();
  if (!any) rm.map.warnings.push_back("the high mesh has no vertex colors: baked as white");
  return rm;
}

BakedMap bake_miss(const GBuffer& g, const PrimaryTrace& tr) {
  BakedMap map{"miss", Image(g.width, g.height, 1), PixelType::Float, ".exr", false, {}};
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
      int covered = 0, missed = 0;
      for (int s = 0; s < g.samples_per_texel; ++s) {
        if (!g.samples[base + s].covered()) continue;
        ++covered;
        if (!tr.hits[base + s].hit()) ++missed;
      }
      *map.image.at(x, y) = covered ? float(missed) / covered : 0.0f;
    }
  });
  return map;
}

}  // namespace kiln::detail
