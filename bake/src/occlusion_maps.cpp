// Hemisphere-sampled maps: ambient occlusion, bent normals, thickness.
//
// AO at a surface point x with unit normal n is A(x) = (1/pi) Integral V(x, w) (n.w) dw over the
// hemisphere, V = 1 when the ray from x along w travels `distance` without hitting the occluder.
// Cosine-weighted directions make the estimator the plain fraction of unoccluded rays. A texel
// averages over its surface points (one per covered, hit G-buffer sample): ray j goes to point
// j mod m with Sobol index j div m, so every point gets a stratified prefix of its own sequence
// (seeded by hash(texel, point), sampling.h). Rays are traced 16 at a time with rtcOccluded16.
//
// Adaptive sampling (target_error > 0), in two passes: every texel first gets min_samples rays;
// then each texel takes the smallest power of two n (up to max_samples) with sqrt(s^2 / n) below
// the target, s^2 the largest pilot variance in its 3x3 neighbourhood (see pass 2 for why). s^2
// is the sample variance of the visibilities, floored by a smoothed binomial variance (see
// standard_error). Powers of two are the fully stratified prefixes of the scrambled Sobol
// sequence. For such points s^2/n over-estimates the true error, so the rule errs on the safe
// side. The error map and the report give sqrt(s^2 / n) of the texel's own rays.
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

// A point rays leave from: the surface, and the point lifted to the smooth surface.
struct SurfacePoint : Surface {
  Vec3 p_smooth;
};

// The surface points of texel (x, y): surfaces of its covered samples that hit. `lift`: also
// their smooth-surface points (only AO's rays leave from there).
void texel_surfaces(const Model& surface, const EmbreeScene& scene, const GBuffer& g, const PrimaryTrace& tr, int x,
                    int y, std::vector<SurfacePoint>& out, int& first_covered, bool lift = false) {
  out.clear();
  first_covered = -1;
  size_t base = (size_t(y) * g.width + x) * g.samples_per_texel;
  for (int s = 0; s < g.samples_per_texel; ++s) {
    if (!g.samples[base + s].covered()) continue;
    if (first_covered < 0) first_covered = s;
    const Hit& h = tr.hits[base + s];
    if (!h.hit()) continue;
    SurfacePoint sp{surface_at(surface, scene, h), {}};
    sp.p_smooth = lift ? smooth_point(surface, scene, h, sp.p) : sp.p;
    out.push_back(sp);
  }
}

// Standard error of the mean of n visibilities in [0, 1]. The sample variance is floored by the
// binomial variance of a smoothed estimate p' = (sum + 1/2) / (n + 1): a texel whose first rays
// all agree (all open, all blocked) has a zero sample variance but is not known exactly, and
// stopping it there would bias AO toward 0 and 1.
double sq(double x) { return x * x; }

double standard_error(double sum, double sum2, int n) {
  double mean = sum / n;
  double var = n > 1 ? std::max(0.0, (sum2 - n * mean * mean) / (n - 1)) : 0.0;
  double p = (sum + 0.5) / (n + 1);
  var = std::max(var, p * (1 - p) / (n + 1));
  return std::sqrt(var / n);
}

// Where a hemisphere ray about the shading normal leaves a flat triangle of a smooth-shaded
// mesh. Directions about the interpolated normal can dip below the triangle's own plane (the
// "shadow terminator"); traced from the flat triangle they hit it or its neighbours, and the
// texel comes out dark in a band where the smooth surface is open (on the golden bunny up to
// 0.3 darker than Blender). Such rays start from the point lifted to the smooth surface instead
// (Surface::p_smooth, Hanika 2021): fully below the plane and near the shading horizon, fading
// out as the ray rises 0.1 in cosine above the plane; other rays start on the triangle. This is
// the offset Cycles applies with its default terminator setting, so AO matches Blender's (mean
// difference on the golden bunny -0.0012 before, -0.0001 after).
Vec3 occlusion_ray_origin(const SurfacePoint& s, Vec3 dir, double eps) {
  constexpr double kCutoff = 0.1;
  const double ngl = dot(dir, s.ng), nl = dot(dir, s.n);
  const double amount = nl < kCutoff ? std::clamp(2 - (ngl + nl) / kCutoff, 0.0, 1.0)
                                     : std::clamp(1 - ngl / kCutoff, 0.0, 1.0);
  return s.p + (s.p_smooth - s.p) * amount + s.ng * eps;
}

// A surface point's tangent frame and scrambling seeds, derived once for all its rays.
struct PointFrame {
  Vec3 t, b;
  OwenSeeds seeds;
};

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

  // Per-texel running sums, so the adaptive pass can continue where the pilot pass stopped.
  struct TexelState {
    float sum = 0, sum2 = 0;
    int n = 0;
    Vec3 bent{};
  };
  std::vector<TexelState> state(texels);
  std::vector<uint8_t> has_points(texels, 0);

  // Traces rays [from, to) of texel (x, y)'s sequence into its state.
  auto trace = [&](int x, int y, int from, int to, std::vector<SurfacePoint>& pts, int& first) {
    thread_local std::vector<PointFrame> frames;
    texel_surfaces(surface, scene, g, tr, x, y, pts, first, true);
    if (pts.empty() || from >= to) return;
    const size_t texel = size_t(y) * g.width + x;
    const uint32_t m = uint32_t(pts.size());
    const uint32_t texel_seed = hash32(uint32_t(texel) ^ 0x5bd1e995U);
    frames.clear();
    for (uint32_t p = 0; p < m; ++p) {
      PointFrame f{{}, {}, OwenSeeds(hash_combine(texel_seed, p))};
      orthonormal_basis(pts[p].n, f.t, f.b);
      frames.push_back(f);
    }
    Ray rays[16];
    Vec3 dirs[16];
    uint8_t occ[16];
    TexelState& ts = state[texel];
    double sum = ts.sum, sum2 = ts.sum2;
    const unsigned mask = tr.mask_of(g.samples[texel * g.samples_per_texel + first].object);
    for (int n = from; n < to; n += 16) {
      int batch = std::min(16, to - n);
      for (int k = 0; k < batch; ++k) {
        uint32_t j = uint32_t(n + k), p = m == 1 ? 0 : j % m;
        const PointFrame& f = frames[p];
        Vec3 l = cosine_hemisphere(sobol_owen_2d(m == 1 ? j : j / m, f.seeds));
        dirs[k] = f.t * l.x + f.b * l.y + pts[p].n * l.z;
        rays[k] = {occlusion_ray_origin(pts[p], dirs[k], eps), dirs[k], 0.0, tfar, mask};
      }
      scene.occluded(rays, occ, size_t(batch));
      for (int k = 0; k < batch; ++k)
        if (!occ[k]) sum += 1, sum2 += 1, ts.bent += dirs[k];
    }
    ts.sum = float(sum), ts.sum2 = float(sum2), ts.n = to;
  };

  // Pass 1: every texel gets min_n rays (all of them without a target error).
  tbb::parallel_for(0, g.height, [&](int y) {
    std::vector<SurfacePoint> pts;
    for (int x = 0; x < g.width; ++x) {
      int first;
      trace(x, y, 0, min_n, pts, first);
      if (!pts.empty()) has_points[size_t(y) * g.width + x] = 1;
    }
  });
  // Pass 2 (adaptive): a texel's ray count is the power of two that brings the largest pilot
  // variance of its 3x3 neighbourhood below target_error^2 * n. Judging by the neighbourhood
  // rather than by the texel's own rays alone keeps a texel whose few rays happened to agree
  // from stopping with a value biased toward 0 or 1 (AO varies smoothly across texels).
  if (adaptive && max_n > min_n) {
    std::vector<float> pilot(texels, 0.0f);
    tbb::parallel_for(0, g.height, [&](int y) {
      for (int x = 0; x < g.width; ++x) {
        size_t t = size_t(y) * g.width + x;
        if (has_points[t]) pilot[t] = float(sq(standard_error(state[t].sum, state[t].sum2, state[t].n)) * state[t].n);
      }
    });
    tbb::parallel_for(0, g.height, [&](int y) {
      std::vector<SurfacePoint> pts;
      for (int x = 0; x < g.width; ++x) {
        size_t t = size_t(y) * g.width + x;
        if (!has_points[t]) continue;
        double var = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            int nx = x + dx, ny = y + dy;
            if (nx < 0 || ny < 0 || nx >= g.width || ny >= g.height) continue;
            size_t nt = size_t(ny) * g.width + nx;
            if (has_points[nt]) var = std::max(var, double(pilot[nt]));
          }
        int n = min_n;
        while (n < max_n && std::sqrt(var / n) >= st.target_error) n *= 2;
        n = std::min(n, max_n);
        int first;
        trace(x, y, min_n, n, pts, first);
      }
    });
  }

  struct RowStats {
    size_t rays = 0, texels = 0, misses = 0;
    int max_n = 0;
    double se2 = 0;
  };
  std::vector<RowStats> rows(g.height);
  tbb::parallel_for(0, g.height, [&](int y) {
    RowStats& rs = rows[y];
    for (int x = 0; x < g.width; ++x) {
      size_t texel = size_t(y) * g.width + x;
      size_t base = texel * g.samples_per_texel;
      int first = -1;
      for (int s = 0; s < g.samples_per_texel && first < 0; ++s)
        if (g.samples[base + s].covered()) first = s;
      if (first < 0) continue;
      if (!has_points[texel]) {
        ++rs.misses;  // no high surface here: left to the padding (0 where it cannot reach)
        continue;
      }
      const TexelState& ts = state[texel];
      double se = standard_error(ts.sum, ts.sum2, ts.n);
      *om.ao.map.image.at(x, y) = float(ts.sum / ts.n);
      *om.error.image.at(x, y) = float(se);
      const Object& lo = low.objects[g.samples[base + first].object];
      Vec3 b = ts.bent;
      if (b == Vec3{}) {
        std::vector<SurfacePoint> pts;
        int f;
        texel_surfaces(surface, scene, g, tr, x, y, pts, f);
        b = pts[0].n;
      }
      encode_unit(world_to_object_normal(lo, b), om.bent.map.image.at(x, y));
      om.ao.filled[texel] = 1;
      rs.rays += size_t(ts.n);
      rs.texels += 1;
      rs.max_n = std::max(rs.max_n, ts.n);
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
    std::vector<SurfacePoint> pts;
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
          rays[k] = {pts[p].p - pts[p].ng * eps, d, 0.0, dist, tr.mask_of(g.samples[texel * g.samples_per_texel + first].object)};
        }
        scene.intersect(rays, hits, size_t(batch), false);
        for (int k = 0; k < batch; ++k) {
          double v = hits[k].hit() ? std::min(double(hits[k].t), dist) / dist : 1.0;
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
