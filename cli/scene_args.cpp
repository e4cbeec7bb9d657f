#include "scene_args.h"

#include "kiln/mesh/error.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

void add_scene_flags(CLI::App& app, SceneArgs& a, bool scene_required) {
  auto* s = app.add_option("--scene", a.scene, "Lit scene: .gltf/.glb (KHR_lights_punctual) or .json scene file");
  if (scene_required) s->required();
  app.add_option("--env", a.env, "Equirectangular environment (.hdr, .exr), radiance in cd/m²");
  app.add_option("--env-color", a.env_color, "Uniform environment radiance R,G,B (cd/m²)");
  a.env_intensity_opt = app.add_option("--env-intensity", a.env_intensity, "Environment multiplier")->check(CLI::NonNegativeNumber);
  a.env_rotation_opt = app.add_option("--env-rotation", a.env_rotation, "Environment rotation about +Y, degrees");
  app.add_option("--bounces", a.bounces, "Diffuse bounces of indirect light")->check(CLI::Range(0, 1024))->capture_default_str();
  app.add_flag("--direct-only", a.direct_only, "Direct light only");
  app.add_flag("--indirect-only", a.indirect_only, "Indirect light only");
  app.add_flag("--per-light", a.per_light, "Also one map per light source (<map>_<source>)");
  app.add_option("--leaks", a.leaks, "Receiver points inside or under geometry (found by probe rays hitting back faces): move them out, discard them (padding fills their texels), or off")->check(CLI::IsMember({"move", "discard", "off"}))->capture_default_str();
  app.add_option("--leak-distance", a.leak_distance, "Length of the leak probe rays, in texels")->check(CLI::Range(0.0, 1e6))->capture_default_str();
  app.add_flag("--directional", a.directional, "Directional lightmaps for normal-mapped surfaces: also <map>_sh.exr (L1 spherical harmonics, 12 channels: L0 rgb, L1x rgb, L1y rgb, L1z rgb) and <map>_dir.exr (dominant direction xyz, directionality)");
  app.add_option("--seed", a.seed, "Scrambling of the samples (light maps, ao): another seed, independent noise; the same seed, the same bytes")->capture_default_str();
  app.add_flag("--denoise", a.denoise, "Denoise irradiance, lightmap and ao (edge-aware, guided by position and normal); the samples are taken in two halves with independent seeds, and the report estimates the error before and after from their difference");
  app.add_option("--light-footprint", a.footprint, "irradiance, lightmap at --supersample 1: gather each texel's light at points spread over this many texels of the receiver, as Cycles bakes (0.5 matches it; 0 = the texel centre's point)")->check(CLI::Range(0.0, 4.0))->capture_default_str();
  app.add_flag("--per-object", a.per_object, "Each receiver into an image of its own, <object>_<map> (for objects with UV layouts of their own); default: one atlas of all receivers");
}

void add_light_shape_flags(CLI::App& app, LightShapeArgs& a) {
  app.add_option("--maps", a.maps, "Lighting maps: irradiance,lightmap")->capture_default_str();
  app.add_option("--size", a.size, "Texture width and height")->check(CLI::Range(1, 16384))->capture_default_str();
  app.add_option("--supersample", a.supersample, "Surface points per texel")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--padding", a.padding, "Texels of padding")->check(CLI::Range(0, 16384))->capture_default_str();
  app.add_option("--uv-set", a.uv_set, "Lightmap UV set (default: TEXCOORD_1 where every receiver has it, else 0)")->check(CLI::Range(0, 7));
  app.add_option("--samples", a.samples, "Samples per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_option("--target-error", a.target_error, "Adaptive: relative standard error per texel")->check(CLI::NonNegativeNumber);
  app.add_option("--max-samples", a.max_samples, "Adaptive: most samples per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_flag("--error-map", a.error_map, "Also irradiance-error: per-texel standard error");
}

SceneOptions scene_options(const SceneArgs& a) {
  SceneOptions o;
  if (!a.env.empty()) o.env = a.env;
  if (!a.env_color.empty()) o.env_color = parse_vec3(a.env_color, "--env-color");
  if (a.env_intensity_opt && a.env_intensity_opt->count()) o.env_intensity = a.env_intensity;
  if (a.env_rotation_opt && a.env_rotation_opt->count()) o.env_rotation_deg = a.env_rotation;
  if (o.env && o.env_color) throw UsageError{"--env and --env-color are two environments: give one"};
  return o;
}

void apply_scene_flags(const SceneArgs& a, LightBakeSettings& s) {
  if (a.direct_only && a.indirect_only) throw UsageError{"--direct-only and --indirect-only exclude each other"};
  s.bounces = a.bounces;
  s.direct = !a.indirect_only;
  s.indirect = !a.direct_only;
  s.per_light = a.per_light;
  s.per_object = a.per_object;
  s.directional = a.directional;
  s.leaks = a.leaks == "off" ? LeakMode::Off : a.leaks == "discard" ? LeakMode::Discard : LeakMode::Move;
  s.leak_distance = a.leak_distance;
  s.seed = a.seed;
  s.denoise = a.denoise;
  s.footprint = a.footprint;
}

std::vector<MapKind> lighting_maps(const std::string& list) {
  std::vector<MapKind> out;
  for (const std::string& m : split_list(list)) {
    auto k = find_map(m);
    if (!k || !traits(*k).lighting) throw UsageError{"--maps: unknown lighting map '" + m + "' (irradiance, lightmap)"};
    out.push_back(*k);
  }
  return out;
}

}  // namespace kiln::cli
