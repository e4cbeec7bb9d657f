#include "kiln/pipeline/param.h"

#include <nlohmann/json.hpp>
#include <tbb/task_arena.h>

#include <algorithm>

#include "files.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/planar.h"
#include "kiln/raster/image.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

const std::vector<std::string>& param_methods() {
  static const std::vector<std::string> m{"lscm", "arap", "conformal", "authalic", "mvc",
                                          "box",  "spherical", "cylindrical", "planar"};
  return m;
}

bool is_projection_method(const std::string& m) { return m == "spherical" || m == "cylindrical" || m == "planar"; }

namespace {

AtlasMethod atlas_method(const std::string& m) {
  if (m == "arap") return AtlasMethod::ARAP;
  if (m == "conformal") return AtlasMethod::Conformal;
  if (m == "authalic") return AtlasMethod::Authalic;
  if (m == "mvc") return AtlasMethod::MeanValue;
  if (m == "box") return AtlasMethod::Box;
  return AtlasMethod::LSCM;
}

void check_options(const ParamOptions& o) {
  const auto& methods = param_methods();
  if (std::find(methods.begin(), methods.end(), o.method) == methods.end()) {
    std::string known;
    for (const std::string& m : methods) known += (known.empty() ? "" : ", ") + m;
    throw Error("unknown UV method '" + o.method + "' (" + known + ")");
  }
  if (o.lightmap && is_projection_method(o.method))
    throw Error("a lightmap atlas needs an atlas method (lscm, arap, conformal, authalic, mvc, box), not a projection");
  if (length(o.axis) == 0 || !std::isfinite(length(o.axis))) throw Error("the projection axis must be a finite non-zero vector");
  if (o.atlas.width < 1 || o.atlas.height < 1 || o.atlas.width > 16384 || o.atlas.height > 16384)
    throw Error("the atlas size must be within 1..16384");
  if (o.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
}

// Projections: objects that already have the UV set are kept unless reparam.
void project_objects(Model& model, const ParamOptions& o, ParamResult& r) {
  Model work;
  std::vector<size_t> moved;
  for (size_t i = 0; i < model.objects.size(); ++i)
    if (o.atlas.reparam || !model.objects[i].has_uvs(r.uv_set)) {
      moved.push_back(i);
      work.objects.push_back(std::move(model.objects[i]));
    }
  r.objects_kept = model.objects.size() - moved.size();
  if (!work.objects.empty()) {
    if (o.method == "planar") {
      project_planar(work, o.axis, r.uv_set);
    } else {
      ProjectionOptions p;
      p.kind = o.method == "cylindrical" ? ProjectionKind::Cylindrical : ProjectionKind::Spherical;
      p.center = o.center;
      p.axis = o.axis;
      p.uv_set = r.uv_set;
      r.projection_stats = project(work, p);
    }
    r.metrics = measure_uvs(work, r.uv_set, o.atlas.width, o.atlas.height);
  }
  for (size_t k = 0; k < moved.size(); ++k) model.objects[moved[k]] = std::move(work.objects[k]);
  r.width = o.atlas.width;
  r.height = o.atlas.height;
}

void atlas_objects(Model& model, const ParamOptions& o, ParamResult& r) {
  AtlasOptions a = o.atlas;
  a.method = atlas_method(o.method);
  a.uv_set = r.uv_set;
  r.atlas = build_atlas(model, a, o.progress);
  // glTF's TEXCOORD_n must be contiguous from 0: an object that had no UV set 0 gets the
  // lightmap there too, so its TEXCOORD_1 can be written.
  if (o.lightmap)
    for (Object& obj : model.objects)
      if (r.uv_set > 0 && obj.has_uvs(r.uv_set))
        for (int s = 0; s < r.uv_set; ++s)
          if (!obj.has_uvs(s)) obj.uvs[s] = obj.uvs[r.uv_set];
  r.metrics = r.atlas.metrics;
  r.objects_kept = r.atlas.objects_kept;
  r.width = r.atlas.width;
  r.height = r.atlas.height;
}

ParamResult parametrize_here(Model& model, const ParamOptions& o) {
  ParamResult r;
  r.uv_set = o.uv_set >= 0 ? o.uv_set : o.lightmap ? 1 : 0;
  r.projection = is_projection_method(o.method);
  r.warnings = model.warnings;
  if (r.projection)
    project_objects(model, o, r);
  else
    atlas_objects(model, o, r);
  if (r.objects_kept)
    r.warnings.push_back(detail::source_name(model.source, "mesh") + ": " + std::to_string(r.objects_kept) +
                         " objects already have UV set " + std::to_string(r.uv_set) +
                         " and were kept (reparam replaces them)");
  return r;
}

}  // namespace

Model merge_models(std::vector<Model> models) {
  if (models.empty()) return {};
  Model all = std::move(models[0]);
  for (size_t i = 1; i < models.size(); ++i) {
    Model& m = models[i];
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

ParamResult parametrize(Model& model, const ParamOptions& options) {
  check_options(options);
  if (options.threads == 0) return parametrize_here(model, options);
  tbb::task_arena arena(options.threads);
  return arena.execute([&] { return parametrize_here(model, options); });
}

std::string param_report_json(const ParamResult& r, const ParamOptions& o, const Model& model,
                              const std::vector<std::string>& inputs) {
  nlohmann::ordered_json j;
  j["input"] = inputs.size() == 1 ? nlohmann::json(inputs[0]) : nlohmann::json(inputs);
  j["method"] = o.method;
  j["uv_set"] = r.uv_set;
  j["triangles"] = model.triangle_count();
  j["charts"] = r.projection ? nlohmann::json(nullptr) : nlohmann::json(r.atlas.charts);
  j["width"] = r.width;
  j["height"] = r.height;
  j["utilization"] = r.metrics.utilization;
  j["stretch_l2"] = r.metrics.stretch_l2;
  j["stretch_linf"] = r.metrics.stretch_linf;
  j["angle_distortion"] = r.metrics.angle_distortion;
  j["flipped"] = r.metrics.flipped;
  j["overlaps"] = r.metrics.overlaps;
  j["seam_ratio"] = r.metrics.seam_ratio;
  j["seam_length"] = r.metrics.seam_length;
  j["degenerate_triangles"] = r.projection ? r.metrics.degenerate_3d : r.atlas.degenerate_triangles;
  j["objects_kept"] = r.objects_kept;
  if (!r.projection) {
    j["nonmanifold_edges"] = r.atlas.nonmanifold_edges;
    j["split_charts"] = r.atlas.split_charts;
    j["merged_charts"] = r.atlas.merged_charts;
    const char* rotate = o.atlas.pack_rotate == PackRotate::None      ? "none"
                         : o.atlas.pack_rotate == PackRotate::Quarter ? "90"
                                                                      : "free";
    j["pack"] = {{"rotate", rotate},
                 {"effort", o.atlas.pack_effort},
                 {"utilization_by_effort", r.atlas.utilization_by_effort}};
    j["seconds"] = {{"segment", r.atlas.seconds_segment},
                    {"parametrize", r.atlas.seconds_parametrize},
                    {"pack", r.atlas.seconds_pack},
                    {"total", r.atlas.seconds_total}};
  }
  return j.dump(2) + "\n";
}

void write_param_preview(const Model& model, const ParamResult& r, const std::filesystem::path& path) {
  const int w = r.width, h = r.height;
  int scale = std::max(1, std::max(w, h) / 2048 + (std::max(w, h) % 2048 != 0));
  RasterOptions ro;
  ro.width = std::max(1, w / scale);
  ro.height = std::max(1, h / scale);
  ro.uv_set = r.uv_set;
  GBuffer g = rasterize(model, ro);
  const AtlasReport* atlas = r.projection ? nullptr : &r.atlas;
  Image img(ro.width, ro.height, 3, 0.0f);
  for (int y = 0; y < ro.height; ++y)
    for (int x = 0; x < ro.width; ++x) {
      const TexelSample& s = g.sample(x, y, 0);
      if (!s.covered()) continue;
      uint64_t id = s.object;
      if (atlas && s.object < atlas->chart_of_triangle.size() && !atlas->chart_of_triangle[s.object].empty())
        id = uint64_t(atlas->chart_of_triangle[s.object][s.triangle]) + 1;
      uint64_t hash = (id + 1) * 0x9E3779B97F4A7C15ull;
      hash ^= hash >> 29;
      float* px = img.at(x, y);
      for (int c = 0; c < 3; ++c) px[c] = 0.25f + 0.75f * float((hash >> (8 * c + 8)) & 255) / 255.0f;
    }
  img.color_space = ColorSpace::sRGB;
  ImageWriteOptions wo;
  wo.type = PixelType::UInt8;
  write_image(img, path, wo);
}

void write_param_outputs(const Model& model, const ParamResult& r, const ParamOptions& o,
                         const std::vector<std::string>& inputs, const std::filesystem::path& output,
                         const std::filesystem::path& report, const std::filesystem::path& preview) {
  if (!output.empty()) save_mesh(model, output);
  if (!report.empty()) write_text_atomically(report, param_report_json(r, o, model, inputs), "the report");
  if (!preview.empty()) write_param_preview(model, r, preview);
}

}  // namespace kiln
