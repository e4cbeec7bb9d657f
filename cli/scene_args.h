// Flags that describe a lit scene and a lighting bake, shared by `kiln plan` and (for the lead
// to wire) `kiln bake --scene`.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"

namespace kiln::cli {

struct SceneArgs {
  std::string scene, env, env_color, maps = "irradiance";
  double env_intensity = 1, env_rotation = 0;
  int size = 1024, supersample = 1, padding = 4, uv_set = -1, bounces = 2, samples = 64;
  double target_error = 0;
  int max_samples = 4096;
  bool direct_only = false, indirect_only = false, per_light = false, error_map = false;
  CLI::Option *env_intensity_opt = nullptr, *env_rotation_opt = nullptr;
};

// Registers --scene (required when `scene_required`), --env, --env-color, --env-intensity,
// --env-rotation, --maps, --size, --supersample, --padding, --uv-set, --bounces, --samples,
// --target-error, --max-samples, --direct-only, --indirect-only, --per-light, --error-map.
void add_scene_flags(CLI::App& app, SceneArgs& args, bool scene_required);
Scene load_scene_from(const SceneArgs& args);
LightBakeSettings light_settings(const SceneArgs& args);

}  // namespace kiln::cli
