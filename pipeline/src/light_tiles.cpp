// Tiled light bakes (kiln/pipeline/tiles.h): a band of an irradiance / light-map bake stored as
// its evaluated texels, and the merge that makes the maps from the assembled bands
// (finish_scene_bake), so the files are the untiled bake's bytes.
#include <nlohmann/json.hpp>

#include "files.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/timer.h"
#include "kiln/version.h"
#include "tile_files.h"

namespace kiln {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

json vec3_json(Vec3 v) { return {v.x, v.y, v.z}; }
Vec3 vec3_of(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

// Every setting that changes a light bake's bytes (not threads or progress).
json light_settings_json(const LightBakeSettings& s) {
  json maps = json::array();
  for (MapKind m : s.maps) maps.push_back(map_name(m));
  json j = detail::texel_settings_json(s);
  j.update(json{{"maps", maps},
          {"bounces", s.bounces},
          {"samples", s.samples},
          {"target_error", s.target_error},
          {"target_rmse", s.target_rmse},
          {"footprint", s.footprint},
          {"min_samples", s.min_samples},
          {"max_samples", s.max_samples},
          {"direct", s.direct},
          {"indirect", s.indirect},
          {"per_light", s.per_light},
          {"per_object", s.per_object},
          {"directional", s.directional},
          {"leaks", int(s.leaks)},
          {"leak_distance", s.leak_distance},
          {"leak_rays", s.leak_rays},
          {"error_map", s.error_map},
          {"seed", s.seed},
          {"rays_per_second", s.rays_per_second}});
  return j;
}

LightBakeSettings light_settings_from_json(const json& j) {
  LightBakeSettings s;
  detail::texel_settings_from_json(j, s);
  s.maps.clear();
  for (const json& m : j["maps"]) {
    const std::optional<MapKind> k = parse_map(m.get<std::string>());
    if (!k) throw Error("unknown map '" + m.get<std::string>() + "'");
    s.maps.push_back(*k);
  }
  s.bounces = j["bounces"];
  s.samples = j["samples"];
  s.target_error = j["target_error"];
  // Absent from manifests written before they were recorded: the defaults those bakes used.
  s.target_rmse = j.value("target_rmse", 0.0);
  s.footprint = j.value("footprint", LightBakeSettings().footprint);
  s.min_samples = j["min_samples"];
  s.max_samples = j["max_samples"];
  s.direct = j["direct"];
  s.indirect = j["indirect"];
  s.per_light = j["per_light"];
  s.per_object = j["per_object"];
  s.directional = j["directional"];
  s.leaks = LeakMode(j["leaks"].get<int>());
  s.leak_distance = j["leak_distance"];
  s.leak_rays = j["leak_rays"];
  s.error_map = j["error_map"];
  s.seed = j["seed"];
  s.rays_per_second = j["rays_per_second"];
  return s;
}

// The scene options but the environment file, which is an input (hashed).
json scene_options_json(const SceneOptions& o) {
  return {{"env_color", o.env_color ? vec3_json(*o.env_color) : json()},
          {"env_intensity", o.env_intensity ? json(*o.env_intensity) : json()},
          {"env_rotation_deg", o.env_rotation_deg ? json(*o.env_rotation_deg) : json()},
          {"load_textures", o.load_textures}};
}

SceneOptions scene_options_from_json(const json& j, const json& env) {
  SceneOptions o;
  if (!env.is_null()) o.env = env["path"].get<std::string>();
  if (!j["env_color"].is_null()) o.env_color = vec3_of(j["env_color"]);
  if (!j["env_intensity"].is_null()) o.env_intensity = j["env_intensity"].get<double>();
  if (!j["env_rotation_deg"].is_null()) o.env_rotation_deg = j["env_rotation_deg"].get<double>();
  o.load_textures = j["load_textures"];
  return o;
}

fs::path path_of(const json& input) { return input.is_null() ? fs::path() : fs::path(input["path"].get<std::string>()); }

}  // namespace

LightTile bake_light_tile(const fs::path& scene, const fs::path& low, const SceneOptions& options,
                          LightBakeSettings settings, const OutputOptions& out, TileIndex tile) {
  check_output_dir(out.dir);
  Stopwatch time;
  settings.rows = tile_rows(tile, settings.height);
  json settings_j = light_settings_json(settings);
  settings_j["scene_options"] = scene_options_json(options);
  const json outputs_j = detail::tile_outputs_json(out);
  const json inputs{{"scene", detail::tile_input_json(scene)},
                    {"low", detail::tile_input_json(low)},
                    {"env", detail::tile_input_json(options.env.value_or(fs::path()))}};
  LightTile t;
  t.bake = bake_scene(load_scene_or_mesh(scene, low, options), settings);
  t.report = {tile, settings.rows, t.bake.result.rays, time.seconds(), {}};
  std::string data;
  json bands = json::array();
  for (const std::string& b : t.bake.result.bands) data += b, bands.push_back(b.size());

  const fs::path stem = tile_stem(out.dir, tile);
  detail::create_output_dir(stem.parent_path());
  const fs::path data_path = fs::path(stem).concat(".bin"), manifest_path = fs::path(stem).concat(".json");
  const json j{{"kiln_tile", 1},
               {"kiln_version", version()},
               {"kind", "light"},
               {"tile", tile.index},
               {"tiles", tile.count},
               {"rows", {settings.rows.begin, settings.rows.end}},
               {"inputs", inputs},
               {"settings", settings_j},
               {"outputs", outputs_j},
               {"settings_hash", detail::tile_hash(settings_j.dump() + outputs_j.dump())},
               {"data",
                {{"file", data_path.filename().string()}, {"bytes", data.size()}, {"hash", detail::tile_hash(data)},
                 {"bands", bands}}},
               {"report", {{"rays", t.report.rays}, {"seconds", t.report.seconds}}}};
  detail::write_tile_bytes(data_path, data, "the tile's light texels");
  write_text_atomically(manifest_path, j.dump(2) + "\n", "the tile manifest");
  t.report.manifest = manifest_path;
  t.written = {{data_path, "tile " + std::to_string(tile.index) + " of " + std::to_string(tile.count) + ": rows " +
                               std::to_string(settings.rows.begin) + ".." + std::to_string(settings.rows.end - 1)},
               {manifest_path, "its manifest"}};
  return t;
}

namespace detail {

MergedBake merge_light_tiles(const std::vector<TileManifest>& tiles, const fs::path& dir, int threads) {
  Stopwatch read_time;
  const json& first = tiles[0].j;
  LightBakeSettings settings = light_settings_from_json(first["settings"]);
  settings.threads = threads;
  const json& inputs = first["inputs"];
  for (const char* input : {"scene", "low", "env"}) check_input_unchanged(inputs[input]);

  MergedBake out;
  std::vector<std::vector<std::string>> bands;
  for (const TileManifest& t : tiles) {
    std::vector<size_t> sizes;
    for (const json& n : t.j["data"]["bands"]) sizes.push_back(n.get<size_t>());
    std::vector<std::string> images = read_tile_data_parts(t, sizes);
    bands.push_back(std::move(images));
    const TexelSettings::Rows rows{t.j["rows"][0], t.j["rows"][1]};
    out.tiles.push_back({{t.index(), t.j["tiles"]}, rows, t.j["report"]["rays"], t.j["report"]["seconds"], t.path});
  }
  Scene scene = load_scene_or_mesh(path_of(inputs["scene"]), path_of(inputs["low"]),
                                   scene_options_from_json(first["settings"]["scene_options"], inputs["env"]));
  out.seconds_read = read_time.seconds();
  Stopwatch finish_time;
  try {
    out.light = finish_scene_bake(std::move(scene), std::move(settings), bands);
  } catch (const Error& e) {
    throw Error((dir / "tiles").string() + ": " + e.what());
  }
  out.seconds_finish = finish_time.seconds();
  // The bake's time is its tiles' (as a merged geometry bake's): the merge's own is not baking.
  out.light->result.seconds = 0;
  for (const TileReport& t : out.tiles) out.light->result.seconds += t.seconds;
  const json& o = first["outputs"];
  Stopwatch write_time;
  out.written = write_outputs(*out.light, tile_outputs_from_json(o, dir), &out.light->warnings);
  out.seconds_write = write_time.seconds();
  const fs::path report = o["report"].get<std::string>();
  if (!report.empty()) {
    write_text_atomically(report, merged_report_json(out), "the report");
    out.written.push_back({report, "report"});
  }
  return out;
}

}  // namespace detail

}  // namespace kiln
