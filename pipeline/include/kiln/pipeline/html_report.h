// The HTML report of a run (--html REPORT.html): one self-contained page that opens offline in
// any browser (images, scripts and the 3D model embedded as data: URIs and inline code; nothing
// is fetched). It shows each map as an image with its range, colour space and file, with
// toggles for overlays (coverage, misses, the error map, chart outlines); the report's table and
// the plan of a light bake; the estimated error against samples of sampled maps as a plot; the
// atlas of `kiln param` with its figures; and the baked asset in 3D (viewer.h).
//
// The figures are those of the run's JSON report (report_json, param_report_json), read back
// from it, so the page and the JSON never disagree.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "kiln/pipeline/geometry_bake.h"
#include "kiln/pipeline/light_bake.h"
#include "kiln/pipeline/outputs.h"
#include "kiln/pipeline/param.h"

namespace kiln {

struct HtmlOptions {
  // Where the page goes: its links to the full-size map files are relative to its directory.
  std::filesystem::path path;
  // Maps wider or taller than this are embedded box-filtered down by the smallest whole factor
  // that fits, with a link to the full file.
  int max_image_size = 1024;
  // The 3D view of the baked asset: the .glb the run wrote (--out-gltf), else the low (the
  // receivers) with its maps written to a temporary .glb through write_outputs; the high too
  // when its .glb is under the viewer's size limit.
  bool viewer = true;
  std::filesystem::path gltf;
  std::string title;  // "" = "kiln bake" / "kiln param"
};

// The page of a geometry bake; `files`: what write_outputs wrote (the maps' files are linked).
// Throws kiln::Error when a temporary file cannot be written or read.
std::string html_report(const GeometryBake& bake, const std::vector<WrittenFile>& files, const HtmlOptions& options);
// The page of a light bake, with its plan.
std::string html_report(const LightBake& bake, const std::vector<WrittenFile>& files, const HtmlOptions& options);
// The page of `kiln param`: the atlas (charts coloured, as write_param_preview draws it) and its
// figures. `model`: the model with its new UVs.
std::string html_report(const Model& model, const ParamResult& result, const ParamOptions& options,
                        const std::vector<std::string>& inputs, const HtmlOptions& options_html);

// Writes `html` to `path` atomically.
void write_html_report(const std::filesystem::path& path, const std::string& html);

}  // namespace kiln
