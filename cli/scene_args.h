// Flags that describe a lit scene and a lighting bake, shared by `kiln plan` and `kiln bake --scene`.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "kiln/bake/plan.h"
#include "kiln/bake/scene.h"

namespace kiln::cli {

// The scene and its light transport.
struct SceneArgs {
  std::string scene, env, env_color;
  double env_intensity = 1, env_rotation = 0;
  int bounces = 2;
  bool direct_only = false, indirect_only = false, per_light = false, per_object = false, directional = false;
  std::string leaks = "move";
  double leak_distance = 1.0;
  uint32_t seed = 0;
  bool denoise = false;
  double footprint = 0.5;
  CLI::Option *env_intensity_opt = nullptr, *env_rotation_opt = nullptr;
};

// The shape of a light bake, for commands other than `kiln bake` (which has these flags itself).
struct LightShapeArgs {
  std::string maps = "irradiance";
  int size = 1024, supersample = 1, padding = 4, uv_set = -1, samples = 64, max_samples = 4096;
  double target_error = 0;
  bool error_map = false;
};

// --scene (required when `scene_required`), --env, --env-color, --env-intensity, --env-rotation,
// --bounces, --direct-only, --indirect-only, --per-light, --leaks, --leak-distance,
// --directional, --per-object, --seed, --denoise, --light-footprint.
void add_scene_flags(CLI::App& app, SceneArgs& args, bool scene_required);
// --maps, --size, --supersample, --padding, --uv-set, --samples, --target-error, --max-samples,
// --error-map.
void add_light_shape_flags(CLI::App& app, LightShapeArgs& args);

SceneOptions scene_options(const SceneArgs& args);
// The light-transport fields of `settings` from the scene flags.
void apply_scene_flags(const SceneArgs& args, LightBakeSettings& settings);
// The lighting maps of a --maps list; throws UsageError for any other name.
std::vector<MapKind> lighting_maps(const std::string& list);

}  // namespace kiln::cli
