// A light bake as `kiln bake --scene` runs it: the scene and its options, the choice (or
// generation) of the lightmap UV set, the bake, and its files (maps, the receivers with their
// generated UVs, the report).
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "kiln/bake/lighting.h"
#include "kiln/bake/plan.h"
#include "kiln/bake/scene.h"
#include "kiln/pipeline/outputs.h"

namespace kiln {

// The scene file (`scene` not empty), or a scene of the one mesh `mesh` with no lights; then
// `options` (environment) applied. Throws kiln::Error naming the file.
Scene load_scene_or_mesh(const std::filesystem::path& scene, const std::filesystem::path& mesh,
                         const SceneOptions& options);

// The lightmap UV set of the receivers (objects that receive and have triangles):
// settings.uv_set when >= 0 (used as is); else TEXCOORD_1 when every receiver has it; else UV
// set 1 generated into the scene with param's lightmap mode (an LSCM atlas of all receivers at
// one density, settings.width square; with settings.per_object one atlas per receiver that
// lacks TEXCOORD_1, the others keep theirs); else, when generation fails, TEXCOORD_0.
struct LightmapUvs {
  int uv_set = 0;
  bool generated = false;
  std::vector<std::string> objects;  // generated for these
  std::string message;               // one line: which set, and whether it was generated
};
LightmapUvs choose_lightmap_uvs(Scene& scene, const LightBakeSettings& settings);

// The receivers' geometry with their UV sets (set 0 filled from set 1 where absent, as glTF's
// TEXCOORD_n must be contiguous), for writing the lightmap UVs the maps were baked into.
Model lightmap_uv_model(const Scene& scene, const std::vector<uint32_t>& receivers);

// The plan `bake_scene` would run, with the UV set it would choose (generated into `scene`).
struct ScenePlan {
  LightmapUvs uvs;
  BakePlan plan;
};
ScenePlan plan_scene(Scene& scene, LightBakeSettings settings);

struct LightBake {
  std::shared_ptr<const Scene> scene;  // with the generated UV set, when one was generated
  LightmapUvs uvs;
  LightBakeSettings settings;          // as run (uv_set resolved)
  LightBakeResult result;
  std::vector<std::string> warnings;   // the scene's and the bake's, one line each
};

// Chooses the lightmap UVs (generating them into `scene` when needed) and bakes.
// Throws kiln::Error for bad settings or scenes, kiln::Cancelled when the progress callback
// cancels.
LightBake bake_scene(Scene scene, LightBakeSettings settings);
// The same with the texels assembled from band bakes (finish_lighting, kiln/bake/lighting.h):
// bands[k] is the LightBakeResult::bands of bake_scene with settings.rows a band.
LightBake finish_scene_bake(Scene scene, LightBakeSettings settings, const std::vector<std::vector<std::string>>& bands);

// Writes the maps to out.dir, DIR/lightmap-uvs.glb when the UVs were generated (the maps are
// only usable with them), the report to out.report, and with out.gltf the receivers with their
// materials and lightmap UV set, the light map attached to each material as MOZ_lightmap: an
// 8-bit sRGB PNG DIR/<map>.gltf.png of irradiance / pi (else of the lightmap map, with a warning
// in `warnings`) scaled so that its largest channel is 1, that scale the extension's intensity.
// out.pack_orm is refused (kiln::Error).
std::vector<WrittenFile> write_outputs(const LightBake& bake, const OutputOptions& out,
                                       std::vector<std::string>* warnings = nullptr);

// The report of --report as JSON text.
std::string report_json(const LightBake& bake);

}  // namespace kiln
