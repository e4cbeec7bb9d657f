// reaction-diffusion: the Gray-Scott pattern simulated on the surface, read at every sample's
// point on it (the high's hit, or the low's own sample), so the map is continuous across every
// UV seam and its wavelength is in world units whatever the UV stretch. Stored as v mapped from
// the simulation's min..max to 0..1, one channel (8-bit PNG by default).
#include "reaction_diffusion_map.h"

#include <tbb/parallel_for.h>

#include <cmath>

namespace kiln::detail {

namespace {

// The low's mean world size of a texel: sqrt(world area / texel count of its UV area), over the
// objects with the UV set (world space, as the pattern's wavelength).
double mean_texel_footprint(const Model& low, int uv_set, int width, int height) {
  double world = 0, uv = 0;
  for (const Object& o : low.objects) {
    if (!o.has_uvs(uv_set)) continue;
    for (size_t t = 0; t < o.triangles.size(); ++t) {
      Vec3 p[3];
      for (int c = 0; c < 3; ++c)
        p[c] = o.transform.is_identity() ? o.corner_position(t, c) : transform_point(o.transform, o.corner_position(t, c));
      const double a = length(cross(p[1] - p[0], p[2] - p[0])) / 2;
      const Vec2 q0 = o.uvs[uv_set].at(t, 0), q1 = o.uvs[uv_set].at(t, 1), q2 = o.uvs[uv_set].at(t, 2);
      const double b = std::abs(cross(q1 - q0, q2 - q0)) / 2;
      if (std::isfinite(a) && std::isfinite(b)) world += a, uv += b;
    }
  }
  return uv > 0 && world > 0 ? std::sqrt(world / (uv * double(width) * height)) : 0;
}

}  // namespace

RayMap bake_reaction_diffusion(const Model& surface, const Model& low, const GBuffer& g,
                               const std::vector<TexelSample>& hits, const SurfaceRdSettings& settings, int uv_set,
                               const ProgressFn& progress) {
  const SurfaceReactionDiffusion rd =
      simulate_reaction_diffusion(surface, settings, mean_texel_footprint(low, uv_set, g.width, g.image_height), progress);
  RayMap rm;
  rm.map = {"reaction-diffusion", Image(g.width, g.height, 1), PixelType::UInt8, ".png", true, {}};
  rm.filled.assign(size_t(g.width) * g.height, 0);
  std::vector<size_t> row_misses(g.height, 0);
  const int spp = g.samples_per_texel;
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x) {
      double sum = 0;
      int n = 0;
      bool covered = false;
      for (int s = 0; s < spp; ++s) {
        const size_t i = (size_t(y) * g.width + x) * spp + s;
        if (!g.samples[i].covered()) continue;
        covered = true;
        const TexelSample& h = hits[i];
        if (!h.covered()) continue;  // the ray found no high surface
        sum += rd.normalized(h.object, h.triangle, h.b1, h.b2);
        ++n;
      }
      if (n) {
        rm.map.image.at(x, y)[0] = float(sum / n);
        rm.filled[size_t(y) * g.width + x] = 1;
      } else if (covered) {
        ++row_misses[y];
      }
    }
  });
  for (size_t m : row_misses) rm.stats.misses += m;
  rm.stats.reaction_diffusion = rd.stats;
  return rm;
}

}  // namespace kiln::detail
