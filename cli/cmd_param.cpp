// `kiln param`: UVs by projection (spherical, cylindrical, planar) or by an automatic atlas
// (LSCM and the other CGAL methods, box), with a JSON report and a preview image.
#include <cstdio>

#include "commands.h"
#include "kiln/mesh/io.h"
#include "kiln/pipeline/html_report.h"
#include "kiln/pipeline/param.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct ParamArgs {
  std::vector<std::string> inputs;
  std::string output, method = "lscm", pack_rotate = "free", center, axis = "0,0,1", size = "1024", report, preview, html;
  int uv_set = -1;  // -1: 0, or 1 with --lightmap
  int padding = 4, pack_effort = AtlasOptions{}.pack_effort;
  double texels_per_unit = 0, max_stretch = 4.0;
  bool reparam = false, lightmap = false;
};

void parse_size(const std::string& text, int& w, int& h) {
  size_t x = text.find('x');
  try {
    size_t used = 0;
    w = std::stoi(text.substr(0, x), &used);
    if (used != (x == std::string::npos ? text.size() : x)) throw std::invalid_argument("");
    h = w;
    if (x != std::string::npos) {
      h = std::stoi(text.substr(x + 1), &used);
      if (used != text.size() - x - 1) throw std::invalid_argument("");
    }
  } catch (const std::exception&) {
    throw UsageError{"--size: expected N or WxH, got '" + text + "'"};
  }
  if (w < 1 || h < 1 || w > 16384 || h > 16384) throw UsageError{"--size: must be within 1..16384, got '" + text + "'"};
}

ParamOptions param_options(const ParamArgs& args, const GlobalOptions& global) {
  if (args.inputs.size() > 1 && !args.lightmap)
    throw UsageError{"several inputs need --lightmap (they are packed into one atlas)"};
  ParamOptions o;
  o.method = args.method;
  parse_size(args.size, o.atlas.width, o.atlas.height);
  if (args.lightmap && is_projection_method(args.method))
    throw UsageError{"--lightmap needs an atlas method (lscm, arap, ..., box)"};
  o.axis = parse_vec3(args.axis, "--axis");
  if (length(o.axis) == 0) throw UsageError{"--axis: must not be the zero vector"};
  if (!args.center.empty()) o.center = parse_vec3(args.center, "--center");
  o.atlas.texels_per_unit = args.texels_per_unit;
  o.atlas.padding = args.padding;
  o.atlas.max_stretch = args.max_stretch;
  o.atlas.reparam = args.reparam;
  o.atlas.pack_rotate = args.pack_rotate == "none" ? PackRotate::None
                        : args.pack_rotate == "90" ? PackRotate::Quarter
                                                   : PackRotate::Free;
  o.atlas.pack_effort = args.pack_effort;
  o.lightmap = args.lightmap;
  o.uv_set = args.uv_set;
  o.threads = global.threads;
  o.progress = terminal_progress(global.quiet);
  return o;
}

void print_summary(const ParamArgs& args, const ParamOptions& o, const ParamResult& r, const Model& model) {
  const std::string& input = args.inputs[0];
  const UvMetrics& m = r.metrics;
  if (!r.projection) {
    const AtlasReport& a = r.atlas;
    std::printf("%s: %s atlas, %zu triangles -> %s\n"
                "  charts %zu  size %dx%d  utilization %.3f  stretch L2 %.4f  Linf %.2f  angle %.4f\n"
                "  flipped %zu  overlapping texels %zu  seam ratio %.3f  seam length %.4g\n",
                input.c_str(), args.method.c_str(), model.triangle_count(), args.output.c_str(), a.charts, r.width,
                r.height, m.utilization, m.stretch_l2, m.stretch_linf, m.angle_distortion, m.flipped, m.overlaps,
                m.seam_ratio, m.seam_length);
    if (!a.utilization_by_effort.empty()) {
      std::printf("  pack: rotate %s, effort %d, utilization by effort", args.pack_rotate.c_str(), args.pack_effort);
      for (double u : a.utilization_by_effort) std::printf(" %.3f", u);
      std::printf("\n");
    }
    std::printf("  seconds: segment %.3f  parametrize %.3f  pack %.3f  total %.3f\n", a.seconds_segment,
                a.seconds_parametrize, a.seconds_pack, a.seconds_total);
    return;
  }
  if (args.method == "planar")
    std::printf("%s: planar projection along %g,%g,%g, %zu triangles\n", input.c_str(), o.axis.x, o.axis.y, o.axis.z,
                model.triangle_count());
  else
    std::printf("%s: %s projection, %zu triangles, %zu across the seam, %zu pole corners\n", input.c_str(),
                args.method.c_str(), model.triangle_count(), r.projection_stats.seam_triangles,
                r.projection_stats.pole_corners);
  std::printf("  -> %s  utilization %.3f  stretch L2 %.4f  Linf %.2f  flipped %zu  overlapping texels %zu\n",
              args.output.c_str(), m.utilization, m.stretch_l2, m.stretch_linf, m.flipped, m.overlaps);
}

int run_param(const ParamArgs& args, const GlobalOptions& global) {
  ParamOptions options = param_options(args, global);
  std::vector<Model> models;
  for (const std::string& in : args.inputs) models.push_back(load_mesh(in));
  Model model = merge_models(std::move(models));
  ParamResult r = parametrize(model, options);
  end_progress();
  for (const std::string& w : r.warnings) warn(w);
  write_param_outputs(model, r, options, args.inputs, args.output, args.report, args.preview);
  if (!args.html.empty()) {
    HtmlOptions ho;
    ho.path = args.html;
    write_html_report(args.html, html_report(model, r, options, args.inputs, ho));
  }
  if (!global.quiet) print_summary(args, options, r, model);
  return 0;
}
}  // namespace

Command add_param(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<ParamArgs>();
  app.add_option("input", args->inputs, "Mesh to parametrize (several with --lightmap)")->required();
  app.add_option("-o,--output", args->output, "Output mesh (.obj .gltf .glb)")->required();
  app.add_option("--method", args->method,
                 "lscm (default), arap, conformal, authalic, mvc, box, or a projection: "
                 "spherical, cylindrical, planar")
      ->check(CLI::IsMember({"lscm", "arap", "conformal", "authalic", "mvc", "box", "spherical",
                             "cylindrical", "planar"}))
      ->capture_default_str();
  app.add_option("--center", args->center, "Projection center x,y,z (default: bounding-box center)");
  app.add_option("--axis", args->axis, "Pole / cylinder / planar axis x,y,z")->capture_default_str();
  app.add_option("--uv-set", args->uv_set, "UV set to write (default 0, 1 with --lightmap)")->check(CLI::Range(0, 7));
  app.add_option("--size", args->size, "Atlas size N or WxH (texels)")->capture_default_str();
  app.add_option("--texels-per-unit", args->texels_per_unit, "Texel density; the atlas size is then chosen")
      ->check(CLI::PositiveNumber);
  app.add_option("--padding", args->padding, "Texels between charts")->check(CLI::Range(0, 256))->capture_default_str();
  app.add_option("--max-stretch", args->max_stretch, "Split charts whose L-inf stretch exceeds this")
      ->check(CLI::Range(1.0, 1e9))
      ->capture_default_str();
  app.add_option("--pack-rotate", args->pack_rotate,
                 "Turns the packer may give a chart: free (64 angles), 90 (quarter turns) or none")
      ->check(CLI::IsMember({"free", "90", "none"}))
      ->capture_default_str();
  app.add_option("--pack-effort", args->pack_effort, "Packing effort: placement orders up to 8, above 8 also two look-ahead placement rules (from 8 with --pack-rotate none or 90) and 100 ruin-and-recreate steps per unit; more is denser and slower")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_flag("--reparam", args->reparam, "Replace existing UVs of the written set");
  app.add_flag("--lightmap", args->lightmap, "Pack all inputs into one atlas at one density, as UV set 1");
  app.add_option("--report", args->report, "Write the atlas report as JSON");
  app.add_option("--preview", args->preview, "Draw the atlas, charts colored (e.g. atlas.png)");
  app.add_option("--html", args->html, "Write a self-contained HTML report: the atlas with its charts coloured and its figures");
  return [args, &global] { return run_param(*args, global); };
}

}  // namespace kiln::cli
