// The files of a tiled bake that geometry tiles (tiles.cpp) and light tiles (light_tiles.cpp)
// share: content hashes, the manifests and their checks, the data files (kiln/pipeline/tiles.h).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/pipeline/outputs.h"
#include "kiln/pipeline/tiles.h"

namespace kiln::detail {

// The fields of TexelSettings that change a bake's bytes (not threads, rows or progress), as
// the first keys of a manifest's "settings", and back.
nlohmann::ordered_json texel_settings_json(const TexelSettings& settings);
void texel_settings_from_json(const nlohmann::ordered_json& j, TexelSettings& settings);

// XXH3-64 of bytes / of a file's bytes, as 16 hex digits.
std::string tile_hash(const std::string& bytes);
std::string tile_file_hash(const std::filesystem::path& file);
// {"path": absolute, "hash"} of an input file, null for "".
nlohmann::ordered_json tile_input_json(const std::filesystem::path& path);
// The outputs written at merge (format, report, gltf, pack_orm), and back (dir: the merge's).
nlohmann::ordered_json tile_outputs_json(const OutputOptions& out);
OutputOptions tile_outputs_from_json(const nlohmann::ordered_json& j, const std::filesystem::path& dir);
// Writes bytes atomically; throws kiln::Error naming the file and `what`.
void write_tile_bytes(const std::filesystem::path& path, const std::string& bytes, const std::string& what);

struct TileManifest {
  std::filesystem::path path;
  nlohmann::ordered_json j;
  int index() const { return j["tile"]; }
};
// Every DIR/tiles/*.json, sorted by tile; throws for none, or one of another kiln.
std::vector<TileManifest> read_tile_manifests(const std::filesystem::path& dir);
// Every tile 0..N-1 once, all of one bake (kind, inputs, settings, outputs): throws naming the
// first tile at fault.
void check_tile_set(const std::vector<TileManifest>& tiles, const std::filesystem::path& dir);
// The tile's data file, checked against its manifest's size and hash.
std::string read_tile_data(const TileManifest& tile);
// The same read into consecutive pieces of `sizes` bytes (which must sum to the file's size).
std::vector<std::string> read_tile_data_parts(const TileManifest& tile, const std::vector<size_t>& sizes);
// Refuses to merge when an input changed on disk since the tiles were baked.
void check_input_unchanged(const nlohmann::ordered_json& input);

// merge_tiles of light tiles (light_tiles.cpp), once check_tile_set has passed.
MergedBake merge_light_tiles(const std::vector<TileManifest>& tiles, const std::filesystem::path& dir, int threads);

}  // namespace kiln::detail
