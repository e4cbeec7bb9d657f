// `kiln param`: UVs by projection (spherical, cylindrical, planar) or by an automatic atlas
// (LSCM and the other CGAL methods, box), with a JSON report and a preview image.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <set>

#include "commands.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "kiln/param/planar.h"
#include "kiln/param/projection.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct ParamArgs {
  std::vector<std::string> inputs;
  std::string output, method = "lscm", center, axis = "0,0,1", size = "1024", report, preview;
  int uv_set = -1;  // -1: 0, or 1 with --lightmap
  int padding = 4;
  double texels_per_unit = 0, max_stretch = 4.0;
  bool reparam = false, lightmap = false;
};

const std::set<std::string> kProjections = {"spherical", "cylindrical", "planar"};

AtlasMethod atlas_method(const std::string& m) {
  if (m == "arap") return AtlasMethod::ARAP;
  if (m == "conformal") return AtlasMethod::Conformal;
  if (m == "authalic") return AtlasMethod::Authalic;
  if (m == "mvc") return AtlasMethod::MeanValue;
  if (m == "box") return AtlasMethod::Box;
  return AtlasMethod::LSCM;
}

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

// All inputs as one model (lightmap mode): objects appended, material indices shifted.
Model load_all(const std::vector<std::string>& inputs) {
  Model all = load_mesh(inputs[0]);
  for (size_t i = 1; i < inputs.size(); ++i) {
    Model m = load_mesh(inputs[i]);
    int32_t shift = int32_t(all.materials.size());
    for (Object& o : m.objects) {
      for (int32_t& mat : o.materials)
        if (mat != kNoMaterial) mat += shift;
      all.objects.push_back(std::move(o));
    }
    for (Material& mat : m.materials) all.materials.push_back(std::move(mat));
    for (std::string& w : m.warnings) all.warnings.push_back(std::move(w));
  }
  return all;
}

// Charts (or, for projections, objects) in distinct colors, background black.
void write_preview(const Model& model, int uv_set, int width, int height, const AtlasReport* atlas,
                   const std::string& path) {
  int scale = std::max(1, std::max(width, height) / 2048 + (std::max(width, height) % 2048 != 0));
  RasterOptions ro;
  ro.width = std::max(1, width / scale);
  ro.height = std::max(1, height / scale);
  ro.uv_set = uv_set;
  GBuffer g = rasterize(model, ro);
  Image img(ro.width, ro.height, 3, 0.0f);
  for (int y = 0; y < ro.height; ++y)
    for (int x = 0; x < ro.width; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered()) continue;
      uint64_t id = s.object;
      if (atlas && s.object < atlas->chart_of_triangle.size() && !atlas->chart_of_triangle[s.object].empty())
        id = uint64_t(atlas->chart_of_triangle[s.object][s.triangle]) + 1;
      uint64_t h = (id + 1) * 0x9E3779B97F4A7C15ull;
      h ^= h >> 29;
      float* px = img.at(x, y);
      for (int c = 0; c < 3; ++c) px[c] = 0.25f + 0.75f * float((h >> (8 * c + 8)) & 255) / 255.0f;
    }
  img.color_space = ColorSpace::sRGB;
  ImageWriteOptions wo;
  wo.type = PixelType::UInt8;
  write_image(img, path, wo);
}

int run_param(const ParamArgs& args, const GlobalOptions& global) {
  if (args.inputs.size() > 1 && !args.lightmap)
    throw UsageError{"several inputs need --lightmap (they are packed into one atlas)"};
  int width = 1024, height = 1024;
  parse_size(args.size, width, height);
  int uv_set = args.uv_set >= 0 ? args.uv_set : args.lightmap ? 1 : 0;
  bool projection = kProjections.count(args.method) > 0;
  if (args.lightmap && projection) throw UsageError{"--lightmap needs an atlas method (lscm, arap, ..., box)"};
  Vec3 axis = parse_vec3(args.axis, "--axis");
  if (length(axis) == 0) throw UsageError{"--axis: must not be the zero vector"};

  Model model = args.lightmap ? load_all(args.inputs) : load_mesh(args.inputs[0]);
  for (const std::string& w : model.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());
  const std::string& input = args.inputs[0];

  nlohmann::ordered_json j;
  j["input"] = args.inputs.size() == 1 ? nlohmann::json(input) : nlohmann::json(args.inputs);
  j["method"] = args.method;
  j["uv_set"] = uv_set;
  j["triangles"] = model.triangle_count();
  AtlasReport atlas;
  UvMetrics metrics;
  size_t kept = 0;
  if (projection) {
    // Objects that already have the UV set are kept unless --reparam.
    Model work;
    std::vector<size_t> moved;
    for (size_t i = 0; i < model.objects.size(); ++i)
      if (args.reparam || !model.objects[i].has_uvs(uv_set)) {
        moved.push_back(i);
        work.objects.push_back(std::move(model.objects[i]));
      }
    kept = model.objects.size() - moved.size();
    if (!work.objects.empty()) {
      if (args.method == "planar") {
        project_planar(work, axis, uv_set);
        std::printf("%s: planar projection along %g,%g,%g, %zu triangles\n", input.c_str(), axis.x, axis.y, axis.z,
                    work.triangle_count());
      } else {
        ProjectionOptions options;
        options.kind = args.method == "cylindrical" ? ProjectionKind::Cylindrical : ProjectionKind::Spherical;
        if (!args.center.empty()) options.center = parse_vec3(args.center, "--center");
        options.axis = axis;
        options.uv_set = uv_set;
        ProjectionStats stats = project(work, options);
        std::printf("%s: %s projection, %zu triangles, %zu across the seam, %zu pole corners\n", input.c_str(),
                    args.method.c_str(), work.triangle_count(), stats.seam_triangles, stats.pole_corners);
      }
      metrics = measure_uvs(work, uv_set, width, height);
    }
    for (size_t k = 0; k < moved.size(); ++k) model.objects[moved[k]] = std::move(work.objects[k]);
    j["charts"] = nullptr;
    j["width"] = width;
    j["height"] = height;
  } else {
    AtlasOptions options;
    options.method = atlas_method(args.method);
    options.uv_set = uv_set;
    options.width = width;
    options.height = height;
    options.texels_per_unit = args.texels_per_unit;
    options.padding = args.padding;
    options.max_stretch = args.max_stretch;
    options.reparam = args.reparam;
    atlas = build_atlas(model, options, terminal_progress(global.quiet));
    end_progress();
    // glTF's TEXCOORD_n must be contiguous from 0: an object that had no UV set 0 gets the
    // lightmap there too, so its TEXCOORD_1 can be written.
    if (args.lightmap)
      for (Object& o : model.objects)
        if (uv_set > 0 && o.has_uvs(uv_set))
          for (int s = 0; s < uv_set; ++s)
            if (!o.has_uvs(s)) o.uvs[s] = o.uvs[uv_set];
    metrics = atlas.metrics;
    kept = atlas.objects_kept;
    width = atlas.width;
    height = atlas.height;
    j["charts"] = atlas.charts;
    j["width"] = atlas.width;
    j["height"] = atlas.height;
  }
  if (kept)
    std::fprintf(stderr, "kiln: warning: %s: %zu objects already have UV set %d and were kept (--reparam replaces them)\n",
                 input.c_str(), kept, uv_set);
  j["utilization"] = metrics.utilization;
  j["stretch_l2"] = metrics.stretch_l2;
  j["stretch_linf"] = metrics.stretch_linf;
  j["angle_distortion"] = metrics.angle_distortion;
  j["flipped"] = metrics.flipped;
  j["overlaps"] = metrics.overlaps;
  j["seam_ratio"] = metrics.seam_ratio;
  j["degenerate_triangles"] = projection ? metrics.degenerate_3d : atlas.degenerate_triangles;
  j["objects_kept"] = kept;
  if (!projection) {
    j["nonmanifold_edges"] = atlas.nonmanifold_edges;
    j["split_charts"] = atlas.split_charts;
    j["seconds"] = {{"segment", atlas.seconds_segment},
                    {"parametrize", atlas.seconds_parametrize},
                    {"pack", atlas.seconds_pack},
                    {"total", atlas.seconds_total}};
  }

  save_mesh(model, args.output);
  if (!args.report.empty())
    write_atomically(args.report, [&](const std::filesystem::path& tmp) {
      std::ofstream f(tmp);
      f << j.dump(2) << "\n";
      if (!f) throw Error(args.report + ": cannot write");
    });
  if (!args.preview.empty()) write_preview(model, uv_set, width, height, projection ? nullptr : &atlas, args.preview);

  if (!projection)
    std::printf("%s: %s atlas, %zu triangles -> %s\n"
                "  charts %zu  size %dx%d  utilization %.3f  stretch L2 %.4f  Linf %.2f  angle %.4f\n"
                "  flipped %zu  overlapping texels %zu  seam ratio %.3f\n"
                "  seconds: segment %.3f  parametrize %.3f  pack %.3f  total %.3f\n",
                input.c_str(), args.method.c_str(), model.triangle_count(), args.output.c_str(), atlas.charts, width,
                height, metrics.utilization, metrics.stretch_l2, metrics.stretch_linf, metrics.angle_distortion,
                metrics.flipped, metrics.overlaps, metrics.seam_ratio, atlas.seconds_segment,
                atlas.seconds_parametrize, atlas.seconds_pack, atlas.seconds_total);
  else
    std::printf("  -> %s  utilization %.3f  stretch L2 %.4f  Linf %.2f  flipped %zu  overlapping texels %zu\n",
                args.output.c_str(), metrics.utilization, metrics.stretch_l2, metrics.stretch_linf, metrics.flipped,
                metrics.overlaps);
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
  app.add_flag("--reparam", args->reparam, "Replace existing UVs of the written set");
  app.add_flag("--lightmap", args->lightmap, "Pack all inputs into one atlas at one density, as UV set 1");
  app.add_option("--report", args->report, "Write the atlas report as JSON");
  app.add_option("--preview", args->preview, "Draw the atlas, charts colored (e.g. atlas.png)");
  return [args, &global] { return run_param(*args, global); };
}

}  // namespace kiln::cli
