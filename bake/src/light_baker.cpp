// Irradiance and light maps by the plan (kiln/bake/lighting.h, kiln/bake/plan.h).
//
// Estimator. At a receiver point x (normal n, geometric normal n_g) the irradiance
// E(x) = ∫ L_i(x, ω) (n·ω)⁺ dω is split by source. Punctual lights are exact: I·cos θ/d²
// (directional: E₀ cos θ) times the spot and range windows of KHR_lights_punctual and one
// shadow ray, and a projector's slide tint (kiln/bake/scene.h). Area lights (emissive triangles) and the environment are estimated with one
// light sample and one cosine-distributed direction per sample, weighted by the power heuristic
// (Veach & Guibas 1995, "Optimally combining sampling techniques"); a uniform environment is
// its own cosine importance sampling, or exact (π L (1 + n·n_g)/2) where nothing can shadow it.
// The cosine direction also continues the path: at a hit y of albedo a the estimate of
// L_o(y) = a/π E(y) reuses the same construction, so the path weight γ is multiplied by a per
// bounce (cosine sampling cancels the cosine and π), with Russian roulette (survival max(a))
// from the second bounce on (Arvo & Kirk 1990). Directions below the geometric plane of the
// surface they leave are blocked by that surface, without a ray. Surfaces reflect on both
// sides (the hit normal faces the ray); single-sided emitters emit from their front.
//
// Every contribution is added to the accumulator of the source that produced it, so per-source
// maps and their sum come from the same paths.
//
// Random numbers: dimension pairs of the Owen-scrambled Sobol sequence (sampling.h), each pair
// with its own seed, seeded per (bake seed, texel, surface point): deterministic for any thread
// count.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cstdio>
#include <bit>
#include <cmath>
#include <cfloat>
#include <map>
#include <memory>

#include "embree_scene.h"
#include "emitters.h"
#include "env_sampler.h"
#include "kiln/bake/lighting.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/timer.h"
#include "kiln/raster/padding.h"
#include "light_denoise.h"
#include "sample_allocation.h"
#include "light_leaks.h"
#include "light_texels.h"
#include "texel_footprint.h"
#include "plan_internal.h"
#include "primary_rays.h"
#include "sampling.h"

namespace kiln {

namespace {

using detail::EmbreeScene;
using detail::ImageTexels;
using detail::Sh;
using detail::kY00;
using detail::kY1;
using detail::Hit;
using detail::Ray;
using detail::luminance;
using detail::mul;

struct SurfacePoint {
  Vec3 p, n, ng;
  uint32_t object = 0;
  Vec3 albedo;
  // A receiver's point with vertex normals: the offset to the smooth surface they describe
  // (Hanika 2021), and that directions about n below the flat triangle's plane count (see
  // Baker::origin). Points further along a path keep the flat rule.
  Vec3 lift{};
  bool smooth = false;
};

// Whether direction w leaves the surface at x: above the shading normal's horizon, and above
// the flat triangle's plane unless x is a smooth receiver, where Cycles too takes such light.
bool leaves(const SurfacePoint& x, Vec3 w) { return dot(w, x.n) > 0 && (x.smooth || dot(w, x.ng) > 0); }

double power_heuristic(double a, double b) { return a * a / (a * a + b * b); }

Vec3 to_world(Vec3 local, Vec3 n) {
  Vec3 t, b;
  detail::orthonormal_basis(n, t, b);
  return t * local.x + b * local.y + n * local.z;
}

// KHR_lights_punctual: spot smooth falloff between the cone cosines, squared; range window
// (1 - (d/range)^4) clamped, as the extension recommends.
double punctual_window(const Light& l, Vec3 to_light, double dist) {
  double w = 1;
  if (l.type == LightType::Spot) {
    double cd = dot(l.direction, -to_light);
    double ci = std::cos(l.inner_cone), co = std::cos(l.outer_cone);
    double scale = 1 / std::max(0.001, ci - co);
    double a = std::clamp((cd - co) * scale, 0.0, 1.0);
    w *= a * a;
  }
  if (l.range > 0 && l.type != LightType::Directional) {
    double r = dist / l.range;
    w *= std::clamp(1 - r * r * r * r, 0.0, 1.0);
  }
  return w;
}

// Irradiance from light l at point s without visibility; sets the unit direction to the light
// and its distance (INFINITY for directional). Zero unless the direction leaves the surface.
Vec3 punctual_irradiance(const Light& l, const SurfacePoint& s, double eps, Vec3& to_light, double& dist) {
  const Vec3 x = s.p;
  if (l.type == LightType::Directional) {
    to_light = -l.direction;
    dist = INFINITY;
    if (!leaves(s, to_light)) return {};
    return l.color * (l.intensity * dot(s.n, to_light));
  }
  Vec3 d = l.position - x;
  dist = length(d);
  if (!(dist > eps)) return {};  // a light on the surface lights it at grazing incidence: 0
  to_light = d / dist;
  double c = dot(s.n, to_light);
  if (!leaves(s, to_light)) return {};
  double w = punctual_window(l, to_light, dist);
  if (w <= 0) return {};
  // A projector tints the light's emission towards x, wherever x is on the path.
  const Vec3 color = l.projector ? mul(l.color, projector_tint(l, x)) : l.color;
  if (color == Vec3{}) return {};
  return color * (l.intensity * c * w / (dist * dist));
}

class Baker {
 public:
  Baker(const Scene& scene, const LightBakeSettings& st, const BakePlan& plan, const EmbreeScene* rays,
        const detail::EnvSampler* env, const detail::EmitterSampler* emit)
      : scene_(scene), st_(st), plan_(plan), rays_(rays), env_(env), emit_(emit) {
    groups_ = plan.sources.size();
    for (size_t s = 0; s < groups_; ++s) {
      if (plan.sources[s].kind == SourceKind::Environment) env_group_ = int(s);
      if (plan.sources[s].kind == SourceKind::Emission) emit_group_ = int(s);
      if (plan.sources[s].kind == SourceKind::Light) lights_.push_back(s);
    }
    eps_ = rays ? rays->epsilon() : 1e-5 * std::max(scene.model.bounds().diagonal(), 1e-30);
  }

  size_t groups() const { return groups_; }

  struct Counters {
    std::vector<size_t> rays;  // per group (shadow and light rays at receivers), then [groups] = paths
    std::vector<size_t> shared;  // per group: path rays (counted in [groups]) that also estimated it
    size_t samples = 0;
  };

  // The deterministic part at one point: punctual lights and the analytic environment.
  void exact(const SurfacePoint& x, std::vector<Vec3>& acc, Counters& k, Sh* sh = nullptr) const {
    if (!st_.direct) return;
    for (size_t s : lights_) {
      Reach r = plan_.sources[s].reach[x.object];
      if (r == Reach::None) continue;
      const Light& l = scene_.lights[plan_.sources[s].light];
      Vec3 dir;
      double dist;
      Vec3 e = punctual_irradiance(l, x, eps_, dir, dist);
      if (e == Vec3{}) continue;
      if (r == Reach::Shadowed) {
        ++k.rays[s];
        if (blocked(x, dir, dist)) continue;
      }
      acc[s] += e;
      if (sh) sh->add(e, dir);
    }
    if (env_group_ >= 0 && env_->uniform() && plan_.sources[size_t(env_group_)].reach[x.object] == Reach::Unshadowed) {
      Vec3 e = env_->radiance(x.n) * (M_PI * (1 + std::clamp(dot(x.n, x.ng), -1.0, 1.0)) / 2);
      acc[size_t(env_group_)] += e;
      // ∫ L (n·ω) ω dω over the hemisphere = (2π/3) L n = (2/3) E n (exact where n = n_g).
      if (sh) sh->c[0] += e * kY00, sh->c[1] += e * (kY1 * 2 / 3 * x.n.x), sh->c[2] += e * (kY1 * 2 / 3 * x.n.y),
          sh->c[3] += e * (kY1 * 2 / 3 * x.n.z);
    }
  }

  // Whether this receiver needs stochastic samples at all.
  bool sampled(uint32_t object) const {
    if (plan_.indirect) return true;
    if (!st_.direct) return false;
    if (emit_group_ >= 0 && plan_.sources[size_t(emit_group_)].reach[object] != Reach::None) return true;
    if (env_group_ >= 0) {
      Reach r = plan_.sources[size_t(env_group_)].reach[object];
      if (r == Reach::Shadowed || (r == Reach::Unshadowed && !env_->uniform())) return true;
    }
    return false;
  }

  // One stochastic sample (index i of the point's sequence) of the remaining terms.
  // With `sh`, every contribution is also projected along the direction it arrives from at the
  // receiver (for light reflected further along the path: the path's first direction).
  void sample(const SurfacePoint& x0, uint32_t i, uint32_t seed, std::vector<Vec3>& c, Counters& k, Sh* sh = nullptr) const {
    SurfacePoint x = x0;
    Vec3 w0;
    Vec3 gamma{1, 1, 1};
    uint32_t dim = 0;
    auto next2 = [&]() { return detail::sobol_owen_2d(i, detail::hash_combine(seed, dim++)); };
    const size_t path_counter = groups_;
    for (int depth = 0;; ++depth) {
      const bool at_receiver = depth == 0;
      const bool record = at_receiver ? st_.direct : true;
      auto put = [&](size_t g, Vec3 v, Vec3 dir) {
        c[g] += v;
        if (sh) sh->add(v, at_receiver ? dir : w0);
      };
      auto reach = [&](int g) {
        if (g < 0) return Reach::None;
        return at_receiver ? plan_.sources[size_t(g)].reach[x.object] : Reach::Shadowed;
      };
      size_t& counter_env = at_receiver && env_group_ >= 0 ? k.rays[size_t(env_group_)] : k.rays[path_counter];
      size_t& counter_emit = at_receiver && emit_group_ >= 0 ? k.rays[size_t(emit_group_)] : k.rays[path_counter];
      const Reach env_reach = reach(env_group_), emit_reach = reach(emit_group_);
      // Which terms the cosine direction estimates at this vertex.
      // (Where nothing shadows a receiver, the uniform environment is exact and a map is its
      // light sample alone; the cosine direction then only continues the path.)
      const bool env_by_bsdf = record && env_reach == Reach::Shadowed;
      const bool emit_by_bsdf = record && emit_reach == Reach::Shadowed;
      // Next-event estimation.
      Vec2 u_env = next2(), u_emit = next2();
      if (record && depth > 0) {
        for (size_t s : lights_) {
          const Light& l = scene_.lights[plan_.sources[s].light];
          Vec3 dir;
          double dist;
          Vec3 e = punctual_irradiance(l, x, eps_, dir, dist);
          if (e == Vec3{}) continue;
          ++k.rays[path_counter];
          if (!blocked(x, dir, dist)) put(s, mul(gamma, e), dir);
        }
      }
      if (record && env_reach != Reach::None && !env_->uniform()) {
        double pdf;
        Vec3 w = env_->sample(u_env, pdf);
        double cn = dot(w, x.n);
        if (pdf > 0 && leaves(x, w)) {
          bool vis = true;
          if (env_reach == Reach::Shadowed) ++counter_env, vis = !blocked(x, w, INFINITY);
          if (vis) {
            // Without shadow rays (Unshadowed) the cosine direction below adds nothing that is
            // not already here, so it is the light sample alone: weight 1.
            double wmis = env_reach == Reach::Shadowed ? power_heuristic(pdf, cn / M_PI) : 1.0;
            put(size_t(env_group_), mul(gamma, env_->radiance(w)) * (cn / pdf * wmis), w);
          }
        }
      }
      if (record && emit_reach != Reach::None) {
        detail::EmitterSample e = emit_->sample(u_emit);
        Vec3 d = e.p - x.p;
        double dist = length(d);
        if (dist > eps_) {
          Vec3 w = d / dist;
          double cn = dot(w, x.n), cl = dot(e.n, -w);
          bool two = detail::triangle_double_sided(scene_, e.object, e.triangle);
          if (two) cl = std::abs(cl);
          if (leaves(x, w) && cl > 0) {
            double pdf = e.pdf_area * dist * dist / cl;
            bool vis = true;
            if (emit_reach == Reach::Shadowed) ++counter_emit, vis = !blocked(x, w, dist * (1 - 1e-7) - 2 * eps_);
            if (vis) {
              double wmis = emit_reach == Reach::Shadowed ? power_heuristic(pdf, cn / M_PI) : 1.0;
              Vec3 le = detail::surface_emission(scene_, e.object, e.triangle, e.b1, e.b2);
              put(size_t(emit_group_), mul(gamma, le) * (cn / pdf * wmis), w);
            }
          }
        }
      }
      // The cosine direction: env and emitters by BSDF sampling, and the next bounce.
      const bool continues = plan_.indirect && depth < plan_.bounces;
      if (!continues && !env_by_bsdf && !emit_by_bsdf) break;
      Vec2 u_dir = next2();
      Vec2 u_rr = next2();
      Vec3 w = to_world(detail::cosine_hemisphere(u_dir), x.n);
      double cn = dot(w, x.n);
      if (!leaves(x, w)) break;  // into the surface it leaves
      if (at_receiver) w0 = w;
      const double pdf_bsdf = cn / M_PI;
      size_t& counter = at_receiver && !continues ? (env_by_bsdf ? counter_env : counter_emit) : k.rays[path_counter];
      ++counter;
      if (at_receiver && continues) {
        if (env_by_bsdf) ++k.shared[size_t(env_group_)];
        if (emit_by_bsdf) ++k.shared[size_t(emit_group_)];
      }
      Ray ray{origin(x, w), w, 0.0, INFINITY};
      if (!continues && !emit_by_bsdf) {
        // Only the environment is looked for: any hit blocks it.
        if (rays_->intersect(ray).hit()) break;
        double wmis = env_->uniform() ? 1.0 : power_heuristic(pdf_bsdf, env_->pdf(w));
        put(size_t(env_group_), mul(gamma, env_->radiance(w)) * (M_PI * wmis), w);
        break;
      }
      Hit h = rays_->intersect(ray);
      if (!h.hit()) {
        if (env_by_bsdf) {
          double wmis = env_->uniform() ? 1.0 : power_heuristic(pdf_bsdf, env_->pdf(w));
          put(size_t(env_group_), mul(gamma, env_->radiance(w)) * (M_PI * wmis), w);
        }
        break;
      }
      detail::Surface y = detail::surface_at(scene_.model, *rays_, h);
      bool front = dot(y.ng, w) < 0;
      if (!front) y.n = -y.n, y.ng = -y.ng;
      if (record && emit_group_ >= 0 && emit_reach != Reach::None) {
        double pa = emit_->pdf_area(h.object, h.triangle);
        if (pa > 0 && (front || detail::triangle_double_sided(scene_, h.object, h.triangle))) {
          double dist = length(y.p - x.p), cl = std::abs(dot(y.ng, w));
          double wmis = emit_reach == Reach::Shadowed && cl > 0 ? power_heuristic(pdf_bsdf, pa * dist * dist / cl) : 0.0;
          // Unshadowed emission is the light sample alone (its weight is 1 there).
          if (wmis > 0) put(size_t(emit_group_), mul(gamma, detail::surface_emission(scene_, h.object, h.triangle, h.b1, h.b2)) * (M_PI * wmis), w);
        }
      }
      if (!continues) break;
      Vec3 a = detail::surface_albedo(scene_, h.object, h.triangle, h.b1, h.b2);
      gamma = mul(gamma, a);
      if (depth >= 1) {
        double q = std::min(1.0, detail::max_component(a));
        if (q <= 0 || u_rr.x >= q) break;
        gamma = gamma / q;
      }
      if (detail::max_component(gamma) <= 0) break;
      x = {y.p, y.n, y.ng, h.object, a};
    }
  }

 private:
  // Where a ray in direction w leaves x: the triangle, offset along its normal; for a smooth
  // receiver, a direction that dips below the triangle's plane (or runs close above it, fading
  // out by 0.1 in cosine) leaves from the point lifted to the smooth surface instead, as AO's
  // rays do and Cycles' terminator offset does (occlusion_maps.cpp: ao_lane). Traced from the
  // flat triangle it would hit the triangle's neighbours and leave a dark band where the smooth
  // surface is lit.
  Vec3 origin(const SurfacePoint& x, Vec3 w) const {
    if (x.lift == Vec3{}) return x.p + x.ng * eps_;
    const double ngl = dot(w, x.ng), nl = dot(w, x.n);
    const double amount = std::clamp(nl < 0.1 ? 2 - (ngl + nl) * 10 : 1 - ngl * 10, 0.0, 1.0);
    return x.p + x.lift * amount + x.ng * eps_;
  }

  bool blocked(const SurfacePoint& x, Vec3 dir, double dist) const {
    Ray r{origin(x, dir), dir, 0.0, std::isfinite(dist) ? std::max(0.0, dist - 2 * eps_) : INFINITY};
    return rays_->intersect(r).hit();
  }

  const Scene& scene_;
  const LightBakeSettings& st_;
  const BakePlan& plan_;
  const EmbreeScene* rays_;
  const detail::EnvSampler* env_;
  const detail::EmitterSampler* emit_;
  size_t groups_ = 0;
  int env_group_ = -1, emit_group_ = -1;
  std::vector<size_t> lights_;
  double eps_ = 0;
};

SurfacePoint receiver_point(const Scene& scene, const std::vector<detail::ObjectGeometry>& geo, const TexelSample& s) {
  const Object& o = scene.model.objects[s.object];
  const auto& tri = o.triangles[s.triangle];
  const auto& w = geo[s.object].world;
  double b1 = s.b1, b2 = s.b2, b0 = 1 - b1 - b2;
  SurfacePoint x;
  x.object = s.object;
  x.p = w[tri[0]] * b0 + w[tri[1]] * b1 + w[tri[2]] * b2;
  x.ng = geo[s.object].face_normal[s.triangle];
  Vec3 n;
  if (!o.normals.empty()) {
    n = o.normals.at(s.triangle, 0) * b0 + o.normals.at(s.triangle, 1) * b1 + o.normals.at(s.triangle, 2) * b2;
    if (!o.transform.is_identity()) n = transform_normal(o.transform, n);
    // Hanika 2021: p projected onto each corner's tangent plane where that moves it outward,
    // the projections interpolated.
    const double w3[3] = {b0, b1, b2};
    Vec3 q{};
    for (int k = 0; k < 3; ++k) {
      Vec3 nk = o.normals.at(s.triangle, k);
      if (!o.transform.is_identity()) nk = transform_normal(o.transform, nk);
      nk = normalize(nk);
      const Vec3 d = x.p - w[tri[k]];
      q = q + (w[tri[k]] + d - nk * std::min(0.0, dot(d, nk))) * w3[k];
    }
    if (std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z)) x.lift = q - x.p;
    x.smooth = true;
  }
  x.n = normalize(n);
  if (x.n == Vec3{}) x.n = x.ng;
  if (x.n == Vec3{}) x.n = x.ng = {0, 0, 1};
  if (x.ng == Vec3{}) x.ng = x.n;
  if (dot(x.ng, x.n) < 0) x.ng = -x.ng;  // the shading normal says which side is the front
  x.albedo = detail::surface_albedo(scene, s.object, s.triangle, b1, b2);
  return x;
}

float to_float(double v, bool& clamped) {
  if (!(std::abs(v) <= FLT_MAX)) {
    clamped = true;
    return std::isnan(v) ? 0.0f : v > 0 ? FLT_MAX : -FLT_MAX;
  }
  return float(v);
}


// What the images of one bake share: the plan, the ray scene and the samplers.
struct BakeContext {
  const Scene& scene;
  const LightBakeSettings& st;
  const BakePlan& plan;
  const std::vector<detail::ObjectGeometry>& geo;
  const Baker& baker;
  const EmbreeScene* rays;
  // finish_lighting: every band bake's LightBakeResult::bands, read instead of baking texels.
  const std::vector<std::vector<std::string>>* bands = nullptr;
};

// What the images of one bake add up: rays per group, paths at [groups], then the rays shared
// with the paths per group; sample counts and relative errors over the covered texels.
struct BakeTotals {
  std::vector<size_t> rays;
  double samples_sum = 0, rel_sum = 0;
  size_t rel_n = 0, covered = 0;
  double error2_sum = 0, luminance_sum = 0;  // over covered texels: squared standard errors, luminances
  std::vector<double> conv_sum;  // per convergence checkpoint (ImageTexels::row_conv_*)
  std::vector<size_t> conv_n;
};

// A model with only `objects` of `scene` (others keep their index, empty): what one image rasterizes.
Model receivers_model(const Scene& scene, const std::vector<uint32_t>& objects) {
  Model m;
  m.source = scene.model.source;
  m.objects.resize(scene.model.objects.size());
  for (uint32_t r : objects) {
    const Object& o = scene.model.objects[r];
    Object& c = m.objects[r];
    c.name = o.name;
    c.positions = o.positions;
    c.triangles = o.triangles;
    c.uvs = o.uvs;
    c.transform = o.transform;
  }
  return m;
}

void add_stats(RasterStats& a, const RasterStats& b) {
  a.triangles += b.triangles, a.degenerate_uv += b.degenerate_uv, a.wrapped += b.wrapped, a.too_large += b.too_large;
  a.covered_texels += b.covered_texels, a.overlapping_samples += b.overlapping_samples;
  a.conservative_samples += b.conservative_samples;
}

// Receivers of one atlas whose UVs claim the same samples: each receiver rasterized alone, the
// samples' owners compared. Only called when the shared raster saw overlapping samples.
std::vector<UvOverlap> cross_object_overlaps(const Scene& scene, const std::vector<uint32_t>& receivers,
                                             const RasterOptions& ro) {
  std::vector<uint32_t> owner;
  std::map<std::pair<uint32_t, uint32_t>, size_t> pairs;
  for (uint32_t r : receivers) {
    GBuffer g = rasterize(receivers_model(scene, {r}), ro);
    if (owner.empty()) owner.assign(g.samples.size(), kNoTriangle);
    for (size_t i = 0; i < g.samples.size(); ++i) {
      if (!g.samples[i].covered()) continue;
      if (owner[i] != kNoTriangle && owner[i] != r) ++pairs[{owner[i], r}];
      else owner[i] = r;
    }
  }
  std::vector<UvOverlap> out;
  for (const auto& [p, n] : pairs) out.push_back({scene.model.objects[p.first].name, scene.model.objects[p.second].name, n});
  return out;
}

// The receivers' texel G-buffer of one image, with warnings where their lightmap UVs overlap.
GBuffer rasterize_receivers(const BakeContext& cx, const std::vector<uint32_t>& receivers, const std::string& prefix,
                            LightBakeResult& result) {
  RasterOptions ro;
  ro.width = cx.plan.width, ro.height = cx.plan.height, ro.supersample = cx.plan.supersample, ro.uv_set = cx.plan.uv_set;
  // A band bake rasterizes and accumulates only its rows (its memory is the band's).
  if (!cx.st.rows.whole()) ro.row_begin = cx.st.rows.begin, ro.row_end = cx.st.rows.end;
  GBuffer g = rasterize(receivers_model(cx.scene, receivers), ro, cx.st.progress);
  add_stats(result.raster, g.stats);
  if (g.stats.overlapping_samples) {
    result.warnings.push_back(std::to_string(g.stats.overlapping_samples) + " samples" +
                              (prefix.empty() ? "" : " of '" + prefix.substr(0, prefix.size() - 1) + "'") +
                              " are claimed by more than one triangle: receivers' lightmap UVs overlap");
    if (receivers.size() > 1)
      for (const UvOverlap& o : cross_object_overlaps(cx.scene, receivers, ro)) {
        result.overlaps.push_back(o);
        result.warnings.push_back("the lightmap UVs of '" + o.a + "' and '" + o.b + "' overlap (" +
                                  std::to_string(o.samples) + " texel samples): they share texels of the one atlas; " +
                                  "give them separate lightmap UVs (kiln param --lightmap) or bake per object");
      }
  }
  return g;
}

// Leak probes of one image: the probe length per receiver triangle (world units), for the
// receivers the plan probes.
struct LeakProbes {
  bool any = false;
  std::vector<std::vector<double>> distance;  // per object, per triangle
};

LeakProbes leak_probes(const BakeContext& cx, const std::vector<uint32_t>& receivers, int width, int height) {
  LeakProbes lp;
  lp.distance.resize(cx.scene.model.objects.size());
  for (uint32_t r : receivers)
    if (cx.plan.leak_check[r] && cx.rays) {
      lp.any = true;
      const Object& o = cx.scene.model.objects[r];
      lp.distance[r].assign(o.triangles.size(), 0.0);
      if (!o.has_uvs(cx.plan.uv_set)) continue;
      for (size_t t = 0; t < o.triangles.size(); ++t)
        lp.distance[r][t] =
            cx.plan.leak_distance * detail::texel_world_size(o, cx.geo[r], cx.plan.uv_set, t, width, height);
    }
  return lp;
}

// The footprint's points of a texel whose one sample is s (texel_footprint.h), each moved as
// the sample's point was (by `moved`, from the leak probes). False where the triangle has no
// footprint (degenerate in UV or in space): the texel keeps its one point.
bool footprint_points(const BakeContext& cx, const GBuffer& g, const TexelSample& s, Vec3 moved,
                      std::vector<SurfacePoint>& pts) {
  thread_local std::vector<std::array<float, 2>> bary;
  const Object& o = cx.scene.model.objects[s.object];
  const auto& tri = o.triangles[s.triangle];
  const auto& w = cx.geo[s.object].world;
  // With a target the grid is that of the most samples a texel may take, the same in every pass.
  const bool target = cx.st.target_error > 0 || cx.st.target_rmse > 0;
  const int most_samples = std::max(cx.st.samples, target ? cx.st.max_samples : 0);
  Vec3 dx, dy;
  if (!detail::texel_steps(o, cx.plan.uv_set, s.triangle, g.width, g.image_height, dx, dy) ||
      !detail::footprint_barycentrics({w[tri[0]], w[tri[1]], w[tri[2]]}, s.b1, s.b2, dx, dy, nullptr, cx.st.footprint,
                                      detail::footprint_grid(most_samples),
                                      target ? detail::GridOrder::Prefixes : detail::GridOrder::Rows, bary))
    return false;
  pts.clear();
  for (const auto& b : bary) {
    SurfacePoint p = receiver_point(cx.scene, cx.geo, TexelSample{s.object, s.triangle, b[0], b[1]});
    p.p += moved;
    pts.push_back(p);
  }
  return true;
}

// The surface points of texel (x, y): one per covered sample, moved out of (or discarded
// from) the geometry that leaks light onto it; at one sample per texel, the footprint's points
// (footprint_points). Counts what the probes did in `lk`. Returns whether pts are the
// footprint's points.
bool texel_points(const BakeContext& cx, const GBuffer& g, const LeakProbes& probes, int x, int y,
                  std::vector<SurfacePoint>& pts, LeakStats& lk) {
  const BakePlan& plan = cx.plan;
  pts.clear();
  bool moved = false, any = false;
  Vec3 shift{};  // how far the leak probes moved the last point kept
  for (int s = 0; s < g.samples_per_texel; ++s) {
    const TexelSample& ts = g.sample(x, y, s);
    if (!ts.covered()) continue;
    any = true;
    SurfacePoint p = receiver_point(cx.scene, cx.geo, ts);
    const Vec3 on_surface = p.p;
    if (probes.any && plan.leak_check[ts.object]) {
      double d = probes.distance[ts.object][ts.triangle];
      auto v = detail::fix_leak(*cx.rays, cx.scene, p.p, p.ng, d, plan.leaks, plan.leak_rays, lk.rays);
      if (v == detail::LeakVerdict::Discarded) {
        ++lk.points_discarded;
        continue;
      }
      if (v == detail::LeakVerdict::Moved) ++lk.points_moved, moved = true;
    }
    shift = p.p - on_surface;
    pts.push_back(p);
  }
  if (any && pts.empty()) ++lk.texels_discarded;
  if (!pts.empty() && moved) ++lk.texels_moved;
  if (g.samples_per_texel != 1 || pts.size() != 1 || !(cx.st.footprint > 0)) return false;
  return footprint_points(cx, g, g.sample(x, y, 0), shift, pts);
}

// One row's scratch for its texels' estimates: the deterministic (det) and stochastic (sto)
// sums per group, for irradiance and (_l) the lightmap, and their SH with directional maps.
struct TexelWork {
  TexelWork(size_t G, bool directional) : det(G), sto(G), c(G), det_l(G), sto_l(G), shp(directional ? &one : nullptr) {
    k.rays.assign(G + 1, 0);
    k.shared.assign(G, 0);
  }
  std::vector<SurfacePoint> pts;
  bool spread = false;  // pts are a texel footprint's points: one sequence of samples for them all
  std::vector<Vec3> det, sto, c, det_l, sto_l;
  Sh det_sh, det_sh_l, sto_sh, sto_sh_l, one;
  Sh* shp;  // &one with directional maps: where Baker projects one contribution
  Baker::Counters k;
  // Per checkpoint k (16 << k samples): the sum of the texels' squared relative errors there, and
  // how many texels reached it.
  std::vector<double> conv_sum;
  std::vector<size_t> conv_n;
};

// The texel's squared relative standard error after its first n samples (-1: no signal yet).
double relative_error2(double sum, double sum2, int n, const std::vector<Vec3>& det) {
  double mean = sum / n, var = std::max(0.0, (sum2 - sum * mean) / std::max(1, n - 1));
  double total = mean;
  for (const Vec3& d : det) total += luminance(d);
  return total > 0 ? var / n / (total * total) : -1.0;
}

// The exact terms of the texel's points, averaged into w.det (w.det_l): whether any of them
// needs stochastic samples too.
bool exact_terms(const Baker& baker, TexelWork& w) {
  const size_t G = baker.groups();
  std::fill(w.det.begin(), w.det.end(), Vec3{});
  std::fill(w.det_l.begin(), w.det_l.end(), Vec3{});
  const double m = double(w.pts.size());
  w.det_sh = w.det_sh_l = Sh{};
  bool any_sampled = false;
  for (const SurfacePoint& p : w.pts) {
    std::fill(w.c.begin(), w.c.end(), Vec3{});
    w.one = Sh{};
    baker.exact(p, w.c, w.k, w.shp);
    if (w.shp) w.det_sh.add_scaled(w.one, Vec3{1, 1, 1} / m), w.det_sh_l.add_scaled(w.one, p.albedo / (M_PI * m));
    for (size_t q = 0; q < G; ++q) w.det[q] += w.c[q] / m, w.det_l[q] += mul(w.c[q], p.albedo) / (M_PI * m);
    any_sampled = any_sampled || baker.sampled(p.object);
  }
  return any_sampled;
}

// The stochastic terms: sample j goes to point j mod m with index j div m, in batches of 16,
// summed into w.sto (w.sto_l): samples [from, to) of the texel's sequence, or with to 0 the
// settings' own (samples; with target_error, until the luminance's standard error is below it
// relative to the texel's total). Returns the samples taken; sets the texel's errors.
int sampled_terms(const BakeContext& cx, size_t texel, TexelWork& w, int from, int to, float& error,
                  float& rel_error2) {
  const LightBakeSettings& st = cx.st;
  const Baker& baker = cx.baker;
  const size_t G = baker.groups();
  const bool adaptive = to == 0 && st.target_error > 0;
  const int min_n = adaptive ? st.min_samples : st.samples;
  const int max_n = to > 0 ? to : adaptive ? st.max_samples : st.samples;
  std::fill(w.sto.begin(), w.sto.end(), Vec3{});
  std::fill(w.sto_l.begin(), w.sto_l.end(), Vec3{});
  w.sto_sh = w.sto_sh_l = Sh{};
  const uint32_t texel_seed = detail::hash32(uint32_t(texel) ^ detail::hash32(st.seed ^ 0x6c8e9cf5U));
  const uint32_t mm = uint32_t(w.pts.size());
  int n = from;
  double sum = 0, sum2 = 0;
  while (n < max_n) {
    int batch = std::min(16, max_n - n);
    for (int b = 0; b < batch; ++b, ++n) {
      uint32_t j = uint32_t(n), pi = j % mm;
      const SurfacePoint& p = w.pts[pi];
      std::fill(w.c.begin(), w.c.end(), Vec3{});
      w.one = Sh{};
      // Footprint points share the texel's sequence (sample j from point j mod m): their own
      // short sequences would add noise, as they did to AO.
      const uint32_t index = w.spread ? j : j / mm, seq = detail::hash_combine(texel_seed, w.spread ? 0 : pi);
      if (baker.sampled(p.object)) baker.sample(p, index, seq, w.c, w.k, w.shp);
      if (w.shp) w.sto_sh.add_scaled(w.one, Vec3{1, 1, 1}), w.sto_sh_l.add_scaled(w.one, p.albedo / M_PI);
      double lum = 0;
      for (size_t q = 0; q < G; ++q) {
        w.sto[q] += w.c[q];
        w.sto_l[q] += mul(w.c[q], p.albedo) / M_PI;
        lum += luminance(w.c[q]);
      }
      sum += lum, sum2 += lum * lum;
    }
    // A checkpoint of the convergence curve (a pass that continues a sequence has no prefix).
    if (from == 0 && n >= 16 && (n & (n - 1)) == 0) {
      const double r2 = relative_error2(sum, sum2, n, w.det);
      const size_t k = size_t(std::countr_zero(unsigned(n))) - 4;
      if (w.conv_sum.size() <= k) w.conv_sum.resize(k + 1, 0.0), w.conv_n.resize(k + 1, 0);
      if (r2 >= 0) w.conv_sum[k] += r2, ++w.conv_n[k];
    }
    if (!adaptive || n < min_n) continue;
    double mean = sum / n, var = std::max(0.0, (sum2 - sum * mean) / std::max(1, n - 1));
    double total = mean;
    for (size_t q = 0; q < G; ++q) total += luminance(w.det[q]);
    if (std::sqrt(var / n) <= st.target_error * std::abs(total)) break;
  }
  const int taken = n - from;
  if (taken <= 0) return 0;
  double mean = sum / taken, var = std::max(0.0, (sum2 - sum * mean) / std::max(1, taken - 1));
  error = float(std::sqrt(var / taken));
  if (const double r2 = relative_error2(sum, sum2, taken, w.det); r2 >= 0) rel_error2 = float(r2);
  return taken;
}

// The exact terms of `texel` as a pass in which they were kept left them (ImageTexels::keep_exact),
// instead of evaluating them again: whether any of its points needs stochastic samples too.
bool kept_exact_terms(const Baker& baker, const ImageTexels& kept, size_t texel, TexelWork& w) {
  const size_t G = baker.groups();
  for (size_t q = 0; q < G; ++q) w.det[q] = kept.exact_irr[texel * G + q], w.det_l[q] = kept.exact_lit[texel * G + q];
  if (w.shp) w.det_sh = kept.exact_sh_irr[texel], w.det_sh_l = kept.exact_sh_lit[texel];
  bool any_sampled = false;
  for (const SurfacePoint& p : w.pts) any_sampled = any_sampled || baker.sampled(p.object);
  return any_sampled;
}

// Texel `texel`'s values from the row's sums (w) of its n samples.
void store_texel(size_t texel, int n, const TexelWork& w, ImageTexels& out) {
  const size_t G = w.det.size();
  out.used[texel] = n;
  if (!out.exact_irr.empty()) {
    for (size_t q = 0; q < G; ++q) out.exact_irr[texel * G + q] = w.det[q], out.exact_lit[texel * G + q] = w.det_l[q];
    if (w.shp) out.exact_sh_irr[texel] = w.det_sh, out.exact_sh_lit[texel] = w.det_sh_l;
  }
  if (w.shp) {
    out.sh_irr[texel] = w.det_sh, out.sh_lit[texel] = w.det_sh_l;
    if (n)
      out.sh_irr[texel].add_scaled(w.sto_sh, Vec3{1, 1, 1} / n), out.sh_lit[texel].add_scaled(w.sto_sh_l, Vec3{1, 1, 1} / n);
  }
  for (size_t q = 0; q < G; ++q) {
    out.irr[texel * G + q] = w.det[q] + (n ? w.sto[q] / n : Vec3{});
    out.lit[texel * G + q] = w.det_l[q] + (n ? w.sto_l[q] / n : Vec3{});
  }
}

// Which of each texel's samples a pass takes: [from, to) of its sequence, `to` per texel of g
// where `counts` is given; to 0: the settings' own (samples, or adaptive to target_error).
struct SamplePass {
  int from = 0, to = 0;
  const std::vector<int>* counts = nullptr;  // per texel: `to`
  const std::vector<int>* taken = nullptr;   // per texel: `from`
  const ImageTexels* exact = nullptr;        // the exact terms kept by an earlier pass (keep_exact)
  int begin(size_t texel) const { return taken ? (*taken)[texel] : from; }
  int end(size_t texel) const { return counts ? (*counts)[texel] : to; }
};

// With --denoise, the second half of every texel's samples (another seed, kiln/bake/plan.h):
// its context, its pass, its texels, and the guide's per-texel surface filled on the way (when
// there is one).
struct SecondHalf {
  const BakeContext& cx;
  SamplePass pass;
  ImageTexels& out;
  DenoiseGuide* guide = nullptr;
};

// Every texel of g, rows in parallel. Blocks of rows so progress is reported from this thread only.
void bake_texels(const BakeContext& cx, const GBuffer& g, const LeakProbes& probes, const std::string& prefix,
                 ImageTexels& out, SecondHalf* half = nullptr, SamplePass pass = {}) {
  const LightBakeSettings& st = cx.st;
  const size_t G = cx.baker.groups();
  auto bake_row = [&](int y) {
    TexelWork w(G, st.directional);
    for (int x = 0; x < g.width; ++x) {
      const size_t texel = size_t(y) * g.width + x;
      w.spread = texel_points(cx, g, probes, x, y, w.pts, out.row_leaks[size_t(y)]);
      if (w.pts.empty()) continue;
      out.filled[texel] = 1;
      const bool any_sampled =
          pass.exact ? kept_exact_terms(cx.baker, *pass.exact, texel, w) : exact_terms(cx.baker, w);
      // Seeded by the texel's place in the whole image, whatever band g holds.
      const int n = any_sampled && G > 0 ? sampled_terms(cx, g.image_texel(x, y), w, pass.begin(texel),
                                                         pass.end(texel), out.error[texel], out.rel_error2[texel])
                                         : 0;
      store_texel(texel, n, w, out);  // w.sto* are read only when n > 0
      if (!half) continue;
      const int n2 = any_sampled && G > 0
                         ? sampled_terms(half->cx, g.image_texel(x, y), w, half->pass.begin(texel),
                                         half->pass.end(texel), half->out.error[texel], half->out.rel_error2[texel])
                         : 0;
      store_texel(texel, n2, w, half->out);
      half->out.filled[texel] = 1;
      if (!half->guide) continue;
      Vec3 p{}, nrm{};
      for (const SurfacePoint& sp : w.pts) p += sp.p / double(w.pts.size()), nrm += sp.n;
      half->guide->position[texel] = p;
      half->guide->normal[texel] = length(nrm) > 0 ? normalize(nrm) : w.pts[0].ng;
      half->guide->object[texel] = int32_t(w.pts[0].object);
    }
    out.row_rays[size_t(y)] = w.k.rays;
    out.row_shared[size_t(y)] = w.k.shared;
    out.row_conv_sum[size_t(y)] = std::move(w.conv_sum);
    out.row_conv_n[size_t(y)] = std::move(w.conv_n);
  };
  const int block = std::max(1, g.height / 32);
  const std::string stage = "bake lighting" + (prefix.empty() ? std::string() : " " + prefix.substr(0, prefix.size() - 1));
  for (int y0 = 0; y0 < g.height; y0 += block) {
    if (st.progress) st.progress(stage, double(y0) / g.height);
    tbb::parallel_for(y0, std::min(g.height, y0 + block), bake_row);
  }
  if (st.progress) st.progress(stage, 1.0);
}

// The map's estimated RMS standard error of luminance over covered texels, over their mean
// luminance, from each texel's own samples.
double normalized_error(const ImageTexels& t) {
  double e2 = 0, mean = 0;
  size_t covered = 0;
  for (size_t i = 0; i < t.filled.size(); ++i)
    if (t.filled[i]) e2 += double(t.error[i]) * t.error[i], mean += detail::texel_luminance(t, i), ++covered;
  return covered && mean > 0 ? std::sqrt(e2 / double(covered)) / (mean / double(covered)) : 0.0;
}

// The warning of a target_rmse bake whose estimate e stayed above the target.
std::string target_missed(const LightBakeSettings& st, const std::string& prefix, double e, const char* after) {
  const std::string image = prefix.empty() ? "" : prefix.substr(0, prefix.size() - 1) + ": ";
  char line[240];
  std::snprintf(line, sizeof line, "%starget RMS error %g not reached at max samples %d: estimated %.5f of the mean%s",
                image.c_str(), st.target_rmse, st.max_samples, e, after);
  return line;
}

// Per texel, half of `total` samples (rounded down: the second half's), or the rest.
std::vector<int> halves_of(const std::vector<int>& total, bool first) {
  std::vector<int> out(total.size());
  for (size_t i = 0; i < total.size(); ++i) out[i] = first ? total[i] - total[i] / 2 : total[i] / 2;
  return out;
}

// --target-rmse without --denoise, in two halves under independent seeds whose difference
// estimates the map's error as it is (each texel's own sample variance overstates the error of
// stratified samples, 2x and more: a target judged by it took 10x the samples). Every texel
// first takes min_samples (half each, in two steps), then passes continue each half's sequences
// up to the texel's Neyman-allocation count (counts_for_halves_target: the variances'
// prediction corrected to the halves' error and how fast it falls); another pass follows while
// the halves' estimate misses the target, at most four. The map is the halves' mean. A pass
// probes leaks again (the same points) and takes the pilot's exact terms. With several images
// (per_object) each appends its passes to result.target_passes in turn.
void bake_texels_to_target(const BakeContext& cx, const GBuffer& g, const LeakProbes& probes, const std::string& prefix,
                           ImageTexels& t, LightBakeResult& result) {
  const LightBakeSettings& st = cx.st;
  const int min_n = std::max(2, std::min(st.min_samples, st.max_samples));
  LightBakeSettings second = st;
  second.seed = detail::second_half_seed(st.seed);
  const BakeContext cx2{cx.scene, second, cx.plan, cx.geo, cx.baker, cx.rays, nullptr};
  const size_t G = cx.baker.groups(), texels = t.filled.size();
  ImageTexels a(g.width, g.height, G, st.directional), b = a;
  auto mean_of = [&] {
    ImageTexels m = a;
    detail::add_samples(m, b);
    return m;
  };
  std::vector<std::pair<double, double>>& passes = result.target_passes;
  // The pilot in two steps, so that the first pass knows how fast the error falls.
  const int first = std::max(1, min_n / 4);
  a.keep_exact();
  {
    SecondHalf half{cx2, SamplePass{0, first}, b};
    bake_texels(cx, g, probes, prefix + "pilot ", a, &half, SamplePass{0, first});
  }
  ImageTexels merged = mean_of();
  passes.push_back({detail::mean_samples(merged), detail::halves_normalized_error(a, b, merged)});
  {
    ImageTexels more_a(g.width, g.height, G, st.directional), more_b = more_a;
    SecondHalf half{cx2, SamplePass{first, min_n / 2, nullptr, nullptr, &a}, more_b};
    const SamplePass pass{first, min_n - min_n / 2, nullptr, nullptr, &a};
    bake_texels(cx, g, probes, prefix + "pilot ", more_a, &half, pass);
    detail::add_samples(a, more_a), detail::add_samples(b, more_b);
  }
  merged = mean_of();
  for (int pass = 0;; ++pass) {
    const double e = detail::halves_normalized_error(a, b, merged);
    passes.push_back({detail::mean_samples(merged), e});
    if (e <= st.target_rmse || pass == 4) break;
    std::vector<float> var(texels, 0.0f);
    std::vector<uint8_t> sampled(texels, 0);
    double mean = 0;
    size_t covered = 0, with_samples = 0;
    for (size_t i = 0; i < texels; ++i) {
      if (!merged.filled[i]) continue;
      mean += detail::texel_luminance(merged, i), ++covered;
      if (merged.used[i])
        var[i] = merged.error[i] * merged.error[i] * float(merged.used[i]), sampled[i] = 1, ++with_samples;
    }
    mean = covered ? mean / double(covered) : 0.0;
    // The target in luminance over the sampled texels: the others (every term exact) count in
    // the map's mean error with error 0. Aimed 10 % below: a pass that ends just short costs
    // another. The passes' and the variances' errors stay over the mean: only their ratio and
    // how fast they fall count.
    const double goal = 0.9 * st.target_rmse * mean * std::sqrt(double(covered) / double(std::max<size_t>(1, with_samples)));
    // Shaped by the neighbourhood (a texel whose pilot missed a rare path still gets samples).
    const std::vector<int> counts =
        detail::counts_for_halves_target(var, detail::neighbourhood_max(var, sampled, g.width, g.height), sampled, goal,
                                         min_n, st.max_samples, merged.used, passes, normalized_error(merged));
    bool grows = false;
    for (size_t i = 0; i < texels && !grows; ++i) grows = sampled[i] && counts[i] > merged.used[i];
    if (!grows) break;  // every texel at max_samples, or already where the allocation puts it
    const std::vector<int> to_a = halves_of(counts, true), to_b = halves_of(counts, false);
    ImageTexels more_a(g.width, g.height, G, st.directional), more_b = more_a;
    SecondHalf half{cx2, SamplePass{0, 0, &to_b, &b.used, &a}, more_b};
    bake_texels(cx, g, probes, prefix, more_a, &half, SamplePass{0, 0, &to_a, &a.used, &a});
    detail::add_samples(a, more_a), detail::add_samples(b, more_b);
    merged = mean_of();
  }
  t = std::move(merged);
  if (passes.back().second > st.target_rmse)
    result.warnings.push_back(target_missed(st, prefix, passes.back().second, ""));
}

// One image's denoise figures added to the bake's (per_object: several images): the RMS figures
// pooled over the images' texels with samples.
void add_denoise_stats(const DenoiseStats& d, DenoiseStats& total) {
  const double n0 = double(total.texels), n1 = double(d.texels);
  auto pool = [&](double& t, double x) { t = n0 + n1 > 0 ? std::sqrt((t * t * n0 + x * x * n1) / (n0 + n1)) : 0.0; };
  pool(total.rms_relative_error_before, d.rms_relative_error_before);
  pool(total.rms_relative_error_after, d.rms_relative_error_after);
  pool(total.normalized_rmse_before, d.normalized_rmse_before);
  pool(total.normalized_rmse_after, d.normalized_rmse_after);
  total.ran = true;
  total.samples[0] = std::max(total.samples[0], d.samples[0]), total.samples[1] = std::max(total.samples[1], d.samples[1]);
  total.seeds[0] = d.seeds[0], total.seeds[1] = d.seeds[1];
  total.seconds += d.seconds;
  total.rounds.insert(total.rounds.end(), d.rounds.begin(), d.rounds.end());
  total.texels += d.texels;
}

// --denoise: the samples in two halves under independent seeds (their rays, leak probes and
// exact terms shared), combined and denoised into t (light_denoise.h). With target_rmse, in
// rounds: from min_samples on, both halves continue their sequences until the denoised map's
// estimated RMS error over its mean luminance is below the target or max_samples is reached,
// each round's count predicted from the last ones (next_round_samples); a round after the
// first probes leaks again (the same points) and takes the exact terms of the first.
void bake_texels_denoised(const BakeContext& cx, const GBuffer& g, const LeakProbes& probes, const std::string& prefix,
                          ImageTexels& t, LightBakeResult& result) {
  const LightBakeSettings& st = cx.st;
  const bool target = st.target_rmse > 0;
  const int max_n = target ? std::max(2, st.max_samples) : st.samples;
  int n = target ? std::clamp(st.min_samples + (st.min_samples & 1), 2, max_n) : st.samples;
  LightBakeSettings second = st;
  second.seed = detail::second_half_seed(st.seed);
  const BakeContext cx2{cx.scene, second, cx.plan, cx.geo, cx.baker, cx.rays, nullptr};
  const size_t G = cx.baker.groups();
  ImageTexels a(g.width, g.height, G, st.directional), b = a;
  DenoiseGuide guide;
  guide.width = g.width, guide.height = g.height;
  guide.position.assign(size_t(g.width) * g.height, Vec3{});
  guide.normal.assign(guide.position.size(), Vec3{});
  guide.object.assign(guide.position.size(), -1);
  DenoiseStats d;
  d.ran = true;
  d.seeds[0] = st.seed, d.seeds[1] = second.seed;
  double seconds = 0;
  for (int round = 1;; ++round) {
    const ImageTexels* exact = round == 1 ? nullptr : &a;
    const SamplePass pa{d.samples[0], n - n / 2, nullptr, nullptr, exact}, pb{d.samples[1], n / 2, nullptr, nullptr, exact};
    ImageTexels more_a(g.width, g.height, G, st.directional), more_b = more_a;
    if (round == 1 && target) more_a.keep_exact();
    SecondHalf half{cx2, pb, more_b, &guide};
    bake_texels(cx, g, probes, target ? prefix + "round " + std::to_string(round) + " " : prefix, more_a, &half, pa);
    if (round == 1) {
      a = std::move(more_a), b = std::move(more_b);
    } else {
      detail::add_samples(a, more_a), detail::add_samples(b, more_b);
    }
    d.samples[0] = pa.to, d.samples[1] = pb.to;
    if (st.progress) st.progress("denoise", 0.0);
    t = a;
    detail::denoise_halves(t, b, guide, d);
    seconds += d.seconds;
    if (st.progress) st.progress("denoise", 1.0);
    if (target) d.rounds.push_back({n, d.normalized_rmse_after});
    if (!target || d.normalized_rmse_after <= st.target_rmse || n >= max_n) break;
    n = detail::next_round_samples(d.rounds, st.target_rmse, max_n);
  }
  if (target && d.normalized_rmse_after > st.target_rmse)
    result.warnings.push_back(target_missed(st, prefix, d.normalized_rmse_after, " after denoising"));
  d.seconds = seconds;
  d.texels = size_t(std::count_if(t.used.begin(), t.used.end(), [](int n) { return n > 0; }));
  add_denoise_stats(d, result.denoise);
}

// The image's rays, leak probes, samples and errors, added to the bake's.
void add_statistics(const ImageTexels& t, size_t G, BakeTotals& totals, LightBakeResult& result) {
  for (const auto& r : t.row_rays)
    for (size_t q = 0; q <= G; ++q) totals.rays[q] += r[q];
  for (const auto& r : t.row_shared)
    for (size_t q = 0; q < G; ++q) totals.rays[G + 1 + q] += r[q];
  for (size_t y = 0; y < t.row_conv_sum.size(); ++y) {
    const std::vector<double>& s = t.row_conv_sum[y];
    if (totals.conv_sum.size() < s.size()) totals.conv_sum.resize(s.size(), 0.0), totals.conv_n.resize(s.size(), 0);
    for (size_t k = 0; k < s.size(); ++k) totals.conv_sum[k] += s[k], totals.conv_n[k] += t.row_conv_n[y][k];
  }
  for (const LeakStats& l : t.row_leaks) {
    result.leaks.rays += l.rays, result.leaks.points_moved += l.points_moved;
    result.leaks.points_discarded += l.points_discarded, result.leaks.texels_moved += l.texels_moved;
    result.leaks.texels_discarded += l.texels_discarded;
  }
  for (size_t i = 0; i < t.filled.size(); ++i) {
    if (!t.filled[i]) continue;
    ++totals.covered;
    if (t.used[i]) totals.samples_sum += t.used[i], result.samples_max = std::max(result.samples_max, t.used[i]);
    if (t.rel_error2[i] >= 0) totals.rel_sum += t.rel_error2[i], ++totals.rel_n;
    totals.error2_sum += double(t.error[i]) * t.error[i];
    totals.luminance_sum += detail::texel_luminance(t, i);
  }
}

// The image's maps, appended to result.maps as <prefix><map>: per map the sum over sources, then
// per source, then the directional pair; and the error map.
void make_maps(const BakeContext& cx, const std::vector<uint32_t>& receivers, const std::string& prefix, int width,
               int height, const ImageTexels& t, LightBakeResult& result) {
  const LightBakeSettings& st = cx.st;
  const BakePlan& plan = cx.plan;
  const size_t G = cx.baker.groups();
  const size_t texels = t.filled.size();
  // Seams of this image's charts, found once for every map (after padding, as bake.cpp does:
  // the bilinear footprints along a seam reach into the padding).
  std::unique_ptr<std::vector<SeamEdge>> seams;
  auto finish = [&](BakedMap& m) {
    std::vector<uint8_t> f = t.filled;
    if (st.padding > 0) pad(m.image, f, st.padding, st.padding_mode);
    if (st.stitch_seams > 0) {
      if (!seams)
        seams = std::make_unique<std::vector<SeamEdge>>(find_seams(receivers_model(cx.scene, receivers), plan.uv_set));
      LightSeamStats s{m.name, measure_seams(m.image, *seams), {}};
      s.after = stitch_seams(m.image, *seams, st.stitch_seams);
      result.seams.push_back(s);
    }
    result.maps.push_back(std::move(m));
  };
  bool clamped = false;
  // The sum over sources (group < 0) or one source's.
  auto make = [&](const std::string& name, const std::vector<Vec3>& acc, int group) {
    BakedMap m{prefix + name, Image(width, height, 3), PixelType::Float, ".exr", true, {}};
    for (size_t i = 0; i < texels; ++i) {
      if (!t.filled[i]) continue;
      Vec3 v{};
      if (group < 0)
        for (size_t q = 0; q < G; ++q) v += acc[i * G + q];
      else
        v = acc[i * G + size_t(group)];
      float* px = m.image.pixels.data() + i * 3;
      px[0] = to_float(v.x, clamped), px[1] = to_float(v.y, clamped), px[2] = to_float(v.z, clamped);
    }
    finish(m);
  };
  // Directional maps: M_sh (12 channels) and M_dir (RGBA), encoding in lighting.h.
  auto make_directional = [&](const std::string& name, const std::vector<Sh>& acc) {
    BakedMap sh{prefix + name + "_sh", Image(width, height, 12), PixelType::Float, ".exr", true, {}};
    BakedMap dir{prefix + name + "_dir", Image(width, height, 4), PixelType::Float, ".exr", true, {}};
    for (size_t i = 0; i < texels; ++i) {
      if (!t.filled[i]) continue;
      float* px = sh.image.pixels.data() + i * 12;
      for (int k = 0; k < 4; ++k) {
        const Vec3& v = acc[i].c[k];
        px[3 * k] = to_float(v.x, clamped), px[3 * k + 1] = to_float(v.y, clamped), px[3 * k + 2] = to_float(v.z, clamped);
      }
      Vec3 l1{luminance(acc[i].c[1]), luminance(acc[i].c[2]), luminance(acc[i].c[3])};
      double len = length(l1), l0 = luminance(acc[i].c[0]);
      float* d = dir.image.pixels.data() + i * 4;
      if (len > 0 && std::isfinite(len)) {
        d[0] = float(l1.x / len), d[1] = float(l1.y / len), d[2] = float(l1.z / len);
        d[3] = l0 > 0 ? float(std::clamp(len / (std::sqrt(3.0) * l0), 0.0, 1.0)) : 0.0f;
      }
    }
    finish(sh);
    finish(dir);
  };
  for (const std::string& name : plan.maps) {
    const auto& acc = name == "irradiance" ? t.irr : t.lit;
    make(name, acc, -1);
    if (st.per_light)
      for (size_t q = 0; q < G; ++q) make(name + "_" + plan.sources[q].name, acc, int(q));
    if (st.directional) make_directional(name, name == "irradiance" ? t.sh_irr : t.sh_lit);
  }
  if (st.error_map) {
    BakedMap m{prefix + "irradiance-error", Image(width, height, 1), PixelType::Float, ".exr", false, {}};
    for (size_t i = 0; i < texels; ++i) m.image.pixels[i] = t.error[i];
    result.maps.push_back(std::move(m));
  }
  if (clamped) result.warnings.push_back("irradiance beyond the float range was clamped to the largest float");
}

// Bakes `receivers` into one image; its maps are appended to result.maps as <prefix><map>.
// The texels of image `image` from every band bake, each row from exactly one band.
void assemble_bands(const BakeContext& cx, size_t image, ImageTexels& t) {
  std::vector<uint8_t> claimed(size_t(t.rows()), 0);
  for (size_t k = 0; k < cx.bands->size(); ++k) {
    const std::string what = "band " + std::to_string(k) + " of the light bake";
    if ((*cx.bands)[k].size() <= image) throw Error(what + ": has no texels of image " + std::to_string(image));
    detail::read_band((*cx.bands)[k][image], t, claimed, what);
  }
  for (size_t y = 0; y < claimed.size(); ++y)
    if (!claimed[y]) throw Error("light bake image " + std::to_string(image) + ": row " + std::to_string(y) + " is in no band");
}

// Bakes `receivers` into image `image`; its maps are appended to result.maps as <prefix><map>
// (a band bake appends the band's texels to result.bands instead).
void bake_image(const BakeContext& cx, size_t image, const std::vector<uint32_t>& receivers, const std::string& prefix,
                LightBakeResult& result, BakeTotals& totals, double* raster_seconds = nullptr) {
  Stopwatch raster;
  GBuffer g = rasterize_receivers(cx, receivers, prefix, result);
  if (raster_seconds) *raster_seconds += raster.seconds();
  const size_t G = cx.baker.groups();
  ImageTexels t(g.width, g.height, G, cx.st.directional);
  if (cx.bands)
    assemble_bands(cx, image, t);
  else if (cx.st.denoise && cx.plan.sampled)
    bake_texels_denoised(cx, g, leak_probes(cx, receivers, g.width, g.image_height), prefix, t, result);
  else if (cx.st.target_rmse > 0 && cx.plan.sampled)
    bake_texels_to_target(cx, g, leak_probes(cx, receivers, g.width, g.image_height), prefix, t, result);
  else
    bake_texels(cx, g, leak_probes(cx, receivers, g.width, g.image_height), prefix, t);
  add_statistics(t, G, totals, result);
  if (!cx.st.rows.whole()) {
    result.bands.push_back(detail::band_bytes(t, g.first_row, g.image_height));
    return;
  }
  make_maps(cx, receivers, prefix, g.width, g.height, t, result);
}

// The ray scene's model: casters (and emitters) only; other objects keep their index but no triangles.
std::unique_ptr<Model> ray_model(const Scene& scene, const std::vector<detail::EmissiveTriangle>& emitters) {
  auto model = std::make_unique<Model>();
  model->source = scene.model.source;
  std::vector<uint8_t> emitter(scene.model.objects.size(), 0);
  for (const auto& e : emitters) emitter[e.object] = 1;
  for (size_t o = 0; o < scene.model.objects.size(); ++o) {
    const Object& src = scene.model.objects[o];
    Object c;
    c.name = src.name;
    c.positions = src.positions;
    c.transform = src.transform;
    if ((o < scene.cast.size() && scene.cast[o]) || emitter[o]) c.triangles = src.triangles;
    model->objects.push_back(std::move(c));
  }
  return model;
}

// The passes and their rays, and the means over the covered texels.
void add_passes(const BakePlan& plan, size_t G, const BakeTotals& totals, LightBakeResult& result) {
  const std::vector<size_t>& rays = totals.rays;
  for (size_t q = 0; q < G; ++q) {
    const PlannedSource& s = plan.sources[q];
    std::string label = s.kind == SourceKind::Light ? "light '" + s.name + "'" : s.name;
    LightPassStats p{label, rays[q], rays[G + 1 + q], {}};
    if (p.shared_rays) p.shared_with = "indirect";
    result.passes.push_back(p);
  }
  if (plan.indirect || rays[G]) result.passes.push_back({"indirect", rays[G], 0, {}});
  if (result.leaks.rays) result.passes.push_back({"leak probes", result.leaks.rays, 0, {}});
  for (const auto& p : result.passes) result.rays += p.rays;
  if (totals.covered) result.samples_mean = totals.samples_sum / double(totals.covered);
  result.rms_relative_error = totals.rel_n ? std::sqrt(totals.rel_sum / double(totals.rel_n)) : 0.0;
  result.normalized_rmse = totals.luminance_sum > 0 && totals.covered
                               ? std::sqrt(totals.error2_sum / double(totals.covered)) /
                                     (totals.luminance_sum / double(totals.covered))
                               : 0.0;
  for (size_t k = 0; k < totals.conv_sum.size(); ++k)
    if (totals.conv_n[k]) result.convergence.emplace_back(double(16 << k), std::sqrt(totals.conv_sum[k] / double(totals.conv_n[k])));
}

// The pilot of pilot_plan: every image baked at reduced resolution with the bake's own ray
// scene and samplers into a result that is thrown away; its figures, scaled by the ratio of
// texels, become the plan's estimates.
constexpr int kPilotDivisor = 8, kPilotMinSide = 64;

void run_pilot(const BakeContext& cx, BakePlan& plan, double setup_seconds) {
  const int pw = std::max(std::min(plan.width, kPilotMinSide), plan.width / kPilotDivisor);
  const int ph = std::max(std::min(plan.height, kPilotMinSide), plan.height / kPilotDivisor);
  if (pw >= plan.width && ph >= plan.height) return;  // the pilot would be the bake
  BakePlan small = plan;
  small.width = pw, small.height = ph;
  LightBakeSettings sst = cx.st;
  sst.width = pw, sst.height = ph;
  // A denoised target: the filter, a fixed number of texels wide, does less at the pilot's
  // size, where charts are a few texels across; the error before denoising is the same at both
  // sizes. Measured on both bench scenes (crate and grazing, 256²–1024² against 64² and 128²
  // pilots): at the bake's size the denoised error is the pilot's times k^-0.5 at 16 samples
  // and about k^-0.4 from 100 on (k the linear size ratio). The pilot aims at the target
  // times k^0.45: its rays then came within -22..+25 % of the bake's in 22 cases
  // (bench/results/2026-12-22-error-targets.md), against +69..+235 % aiming at the target.
  if (sst.denoise && sst.target_rmse > 0)
    sst.target_rmse *= std::pow(double(plan.width) * plan.height / (double(pw) * ph), 0.45 / 2);
  // Shown as its own stage; cancelling still works through the caller's callback.
  sst.progress = cx.st.progress ? ProgressFn([&](std::string_view, double f) { cx.st.progress("pilot", f); })
                                : ProgressFn();
  const BakeContext pcx{cx.scene, sst, small, cx.geo, cx.baker, cx.rays, nullptr};
  const size_t G = cx.baker.groups();
  LightBakeResult scratch;
  BakeTotals totals;
  totals.rays.assign(2 * G + 1, 0);
  Stopwatch timer;
  double raster = 0;
  if (plan.per_object) {
    for (size_t i = 0; i < plan.receivers.size(); ++i)
      bake_image(pcx, i, {plan.receivers[i]}, plan.images[i] + "_", scratch, totals, &raster);
  } else {
    bake_image(pcx, 0, plan.receivers, "", scratch, totals, &raster);
  }
  add_passes(small, G, totals, scratch);
  const double seconds = timer.seconds();
  const double ratio = double(plan.width) * plan.height / (double(pw) * ph);
  auto scaled = [ratio](size_t rays) { return size_t(std::llround(double(rays) * ratio)); };
  plan.analytic_rays = plan.estimated_rays, plan.analytic_seconds = plan.estimated_seconds;
  for (size_t q = 0; q < G; ++q) plan.sources[q].estimated_rays = scaled(totals.rays[q]);
  plan.estimated_indirect_rays = scaled(totals.rays[G]);
  plan.estimated_leak_rays = scaled(scratch.leaks.rays);
  plan.estimated_rays = scaled(scratch.rays);
  // The bake's time: setup, this pilot, then the images at the pilot's cost per texel. Its
  // rasterizing is counted once, not scaled: at the pilot's size it is mostly the triangles'
  // setup, which the full image pays once too (Spot at 64²: 5 ms of the pilot's 25, scaled by
  // 64 it overstated a 1.3 s bake by 0.35 s); the full image's per-texel share of it is small.
  plan.estimated_seconds = setup_seconds + seconds + raster + (seconds - raster) * ratio;
  plan.piloted = true;
  plan.pilot_width = pw, plan.pilot_height = ph;
  plan.pilot_rays = scratch.rays;
  plan.pilot_seconds = seconds;
  plan.setup_seconds = setup_seconds;
}

// What `bake_lighting_in_this_arena` does: bake, assemble bands, or only plan with a pilot.
enum class Run { Bake, Assemble, PilotOnly };

LightBakeResult bake_lighting_in_this_arena(const Scene& scene, const LightBakeSettings& st, Run run,
                                            const std::vector<std::vector<std::string>>* bands = nullptr) {
  Stopwatch timer;
  validate_scene(scene);
  LightBakeResult result;
  auto geo = detail::object_geometry(scene);
  auto emitters = detail::emissive_triangles(scene, geo);
  result.plan = detail::plan_lighting(scene, st, geo, emitters);
  const BakePlan& plan = result.plan;
  if (st.progress) st.progress("plan", 1.0);

  std::unique_ptr<Model> rays_of;
  std::unique_ptr<EmbreeScene> rays;
  if (st.rows.begin < 0 || st.rows.end > plan.height || (bands && !st.rows.whole()))
    throw Error("light bake rows " + std::to_string(st.rows.begin) + ".." + std::to_string(st.rows.end) +
                " are not a band of the " + std::to_string(plan.height) + "-row image");
  if (plan.needs_ray_scene && !bands) {  // assembling bands traces nothing
    rays_of = ray_model(scene, emitters);
    if (st.progress) st.progress("build ray scene", 0.0);
    rays = std::make_unique<EmbreeScene>(*rays_of, scene.source.string());
  }
  std::unique_ptr<detail::EnvSampler> env;
  if (plan.find(SourceKind::Environment)) env = std::make_unique<detail::EnvSampler>(scene.env);
  std::unique_ptr<detail::EmitterSampler> emit;
  if (plan.find(SourceKind::Emission)) emit = std::make_unique<detail::EmitterSampler>(scene, geo, emitters);

  Baker baker(scene, st, plan, rays.get(), env.get(), emit.get());
  const size_t G = baker.groups();
  BakeContext cx{scene, st, plan, geo, baker, rays.get(), bands};
  // Band bakes and their assembly are parts of a bake another process estimated (or none).
  if (run != Run::Assemble && st.rows.whole()) run_pilot(cx, result.plan, timer.seconds());
  if (run == Run::PilotOnly) return result;
  BakeTotals totals;
  totals.rays.assign(2 * G + 1, 0);
  if (plan.per_object) {
    for (size_t i = 0; i < plan.receivers.size(); ++i)
      bake_image(cx, i, {plan.receivers[i]}, plan.images[i] + "_", result, totals);
  } else {
    bake_image(cx, 0, plan.receivers, "", result, totals);
  }
  add_passes(plan, G, totals, result);
  if (st.denoise && !plan.sampled)
    result.warnings.push_back("denoise: nothing in this bake is sampled (every term is exact), so there is no noise to remove");
  for (const auto& w : scene.warnings) result.warnings.push_back(w);
  result.seconds = timer.seconds();
  return result;
}

}  // namespace

LightBakeResult bake_lighting(const Scene& scene, const LightBakeSettings& st) {
  if (st.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
  if (st.threads == 0) return bake_lighting_in_this_arena(scene, st, Run::Bake);
  tbb::task_arena arena(st.threads);  // its own, as bake() does
  return arena.execute([&] { return bake_lighting_in_this_arena(scene, st, Run::Bake); });
}

BakePlan pilot_plan(const Scene& scene, const LightBakeSettings& st) {
  if (st.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
  if (st.threads == 0) return bake_lighting_in_this_arena(scene, st, Run::PilotOnly).plan;
  tbb::task_arena arena(st.threads);
  return arena.execute([&] { return bake_lighting_in_this_arena(scene, st, Run::PilotOnly).plan; });
}

LightBakeResult finish_lighting(const Scene& scene, const LightBakeSettings& st,
                                const std::vector<std::vector<std::string>>& bands) {
  if (st.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
  if (bands.empty()) throw Error("finish_lighting: no bands to assemble");
  if (st.threads == 0) return bake_lighting_in_this_arena(scene, st, Run::Assemble, &bands);
  tbb::task_arena arena(st.threads);
  return arena.execute([&] { return bake_lighting_in_this_arena(scene, st, Run::Assemble, &bands); });
}

Image combine_images(const std::vector<Image>& images, const std::vector<double>& weights,
                     const std::vector<std::string>& names) {
  if (images.empty()) throw Error("combine: no maps given");
  if (weights.size() != images.size())
    throw Error("combine: " + std::to_string(weights.size()) + " weights for " + std::to_string(images.size()) + " maps");
  const Image& first = images[0];
  Image out(first.width, first.height, first.channels);
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string what = i < names.size() ? names[i] : "map " + std::to_string(i);
    const Image& im = images[i];
    if (im.width != first.width || im.height != first.height || im.channels != first.channels)
      throw Error(what + ": " + std::to_string(im.width) + "x" + std::to_string(im.height) + "x" +
                  std::to_string(im.channels) + " differs from the first map's " + std::to_string(first.width) + "x" +
                  std::to_string(first.height) + "x" + std::to_string(first.channels));
    if (!std::isfinite(weights[i])) throw Error(what + ": weight is not finite");
    for (size_t p = 0; p < out.pixels.size(); ++p) {
      if (!std::isfinite(im.pixels[p])) throw Error(what + ": texel value is not finite");
      out.pixels[p] += float(weights[i] * im.pixels[p]);
    }
  }
  return out;
}

}  // namespace kiln
