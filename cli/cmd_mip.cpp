// kiln mip IN OUT: a MIP chain of any image, as one file per level or one tiled mipmapped file.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "commands.h"
#include "kiln/raster/image.h"
#include "kiln/raster/mip.h"
#include "terminal.h"

namespace kiln::cli {

namespace {

struct MipArgs {
  std::string in, out, filter = "box", layout = "files", wrap = "clamp", type;
  bool normal_map = false, no_alpha_coverage = false;
  float alpha_cutoff = 0.5f;
};

Wrap parse_wrap(const std::string& s) {
  return s == "repeat" ? Wrap::Repeat : s == "mirror" ? Wrap::Mirror : Wrap::Clamp;
}

// --type, or by default: float for EXR, 16-bit for integer formats (8-bit where that is all the
// format has; write_image falls back by itself).
PixelType pixel_type(const std::string& type, const std::filesystem::path& out) {
  if (type == "u8") return PixelType::UInt8;
  if (type == "u16") return PixelType::UInt16;
  if (type == "half") return PixelType::Half;
  if (type == "float") return PixelType::Float;
  return out.extension() == ".exr" ? PixelType::Float : PixelType::UInt16;
}

int run_mip(const MipArgs& args, const GlobalOptions& global) {
  const std::filesystem::path out = args.out;
  Image image = read_image(args.in);
  MipOptions options;
  options.filter = parse_mip_filter(args.filter);
  options.normal_map = args.normal_map;
  options.wrap = parse_wrap(args.wrap);
  options.preserve_alpha_coverage = !args.no_alpha_coverage;
  options.alpha_cutoff = args.alpha_cutoff;
  if (options.normal_map && image.channels < 3)
    throw UsageError{"--normal-map: " + args.in + " has " + std::to_string(image.channels) + " channels, a normal map needs 3"};
  const std::vector<Image> levels = build_mip_chain(image, options);
  const ImageWriteOptions write{pixel_type(args.type, out)};
  if (args.layout == "tiled") {
    write_mipmapped_image(levels, out, write);
  } else {
    for (size_t k = 0; k < levels.size(); ++k) write_image(levels[k], mip_level_path(out, int(k)), write);
  }
  if (!global.quiet)
    std::fprintf(stderr, "kiln: %s: %zu levels (%dx%d to %dx%d), %s filter%s -> %s\n", args.in.c_str(), levels.size(),
                 levels.front().width, levels.front().height, levels.back().width, levels.back().height,
                 args.filter.c_str(), args.normal_map ? ", renormalized normals" : "",
                 args.layout == "tiled" ? out.string().c_str() : mip_level_path(out, 0).string().c_str());
  return 0;
}

}  // namespace

Command add_mip(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<MipArgs>();
  app.add_option("IN", args->in, "Image to build MIP levels of")->required();
  app.add_option("OUT", args->out, "Output: files writes OUT's name with .mip<k> before the extension; tiled writes OUT (.exr or .tif)")->required();
  app.add_option("--mip-filter", args->filter, "Downsampling filter")->check(CLI::IsMember({"box", "kaiser", "lanczos"}))->capture_default_str();
  app.add_option("--mips", args->layout, "files: one file per level; tiled: one tiled, mipmapped EXR/TIFF")->check(CLI::IsMember({"files", "tiled"}))->capture_default_str();
  app.add_flag("--normal-map", args->normal_map, "RGB holds normals n*0.5+0.5: renormalize every level");
  app.add_option("--wrap", args->wrap, "How filters read past the border")->check(CLI::IsMember({"clamp", "repeat", "mirror"}))->capture_default_str();
  app.add_option("--alpha-cutoff", args->alpha_cutoff, "Alpha test threshold whose coverage every level keeps")->check(CLI::Range(0.0f, 1.0f))->capture_default_str();
  app.add_flag("--no-alpha-coverage", args->no_alpha_coverage, "Filter alpha plainly, without preserving its coverage");
  app.add_option("--type", args->type, "Pixel type (default: float for EXR, 16-bit otherwise)")->check(CLI::IsMember({"u8", "u16", "half", "float"}));
  return [args, &global] { return run_mip(*args, global); };
}

}  // namespace kiln::cli
