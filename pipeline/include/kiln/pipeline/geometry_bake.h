// A geometry bake as `kiln bake --low` runs it: the low (and high, cage) meshes, the bake, and
// the files it writes (maps, report, the low as glTF with the maps attached). The CLI, the
// Python module and C++ callers all go through here, so the same inputs and settings give the
// same bytes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "kiln/bake/bake.h"
#include "kiln/mesh/model.h"
#include "kiln/pipeline/outputs.h"

namespace kiln {

struct GeometryBake {
  std::shared_ptr<const Model> low, high, cage;  // high, cage: null when not given
  BakeSettings settings;                         // as run: high and cage point at the models above
  BakeResult result;
  // Everything worth a warning, one line each naming its file: the meshes' load warnings, the
  // bake's, each map's, objects without the UV set, overlapping UVs, texels whose rays missed.
  std::vector<std::string> warnings;
};

// Bakes settings.maps of `low` from `high` (may be null) with `cage` (may be null; needs
// settings.rays.mode == RayMode::Cage). settings.high and settings.cage are set from the
// arguments. Throws kiln::Error for bad settings or inputs, kiln::Cancelled when the progress
// callback cancels.
GeometryBake bake_geometry(std::shared_ptr<const Model> low, std::shared_ptr<const Model> high,
                           std::shared_ptr<const Model> cage, BakeSettings settings);

// Loads the meshes by path (high, cage: "" for none) and bakes, as above.
GeometryBake bake_geometry_files(const std::filesystem::path& low, const std::filesystem::path& high,
                                 const std::filesystem::path& cage, BakeSettings settings);

// Writes the maps to out.dir (each in its default format, or out.format), the report to
// out.report and the glTF to out.gltf when given. Returns the files in the order written;
// appends to `warnings` what the glTF cannot carry (a DirectX normal map).
std::vector<WrittenFile> write_outputs(const GeometryBake& bake, const OutputOptions& out,
                                       std::vector<std::string>* warnings = nullptr);

// The report of --report as JSON text.
std::string report_json(const GeometryBake& bake);

}  // namespace kiln
