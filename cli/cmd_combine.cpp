// kiln combine: weighted sum of baked maps (per-light lightmaps switched or dimmed without rebaking).
#include <charconv>
#include <cmath>
#include <cstdio>

#include "commands.h"
#include "kiln/bake/lighting.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct CombineArgs {
  std::vector<std::string> maps;
  std::string weights, out;
};
}  // namespace

Command add_combine(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<CombineArgs>();
  app.add_option("maps", args->maps, "Maps to sum (same size and channels)")->required();
  app.add_option("--weights", args->weights, "Comma-separated weight per map (default: all 1)");
  app.add_option("--out", args->out, "Output image (.exr keeps float)")->required();
  return [args, &global] {
    std::vector<double> w(args->maps.size(), 1.0);
    if (!args->weights.empty()) {
      auto items = split_list(args->weights);
      if (items.size() != args->maps.size())
        throw UsageError{"--weights: " + std::to_string(items.size()) + " weights for " + std::to_string(args->maps.size()) + " maps"};
      for (size_t i = 0; i < items.size(); ++i) {
        const char *b = items[i].data(), *e = b + items[i].size();
        auto [p, ec] = std::from_chars(b, e, w[i]);
        if (ec != std::errc() || p != e || !std::isfinite(w[i])) throw UsageError{"--weights: '" + items[i] + "' is not a number"};
      }
    }
    std::vector<Image> images;
    for (const std::string& m : args->maps) images.push_back(read_image(m));
    write_image(combine_images(images, w, args->maps), args->out);
    if (!global.quiet) std::printf("wrote %s\n", args->out.c_str());
    return 0;
  };
}

}  // namespace kiln::cli
