// Flags that describe a lit scene and a lighting bake, shared by `kiln plan` and `kiln bake --scene`.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <string>
#include <vector>

#include "kiln/bake/lighting.h"
#include "kiln/bake/scene.h"

namespace kiln::cli {

struct SceneArgs {
  std::string scene, env, env_color, maps = "irradiance";
  double env_intensity = 1, env_rotation = 0;
  int size = 1024, supersample = 1, padding = 4, uv_set = -1, bounces = 2, samples = 64;
  double target_error = 0;
  int max_samples = 4096;
  bool direct_only = false, indirect_only = false, per_light = false, error_map = false, per_object = false, directional = false;
  std::string leaks = "move";
  double leak_distance = 1.0;
  CLI::Option *env_intensity_opt = nullptr, *env_rotation_opt = nullptr;
};

// The flags that describe the scene and the light transport: --scene (required when
// `scene_required`), --env, --env-color, --env-intensity, --env-rotation, --bounces,
// --direct-only, --indirect-only, --per-light, --per-object. `kiln bake` adds these beside its own.
void add_scene_flags(CLI::App& app, SceneArgs& args, bool scene_required);
// The flags that shape a bake (--maps, --size, --supersample, --padding, --uv-set, --samples,
// --target-error, --max-samples, --error-map), for commands other than `kiln bake`, which has them.
void add_light_bake_flags(CLI::App& app, SceneArgs& args);
// The scene file, or when `low` is given instead, a scene of that one mesh and no lights.
Scene load_scene_from(const SceneArgs& args, const std::string& low = {});
LightBakeSettings light_settings(const SceneArgs& args);

// The lightmap UV set of the receivers (objects that receive and have triangles):
// --uv-set when given (used as is); else TEXCOORD_1 when every receiver has it; else UV set 1
// generated into the scene with param's lightmap mode (kiln param --lightmap: an LSCM atlas of
// all receivers at one density, --size square; with --per-object one atlas per receiver that
// lacks TEXCOORD_1, the others keep theirs); else, when generation fails, TEXCOORD_0.
struct LightmapUvs {
  int uv_set = 0;
  bool generated = false;
  std::vector<std::string> objects;  // generated for these
  std::string message;               // one line: which set, and whether it was generated
};
LightmapUvs choose_lightmap_uvs(Scene& scene, const SceneArgs& args);
// The receivers' geometry with their UV sets (set 0 filled from set 1 where absent, as glTF's
// TEXCOORD_n must be contiguous), for writing the lightmap UVs the maps were baked into.
Model lightmap_uv_model(const Scene& scene, const std::vector<uint32_t>& receivers);

}  // namespace kiln::cli
