// `kiln bump HEIGHT -o NORMAL`: a height map becomes a tangent-space normal map, in the low's own
// frame with --low (world-space slopes), or in image space with --strength (kiln/bake/bump.h).
#include <cstdio>

#include "commands.h"
#include "kiln/bake/bump.h"
#include "kiln/mesh/io.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct BumpArgs {
  std::string height, low, out, normal_y = "+";
  int uv_set = 0, supersample = 1, channels = 3;
  double height_scale = 1, strength = 1;
  CLI::Option *height_scale_opt = nullptr, *strength_opt = nullptr, *uv_set_opt = nullptr;
};

int run_bump(const BumpArgs& a, const GlobalOptions& global) {
  if (a.low.empty() && (a.height_scale_opt->count() || a.uv_set_opt->count()))
    throw UsageError{"--height-scale and --uv-set need --low (the mesh whose UVs the height map is in)"};
  if (!a.low.empty() && a.strength_opt->count())
    throw UsageError{"--strength is for image-space bumps without --low; with --low give --height-scale"};
  Image height = read_image(a.height);
  Image normal;
  if (a.low.empty()) {
    normal = bump_to_normal_image(height, a.strength, a.normal_y == "-");
  } else {
    BumpSettings s;
    s.height_scale = a.height_scale;
    s.uv_set = a.uv_set;
    s.normal_y_down = a.normal_y == "-";
    s.supersample = a.supersample;
    Model low = load_mesh(a.low);
    for (const std::string& w : low.warnings) warn(w);
    normal = bump_to_normal(low, height, s);
  }
  ImageWriteOptions options;
  options.type = PixelType::UInt16;  // a normal map keeps 16 bits, as kiln bake writes them
  // Two channels: the (r, g), stored as kiln bake stores them (kiln/bake/bump.h).
  if (a.channels == 2) normal = two_channel_normal(normal);
  write_image(a.channels == 2 ? two_channel_normal_file(normal, a.out) : normal, a.out, options);
  if (!global.quiet) std::printf("wrote %s (%dx%d)\n", a.out.c_str(), normal.width, normal.height);
  return 0;
}
}  // namespace

Command add_bump(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<BumpArgs>();
  app.add_option("height", args->height, "Height map (1 channel used); with --low in that mesh's UVs, in world units x --height-scale")->required();
  app.add_option("-o,--output", args->out, "Normal map to write (16-bit PNG, or by extension)")->required();
  app.add_option("--low", args->low, "The mesh whose UVs the height map is in: the normals are in its MikkTSpace frame with world-space slopes");
  args->uv_set_opt = app.add_option("--uv-set", args->uv_set, "UV set of --low the height map is in")->check(CLI::Range(0, 7))->capture_default_str();
  args->height_scale_opt = app.add_option("--height-scale", args->height_scale, "World units per height unit (with --low)")->capture_default_str();
  args->strength_opt = app.add_option("--strength", args->strength, "Image space (without --low): slope per height unit per texel")->capture_default_str();
  app.add_option("--normal-y", args->normal_y, "Green channel: + (OpenGL, glTF) or - (DirectX)")->check(CLI::IsMember({"+", "-"}))->capture_default_str();
  app.add_option("--channels", args->channels, "Channels: 3, or 2 (x, y; z rebuilt by the consumer): EXR keeps 2 channels, PNG/TIFF get RGB with B = 0")->check(CLI::IsMember({2, 3}))->capture_default_str();
  app.add_option("--supersample", args->supersample, "Samples per texel on --low (chart borders)")->check(CLI::Range(1, 256))->capture_default_str();
  return [args, &global] { return run_bump(*args, global); };
}

}  // namespace kiln::cli
