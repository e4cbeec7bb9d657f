// The lighting bake plan: culling of sources, receivers, shadow rays and passes (the rules are
// listed in kiln/bake/plan.h), cost estimates, and its text and JSON forms.
#include "kiln/bake/plan.h"

#include <nlohmann/json.hpp>
#include <tbb/info.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include "kiln/mesh/error.h"
#include "plan_internal.h"

namespace kiln {

namespace detail {

namespace {

bool boxes_overlap(const Bounds3& a, const Bounds3& b) {
  return !a.empty() && !b.empty() && a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y &&
         a.lo.z <= b.hi.z && b.lo.z <= a.hi.z;
}

double box_distance(const Bounds3& b, Vec3 p) {
  Vec3 d{std::fmax(0.0, std::fmax(b.lo.x - p.x, p.x - b.hi.x)), std::fmax(0.0, std::fmax(b.lo.y - p.y, p.y - b.hi.y)),
         std::fmax(0.0, std::fmax(b.lo.z - p.z, p.z - b.hi.z))};
  return length(d);
}

// Projections of the box's corners onto `axis`: [min, max].
std::pair<double, double> box_extent_along(const Bounds3& b, Vec3 axis) {
  double lo = INFINITY, hi = -INFINITY;
  for (int c = 0; c < 8; ++c) {
    Vec3 p{c & 1 ? b.hi.x : b.lo.x, c & 2 ? b.hi.y : b.lo.y, c & 4 ? b.hi.z : b.lo.z};
    double d = dot(p, axis);
    lo = std::fmin(lo, d), hi = std::fmax(hi, d);
  }
  return {lo, hi};
}

std::string sanitize(const std::string& name) { return file_safe_name(name, "light"); }

const char* kind_name(SourceKind k) {
  return k == SourceKind::Light ? "light" : k == SourceKind::Environment ? "environment" : "emission";
}

double uv_area(const Object& o, int set) {
  if (!o.has_uvs(set)) return 0;
  double a = 0;
  for (size_t t = 0; t < o.triangles.size(); ++t) a += uv_triangle_area(o, set, t);
  return std::isfinite(a) ? std::min(a, 1.0) : 0.0;
}

// The largest world size of one texel over the object's triangles.
double max_texel_world_size(const Object& o, const ObjectGeometry& g, int set, int width, int height) {
  if (!o.has_uvs(set)) return 0;
  double out = 0;
  for (size_t t = 0; t < o.triangles.size(); ++t) out = std::max(out, texel_world_size(o, g, set, t, width, height));
  return out;
}

struct Context {
  const Scene& scene;
  const std::vector<ObjectGeometry>& geo;
  const std::vector<EmissiveTriangle>& emitters;
  std::vector<uint8_t> emitter_object;  // has an emissive triangle
  std::vector<uint8_t> caster;  // in the ray scene, with triangles
  bool is_caster(size_t o) const { return caster[o]; }
  // The receiver can shadow itself.
  bool self_shadows(size_t r) const { return caster[r] && !geo[r].convex; }
  // Some other caster can shadow receiver r (with skip_convex_emitters, not counting convex
  // objects that are all emitter: they cannot shadow their own light).
  bool other_casters(size_t r, bool skip_convex_emitters) const {
    const auto& objects = scene.model.objects;
    for (size_t k = 0; k < objects.size(); ++k) {
      if (k == r || !caster[k]) continue;
      if (skip_convex_emitters && geo[k].convex && emitter_object[k]) {
        size_t n = 0;
        for (const EmissiveTriangle& e : emitters) n += e.object == k;
        if (n == objects[k].triangles.size()) continue;  // a convex emitter cannot shadow its own light
      }
      return true;
    }
    return false;
  }
};

Context make_context(const Scene& scene, const std::vector<ObjectGeometry>& geo,
                     const std::vector<EmissiveTriangle>& emitters) {
  const auto& objects = scene.model.objects;
  Context c{scene, geo, emitters, std::vector<uint8_t>(objects.size(), 0), std::vector<uint8_t>(objects.size(), 0)};
  for (const EmissiveTriangle& e : emitters) c.emitter_object[e.object] = 1;
  for (size_t o = 0; o < objects.size(); ++o)
    c.caster[o] = !objects[o].triangles.empty() && ((o < scene.cast.size() && scene.cast[o]) || c.emitter_object[o]);
  return c;
}

Reach light_reach(const Context& c, const Light& l, size_t r, std::string& why) {
  const ObjectGeometry& g = c.geo[r];
  const Object& o = c.scene.model.objects[r];
  if (l.type == LightType::Directional) {
    Vec3 to_light = -l.direction;
    if (faces_away_from_direction(g, to_light)) return why = "faces away", Reach::None;
    if (c.self_shadows(r)) return Reach::Shadowed;
    auto [rlo, rhi] = box_extent_along(g.bounds, to_light);
    (void)rhi;
    double rr = g.bounds.diagonal() / 2;
    Vec3 rc = g.bounds.center() - to_light * dot(g.bounds.center(), to_light);
    for (size_t k = 0; k < c.geo.size(); ++k) {
      if (k == r || !c.is_caster(k)) continue;
      const Bounds3& b = c.geo[k].bounds;
      auto [clo, chi] = box_extent_along(b, to_light);
      (void)clo;
      if (chi <= rlo) continue;  // entirely downstream of the receiver
      Vec3 cc = b.center() - to_light * dot(b.center(), to_light);
      if (length(cc - rc) >= rr + b.diagonal() / 2) continue;  // beside the receiver's light column
      return Reach::Shadowed;
    }
    return Reach::Unshadowed;
  }
  if (l.range > 0 && box_distance(g.bounds, l.position) >= l.range) return why = "out of range", Reach::None;
  if (l.type == LightType::Spot) {
    Vec3 to_center = g.bounds.center() - l.position;
    double d = length(to_center), radius = g.bounds.diagonal() / 2;
    if (d > radius) {
      double angle = std::acos(std::clamp(dot(to_center / d, l.direction), -1.0, 1.0));
      if (angle - std::asin(std::min(1.0, radius / d)) >= l.outer_cone) return why = "outside the cone", Reach::None;
    }
    if (outside_projector_frustum(l, g.bounds))
      return why = "outside the frustum of projector '" + l.projector->image + "'", Reach::None;
  }
  if (faces_away_from_point(g, o, l.position)) return why = "faces away", Reach::None;
  if (c.self_shadows(r)) return Reach::Shadowed;
  Bounds3 between = g.bounds;
  between.extend(l.position);
  for (size_t k = 0; k < c.geo.size(); ++k)
    if (k != r && c.is_caster(k) && boxes_overlap(c.geo[k].bounds, between)) return Reach::Shadowed;
  return Reach::Unshadowed;
}

}  // namespace

std::string file_safe_name(const std::string& name, const std::string& fallback) {
  std::string out;
  for (char c : name) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return out.empty() ? fallback : out;
}

bool environment_has_power(const Environment& env) {
  if (!env.present || !(env.intensity > 0)) return false;
  if (env.uniform()) return max_component(env.color) > 0;
  for (size_t i = 0; i < env.image.pixels.size(); i += size_t(env.image.channels))
    for (int c = 0; c < std::min(env.image.channels, 3); ++c)
      if (env.image.pixels[i + size_t(c)] > 0) return true;
  return false;
}

std::vector<EmissiveTriangle> emissive_triangles(const Scene& scene, const std::vector<ObjectGeometry>& geo) {
  std::vector<EmissiveTriangle> out;
  std::vector<Vec3> bounds = material_emission_bounds(scene);
  for (uint32_t o = 0; o < scene.model.objects.size(); ++o) {
    const Object& obj = scene.model.objects[o];
    for (uint32_t t = 0; t < obj.triangles.size(); ++t)
      if (max_component(triangle_emission_bound(scene, bounds, o, t)) > 0 && geo[o].face_normal[t] != Vec3{})
        out.push_back({o, t});
  }
  return out;
}

namespace {

void validate(const LightBakeSettings& st) {
  for (MapKind m : st.maps)
    if (!traits(m).lighting) throw Error(std::string("map '") + map_name(m) + "' is not a lighting map (irradiance, lightmap)");
  if (st.maps.empty()) throw Error("no lighting map requested (irradiance, lightmap)");
  if (st.width < 1 || st.height < 1 || st.width > 16384 || st.height > 16384) throw Error("map size must be 1..16384");
  if (st.supersample < 1 || st.supersample > 256) throw Error("supersample must be 1..256");
  if (st.samples < 1 || st.min_samples < 1 || st.max_samples < st.min_samples) throw Error("samples must be at least 1");
  if (st.bounces < 0 || st.bounces > 1024) throw Error("bounces must be 0..1024");
  if (!std::isfinite(st.target_error) || st.target_error < 0) throw Error("target error must be finite and >= 0");
  if (!std::isfinite(st.target_rmse) || st.target_rmse < 0) throw Error("target RMS error must be finite and >= 0");
  if (st.target_error > 0 && st.target_rmse > 0)
    throw Error("a per-texel target error or a map RMS target (target_rmse), not both");
  if (!st.direct && !st.indirect) throw Error("direct and indirect light are both off: nothing to bake");
  if (st.stitch_seams < 0 || st.stitch_seams > 1000) throw Error("seam stitching iterations must be 0..1000");
  if (!std::isfinite(st.leak_distance) || st.leak_distance < 0 || st.leak_distance > 1e6)
    throw Error("leak distance must be finite and >= 0 (texels)");
  if (st.leak_rays < 1 || st.leak_rays > 1024) throw Error("leak probe rays must be 1..1024");
  if (st.denoise && st.target_error > 0)
    throw Error("denoise takes a sample count (samples) or a map RMS target (target_rmse), not a per-texel target "
                "error: its error is estimated from two halves of equal size");
  if (st.denoise && st.target_rmse <= 0 && st.samples < 2) throw Error("denoise needs at least 2 samples per texel (two halves)");
  if (st.denoise && st.target_rmse > 0 && st.max_samples < 2)
    throw Error("denoise needs at least 2 samples per texel (two halves): max samples is below 2");
  if (st.denoise && !st.rows.whole()) throw Error("denoise filters the whole image: it cannot run on a band of rows (a tile)");
  if (st.target_rmse > 0 && !st.rows.whole())
    throw Error("target_rmse allocates samples over the whole image: it cannot run on a band of rows (a tile)");
}

// The UV set (set 1 where every receiving object has one, else 0, unless asked) and the
// receivers that have it; with per-object images, their file-safe unique names.
void plan_receivers(const Scene& scene, const LightBakeSettings& st, BakePlan& plan) {
  const auto& objects = scene.model.objects;
  std::vector<uint32_t> candidates;
  for (uint32_t o = 0; o < objects.size(); ++o)
    if (o < scene.receive.size() && scene.receive[o] && !objects[o].triangles.empty()) candidates.push_back(o);
  if (st.uv_set >= 0) {
    plan.uv_set = st.uv_set;
  } else {
    bool all1 = !candidates.empty();
    for (uint32_t o : candidates) all1 = all1 && objects[o].has_uvs(1);
    plan.uv_set = all1 ? 1 : 0;
  }
  for (uint32_t o : candidates) {
    if (objects[o].has_uvs(plan.uv_set)) plan.receivers.push_back(o);
    else plan.culled.push_back("receiver '" + objects[o].name + "': no UV set " + std::to_string(plan.uv_set));
  }
  if (plan.receivers.empty()) {
    const std::string file = scene.source.empty() ? std::string("scene") : scene.source.string();
    throw Error(file + ": no receiving object has UV set " + std::to_string(plan.uv_set) +
                " to bake into (give it lightmap UVs, e.g. kiln param --lightmap)");
  }

  plan.per_object = st.per_object;
  plan.directional = st.directional;
  if (st.per_object) {
    std::set<std::string> used;
    for (uint32_t r : plan.receivers) {
      std::string base = file_safe_name(objects[r].name, "object" + std::to_string(r)), n = base;
      for (int k = 2; used.count(n); ++k) n = base + "_" + std::to_string(k);
      used.insert(n);
      plan.images.push_back(n);
    }
  }
}

// The sources with power, in order: lights, the environment, emission; each with its reach per
// receiver (and the environment's strategy). Sources that reach no receiver are culled.
void plan_sources(const Context& c, BakePlan& plan) {
  const Scene& scene = c.scene;
  const auto& objects = scene.model.objects;
  std::set<std::string> names;
  auto unique_name = [&](const std::string& base) {
    std::string n = sanitize(base);
    for (int k = 2; names.count(n); ++k) n = sanitize(base) + "_" + std::to_string(k);
    names.insert(n);
    return n;
  };
  auto keep = [&](PlannedSource s) {
    bool any = std::any_of(s.reach.begin(), s.reach.end(), [](Reach r) { return r != Reach::None; });
    if (any) plan.sources.push_back(std::move(s));
    else plan.culled.push_back(std::string(kind_name(s.kind)) + " '" + s.name + "': reaches no receiver");
  };

  for (size_t i = 0; i < scene.lights.size(); ++i) {
    const Light& l = scene.lights[i];
    if (!(l.intensity > 0) || max_component(l.color) <= 0) {
      plan.culled.push_back("light '" + l.name + "': zero power");
      continue;
    }
    PlannedSource s;
    s.kind = SourceKind::Light;
    s.light = i;
    s.name = unique_name(l.name);
    s.reach.assign(objects.size(), Reach::None);
    for (uint32_t r : plan.receivers) {
      std::string why;
      s.reach[r] = light_reach(c, l, r, why);
      if (s.reach[r] == Reach::None) plan.culled.push_back("light '" + l.name + "' -> '" + objects[r].name + "': " + why);
    }
    keep(std::move(s));
  }

  if (scene.env.present) {
    if (!environment_has_power(scene.env)) {
      plan.culled.push_back("environment: zero power");
    } else {
      PlannedSource s;
      s.kind = SourceKind::Environment;
      s.name = unique_name("environment");
      s.reach.assign(objects.size(), Reach::None);
      bool any_shadowed = false;
      for (uint32_t r : plan.receivers) {
        s.reach[r] = c.self_shadows(r) || c.other_casters(r, false) ? Reach::Shadowed : Reach::Unshadowed;
        any_shadowed = any_shadowed || s.reach[r] == Reach::Shadowed;
      }
      plan.env = !scene.env.uniform() ? EnvStrategy::Mis : any_shadowed ? EnvStrategy::Cosine : EnvStrategy::Analytic;
      keep(std::move(s));
    }
  }

  if (!c.emitters.empty()) {
    PlannedSource s;
    s.kind = SourceKind::Emission;
    s.name = unique_name("emission");
    s.reach.assign(objects.size(), Reach::None);
    Bounds3 eb;
    for (const EmissiveTriangle& e : c.emitters)
      for (int k = 0; k < 3; ++k) eb.extend(c.geo[e.object].world[objects[e.object].triangles[e.triangle][k]]);
    for (uint32_t r : plan.receivers) {
      if (faces_away_from_box(c.geo[r], objects[r], eb)) {
        plan.culled.push_back("emission -> '" + objects[r].name + "': faces away");
        continue;
      }
      s.reach[r] = c.self_shadows(r) || c.other_casters(r, true) ? Reach::Shadowed : Reach::Unshadowed;
    }
    keep(std::move(s));
  }
}

// Indirect light runs when some surface can reflect light onto a receiver.
void plan_indirect(const Context& c, const LightBakeSettings& st, BakePlan& plan) {
  const Scene& scene = c.scene;
  if (st.bounces == 0) plan.indirect_reason = "bounces = 0";
  else if (!st.indirect) plan.indirect_reason = "direct light only was asked for";
  else if (plan.sources.empty()) plan.indirect_reason = "no light source has power";
  else {
    bool reflect = false;
    for (uint32_t r : plan.receivers) {
      if (c.self_shadows(r) && object_reflects(scene, r)) reflect = true;
      for (size_t k = 0; k < scene.model.objects.size() && !reflect; ++k)
        if (k != r && c.caster[k] && object_reflects(scene, uint32_t(k))) reflect = true;
      if (reflect) break;
    }
    if (reflect) {
      plan.indirect = true;
      plan.bounces = st.bounces;
      plan.indirect_reason = "surfaces can reflect light onto receivers";
    } else {
      plan.indirect_reason = "no surface can reflect light onto a receiver (convex receivers, no other reflecting casters)";
    }
  }
}

// Leak probes: receivers that geometry can stand on or enclose, within the probe distance.
void plan_leak_probes(const Context& c, const LightBakeSettings& st, BakePlan& plan) {
  const auto& objects = c.scene.model.objects;
  const auto& geo = c.geo;
  plan.leaks = st.leak_distance > 0 ? st.leaks : LeakMode::Off;
  plan.leak_check.assign(objects.size(), 0);
  plan.leak_distance = st.leak_distance;
  plan.leak_rays = st.leak_rays;
  if (plan.leaks == LeakMode::Off) return;
  for (uint32_t r : plan.receivers) {
    double reach = st.leak_distance * max_texel_world_size(objects[r], geo[r], plan.uv_set, st.width, st.height);
    Bounds3 grown = geo[r].bounds;
    grown.lo = grown.lo - Vec3{reach, reach, reach}, grown.hi = grown.hi + Vec3{reach, reach, reach};
    // Without a source reaching it, the receiver is black wherever its points lie.
    bool lit = std::any_of(plan.sources.begin(), plan.sources.end(), [&](const PlannedSource& s) { return s.reach[r] != Reach::None; });
    if (!lit) continue;
    bool check = c.self_shadows(r);
    for (size_t k = 0; k < objects.size() && !check; ++k)
      check = k != r && c.caster[k] && boxes_overlap(geo[k].bounds, grown);
    plan.leak_check[r] = check;
  }
}

// What is sampled and traced; estimates from the receivers' UV area.
void estimate_costs(const Scene& scene, const LightBakeSettings& st, BakePlan& plan) {
  const auto& objects = scene.model.objects;
  std::vector<double> points(objects.size(), 0.0);
  for (uint32_t r : plan.receivers) {
    points[r] = uv_area(objects[r], plan.uv_set) * st.width * st.height * st.supersample;
    plan.estimated_points += points[r];
  }
  const double n = st.target_error > 0 || st.target_rmse > 0 ? st.min_samples : st.samples;
  for (PlannedSource& s : plan.sources) {
    double rays = 0;
    for (uint32_t r : plan.receivers) {
      if (s.reach[r] == Reach::None) continue;
      bool stochastic = s.kind == SourceKind::Emission || (s.kind == SourceKind::Environment && plan.env != EnvStrategy::Analytic);
      if (st.direct && stochastic && !(s.kind == SourceKind::Environment && plan.env == EnvStrategy::Cosine && s.reach[r] == Reach::Unshadowed))
        plan.sampled = true;
      if (!st.direct || s.reach[r] != Reach::Shadowed) continue;
      plan.needs_ray_scene = true;
      rays += s.kind == SourceKind::Light ? points[r] : points[r] * n * (s.kind == SourceKind::Environment && plan.env == EnvStrategy::Cosine ? 1 : 2);
    }
    s.estimated_rays = size_t(rays);
    plan.estimated_rays += s.estimated_rays;
  }
  for (uint32_t r : plan.receivers)
    if (plan.leak_check[r]) {
      plan.needs_ray_scene = true;
      plan.estimated_leak_rays += size_t(points[r] * st.leak_rays);
    }
  plan.estimated_rays += plan.estimated_leak_rays;
  if (plan.indirect) {
    plan.sampled = plan.needs_ray_scene = true;
    double per_vertex = 1 + double(plan.sources.size());
    double first = plan.estimated_points * n;  // the first bounce ray of every sample
    plan.estimated_indirect_rays = size_t(first + first * (plan.bounces) * per_vertex);
    plan.estimated_rays += plan.estimated_indirect_rays;
  }
  double threads = std::max(1, tbb::info::default_concurrency());
  plan.estimated_seconds = double(plan.estimated_rays) / (st.rays_per_second * threads);
}

}  // namespace

BakePlan plan_lighting(const Scene& scene, const LightBakeSettings& st, const std::vector<ObjectGeometry>& geo,
                       const std::vector<EmissiveTriangle>& emitters) {
  validate(st);
  BakePlan plan;
  for (MapKind m : st.maps) plan.maps.push_back(map_name(m));
  plan.width = st.width, plan.height = st.height, plan.supersample = st.supersample;
  plan.direct = st.direct;
  plan.samples = st.samples;
  plan.target_error = st.target_error;
  plan.target_rmse = st.target_rmse;
  plan.denoise = st.denoise;
  plan_receivers(scene, st, plan);

  const Context c = make_context(scene, geo, emitters);
  plan.emissive_triangles = emitters.size();
  plan_sources(c, plan);
  plan_indirect(c, st, plan);
  plan_leak_probes(c, st, plan);
  estimate_costs(scene, st, plan);
  return plan;
}

}  // namespace detail

const PlannedSource* BakePlan::find(SourceKind kind) const {
  for (const PlannedSource& s : sources)
    if (s.kind == kind) return &s;
  return nullptr;
}

BakePlan plan_lighting(const Scene& scene, const LightBakeSettings& settings) {
  auto geo = detail::object_geometry(scene);
  return detail::plan_lighting(scene, settings, geo, detail::emissive_triangles(scene, geo));
}

namespace {

const char* env_name(EnvStrategy e) {
  switch (e) {
    case EnvStrategy::None: return "none";
    case EnvStrategy::Analytic: return "analytic";
    case EnvStrategy::Cosine: return "cosine";
    case EnvStrategy::Mis: return "mis";
  }
  return "none";
}
const char* leak_name(LeakMode m) { return m == LeakMode::Off ? "off" : m == LeakMode::Move ? "move" : "discard"; }
const char* reach_name(Reach r) { return r == Reach::None ? "none" : r == Reach::Unshadowed ? "unshadowed" : "shadowed"; }
const char* kind_label(SourceKind k) {
  return k == SourceKind::Light ? "light" : k == SourceKind::Environment ? "environment" : "emission";
}

}  // namespace

std::string plan_json(const BakePlan& p, const Scene& scene) {
  nlohmann::ordered_json j;
  j["maps"] = p.maps;
  j["size"] = {p.width, p.height};
  j["supersample"] = p.supersample;
  j["uv_set"] = p.uv_set;
  auto& rec = j["receivers"] = nlohmann::json::array();
  for (uint32_t r : p.receivers) rec.push_back(scene.model.objects[r].name);
  j["per_object"] = p.per_object;
  j["directional"] = p.directional;
  if (p.per_object) j["images"] = p.images;
  auto& src = j["sources"] = nlohmann::json::array();
  for (const PlannedSource& s : p.sources) {
    nlohmann::ordered_json e{{"name", s.name}, {"kind", kind_label(s.kind)}};
    if (s.kind == SourceKind::Light) e["light"] = s.light;
    if (s.kind == SourceKind::Light && scene.lights[s.light].projector) {
      const Light::Projector& pr = *scene.lights[s.light].projector;
      e["projector"] = {{"image", pr.image}, {"fov", pr.fov_deg}};
    }
    nlohmann::ordered_json reach = nlohmann::ordered_json::object();
    for (uint32_t r : p.receivers) reach[scene.model.objects[r].name] = reach_name(s.reach[r]);
    e["receivers"] = reach;
    e["estimated_rays"] = s.estimated_rays;
    src.push_back(e);
  }
  j["culled"] = p.culled;
  j["environment"] = env_name(p.env);
  j["emissive_triangles"] = p.emissive_triangles;
  j["direct"] = p.direct;
  j["indirect"] = {{"runs", p.indirect}, {"bounces", p.bounces}, {"reason", p.indirect_reason},
                   {"estimated_rays", p.estimated_indirect_rays}};
  {
    nlohmann::ordered_json probed = nlohmann::json::array();
    for (uint32_t r : p.receivers)
      if (p.leak_check[r]) probed.push_back(scene.model.objects[r].name);
    j["leaks"] = {{"mode", leak_name(p.leaks)}, {"probed", probed}, {"distance_texels", p.leak_distance},
                  {"rays_per_point", p.leak_rays}, {"estimated_rays", p.estimated_leak_rays}};
  }
  j["sampled"] = p.sampled;
  j["samples"] = p.samples;
  j["target_error"] = p.target_error;
  j["target_rmse"] = p.target_rmse;
  j["denoise"] = p.denoise;
  j["traces_rays"] = p.needs_ray_scene;
  j["estimated_points"] = p.estimated_points;
  j["estimated_rays"] = p.estimated_rays;
  j["estimated_seconds"] = p.estimated_seconds;
  if (p.piloted)
    j["pilot"] = {{"size", {p.pilot_width, p.pilot_height}}, {"rays", p.pilot_rays}, {"seconds", p.pilot_seconds},
                  {"setup_seconds", p.setup_seconds}, {"analytic_rays", p.analytic_rays},
                  {"analytic_seconds", p.analytic_seconds}};
  return j.dump(2) + "\n";
}

std::string plan_text(const BakePlan& p, const Scene& scene) {
  std::string out;
  char line[512];
  std::snprintf(line, sizeof line, "bake plan: %dx%d, %d samples/texel point%s, UV set %d, %zu receivers\n", p.width,
                p.height, p.supersample, p.supersample == 1 ? "" : "s", p.uv_set, p.receivers.size());
  out += line;
  std::string names;
  for (uint32_t r : p.receivers) names += (names.empty() ? "" : ", ") + scene.model.objects[r].name;
  out += "  receivers: " + names + "\n";
  if (p.directional) out += "  directional: L1 SH per texel, <map>_sh (12 channels) and <map>_dir (dominant direction)\n";
  if (p.per_object) {
    std::string files;
    for (const std::string& n : p.images) files += (files.empty() ? "" : ", ") + n + "_<map>";
    out += "  per object: one " + std::to_string(p.width) + "x" + std::to_string(p.height) + " image each: " + files + "\n";
  } else if (p.receivers.size() > 1) {
    out += "  one atlas: the receivers' lightmap UVs must not overlap across objects\n";
  }
  for (const PlannedSource& s : p.sources) {
    size_t shadowed = 0, unshadowed = 0;
    for (uint32_t r : p.receivers) shadowed += s.reach[r] == Reach::Shadowed, unshadowed += s.reach[r] == Reach::Unshadowed;
    std::snprintf(line, sizeof line, "  %-12s %-20s %zu receivers with shadow rays, %zu without; ~%zu rays%s\n",
                  kind_label(s.kind), s.name.c_str(), shadowed, unshadowed, s.estimated_rays,
                  s.kind == SourceKind::Environment ? (std::string(" (") + env_name(p.env) + ")").c_str() : "");
    out += line;
    if (s.kind == SourceKind::Light && scene.lights[s.light].projector) {
      const Light::Projector& pr = *scene.lights[s.light].projector;
      std::string reached;
      for (uint32_t r : p.receivers)
        if (s.reach[r] != Reach::None) reached += (reached.empty() ? "" : ", ") + scene.model.objects[r].name;
      std::snprintf(line, sizeof line, "%g", pr.fov_deg);
      out += "               projects '" + pr.image + "' (fov " + line + " deg) onto: " + reached + "\n";
    }
  }
  if (p.sources.empty()) out += "  no light source reaches a receiver: the maps are black\n";
  if (!p.direct) out += "  direct light: not baked (indirect only)\n";
  std::snprintf(line, sizeof line, "  indirect: %s (%s)%s\n", p.indirect ? "runs" : "none", p.indirect_reason.c_str(),
                p.indirect ? (", " + std::to_string(p.bounces) + " bounces, ~" + std::to_string(p.estimated_indirect_rays) + " rays").c_str() : "");
  out += line;
  {
    size_t probed = 0;
    for (uint32_t r : p.receivers) probed += p.leak_check[r];
    if (p.leaks == LeakMode::Off)
      out += "  leaks: not probed (off)\n";
    else if (!probed)
      out += "  leaks: not probed (no receiver can lie under or inside geometry)\n";
    else {
      std::snprintf(line, sizeof line, "  leaks: %zu receivers probed, %d rays per point within %g texels, then %s; ~%zu rays\n",
                    probed, p.leak_rays, p.leak_distance, p.leaks == LeakMode::Move ? "moved out" : "discarded",
                    p.estimated_leak_rays);
      out += line;
    }
  }
  if (p.sampled) {
    const char* denoised = p.denoise ? ", denoised" : "";
    if (p.target_error > 0) std::snprintf(line, sizeof line, "  sampling: adaptive to %g relative error\n", p.target_error);
    else if (p.target_rmse > 0)
      std::snprintf(line, sizeof line, "  sampling: adaptive to %g RMS error over the map's mean%s\n", p.target_rmse,
                    p.denoise ? " after denoising" : "");
    else std::snprintf(line, sizeof line, "  sampling: %d samples per texel%s\n", p.samples, denoised);
    out += line;
  } else {
    out += "  sampling: none (every term is exact)\n";
  }
  for (const std::string& c : p.culled) out += "  culled: " + c + "\n";
  std::snprintf(line, sizeof line, "  estimate: %.0f surface points, %zu rays, %.2f s\n", p.estimated_points,
                p.estimated_rays, p.estimated_seconds);
  out += line;
  if (p.piloted) {
    std::snprintf(line, sizeof line, "            measured by a %dx%d pilot: %zu rays in %.3f s after %.3f s of setup\n",
                  p.pilot_width, p.pilot_height, p.pilot_rays, p.pilot_seconds, p.setup_seconds);
    out += line;
  }
  return out;
}

}  // namespace kiln
