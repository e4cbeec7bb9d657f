#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct BakeArgs {
  std::string low, maps, out, format;
  int size = 1024, supersample = 1, padding = 4, uv_set = 0;
};

int run_bake(const BakeArgs& args, const GlobalOptions& global) {
  BakeSettings settings;
  settings.maps = split_list(args.maps);
  if (settings.maps.empty()) throw UsageError{"--maps: no map named"};
  for (const std::string& m : settings.maps)
    if (!is_known_map(m)) {
      std::string known;
      for (const auto& k : known_maps()) known += (known.empty() ? "" : ", ") + k;
      throw UsageError{"--maps: unknown map '" + m + "' (known: " + known + ")"};
    }
  if (args.padding > args.size) throw UsageError{"--padding " + std::to_string(args.padding) + " is larger than --size " + std::to_string(args.size)};
  settings.width = settings.height = args.size;
  settings.supersample = args.supersample;
  settings.padding = args.padding;
  settings.uv_set = args.uv_set;
  settings.progress = terminal_progress(global.quiet);

  std::filesystem::path out = args.out;
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw Error(out.string() + ": exists and is not a directory");

  Model low = load_mesh(args.low);
  BakeResult result = bake(low, settings);
  end_progress();
  if (result.objects_without_uvs)
    std::fprintf(stderr, "kiln: warning: %s: %zu objects have no UV set %d and were not baked\n", args.low.c_str(),
                 result.objects_without_uvs, args.uv_set);

  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create directory: " + ec.message());
  std::optional<std::string> format;
  if (!args.format.empty()) format = args.format;
  for (const BakedMap& map : result.maps) {
    for (const auto& w : map.warnings) std::fprintf(stderr, "kiln: warning: %s: %s\n", args.low.c_str(), w.c_str());
    auto path = write_map(map, out, format);
    std::printf("wrote %s\n", path.string().c_str());
  }
  const RasterStats& r = result.raster;
  std::printf("%dx%d, %d samples/texel: %zu covered texels, %zu triangles (%zu degenerate in UV, %zu wrapped), "
              "raster %.3f s, maps %.3f s\n",
              args.size, args.size, args.supersample, r.covered_texels, r.triangles, r.degenerate_uv, r.wrapped,
              result.seconds_raster, result.seconds_maps);
  if (r.overlapping_samples)
    std::fprintf(stderr, "kiln: warning: %s: overlapping UVs: %zu samples claimed by more than one triangle\n",
                 args.low.c_str(), r.overlapping_samples);
  return 0;
}
}  // namespace

Command add_bake(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<BakeArgs>();
  app.add_option("--low", args->low, "The mesh to bake into (needs UVs)")->required();
  std::string known;
  for (const auto& k : known_maps()) known += (known.empty() ? "" : ",") + k;
  app.add_option("--maps", args->maps, "Comma-separated maps: " + known)->required();
  app.add_option("--out", args->out, "Output directory; maps are written as <map>.<ext>")->required();
  app.add_option("--size", args->size, "Texture width and height in texels")->check(CLI::Range(1, 16384))->capture_default_str();
  app.add_option("--supersample", args->supersample, "Samples per texel (1 = texel center)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--padding", args->padding, "Texels of padding grown around charts (0 = none)")->check(CLI::Range(0, 16384))->capture_default_str();
  app.add_option("--format", args->format, "Override every map's file format")->check(CLI::IsMember({"png", "exr", "tif"}));
  app.add_option("--uv-set", args->uv_set, "UV set of the low mesh to bake into")->check(CLI::Range(0, 7))->capture_default_str();
  return [args, &global] { return run_bake(*args, global); };
}

}  // namespace kiln::cli
