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
#include "kiln/pipeline/texture_sets.h"

namespace kiln {

// One image set of a split bake (BakeLayout: UDIM tiles, texture sets): the bake of the low's
// triangles of one texture set in one tile.
struct BakePart {
  std::string set;            // split by material: the set's directory name (texture_sets.h); else ""
  int material = kNoMaterial;  // split by material: the set's material (kNoMaterial: `default`)
  int tile = 0;               // udim: the UDIM tile number; else 0
  size_t triangles = 0;       // the low's triangles baked into it
  BakeResult result;

  // Where `map` of this part goes, relative to the output directory and without extension:
  // [<set>/]<map>[.<tile>], e.g. "wood/normal.1002".
  std::string file_stem(const std::string& map) const;
  // "set wood, tile 1002" (or one of them), for messages and tables.
  std::string label() const;
};

struct GeometryBake {
  std::shared_ptr<const Model> low, high, cage;  // high, cage: null when not given
  BakeSettings settings;                         // as run: high and cage point at the models above
  BakeLayout layout;
  // Without layout.split(): the bake. With it, empty: the bakes are in `parts`.
  BakeResult result;
  // layout.split(): one bake per texture set and occupied tile, in set order, then tile order.
  std::vector<BakePart> parts;
  // Everything worth a warning, one line each naming its file: the meshes' load warnings, the
  // bake's, each map's, objects without the UV set, overlapping UVs, texels whose rays missed.
  std::vector<std::string> warnings;
};

// Bakes settings.maps of `low` from `high` (may be null) with `cage` (may be null; needs
// settings.rays.mode == RayMode::Cage). settings.high and settings.cage are set from the
// arguments. Throws kiln::Error for bad settings or inputs, kiln::Cancelled when the progress
// callback cancels.
//
// With layout.udim, every occupied UDIM tile of UV set settings.uv_set is baked on its own
// (texture_sets.h: tile numbers, texel centres), padded and stitched within the tile; a triangle
// across a tile border, or in a tile outside 1001..2000, is refused (kiln::Error naming the
// count and the objects). With layout.split_by == Material, each texture set is baked from the
// low's triangles of its material. Both: each set's tiles. Only the part's triangles are
// rasterized, but the rays of maps of the low on itself (ao, bent-normal, thickness) still hit
// the whole low, and the whole high is traced. Curvature of the low on itself is computed per
// part of each object, so a chart border between two parts reads as a mesh border there.
GeometryBake bake_geometry(std::shared_ptr<const Model> low, std::shared_ptr<const Model> high,
                           std::shared_ptr<const Model> cage, BakeSettings settings,
                           const BakeLayout& layout = {});

// Loads the meshes by path (high, cage: "" for none) and bakes, as above.
GeometryBake bake_geometry_files(const std::filesystem::path& low, const std::filesystem::path& high,
                                 const std::filesystem::path& cage, BakeSettings settings,
                                 const BakeLayout& layout = {});

// Every baked map with where it goes (BakePart::file_stem; the map's name without parts), in
// the order write_outputs writes them.
struct MapFile {
  std::string stem;
  const BakedMap* map = nullptr;
};
std::vector<MapFile> map_files(const GeometryBake& bake);

// Writes the maps to out.dir (each in its default format, or out.format; parts as
// out.dir/<stem><ext>), the report to out.report and the glTF to out.gltf when given. Returns the
// files in the order written; appends to `warnings` what the glTF cannot carry (a DirectX
// normal map). Split by material, the glTF attaches each texture set to its material (the
// `default` set to the material of the triangles without one). A UDIM bake writes no glTF (glTF
// has no UDIM tiles), and split bakes write no packed ORM image yet: both throw kiln::Error
// before writing anything.
std::vector<WrittenFile> write_outputs(const GeometryBake& bake, const OutputOptions& out,
                                       std::vector<std::string>* warnings = nullptr);

// The report of --report as JSON text. Split bakes: {"udim", "split_by", "parts": [{"set",
// "material", "tile", "triangles", and the bake's report (size, raster, maps, ...)}]}.
std::string report_json(const GeometryBake& bake);

}  // namespace kiln
