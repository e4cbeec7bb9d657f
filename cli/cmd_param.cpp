#include <cstdio>

#include "commands.h"
#include "kiln/mesh/io.h"
#include "kiln/param/projection.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct ParamArgs {
  std::string input, output, method = "spherical", center, axis = "0,0,1";
  int uv_set = 0;
};

int run_param(const ParamArgs& args) {
  ProjectionOptions options;
  options.kind = args.method == "cylindrical" ? ProjectionKind::Cylindrical : ProjectionKind::Spherical;
  if (!args.center.empty()) options.center = parse_vec3(args.center, "--center");
  options.axis = parse_vec3(args.axis, "--axis");
  if (length(options.axis) == 0) throw UsageError{"--axis: must not be the zero vector"};
  options.uv_set = args.uv_set;

  Model model = load_mesh(args.input);
  ProjectionStats stats = project(model, options);
  save_mesh(model, args.output);
  std::printf("%s: %s projection, %zu triangles, %zu across the seam, %zu pole corners -> %s\n", args.input.c_str(),
              args.method.c_str(), model.triangle_count(), stats.seam_triangles, stats.pole_corners,
              args.output.c_str());
  return 0;
}
}  // namespace

Command add_param(CLI::App& app, const GlobalOptions&) {
  auto args = std::make_shared<ParamArgs>();
  app.add_option("input", args->input, "Mesh to parametrize")->required();
  app.add_option("-o,--output", args->output, "Output mesh (.obj .gltf .glb)")->required();
  app.add_option("--method", args->method, "Projection: spherical or cylindrical")
      ->check(CLI::IsMember({"spherical", "cylindrical"}))
      ->capture_default_str();
  app.add_option("--center", args->center, "Projection center x,y,z (default: bounding-box center)");
  app.add_option("--axis", args->axis, "Pole / cylinder axis x,y,z")->capture_default_str();
  app.add_option("--uv-set", args->uv_set, "UV set to write (0 = TEXCOORD_0)")->check(CLI::Range(0, 7))->capture_default_str();
  return [args] { return run_param(*args); };
}

}  // namespace kiln::cli
