// kiln plan: the lighting bake plan of a scene, without baking.
#include <cstdio>

#include "commands.h"
#include "kiln/pipeline/light_bake.h"
#include "scene_args.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct PlanArgs {
  SceneArgs scene;
  LightShapeArgs shape;
  bool json = false;
};

LightBakeSettings plan_settings(const PlanArgs& a) {
  LightBakeSettings s;
  s.maps = lighting_maps(a.shape.maps);
  s.width = s.height = a.shape.size;
  s.supersample = a.shape.supersample;
  s.padding = a.shape.padding;
  s.uv_set = a.shape.uv_set;
  s.samples = a.shape.samples;
  s.target_error = a.shape.target_error;
  s.max_samples = a.shape.max_samples;
  s.min_samples = std::min(s.min_samples, a.shape.max_samples);
  s.error_map = a.shape.error_map;
  apply_scene_flags(a.scene, s);
  return s;
}
}  // namespace

Command add_plan(CLI::App& app, const GlobalOptions&) {
  auto args = std::make_shared<PlanArgs>();
  add_scene_flags(app, args->scene, true);
  add_light_shape_flags(app, args->shape);
  app.add_flag("--json", args->json, "Print the plan as JSON");
  return [args] {
    LightBakeSettings settings = plan_settings(*args);
    Scene scene = load_scene_or_mesh(args->scene.scene, {}, scene_options(args->scene));
    ScenePlan p = plan_scene(scene, settings);  // the UVs as kiln bake chooses them
    std::fprintf(args->json ? stderr : stdout, "%s\n", cli_message(p.uvs.message).c_str());
    for (const std::string& w : scene.warnings) warn(w);
    std::fputs((args->json ? plan_json(p.plan, scene) : cli_message(plan_text(p.plan, scene))).c_str(), stdout);
    return 0;
  };
}

}  // namespace kiln::cli
