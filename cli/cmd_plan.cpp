// kiln plan: the lighting bake plan of a scene, without baking.
#include <cstdio>

#include "commands.h"
#include "kiln/bake/plan.h"
#include "scene_args.h"

namespace kiln::cli {

namespace {
struct PlanArgs {
  SceneArgs scene;
  bool json = false;
};
}  // namespace

Command add_plan(CLI::App& app, const GlobalOptions&) {
  auto args = std::make_shared<PlanArgs>();
  add_scene_flags(app, args->scene, true);
  add_light_bake_flags(app, args->scene);
  app.add_flag("--json", args->json, "Print the plan as JSON");
  return [args] {
    Scene scene = load_scene_from(args->scene);
    LightBakeSettings settings = light_settings(args->scene);
    LightmapUvs uvs = choose_lightmap_uvs(scene, args->scene);  // as kiln bake chooses them
    settings.uv_set = uvs.uv_set;
    std::fprintf(args->json ? stderr : stdout, "%s\n", uvs.message.c_str());
    BakePlan plan = plan_lighting(scene, settings);
    for (const std::string& w : scene.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());
    std::fputs((args->json ? plan_json(plan, scene) : plan_text(plan, scene)).c_str(), stdout);
    return 0;
  };
}

}  // namespace kiln::cli
