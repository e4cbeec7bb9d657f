// `kiln param` as a library call: UVs by projection (spherical, cylindrical, planar) or by an
// automatic atlas (LSCM and the other CGAL methods, box), with the report and the preview.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kiln/mesh/math.h"
#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"
#include "kiln/param/atlas.h"
#include "kiln/param/metrics.h"
#include "kiln/param/projection.h"

namespace kiln {

struct ParamOptions {
  // lscm, arap, conformal, authalic, mvc, box (atlases) or spherical, cylindrical, planar
  // (projections).
  std::string method = "lscm";
  // Size, density, padding, stretch bound and reparam (kiln/param/atlas.h). Projections use the
  // size (for their metrics) and reparam. Its method and uv_set are set from this struct's.
  AtlasOptions atlas;
  bool lightmap = false;       // one atlas of every object at one density, as UV set 1
  int uv_set = -1;             // -1: 0, or 1 with lightmap
  std::optional<Vec3> center;  // projections: default the bounding-box center
  Vec3 axis{0, 0, 1};          // projections: pole / cylinder / planar axis
  int threads = 0;             // 0 = all cores
  ProgressFn progress;
};

// The method names ParamOptions::method takes.
const std::vector<std::string>& param_methods();
bool is_projection_method(const std::string& method);

struct ParamResult {
  int uv_set = 0;
  bool projection = false;
  int width = 0, height = 0;
  AtlasReport atlas;              // atlases only
  ProjectionStats projection_stats;  // spherical, cylindrical only
  UvMetrics metrics;
  size_t objects_kept = 0;        // already had the UV set and were kept (reparam false)
  std::vector<std::string> warnings;
};

// Several models as one (lightmap atlases of several files): objects appended in order,
// material indices shifted, warnings kept.
Model merge_models(std::vector<Model> models);

// Writes the UVs into `model`. Throws kiln::Error for an unknown method, a lightmap with a
// projection, a zero axis, bad sizes; kiln::Cancelled when the progress callback cancels.
ParamResult parametrize(Model& model, const ParamOptions& options);

// The report of `kiln param --report` as JSON text; `inputs` are the files it came from.
std::string param_report_json(const ParamResult& result, const ParamOptions& options, const Model& model,
                              const std::vector<std::string>& inputs);

// Charts (or, for projections, objects) in distinct colors, background black: an 8-bit sRGB PNG
// of the UV set (at most 2048 texels wide). Atomic.
void write_param_preview(const Model& model, const ParamResult& result, const std::filesystem::path& path);

// Writes the model with its UVs to `output` (.obj, .gltf, .glb), the report to `report` and the
// preview to `preview` (either "" for none), in that order.
void write_param_outputs(const Model& model, const ParamResult& result, const ParamOptions& options,
                         const std::vector<std::string>& inputs, const std::filesystem::path& output,
                         const std::filesystem::path& report, const std::filesystem::path& preview);

}  // namespace kiln
