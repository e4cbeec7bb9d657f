// kiln env-irradiance: 9 SH irradiance coefficients of an environment and its prefiltered map.
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/bake/env_irradiance.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

#include <fstream>

namespace kiln::cli {

namespace {
struct EnvArgs {
  std::string env, json, map;
  double intensity = 1, rotation = 0;
  int width = 128;
};
}  // namespace

Command add_env_irradiance(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<EnvArgs>();
  app.add_option("env", args->env, "Equirectangular environment (.hdr, .exr)")->required();
  app.add_option("--json", args->json, "Write the coefficients here (default: stdout)");
  app.add_option("--map", args->map, "Write the prefiltered irradiance equirect (lux) here (.exr)");
  app.add_option("--width", args->width, "Width of the irradiance map (height = width / 2)")->check(CLI::Range(2, 16384))->capture_default_str();
  app.add_option("--env-intensity", args->intensity, "Multiplier")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--env-rotation", args->rotation, "Rotation about +Y, degrees")->capture_default_str();
  return [args, &global] {
    Environment env;
    env.present = true;
    env.file = args->env;
    if (!std::filesystem::exists(env.file)) throw Error(args->env + ": environment file not found");
    env.image = read_image(env.file);
    env.intensity = args->intensity;
    env.rotation_deg = args->rotation;
    check_environment_image(env.image, args->env);
    ShIrradiance sh = sh_irradiance(env);
    std::string text = sh_json(sh);
    if (args->json.empty()) {
      std::fputs(text.c_str(), stdout);
    } else {
      write_text_atomically(args->json, text, "the coefficients");
      if (!global.quiet) std::printf("wrote %s\n", args->json.c_str());
    }
    if (!args->map.empty()) {
      // The coefficients already include the rotation: the map is in world directions.
      write_image(sh_irradiance_map(sh, args->width, std::max(1, args->width / 2)), args->map);
      if (!global.quiet) std::printf("wrote %s\n", args->map.c_str());
    }
    return 0;
  };
}

}  // namespace kiln::cli
