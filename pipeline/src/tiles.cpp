// Tiled geometry bakes: a band of rows baked and stored raw, and the merge that finishes the
// assembled image with the bake's own finishing step (finish_bake), so the files are the
// untiled bake's bytes.
#include "kiln/pipeline/tiles.h"

#include <nlohmann/json.hpp>
#include <xxhash.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>

#include "bake_warnings.h"
#include "tile_files.h"
#include "files.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/timer.h"
#include "kiln/version.h"

namespace kiln {

namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr int kTileFormat = 1;

// XXH3-64 (libxxhash, as kiln batch's stamps): it only has to tell a changed input or data
// file from the one a tile recorded, and at tens of GB/s it costs the merge nothing next to
// reading the gigabytes of a large bake's tiles.
std::string hex64(XXH64_hash_t h) {
  char s[17];
  std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h));
  return s;
}

std::string text_hash(const std::string& text) { return hex64(XXH3_64bits(text.data(), text.size())); }

std::string file_hash(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot read");
  std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), &XXH3_freeState);
  XXH3_64bits_reset(state.get());
  std::vector<char> buf(1 << 20);
  while (in) {
    in.read(buf.data(), std::streamsize(buf.size()));
    XXH3_64bits_update(state.get(), buf.data(), size_t(in.gcount()));
  }
  return hex64(XXH3_64bits_digest(state.get()));
}

// Every setting that changes a bake's bytes (not threads or progress), by field.
json settings_json(const BakeSettings& s) {
  json j = detail::texel_settings_json(s);
  json maps = json::array();
  for (MapKind m : s.maps) maps.push_back(map_name(m));
  j["maps"] = maps;
  j["rays"] = {{"mode", int(s.rays.mode)}, {"extrusion", s.rays.extrusion}, {"max_distance", s.rays.max_distance},
               {"front", s.rays.front},   {"back", s.rays.back},           {"relative", s.rays.relative}};
  j["normal_y_down"] = s.normal_y_down;
  j["high_normal_map"] = s.high_normal_map;
  const OcclusionSettings& o = s.occlusion;
  j["occlusion"] = {{"distance", o.distance},       {"samples", o.samples},         {"target_error", o.target_error},
                    {"target_rmse", o.target_rmse}, {"min_samples", o.min_samples}, {"max_samples", o.max_samples},
                    {"seed", o.seed},               {"footprint", o.footprint}};
  j["height_range"] = s.height_range ? json{s.height_range->first, s.height_range->second} : json();
  j["error_map"] = s.error_map;
  j["high_texture"] = s.high_texture.string();
  j["texture_filter"] = int(s.texture_filter);
  j["pairs"] = s.pairs;
  j["curvature_scale"] = s.curvature_scale;
  j["id_source"] = int(s.id_source);
  const SolidSettings& so = s.solid;
  j["solid"] = {{"pattern", int(so.pattern)}, {"frequency", so.frequency}, {"octaves", so.octaves},
                {"lacunarity", so.lacunarity}, {"gain", so.gain},          {"seed", so.seed},
                {"color_a", {so.color_a.x, so.color_a.y, so.color_a.z}},
                {"color_b", {so.color_b.x, so.color_b.y, so.color_b.z}},
                {"axis", {so.axis.x, so.axis.y, so.axis.z}}};
  j["normal_channels"] = s.normal_channels;
  const SurfaceRdSettings& rd = s.reaction_diffusion;
  j["reaction_diffusion"] = {{"feed", rd.feed},         {"kill", rd.kill},
                             {"scale", rd.scale},       {"seed", rd.seed},
                             {"duration", rd.duration}, {"max_vertices", rd.max_vertices}};
  return j;
}

Vec3 vec3(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

BakeSettings settings_from_json(const json& j) {
  BakeSettings s;
  detail::texel_settings_from_json(j, s);
  for (const json& m : j["maps"]) {
    const std::optional<MapKind> k = parse_map(m.get<std::string>());
    if (!k) throw Error("unknown map '" + m.get<std::string>() + "'");
    s.maps.push_back(*k);
  }
  const json& r = j["rays"];
  s.rays = {RayMode(r["mode"].get<int>()), r["extrusion"].get<double>(), r["max_distance"].get<double>(),
            r["front"].get<double>(), r["back"].get<double>(), r["relative"].get<bool>()};
  s.normal_y_down = j["normal_y_down"];
  s.high_normal_map = j["high_normal_map"];
  const json& o = j["occlusion"];
  s.occlusion = {o["distance"].get<double>(),    o["samples"].get<int>(),     o["target_error"].get<double>(),
                 o["target_rmse"].get<double>(), o["min_samples"].get<int>(), o["max_samples"].get<int>()};
  // Absent from manifests written before they were recorded: the defaults those bakes used.
  s.occlusion.seed = o.value("seed", OcclusionSettings().seed);
  s.occlusion.footprint = o.value("footprint", OcclusionSettings().footprint);
  if (!j["height_range"].is_null()) s.height_range = std::pair{j["height_range"][0].get<double>(), j["height_range"][1].get<double>()};
  s.error_map = j["error_map"];
  s.high_texture = j["high_texture"].get<std::string>();
  s.texture_filter = Filter(j["texture_filter"].get<int>());
  s.pairs = j["pairs"].get<std::vector<std::pair<std::string, std::string>>>();
  s.curvature_scale = j["curvature_scale"];
  s.id_source = IdSource(j["id_source"].get<int>());
  const json& so = j["solid"];
  s.solid = {SolidPattern(so["pattern"].get<int>()), so["frequency"].get<double>(), so["octaves"].get<int>(),
             so["lacunarity"].get<double>(), so["gain"].get<double>(), so["seed"].get<uint32_t>(),
             vec3(so["color_a"]), vec3(so["color_b"]), vec3(so["axis"])};
  s.normal_channels = j["normal_channels"];
  const json& rd = j["reaction_diffusion"];
  s.reaction_diffusion = {rd["feed"].get<double>(),  rd["kill"].get<double>(),     rd["scale"].get<double>(),
                          rd["seed"].get<uint32_t>(), rd["duration"].get<double>(), rd["max_vertices"].get<size_t>()};
  return s;
}

json outputs_json(const OutputOptions& out) {
  auto abs = [](const fs::path& p) { return p.empty() ? std::string() : fs::absolute(p).lexically_normal().string(); };
  return {{"format", out.format ? json(*out.format) : json()},
          {"report", abs(out.report)},
          {"gltf", abs(out.gltf)},
          {"pack_orm", out.pack_orm}};
}

json input_json(const fs::path& path) {
  if (path.empty()) return json();
  return {{"path", fs::absolute(path).lexically_normal().string()}, {"hash", file_hash(path)}};
}

json range_json(std::pair<double, double> r) {
  // JSON has no infinity: a band without a hit has no range.
  return r.first <= r.second ? json{r.first, r.second} : json();
}

json stats_json(const MapStats& m) {
  json e{{"name", m.name},     {"samples_mean", m.samples_mean}, {"samples_max", m.samples_max},
         {"rays", m.rays},     {"seconds", m.seconds},           {"rms_error", m.rms_error},
         {"misses", m.misses}, {"primary_shared", m.primary_shared}};
  json c = json::array();
  for (const auto& [n, err] : m.convergence) c.push_back({n, err});
  e["convergence"] = c;
  e["octaves"] = m.octaves ? json{m.octaves->first, m.octaves->second} : json();
  e["high_normal_materials"] = m.high_normal_materials ? json(*m.high_normal_materials) : json();
  return e;
}

MapStats stats_from_json(const json& e) {
  MapStats m;
  m.name = e["name"];
  m.samples_mean = e["samples_mean"];
  m.samples_max = e["samples_max"];
  m.rays = e["rays"];
  m.seconds = e["seconds"];
  m.rms_error = e["rms_error"];
  m.misses = e["misses"];
  m.primary_shared = e["primary_shared"];
  for (const json& p : e["convergence"]) m.convergence.emplace_back(p[0].get<double>(), p[1].get<double>());
  if (!e["octaves"].is_null()) m.octaves = std::pair{e["octaves"][0].get<double>(), e["octaves"][1].get<double>()};
  if (!e["high_normal_materials"].is_null()) m.high_normal_materials = e["high_normal_materials"].get<std::vector<std::string>>();
  return m;
}

size_t band_texels(const TexelSettings::Rows& rows, int width) { return size_t(rows.end - rows.begin) * width; }

// The bytes a map's band takes in the data file.
size_t map_bytes(bool raw, int channels, size_t texels) {
  return (raw ? sizeof(double) : sizeof(float) * channels) * texels + texels;
}

// Appends the band [first, first + count) of `v` to `out`.
template <class T>
void put_band(std::string& out, const std::vector<T>& v, size_t first, size_t count) {
  out.append(reinterpret_cast<const char*>(v.data() + first), count * sizeof(T));
}

// A band bake's maps hold the band's rows only (TexelSettings::rows).
std::string tile_data(const BakeResult& r, const TexelSettings::Rows& rows, int width) {
  const size_t first = 0, n = band_texels(rows, width);
  std::string out;
  for (const UnfinishedMap& um : r.unfinished) {
    if (!um.raw.empty())
      put_band(out, um.raw, first, n);
    else
      put_band(out, um.map.image.pixels, first * um.map.image.channels, n * um.map.image.channels);
    put_band(out, um.filled, first, n);
  }
  if (!r.missed.empty()) put_band(out, r.missed, first, n);
  return out;
}

void write_bytes(const fs::path& path, const std::string& bytes, const std::string& what) {
  write_atomically(path, [&](const fs::path& tmp) {
    std::ofstream f(tmp, std::ios::binary);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    f.close();
    if (!f) throw Error(path.string() + ": cannot write " + what);
  });
}

size_t tile_rays(const BakeResult& r) {
  size_t rays = r.primary_rays;
  for (const UnfinishedMap& um : r.unfinished)
    if (um.kind && !um.stats.primary_shared) rays += um.stats.rays;
  return rays;
}

json result_json(const GeometryBake& b) {
  const BakeResult& r = b.result;
  json maps = json::array();
  for (const UnfinishedMap& um : r.unfinished) {
    const BakedMap& m = um.map;
    maps.push_back({{"name", m.name},
                    {"kind", um.kind ? json(map_name(*um.kind)) : json()},
                    {"channels", um.raw.empty() ? m.image.channels : 1},
                    {"raw", !um.raw.empty()},
                    {"raw_range", range_json(um.raw_range)},
                    {"color_space", int(m.image.color_space)},
                    {"type", int(m.type)},
                    {"extension", m.extension},
                    {"pad", m.pad},
                    {"warnings", m.warnings},
                    {"stats", stats_json(um.stats)}});
  }
  const RasterStats& rs = r.raster;
  return {{"maps", maps},
          {"raster", {rs.triangles, rs.degenerate_uv, rs.wrapped, rs.too_large, rs.covered_texels,
                      rs.overlapping_samples, rs.conservative_samples}},
          {"objects_without_uvs", r.objects_without_uvs},
          {"seconds", {r.seconds_raster, r.seconds_scene, r.seconds_maps, r.seconds_primary}},
          {"primary", {r.primary_rays, r.covered_samples, r.missed_samples, r.missed_texels}},
          {"missed", !r.missed.empty()},
          {"matched_pairs", r.matched_pairs},
          {"warnings", r.warnings},
          {"high_warnings", b.high ? b.high->warnings : std::vector<std::string>{}},
          {"cage_warnings", b.cage ? b.cage->warnings : std::vector<std::string>{}}};
}

}  // namespace

bool trilinear_transfer(const BakeSettings& s) {
  if (s.texture_filter != Filter::Trilinear) return false;
  for (MapKind m : s.maps)
    if (m == MapKind::Texture || m == MapKind::BaseColor || m == MapKind::Roughness || m == MapKind::Metallic ||
        m == MapKind::Emissive)
      return true;
  return false;
}

namespace {

void check_tileable(const BakeSettings& s) {
  if (s.occlusion.target_error > 0 || s.occlusion.target_rmse > 0)
    throw Error("a tiled bake takes a fixed number of occlusion samples: the adaptive pass judges each texel by its "
                "neighbours' and the whole map's pilot rays");
  if (trilinear_transfer(s))
    throw Error("a tiled bake cannot transfer textures with the trilinear filter: its MIP level comes from the "
                "neighbouring texels' hits, across the tile's edge");
}

}  // namespace

TileIndex parse_tile(const std::string& text) {
  const size_t slash = text.find('/');
  TileIndex t{-1, 0};
  auto number = [](std::string_view s, int& v) {
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    return ec == std::errc() && p == s.data() + s.size() && !s.empty();
  };
  const bool ok = slash != std::string::npos && number(std::string_view(text).substr(0, slash), t.index) &&
                  number(std::string_view(text).substr(slash + 1), t.count);
  if (!ok || t.count < 1 || t.index < 0 || t.index >= t.count)
    throw Error("'" + text + "': expected I/N, tile I of N with 0 <= I < N (e.g. 0/8)");
  return t;
}

TexelSettings::Rows tile_rows(TileIndex t, int height) {
  if (t.count > height)
    throw Error(std::to_string(t.count) + " tiles: more than the image's " + std::to_string(height) + " rows");
  auto edge = [&](int i) { return int(int64_t(i) * height / t.count); };
  return {edge(t.index), edge(t.index + 1)};
}

fs::path tile_stem(const fs::path& dir, TileIndex t) {
  return dir / "tiles" / ("tile-" + std::to_string(t.index) + "-of-" + std::to_string(t.count));
}

GeometryTile bake_geometry_tile(const fs::path& low, const fs::path& high, const fs::path& cage, BakeSettings settings,
                                const OutputOptions& out, TileIndex tile) {
  check_tileable(settings);
  check_output_dir(out.dir);
  Stopwatch time;
  settings.rows = tile_rows(tile, settings.height);
  const json settings_j = settings_json(settings);
  const json outputs_j = outputs_json(out);
  json inputs{{"low", input_json(low)}, {"high", input_json(high)}, {"cage", input_json(cage)},
              {"high_texture", input_json(settings.high_texture)}};
  GeometryTile t;
  t.bake = bake_geometry_files(low, high, cage, settings);
  t.report = {tile, settings.rows, tile_rays(t.bake.result), time.seconds(), {}};
  const std::string data = tile_data(t.bake.result, settings.rows, settings.width);

  const fs::path stem = tile_stem(out.dir, tile);
  detail::create_output_dir(stem.parent_path());
  const fs::path data_path = fs::path(stem).concat(".bin"), manifest_path = fs::path(stem).concat(".json");
  json report{{"rays", t.report.rays}, {"seconds", t.report.seconds}};
  json j{{"kiln_tile", kTileFormat},
         {"kiln_version", version()},
         {"kind", "geometry"},
         {"tile", tile.index},
         {"tiles", tile.count},
         {"rows", {settings.rows.begin, settings.rows.end}},
         {"inputs", inputs},
         {"settings", settings_j},
         {"outputs", outputs_j},
         {"settings_hash", text_hash(settings_j.dump() + outputs_j.dump())},
         {"data", {{"file", data_path.filename().string()}, {"bytes", data.size()}, {"hash", text_hash(data)}}},
         {"result", result_json(t.bake)},
         {"report", report}};
  write_bytes(data_path, data, "the tile's maps");
  write_text_atomically(manifest_path, j.dump(2) + "\n", "the tile manifest");
  t.report.manifest = manifest_path;
  t.written = {{data_path, "tile " + std::to_string(tile.index) + " of " + std::to_string(tile.count) + ": rows " +
                               std::to_string(settings.rows.begin) + ".." + std::to_string(settings.rows.end - 1)},
               {manifest_path, "its manifest"}};
  return t;
}

namespace {

using Manifest = detail::TileManifest;

std::vector<Manifest> read_manifests(const fs::path& dir) {
  const fs::path tiles = dir / "tiles";
  if (!fs::is_directory(tiles)) throw Error(tiles.string() + ": no tiles to merge (not a directory)");
  std::vector<Manifest> out;
  for (const fs::directory_entry& e : fs::directory_iterator(tiles)) {
    if (e.path().extension() != ".json") continue;
    std::ifstream in(e.path());
    Manifest m{e.path(), json::parse(in, nullptr, false)};
    if (m.j.is_discarded() || !m.j.is_object() || !m.j.contains("kiln_tile"))
      throw Error(e.path().string() + ": not a kiln tile manifest");
    if (m.j["kiln_tile"] != kTileFormat || m.j["kiln_version"] != version())
      throw Error(e.path().string() + ": tile written by kiln " + m.j.value("kiln_version", std::string("?")) +
                  ", this is " + version() + ": bake the tiles again");
    out.push_back(std::move(m));
  }
  if (out.empty()) throw Error(tiles.string() + ": no tile manifests (*.json) to merge");
  std::sort(out.begin(), out.end(), [](const Manifest& a, const Manifest& b) {
    return a.index() != b.index() ? a.index() < b.index() : a.path < b.path;
  });
  return out;
}

// Every tile 0..N-1 once, all of one bake: throws naming the first tile at fault.
void check_tiles(const std::vector<Manifest>& m, const fs::path& dir) {
  const int n = m[0].j["tiles"];
  auto name = [](const Manifest& t) { return "tile " + std::to_string(t.index()) + " (" + t.path.string() + ")"; };
  for (const Manifest& t : m)
    if (t.j["tiles"] != n)
      throw Error(name(t) + ": one of " + std::to_string(t.j["tiles"].get<int>()) + " tiles, " + name(m[0]) +
                  " one of " + std::to_string(n));
  for (size_t i = 1; i < m.size(); ++i)
    if (m[i].index() == m[i - 1].index())
      throw Error("tile " + std::to_string(m[i].index()) + ": claimed by two manifests, " + m[i - 1].path.string() +
                  " and " + m[i].path.string());
  for (int i = 0, k = 0; i < n; ++i, ++k)
    if (k >= int(m.size()) || m[size_t(k)].index() != i)
      throw Error("tile " + std::to_string(i) + " of " + std::to_string(n) + ": missing (no manifest in " +
                  (dir / "tiles").string() + "; bake it with --tile " + std::to_string(i) + "/" + std::to_string(n) + ")");
  for (const Manifest& t : m) {
    if (t.j["kind"] != m[0].j["kind"])
      throw Error(name(t) + ": a " + t.j["kind"].get<std::string>() + " tile, tile 0 a " + m[0].j["kind"].get<std::string>() + " tile");
    for (const auto& [input, value] : m[0].j["inputs"].items())
      if (t.j["inputs"][input] != value)
        throw Error(name(t) + ": baked from another " + input + " than tile 0 (" + t.j["inputs"][input].dump() +
                    " against " + value.dump() + ")");
    if (t.j["settings_hash"] != m[0].j["settings_hash"] || t.j["settings"] != m[0].j["settings"] ||
        t.j["outputs"] != m[0].j["outputs"] ||
        (t.j.contains("result") && t.j["result"]["maps"].size() != m[0].j["result"]["maps"].size()))
      throw Error(name(t) + ": baked with other settings than tile 0");
  }
}

// The data file's bytes, checked against the manifest.
std::string read_data(const Manifest& t) {
  const fs::path path = t.path.parent_path() / t.j["data"]["file"].get<std::string>();
  const std::string what = "tile " + std::to_string(t.index()) + " (" + path.string() + ")";
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(what + ": data file missing");
  // One read of the whole file: a stream iterator moves a byte at a time (~100 MB/s), which
  // made reading a large bake's tiles most of the merge.
  std::string bytes(size_t(in.tellg()), '\0');
  in.seekg(0);
  in.read(bytes.data(), std::streamsize(bytes.size()));
  if (!in) throw Error(what + ": cannot read the data file");
  if (bytes.size() != t.j["data"]["bytes"].get<size_t>() || text_hash(bytes) != t.j["data"]["hash"])
    throw Error(what + ": data file does not match its manifest (size or hash)");
  return bytes;
}

// The data file read straight into pieces of the given sizes (no copy of the whole file: at
// gigabytes, page faults are most of the cost), its hash checked as it streams.
std::vector<std::string> read_data_parts(const Manifest& t, const std::vector<size_t>& sizes) {
  const fs::path path = t.path.parent_path() / t.j["data"]["file"].get<std::string>();
  const std::string what = "tile " + std::to_string(t.index()) + " (" + path.string() + ")";
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw Error(what + ": data file missing");
  size_t total = 0;
  for (size_t n : sizes) total += n;
  if (size_t(in.tellg()) != t.j["data"]["bytes"].get<size_t>() || total != size_t(in.tellg()))
    throw Error(what + ": data file does not match its manifest (size)");
  in.seekg(0);
  std::unique_ptr<XXH3_state_t, decltype(&XXH3_freeState)> state(XXH3_createState(), &XXH3_freeState);
  XXH3_64bits_reset(state.get());
  std::vector<std::string> parts;
  for (size_t n : sizes) {
    std::string& p = parts.emplace_back(n, '\0');
    in.read(p.data(), std::streamsize(n));
    if (!in) throw Error(what + ": cannot read the data file");
    XXH3_64bits_update(state.get(), p.data(), n);
  }
  if (hex64(XXH3_64bits_digest(state.get())) != t.j["data"]["hash"])
    throw Error(what + ": data file does not match its manifest (hash)");
  return parts;
}

// A mesh that only stands for the high (or cage) in the merged bake: its file and load
// warnings, for the report and the messages; nothing is traced at merge.
std::shared_ptr<const Model> stand_in(const json& input, const json& warnings) {
  if (input.is_null()) return nullptr;
  auto m = std::make_shared<Model>();
  m->source = input["path"].get<std::string>();
  m->warnings = warnings.get<std::vector<std::string>>();
  return m;
}

template <class T>
void get_band(const std::string& bytes, size_t& at, std::vector<T>& v, size_t first, size_t count) {
  std::memcpy(reinterpret_cast<char*>(v.data() + first), bytes.data() + at, count * sizeof(T));
  at += count * sizeof(T);
}

}  // namespace

MergedBake merge_tiles(const fs::path& dir, int threads) {
  Stopwatch read_time;
  std::vector<Manifest> tiles = read_manifests(dir);
  check_tiles(tiles, dir);
  const json& first = tiles[0].j;
  if (first["kind"] == "light") return detail::merge_light_tiles(tiles, dir, threads);
  BakeSettings settings = settings_from_json(first["settings"]);
  settings.threads = threads;
  const size_t texels = size_t(settings.width) * settings.height;
  const json& maps_j = first["result"]["maps"];
  for (const Manifest& t : tiles) {  // the layout the data files are read by
    size_t bytes = 0;
    const size_t n = size_t(t.j["rows"][1].get<int>() - t.j["rows"][0].get<int>()) * settings.width;
    for (const json& m : maps_j) bytes += map_bytes(m["raw"], m["channels"], n);
    if (first["result"]["missed"]) bytes += n;
    if (bytes != t.j["data"]["bytes"].get<size_t>())
      throw Error("tile " + std::to_string(t.index()) + " (" + t.path.string() + "): its data does not have the size of its rows");
  }
  const json& low_j = first["inputs"]["low"];
  const fs::path low_path = low_j["path"].get<std::string>();
  detail::check_input_unchanged(low_j);

  MergedBake out;
  GeometryBake& b = out.bake;
  b.low = std::make_shared<const Model>(load_mesh(low_path));
  b.high = stand_in(first["inputs"]["high"], first["result"]["high_warnings"]);
  b.cage = stand_in(first["inputs"]["cage"], first["result"]["cage_warnings"]);
  settings.high = b.high.get();
  settings.cage = b.cage.get();
  BakeResult& r = b.result;
  const json& res = first["result"];
  const json& rs = res["raster"];
  auto z = [&](int i) { return rs[size_t(i)].get<size_t>(); };
  // Per triangle the same in every tile; per texel and sample each tile's own (summed below).
  r.raster = {z(0), z(1), z(2), z(3), 0, 0, 0};
  r.objects_without_uvs = res["objects_without_uvs"];
  r.matched_pairs = res["matched_pairs"];
  r.warnings = res["warnings"].get<std::vector<std::string>>();
  if (res["missed"]) r.missed.assign(texels, 0);
  r.unfinished.resize(maps_j.size());
  for (size_t i = 0; i < maps_j.size(); ++i) {
    const json& m = maps_j[i];
    UnfinishedMap& um = r.unfinished[i];
    if (!m["kind"].is_null()) um.kind = parse_map(m["kind"].get<std::string>());
    um.map.name = m["name"];
    um.map.type = PixelType(m["type"].get<int>());
    um.map.extension = m["extension"];
    um.map.pad = m["pad"];
    if (m["raw"])
      um.raw.assign(texels, 0.0);
    else
      um.map.image = Image(settings.width, settings.height, m["channels"]);
    um.map.image.color_space = ColorSpace(m["color_space"].get<int>());
    um.filled.assign(texels, 0);
  }
  std::vector<std::vector<MapStats>> stats(maps_j.size());
  for (const Manifest& t : tiles) {
    const std::string bytes = read_data(t);
    const TexelSettings::Rows rows{t.j["rows"][0], t.j["rows"][1]};
    const size_t at0 = size_t(rows.begin) * settings.width, n = band_texels(rows, settings.width);
    size_t at = 0;
    const json& tr = t.j["result"];
    for (size_t i = 0; i < maps_j.size(); ++i) {
      UnfinishedMap& um = r.unfinished[i];
      if (!um.raw.empty())
        get_band(bytes, at, um.raw, at0, n);
      else
        get_band(bytes, at, um.map.image.pixels, at0 * um.map.image.channels, n * um.map.image.channels);
      get_band(bytes, at, um.filled, at0, n);
      const json& tm = tr["maps"][i];
      if (!tm["raw_range"].is_null())
        um.raw_range = {std::min(um.raw_range.first, tm["raw_range"][0].get<double>()),
                        std::max(um.raw_range.second, tm["raw_range"][1].get<double>())};
      for (const std::string& w : tm["warnings"].get<std::vector<std::string>>())
        if (std::find(um.map.warnings.begin(), um.map.warnings.end(), w) == um.map.warnings.end()) um.map.warnings.push_back(w);
      stats[i].push_back(stats_from_json(tm["stats"]));
    }
    if (!r.missed.empty()) get_band(bytes, at, r.missed, at0, n);
    r.raster.covered_texels += tr["raster"][4].get<size_t>();
    r.raster.overlapping_samples += tr["raster"][5].get<size_t>();
    r.raster.conservative_samples += tr["raster"][6].get<size_t>();
    r.primary_rays += tr["primary"][0].get<size_t>();
    r.covered_samples += tr["primary"][1].get<size_t>();
    r.missed_samples += tr["primary"][2].get<size_t>();
    r.missed_texels += tr["primary"][3].get<size_t>();
    r.seconds_raster += tr["seconds"][0].get<double>();
    r.seconds_scene += tr["seconds"][1].get<double>();
    r.seconds_maps += tr["seconds"][2].get<double>();
    r.seconds_primary += tr["seconds"][3].get<double>();
    out.tiles.push_back({{t.index(), t.j["tiles"]}, rows, t.j["report"]["rays"], t.j["report"]["seconds"], t.path});
  }
  for (size_t i = 0; i < maps_j.size(); ++i) r.unfinished[i].stats = merge_band_stats(stats[i]);
  out.seconds_read = read_time.seconds();
  Stopwatch finish_time;
  finish_bake(*b.low, settings, r);
  out.seconds_finish = finish_time.seconds();
  b.settings = std::move(settings);
  for (const auto& m : {b.low, b.high, b.cage})  // as bake_geometry orders them
    if (m) b.warnings.insert(b.warnings.end(), m->warnings.begin(), m->warnings.end());
  detail::add_geometry_bake_warnings(b, b.warnings);

  const json& o = first["outputs"];
  const OutputOptions opt = detail::tile_outputs_from_json(o, dir);
  Stopwatch write_time;
  out.written = write_outputs(b, opt, &b.warnings);
  out.seconds_write = write_time.seconds();
  const fs::path report = o["report"].get<std::string>();
  if (!report.empty()) {
    write_text_atomically(report, merged_report_json(out), "the report");
    out.written.push_back({report, "report"});
  }
  return out;
}

std::string merged_report_json(const MergedBake& merged) {
  json j = json::parse(merged.light ? report_json(*merged.light) : report_json(merged.bake));
  json per = json::array();
  size_t rays = 0;
  double seconds = 0;
  for (const TileReport& t : merged.tiles) {
    per.push_back({{"tile", t.tile.index}, {"rows", {t.rows.begin, t.rows.end}}, {"rays", t.rays}, {"seconds", t.seconds}});
    rays += t.rays, seconds += t.seconds;
  }
  j["tiles"] = {{"count", merged.tiles.size()}, {"rays", rays}, {"seconds", seconds}, {"per_tile", per}};
  return j.dump(2) + "\n";
}

namespace detail {

json texel_settings_json(const TexelSettings& s) {
  return {{"size", {s.width, s.height}}, {"supersample", s.supersample},   {"padding", s.padding},
          {"padding_mode", int(s.padding_mode)}, {"stitch_seams", s.stitch_seams}, {"uv_set", s.uv_set}};
}

void texel_settings_from_json(const json& j, TexelSettings& s) {
  s.width = j["size"][0], s.height = j["size"][1];
  s.supersample = j["supersample"];
  s.padding = j["padding"];
  s.padding_mode = PaddingMode(j["padding_mode"].get<int>());
  s.stitch_seams = j["stitch_seams"];
  s.uv_set = j["uv_set"];
}

std::string tile_hash(const std::string& bytes) { return text_hash(bytes); }
std::string tile_file_hash(const fs::path& file) { return file_hash(file); }
json tile_input_json(const fs::path& path) { return input_json(path); }
json tile_outputs_json(const OutputOptions& out) { return outputs_json(out); }
void write_tile_bytes(const fs::path& path, const std::string& bytes, const std::string& what) {
  write_bytes(path, bytes, what);
}
std::vector<TileManifest> read_tile_manifests(const fs::path& dir) { return read_manifests(dir); }
void check_tile_set(const std::vector<TileManifest>& tiles, const fs::path& dir) { check_tiles(tiles, dir); }
std::string read_tile_data(const TileManifest& tile) { return read_data(tile); }
std::vector<std::string> read_tile_data_parts(const TileManifest& tile, const std::vector<size_t>& sizes) {
  return read_data_parts(tile, sizes);
}

OutputOptions tile_outputs_from_json(const json& o, const fs::path& dir) {
  OutputOptions opt;
  opt.dir = dir;
  if (!o["format"].is_null()) opt.format = o["format"].get<std::string>();
  opt.gltf = o["gltf"].get<std::string>();
  opt.pack_orm = o["pack_orm"];
  return opt;
}

void check_input_unchanged(const json& input) {
  if (input.is_null()) return;
  const fs::path path = input["path"].get<std::string>();
  if (file_hash(path) != input["hash"])
    throw Error(path.string() + ": changed since the tiles were baked (content hash differs): bake them again");
}

}  // namespace detail

}  // namespace kiln
