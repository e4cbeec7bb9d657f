// Hemisphere-sampled maps: ambient occlusion, bent normals, thickness.
//
// AO at a surface point x with unit normal n is A(x) = (1/pi) Integral V(x, w) (n.w) dw over the
// hemisphere, V = 1 when the ray from x along w travels `distance` without hitting the occluder.
// Cosine-weighted directions make the estimator the plain fraction of unoccluded rays. A texel
// averages over its surface points (one per covered, hit G-buffer sample): ray j goes to point
// j mod m with Sobol index j div m, so every point gets a stratified prefix of its own sequence
// (seeded by hash(texel, point), sampling.h). Rays are traced 16 at a time with rtcOccluded16.
//
// Adaptive sampling (target_error > 0): at each power-of-two ray count from min_samples on, the
// texel's standard error sqrt(s^2 / n) is compared with the target; the texel stops when below
// it, or at max_samples. s^2 is the sample variance of the visibilities, floored by a smoothed
// binomial variance (see standard_error) so texels whose first rays agree are not stopped
// early with a biased value. For scrambled low-discrepancy points s^2/n over-estimates the true
// error, so the rule errs on the safe side. The error map and the report use the same estimate.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "ray_maps.h"
#include "sampling.h"

namespace kiln::detail {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Vec3 to_world(Vec3 local, Vec3 n) {
  Vec3 t, b;
  orthonormal_basis(n, t, b);
  return t * local.x + b * local.y + n * local.z;
}

// The surface points of texel (x, y): surfaces of its covered samples that hit.
void texel_surfaces(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr, int x,
                    int y, std::vector<Surface>& out, int& first_covered) {
  out.clear();
  first_covered = -1;
  size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
  for (int s = 0; s < g.samples_per_texel; ++s) {
    if (!g.samples[base + s].covered()) continue;
    if (first_covered < 0) first_covered = s;
    if (tr.hits[base + s].hit()) out.push_back(surface_at(surface, scene, tr.hits[base + s]));
  }
}

// Standard error of the mean of n visibilities in [0, 1]. The sample variance is floored by the
// binomial variance of a smoothed estimate p' = (sum + 1/2) / (n + 1): a texel whose first rays
// all agree (all open, all blocked) has a zero sample variance but is not known exactly, and
// stopping it there would bias AO toward 0 and 1.
double standard_error(double sum, double sum2, int n) {
  double mean = sum / n;
  double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
  double p = (sum + 0.5) / (n + 1);
  var = std::max(var, p * (1 - p) / (n + 1));
  return std::sqrt(var / n);
}

void encode_unit(const Vec3& v, float* out) {
  Vec3 n = normalize(v);
  if (n == Vec3{}) n = {0, 0, 1};
  out[0] = float(n.x * 0.5 + 0.5), out[1] = float(n.y * 0.5 + 0.5), out[2] = float(n.z * 0.5 + 0.5);
}

}  // namespace

OcclusionMaps bake_occlusion(const Model& surface, const EmbreeScene& scene, const Model& low, const GBuffer& g,
                             const PrimaryTrace& tr, const OcclusionSettings& st) {
  auto t0 = std::chrono::steady_clock::now();
  OcclusionMaps om;
  const size_t texels = size_t(g.width) * g.height;
  om.ao.map = {"ao", Image(g.width, g.height, 1), PixelType::UInt16, ".png", true, {}};
  om.bent.map = {"bent-normal", Image(g.width, g.height, 3), PixelType::UInt16, ".png", true, {}};
  om.error = {"ao-error", Image(g.width, g.height, 1), PixelType::Float, ".exr", false, {}};
  om.ao.filled.assign(texels, 0);
  const double eps = scene.epsilon();
  const double tfar = st.distance > 0 ? st.distance : INFINITY;
  const bool adaptive = st.target_error > 0;
  const int min_n = adaptive ? std::max(1, std::min(st.min_samples, st.max_samples)) : st.samples;
  const int max_n = adaptive ? std::max(1, st.max_samples) : st.samples;

  struct RowStats {
    size_t rays = 0, texels = 0, misses = 0;
    int max_n = 0;
    double se2 = 0;
  };
  std::vector<RowStats> rows(g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<Surface> pts;
    Ray rays[16];
    Vec3 dirs[16];
    uint8_t occ[16];
    RowStats& rs = rows[y];
    for (int x = 0; x < g.width; ++x) {
      int first;
      texel_surfaces(surface, scene, g, tr, x, y, pts, first);
      if (first < 0) continue;
      size_t texel = size_t(y) * g.width + x;
      if (pts.empty()) {
        ++rs.misses;  // no high surface here: left to the padding (0 where it cannot reach)
        continue;
      }
      const uint32_t m = uint32_t(pts.size());
      const uint32_t texel_seed = hash32(uint32_t(texel) ^ 0x5bd1e995U);
      double sum = 0, sum2 = 0;
      Vec3 bent{};
      int n = 0;
      double se = 0;
      while (n < max_n) {
        int batch = std::min(16, max_n - n);
        for (int k = 0; k < batch; ++k) {
          uint32_t j = uint32_t(n + k), p = j % m;
          Vec2 u = sobol_owen_2d(j / m, hash_combine(texel_seed, p));
          dirs[k] = to_world(cosine_hemisphere(u), pts[p].n);
          rays[k] = {pts[p].p + pts[p].ng * eps, dirs[k], 0.0, tfar};
        }
        scene.occluded(rays, occ, size_t(batch));
        for (int k = 0; k < batch; ++k) {
          double v = occ[k] ? 0.0 : 1.0;
          sum += v, sum2 += v * v;
          if (!occ[k]) bent += dirs[k];
        }
        n += batch;
        se = standard_error(sum, sum2, n);
        // Judge only at powers of two: those prefixes of the scrambled Sobol sequence are fully
        // stratified, so the texel's estimate is at its best where it is judged.
        if (adaptive && n >= min_n && (n & (n - 1)) == 0 && se < st.target_error) break;
      }
      *om.ao.map.image.at(x, y) = float(sum / n);
      *om.error.image.at(x, y) = float(se);
      const Object& lo = low.objects[g.samples[texel * g.samples_per_texel + first].object];
      Vec3 b = bent == Vec3{} ? pts[0].n : bent;
      encode_unit(world_to_object_normal(lo, b), om.bent.map.image.at(x, y));
      om.ao.filled[texel] = 1;
      rs.rays += size_t(n);
      rs.texels += 1;
      rs.max_n = std::max(rs.max_n, n);
      rs.se2 += se * se;
    }
  });
  MapStats s;
  size_t tex = 0;
  double se2 = 0;
  for (const RowStats& r : rows) {
    s.rays += r.rays, s.misses += r.misses, s.samples_max = std::max(s.samples_max, r.max_n);
    tex += r.texels, se2 += r.se2;
  }
  s.samples_mean = tex ? double(s.rays) / tex : 0;
  s.rms_error = tex ? std::sqrt(se2 / tex) : 0;
  s.seconds = seconds_since(t0);
  om.ao.stats = s;
  om.bent.stats = s;
  om.bent.filled = om.ao.filled;
  return om;
}

RayMap bake_thickness(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr,
                      const OcclusionSettings& st) {
  auto t0 = std::chrono::steady_clock::now();
  RayMap rm;
  rm.map = {"thickness", Image(g.width, g.height, 1), PixelType::UInt16, ".png", true, {}};
  rm.filled.assign(size_t(g.width) * g.height, 0);
  const double eps = scene.epsilon();
  const double dist = st.distance > 0 ? st.distance : scene.bounds().diagonal();
  const int samples = std::max(1, st.samples);
  std::vector<size_t> row_rays(g.height, 0), row_texels(g.height, 0), row_misses(g.height, 0);
  std::vector<double> row_se2(g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<Surface> pts;
    Ray rays[16];
    Hit hits[16];
    for (int x = 0; x < g.width; ++x) {
      int first;
      texel_surfaces(surface, scene, g, tr, x, y, pts, first);
      if (first < 0) continue;
      size_t texel = size_t(y) * g.width + x;
      if (pts.empty()) {
        ++row_misses[y];
        continue;
      }
      const uint32_t m = uint32_t(pts.size());
      const uint32_t seed = hash32(uint32_t(texel) ^ 0x27d4eb2fU);
      double sum = 0, sum2 = 0;
      for (int n = 0; n < samples; n += 16) {
        int batch = std::min(16, samples - n);
        for (int k = 0; k < batch; ++k) {
          uint32_t j = uint32_t(n + k), p = j % m;
          Vec3 d = to_world(cosine_hemisphere(sobol_owen_2d(j / m, hash_combine(seed, p))), -pts[p].n);
          rays[k] = {pts[p].p - pts[p].ng * eps, d, 0.0, dist};
        }
        scene.intersect(rays, hits, size_t(batch), false);
        for (int k = 0; k < batch; ++k) {
          double v = hits[k].hit() ? std::min(hits[k].t, dist) / dist : 1.0;
          sum += v, sum2 += v * v;
        }
      }
      double mean = sum / samples;
      double var = samples > 1 ? std::max(0.0, (sum2 - samples * mean * mean) / (samples - 1)) : 0.0;
      *rm.map.image.at(x, y) = float(mean);
      rm.filled[texel] = 1;
      row_rays[y] += size_t(samples);
      row_texels[y] += 1;
      row_se2[y] += var / samples;
    }
  });
  size_t tex = 0;
  double se2 = 0;
  for (int y = 0; y < g.height; ++y)
    rm.stats.rays += row_rays[y], rm.stats.misses += row_misses[y], tex += row_texels[y], se2 += row_se2[y];
  rm.stats.samples_mean = tex ? double(rm.stats.rays) / tex : 0;
  rm.stats.samples_max = tex ? samples : 0;
  rm.stats.rms_error = tex ? std::sqrt(se2 / tex) : 0;
  rm.stats.seconds = seconds_since(t0);
  return rm;
}

}  // namespace kiln::detail
