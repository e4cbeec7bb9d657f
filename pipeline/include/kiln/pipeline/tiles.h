// Tiled bakes: one bake split into work units that separate processes (or machines) bake, then
// one merge that writes exactly the files the untiled bake writes.
//
// Command-line contract (what a job script relies on):
//
//   kiln bake <the bake's flags> --out DIR --tile I/N     # I = 0 .. N-1, one process per tile
//   kiln merge DIR                                          # once every tile is done
//
//   * Tile I of N is the band of image rows [floor(I*H/N), floor((I+1)*H/N)) (H = --size), so
//     1 <= N <= H. Tiles can be baked in any order, on any machine with the same input files
//     (the merge checks their content hashes), with any --threads: a tile's data file is the
//     same bytes whoever bakes it.
//   * A tile writes two files and nothing else: DIR/tiles/tile-I-of-N.bin (the band's raw maps)
//     then DIR/tiles/tile-I-of-N.json (the manifest: format "kiln_tile" 1, kiln version, tile,
//     tiles, rows, inputs with their paths and XXH3-64 content hashes, every setting and its
//     hash, the outputs to write at merge, the tile's own report: rays, seconds, per map). The
//     manifest is written last (atomically): a tile is done when its .json exists.
//   * `kiln merge DIR` reads every DIR/tiles/*.json, checks that tiles 0 .. N-1 are each there
//     exactly once, baked with the same settings from the same inputs (and the low mesh on disk
//     still has the hash recorded), then pads, stitches and writes the maps to DIR, the
//     --report and --out-gltf given at bake time. A missing, duplicated or mismatching tile is
//     refused naming its number, before anything is written (exit 1). DIR/tiles/ is left as it is.
//   * Light bakes (--scene, irradiance and lightmap) tile the same way: a tile stores its band's
//     texel sums and counters as evaluated, and the merge makes the maps from them
//     (finish_lighting, kiln/bake/lighting.h); the scene and --env files are hashed as inputs,
//     and a light bake's --target-error tiles (each texel stops on its own samples).
//   * --tile refuses (exit 2) what needs the whole image before tracing or writes per part:
//     for geometry maps --target-error and --target-rmse (the adaptive AO pass judges texels by
//     their neighbours and by the whole map's pilot), --filter trilinear with a texture or material map (its MIP
//     level comes from the neighbouring texels' hits), --udim, --split-by, --html. --out-gltf
//     and --pack-orm are written at merge.
//
// The data file: for each map in manifest order, its band of rows: float32 texels (channels
// interleaved), or float64 values for the maps encoded at merge (height, curvature), then one
// byte per texel, 1 where the texel holds a value (padding grows from it); then, with a high
// mesh, one byte per texel, 1 where the texel's rays all missed. Little-endian, no header: the
// manifest gives its layout, size and hash.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "kiln/pipeline/geometry_bake.h"
#include "kiln/pipeline/light_bake.h"

namespace kiln {

struct TileIndex {
  int index = 0, count = 1;
};

// "I/N" with 0 <= I < N; throws kiln::Error naming the text otherwise.
TileIndex parse_tile(const std::string& text);
// The rows of tile t of an image `height` rows high; throws kiln::Error when t.count > height.
TexelSettings::Rows tile_rows(TileIndex t, int height);
// DIR/tiles/tile-I-of-N (without extension).
std::filesystem::path tile_stem(const std::filesystem::path& dir, TileIndex t);

// Whether settings transfer a texture with the trilinear filter, which a tile refuses.
bool trilinear_transfer(const BakeSettings& settings);

// What one tile cost (its manifest's "report").
struct TileReport {
  TileIndex tile;
  TexelSettings::Rows rows;
  size_t rays = 0;  // primary rays plus every map's own rays
  double seconds = 0;
  std::filesystem::path manifest;
};

struct GeometryTile {
  GeometryBake bake;  // result.unfinished holds the band's maps
  TileReport report;
  std::vector<WrittenFile> written;  // the data file, then the manifest
};

// Bakes tile `tile` of the geometry bake of low/high/cage (paths; "" for none) with `settings`,
// and writes it to out.dir/tiles/ as above; out.format, out.report, out.gltf and out.pack_orm are
// recorded for the merge. Throws kiln::Error for settings a tile cannot take (adaptive AO) and
// whatever bake_geometry_files throws.
GeometryTile bake_geometry_tile(const std::filesystem::path& low, const std::filesystem::path& high,
                                const std::filesystem::path& cage, BakeSettings settings, const OutputOptions& out,
                                TileIndex tile);

// Bakes tile `tile` of the light bake of `scene` (a scene file), or of the mesh `low` lit by
// options' environment, into out.dir/tiles/ as above: the band's texels as evaluated
// (LightBakeResult::bands), the manifest with the scene's (and environment's) content hash.
struct LightTile {
  LightBake bake;
  TileReport report;
  std::vector<WrittenFile> written;
};
LightTile bake_light_tile(const std::filesystem::path& scene, const std::filesystem::path& low,
                          const SceneOptions& options, LightBakeSettings settings, const OutputOptions& out,
                          TileIndex tile);

struct MergedBake {
  std::optional<LightBake> light;   // light tiles: the merged light bake (`bake` is then empty)
  GeometryBake bake;                // as bake_geometry would return it (timings: summed over tiles)
  std::vector<TileReport> tiles;    // in tile order
  // The merge's own time: reading and checking the tiles, assembling and finishing the maps
  // (padding, seams), writing the files.
  double seconds_read = 0, seconds_finish = 0, seconds_write = 0;
  std::vector<WrittenFile> written;  // as write_outputs returns them
};

// Checks and merges the tiles in dir/tiles/ and writes the outputs (see above). threads: for the
// padding and stitching (0 = all cores). Throws kiln::Error naming the tile at fault.
MergedBake merge_tiles(const std::filesystem::path& dir, int threads = 0);

// The report of a merged bake: report_json of the bake, plus "tiles": {"count", "rays",
// "seconds", "per_tile": [{"tile", "rows", "rays", "seconds"}]}.
std::string merged_report_json(const MergedBake& merged);

}  // namespace kiln
