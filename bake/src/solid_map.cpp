// solid: a solid texture evaluated at every sample's point on the surface (the high's hit, or the
// low's own sample), so the map is continuous across every UV seam; antialiased by each texel's
// world-space footprint on the low.
#include "solid_map.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "scene_geometry.h"

namespace kiln::detail {

namespace {

// Per low object and triangle: the world size of a texel on it, in the object's own space (where
// the solid texture is evaluated).
std::vector<std::vector<double>> texel_footprints(const Model& low, int uv_set, int width, int height) {
  std::vector<std::vector<double>> out(low.objects.size());
  for (size_t o = 0; o < low.objects.size(); ++o) {
    const Object& obj = low.objects[o];
    if (!obj.has_uvs(uv_set)) continue;
    out[o].resize(obj.triangles.size());
    for (size_t t = 0; t < obj.triangles.size(); ++t)
      out[o][t] = texel_world_size(obj, obj.positions, uv_set, t, width, height);
  }
  return out;
}

}  // namespace

RayMap bake_solid(const Model& surface, const Model& low, const GBuffer& g, const std::vector<TexelSample>& hits,
                  const SolidSettings& settings, int uv_set) {
  RayMap rm;
  rm.map = {"solid", Image(g.width, g.height, 3), PixelType::UInt8, ".png", true, {}};
  rm.map.image.color_space = ColorSpace::sRGB;  // stored linear, written sRGB
  rm.filled.assign(size_t(g.width) * g.height, 0);
  const auto footprint = texel_footprints(low, uv_set, g.width, g.image_height);
  struct Row {
    double octaves_sum = 0, octaves_min = 1e300;
    size_t texels = 0, misses = 0;
  };
  std::vector<Row> rows(g.height);
  const int spp = g.samples_per_texel;
  tbb::parallel_for(0, g.height, [&](int y) {
    Row& row = rows[y];
    for (int x = 0; x < g.width; ++x) {
      double v = 0, oct = 0;
      int n = 0;
      bool covered = false;
      for (int s = 0; s < spp; ++s) {
        const size_t i = (size_t(y) * g.width + x) * spp + s;
        const TexelSample& low_s = g.samples[i];
        if (!low_s.covered()) continue;
        covered = true;
        const TexelSample& h = hits[i];
        if (!h.covered()) continue;  // the ray found no high surface
        const Object& obj = surface.objects[h.object];
        const Vec3 p = obj.corner_position(h.triangle, 0) * double(h.b0()) +
                       obj.corner_position(h.triangle, 1) * double(h.b1) +
                       obj.corner_position(h.triangle, 2) * double(h.b2);
        double used = 0;
        v += solid_value(p, settings, footprint[low_s.object][low_s.triangle], &used);
        oct += used;
        ++n;
      }
      if (!covered) continue;
      if (n == 0) {
        ++row.misses;
        continue;
      }
      const double t = v / n;
      const Vec3 c = settings.color_a * (1 - t) + settings.color_b * t;
      float* px = rm.map.image.at(x, y);
      px[0] = float(c.x), px[1] = float(c.y), px[2] = float(c.z);
      rm.filled[size_t(y) * g.width + x] = 1;
      row.octaves_sum += oct / n;
      row.octaves_min = std::min(row.octaves_min, oct / n);
      ++row.texels;
    }
  });
  double sum = 0, lowest = 1e300;
  size_t texels = 0;
  for (const Row& r : rows) sum += r.octaves_sum, lowest = std::min(lowest, r.octaves_min), texels += r.texels, rm.stats.misses += r.misses;
  if (texels) rm.stats.octaves = std::pair{sum / texels, lowest};
  return rm;
}

}  // namespace kiln::detail
