// `kiln compare A B`: two baked maps texel by texel over the covered texels, with the measure
// that fits the map; exit 0 within --tolerance, 1 otherwise (kiln/pipeline/compare.h).
#include <cstdio>

#include "commands.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/compare.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct CompareArgs {
  std::string a, b, as, normal_y = "+", normal_y_b, heatmap;
  std::vector<std::string> masks;
  bool include_padding = false, json = false;
  double tolerance = 0;
  size_t max_over = 0;
  CLI::Option* tolerance_opt = nullptr;
};

int run_compare(const CompareArgs& args, const GlobalOptions& global) {
  CompareOptions o;
  if (!args.as.empty()) o.measure = find_measure(args.as);
  o.normal_y_down_a = args.normal_y == "-";
  o.normal_y_down_b = (args.normal_y_b.empty() ? args.normal_y : args.normal_y_b) == "-";
  o.include_padding = args.include_padding;
  if (args.tolerance_opt->count()) o.tolerance = args.tolerance;
  o.max_over = args.max_over;
  std::vector<std::filesystem::path> masks(args.masks.begin(), args.masks.end());
  std::string mask_note;
  if (masks.empty()) {
    // The coverage maps the two bakes wrote beside their maps, when there are.
    Image a;
    try {
      a = read_image(args.a);
    } catch (const kiln::Error& e) {
      throw kiln::Error("comparing " + args.a + " and " + args.b + ": " + e.what());
    }
    for (const std::string& m : {args.a, args.b})
      if (auto c = coverage_beside(m, a.width, a.height); !c.empty() && (masks.empty() || c != masks[0]))
        masks.push_back(c);
  }
  for (const auto& m : masks) mask_note += (mask_note.empty() ? "" : " or ") + m.string();
  if (mask_note.empty())
    mask_note = "those non-zero in either map; no coverage map, so padding is included";
  else
    mask_note = "those covered in " + mask_note + (args.include_padding ? ", and the padding" : "");

  Comparison c = compare_files(args.a, args.b, o, masks);
  const CompareStats& s = c.stats;
  if (!args.heatmap.empty()) write_heatmap(c, args.heatmap, args.a, args.b);
  if (args.json) {
    std::printf("%s\n", compare_json(s).c_str());
  } else if (!global.quiet) {
    auto f = [&](double v) { return format_error(s, v); };
    std::printf("%s, %s: %zu texels compared, %s\n", measure_name(s.measure), s.unit.c_str(), s.count,
                mask_note.c_str());
    std::printf("mean %s  rms %s  p50 %s  p99 %s  max %s", f(s.mean).c_str(), f(s.rms).c_str(), f(s.p50).c_str(),
                f(s.p99).c_str(), f(s.max).c_str());
    if (s.max > 0) std::printf(" at texel (%d, %d)", s.max_x, s.max_y);
    std::printf("\n%zu texels over %s (%zu allowed): %s\n", s.over, f(s.tolerance).c_str(), s.max_over,
                s.passed ? "within tolerance" : "DIFFERENT");
    if (!args.heatmap.empty()) std::printf("wrote %s\n", args.heatmap.c_str());
  }
  return s.passed ? 0 : kExitFailure;
}
}  // namespace

Command add_compare(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<CompareArgs>();
  app.add_option("a", args->a, "The reference map")->required();
  app.add_option("b", args->b, "The map to compare with it (same size and channels)")->required();
  app.add_option("--as", args->as,
                 "Measure: normal, normal-object (angle in degrees), color (linear-light distance), data (largest "
                 "absolute difference over channels), id (mismatched texels); default from A's file name")
      ->check(CLI::IsMember({"normal", "normal-object", "color", "data", "id"}));
  app.add_option("--mask", args->masks,
                 "Coverage map: compare the texels where it is > 0 (repeatable: their union; default: coverage.* "
                 "beside A and B, else the texels non-zero in either map)");
  app.add_flag("--include-padding", args->include_padding, "Also compare the texels non-zero in either map (padding)");
  app.add_option("--normal-y", args->normal_y, "Green channel of the normal maps: + (OpenGL) or - (DirectX)")
      ->check(CLI::IsMember({"+", "-"}))
      ->capture_default_str();
  app.add_option("--normal-y-b", args->normal_y_b, "B's green channel when it differs from A's")
      ->check(CLI::IsMember({"+", "-"}));
  args->tolerance_opt = app.add_option("--tolerance", args->tolerance, "A texel differs when its error exceeds this (default 0)")
                            ->check(CLI::NonNegativeNumber);
  app.add_option("--max-over", args->max_over, "Texels that may exceed --tolerance")->capture_default_str();
  app.add_flag("--json", args->json, "Print the figures as one JSON object");
  app.add_option("--heatmap", args->heatmap,
                 "Write the error as an 8-bit PNG (viridis from 0 to --tolerance, or to the max; uncovered grey); "
                 "the scale goes to <heatmap>.json");
  return [args, &global] { return run_compare(*args, global); };
}

}  // namespace kiln::cli
