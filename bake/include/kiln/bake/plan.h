// The bake plan of a lighting bake: which light sources light which receivers, with or without
// shadow rays, whether an indirect pass runs, and what it will cost. It is computed from the
// scene and the requested maps before any ray is traced, and the baker executes it as written:
// a source or pass that is not in the plan is never evaluated.
//
// Culling rules (all conservative: they only drop work whose result is exactly zero or whose
// rays cannot be blocked):
// - a light of zero power (intensity 0 or black color), a black or zero-intensity environment,
//   emission only when some triangle emits;
// - per receiver: a point/spot light whose range ends before the receiver's bounding box, a spot
//   whose outer cone misses its bounding sphere or whose projector's frustum misses its bounding
//   box (all corners beyond one frustum plane), a light (or all emitters) behind the plane of
//   every receiver triangle;
// - shadow rays for (source, receiver) only when a caster can lie between them: the receiver is
//   not convex (some vertex in front of one of its own triangle planes), or another caster's
//   bounds meet the region between the light and the receiver (for the environment and emitters:
//   any other caster; convex objects whose triangles all emit cannot shadow their own light);
// - the indirect pass only when bounces > 0, indirect light is asked for, some source has power
//   and some reflecting surface (a caster of non-zero albedo) can be seen from a receiver: the
//   receiver itself when it is not convex, or any other caster.
// A uniform environment over a receiver that needs no shadow rays is integrated analytically
// (E = π L (1 + n·n_g)/2, the hemisphere of the geometric normal clipping the cosine lobe of
// the shading normal); over one that does, it is cosine sampled (for a uniform environment
// that is its exact importance sampling).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "kiln/bake/maps.h"
#include "kiln/bake/scene.h"
#include "kiln/bake/settings.h"
#include "kiln/mesh/progress.h"

namespace kiln {

// Light leaking: receiver points inside or under other geometry (the floor under a wall
// standing on it) are found by probe rays that hit back faces close by (bake/src/light_leaks.cpp)
// and moved out of the geometry, or discarded (their texel filled by padding when no point of
// it is left).
enum class LeakMode { Off, Move, Discard };

struct LightBakeSettings : TexelSettings {
  LightBakeSettings() { uv_set = -1; }  // -1: TEXCOORD_1 when every receiver has it, else TEXCOORD_0
  std::vector<MapKind> maps{MapKind::Irradiance};  // Irradiance, Lightmap
  int bounces = 2;            // diffuse reflections of indirect light; 0 = direct only
  int samples = 64;           // stochastic samples per texel (fixed count when target_error is 0)
  double target_error = 0;    // > 0: adaptive, a texel stops once its relative standard error is below this
  // > 0: adaptive, the map's RMS error over its mean, luminance over covered texels
  // (light_bench's rel_rmse), below this with the fewest samples, estimated from two halves of
  // every texel's samples under independent seeds (LightBakeResult::target_passes): min_samples
  // per texel, then counts by Neyman allocation from the variances. With denoise: the denoised
  // map's estimate (DenoiseStats::normalized_rmse_after), in rounds of more samples per texel.
  double target_rmse = 0;
  int min_samples = 16, max_samples = 4096;  // adaptive bounds
  bool direct = true, indirect = true;       // --indirect-only / --direct-only
  bool per_light = false;     // also one map per source: <map>_<source>
  // Each receiver into an image of its own (width x height, its own UV layout): maps named
  // <object>_<map>. Otherwise all receivers share one atlas, whose UVs must not overlap across
  // objects (checked: LightBakeResult::overlaps).
  bool per_object = false;
  // Directional lightmaps: also <map>_sh (L1 spherical harmonics per texel, 12 channels) and
  // <map>_dir (dominant direction) for each map; encoding in kiln/bake/lighting.h.
  bool directional = false;
  LeakMode leaks = LeakMode::Move;
  double leak_distance = 1.0;  // probe length, in texels of the receiver triangle's world size
  int leak_rays = 16;          // probe rays per surface point
  bool error_map = false;     // also irradiance-error: per-texel standard error (lux, luminance)
  // Denoise irradiance and lightmap (kiln/raster/denoise.h): each texel's samples are taken in
  // two halves with independent seeds, the maps are the denoised mean, and the error before and
  // after is estimated from the two halves' difference (LightBakeResult::denoise). Needs
  // `samples` of at least 2 or a target_rmse (not target_error), and the whole image (no rows
  // band).
  bool denoise = false;
  uint32_t seed = 0;
  // At one sample per texel: each texel's light is gathered at points spread over its footprint
  // on the receiver, this many texels wide, as Cycles bakes (bake/src/texel_footprint.h); hard
  // shadow edges then come out as Cycles' do. 0 = at the texel centre's point only (what the
  // analytic tests check). On the light bench against Cycles (1024 samples, 512², valid texels):
  // interior relative RMSE 0.022 at 0, 0.0096 at 0.5.
  double footprint = 0.5;
  double rays_per_second = 4e6;  // per thread, for the plan's time estimate
};

enum class SourceKind { Light, Environment, Emission };
// How a source reaches one receiver.
enum class Reach : uint8_t { None = 0, Unshadowed = 1, Shadowed = 2 };
// How the environment is integrated at receivers that it reaches.
enum class EnvStrategy { None, Analytic, Cosine, Mis };

struct PlannedSource {
  SourceKind kind = SourceKind::Light;
  size_t light = 0;           // index into Scene::lights (kind Light)
  std::string name;           // unique, file-name safe: the per-light map suffix
  std::vector<Reach> reach;   // per object of the scene (None for non-receivers)
  size_t estimated_rays = 0;
};

struct BakePlan {
  std::vector<std::string> maps;          // map files the bake writes
  std::vector<uint32_t> receivers;        // objects baked into the atlas
  bool per_object = false;                // each receiver into its own image
  bool directional = false;               // also <map>_sh and <map>_dir
  std::vector<std::string> images;        // per_object: per receiver, the file-name prefix of its maps
  int uv_set = 0;
  int width = 0, height = 0, supersample = 1;
  std::vector<PlannedSource> sources;     // evaluated, in per-light map order
  std::vector<std::string> culled;        // what was dropped and why, one line each
  EnvStrategy env = EnvStrategy::None;
  size_t emissive_triangles = 0;
  bool direct = true;
  bool indirect = false;                  // the indirect pass runs
  int bounces = 0;
  std::string indirect_reason;            // why it runs or does not
  // Leak probes: per object, whether its points are probed (a receiver some source reaches
  // that can lie under or inside geometry: another caster's bounds within the probe distance,
  // or its own when it is not convex).
  LeakMode leaks = LeakMode::Off;
  std::vector<uint8_t> leak_check;
  double leak_distance = 0;
  int leak_rays = 0;
  size_t estimated_leak_rays = 0;
  bool sampled = false;                   // any stochastic estimate (samples per texel apply)
  int samples = 0;
  double target_error = 0;
  double target_rmse = 0;
  bool denoise = false;
  bool needs_ray_scene = false;           // any ray is traced at all
  double estimated_points = 0;            // surface points (covered samples), from the UV area
  // The estimates (rays per source and pass, all rays, seconds): from the UV area and a fixed
  // ray rate, or, once `piloted`, measured by a pilot bake (kiln/bake/lighting.h) and scaled.
  size_t estimated_rays = 0;
  double estimated_seconds = 0;
  size_t estimated_indirect_rays = 0;
  bool piloted = false;
  int pilot_width = 0, pilot_height = 0;
  size_t pilot_rays = 0;                  // what the pilot traced
  double pilot_seconds = 0;               // its rasterizing, tracing and maps
  double setup_seconds = 0;               // plan, ray scene and samplers, before any texel
  size_t analytic_rays = 0;               // the estimates before the pilot
  double analytic_seconds = 0;

  const PlannedSource* find(SourceKind kind) const;
};

// Throws kiln::Error for unknown map names, no receivers with the UV set, bad settings.
BakePlan plan_lighting(const Scene& scene, const LightBakeSettings& settings);
std::string plan_text(const BakePlan& plan, const Scene& scene);
std::string plan_json(const BakePlan& plan, const Scene& scene);

}  // namespace kiln
