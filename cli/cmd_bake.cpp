#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/mesh/error.h"
#include "kiln/pipeline/geometry_bake.h"
#include "kiln/pipeline/html_report.h"
#include "kiln/pipeline/light_bake.h"
#include "kiln/pipeline/tiles.h"
#include "parse.h"
#include "scene_args.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct BakeArgs {
  std::string low, maps, out, format, padding_mode = "flood", high_texture, filter = "bilinear";
  int size = 1024, supersample = 1, padding = kDefaultPadding, uv_set = 0, stitch_seams = 0;
  // Rays to a high mesh.
  std::string high, cage, normal_y = "+", height_range, report, out_gltf, high_normal_map = "on", html;
  bool pack_orm = false;  // --pack-orm: DIR/orm.png (occlusion, roughness, metallic)
  int channels = 3;       // --channels: of the tangent-space normal map (2: x, y; kiln/bake/bump.h)
  double extrusion = 0, max_distance = 0, front = 0.02, back = 0.02;
  bool relative = false;
  // Hemisphere sampling (and the light bake's samples).
  double ao_distance = 0, target_error = 0, target_rmse = 0, curvature_scale = 0;
  double ao_footprint = OcclusionSettings().footprint;
  std::string id_by = "object";
  // UDIM tiles and texture sets.
  bool udim = false;
  std::string split_by;
  int samples = 64, max_samples = 1024;
  bool error_map = false;
  std::vector<std::string> pairs;
  // Solid textures.
  std::string solid = "fbm", solid_colors, solid_axis = "0,0,1";
  SolidSettings solid_settings;
  SurfaceRdSettings rd_settings;  // reaction-diffusion: --rd-feed, --rd-kill, --rd-scale, --rd-seed
  CLI::Option *extrusion_opt = nullptr, *max_distance_opt = nullptr, *front_opt = nullptr, *back_opt = nullptr;
  CLI::Option* uv_set_opt = nullptr;
  // Lit scenes (irradiance, lightmap).
  SceneArgs scene;
  std::string tile;  // --tile I/N (kiln/pipeline/tiles.h)
};

// What geometry and light bakes share, from bake's own flags.
TexelSettings texel_settings(const BakeArgs& a, const GlobalOptions& global) {
  if (a.padding > a.size)
    throw UsageError{"--padding " + std::to_string(a.padding) + " is larger than --size " + std::to_string(a.size)};
  TexelSettings t;
  t.width = t.height = a.size;
  t.supersample = a.supersample;
  t.padding = a.padding;
  t.padding_mode = parse_padding_mode(a.padding_mode);
  t.stitch_seams = a.stitch_seams;
  t.uv_set = a.uv_set;
  t.threads = global.threads;
  t.progress = terminal_progress(global.quiet);
  return t;
}

OutputOptions output_options(const BakeArgs& a) {
  OutputOptions o;
  o.dir = a.out;
  if (!a.format.empty()) o.format = a.format;
  o.report = a.report;
  o.gltf = a.out_gltf;
  o.pack_orm = a.pack_orm;
  return o;
}

void print_written(const std::vector<WrittenFile>& files) {
  for (const WrittenFile& f : files)
    if (f.note.empty() || f.note == "report")
      std::printf("wrote %s\n", f.path.string().c_str());
    else
      std::printf("wrote %s (%s)\n", f.path.string().c_str(), f.note.c_str());
}

void print_light_summary(const LightBake& b) {
  const LightBakeResult& result = b.result;
  std::fputs(cli_message(plan_text(result.plan, *b.scene)).c_str(), stdout);
  for (const LightPassStats& p : result.passes) {
    std::printf("pass %-24s %12zu rays", p.name.c_str(), p.rays);
    if (p.shared_rays) std::printf(" (+%zu rays shared with %s, counted there)", p.shared_rays, p.shared_with.c_str());
    std::printf("\n");
  }
  if (result.leaks.rays)
    std::printf("leaks: %zu texels with points moved out of geometry, %zu discarded (%zu points moved, %zu discarded; %zu probe rays)\n",
                result.leaks.texels_moved, result.leaks.texels_discarded, result.leaks.points_moved,
                result.leaks.points_discarded, result.leaks.rays);
  for (const LightSeamStats& s : result.seams)
    std::printf("seams of %s: %zu edges, mean difference %.4g -> %.4g, max %.4g -> %.4g\n", s.map.c_str(),
                s.before.edges, s.before.mean, s.after.mean, s.before.max, s.after.max);
  std::printf("%zu rays in %.3f s, %.1f samples/texel (max %d), estimated RMS relative error %.4f, RMS/mean %.4f\n",
              result.rays, result.seconds, result.samples_mean, result.samples_max, result.rms_relative_error,
              result.normalized_rmse);
  if (result.denoise.ran)
    std::printf("denoised in %.3f s, error estimated from two halves of %d and %d samples: RMS/mean %.4f -> %.4f, "
                "RMS relative %.4f -> %.4f\n",
                result.denoise.seconds, result.denoise.samples[0], result.denoise.samples[1],
                result.denoise.normalized_rmse_before, result.denoise.normalized_rmse_after,
                result.denoise.rms_relative_error_before, result.denoise.rms_relative_error_after);
  if (!result.target_passes.empty()) {
    std::printf("passes to the target (samples/texel: RMS/mean from two halves):");
    for (const auto& [n, err] : result.target_passes) std::printf(" %.1f: %.4f", n, err);
    std::printf("\n");
  }
  if (!result.denoise.rounds.empty()) {
    std::printf("rounds to the target (samples: RMS/mean after):");
    for (const auto& [n, err] : result.denoise.rounds) std::printf(" %d: %.4f", n, err);
    std::printf("\n");
  }
  const BakePlan& p = result.plan;
  if (p.piloted && result.rays > 0 && result.seconds > 0)
    std::printf("estimated %zu rays (%+.0f %%), %.3f s (%+.0f %%) by a %dx%d pilot\n", p.estimated_rays,
                100 * (double(p.estimated_rays) / double(result.rays) - 1), p.estimated_seconds,
                100 * (p.estimated_seconds / result.seconds - 1), p.pilot_width, p.pilot_height);
}

// --html: its directory must exist (or be --out, created by the bake's outputs), checked before
// baking so that a long bake does not end in a failure to write.
void check_html_dir(const BakeArgs& args) {
  if (args.html.empty()) return;
  const std::filesystem::path dir = std::filesystem::path(args.html).parent_path();
  if (dir.empty() || std::filesystem::is_directory(dir) ||
      std::filesystem::absolute(dir).lexically_normal() == std::filesystem::absolute(args.out).lexically_normal())
    return;
  throw Error(args.html + ": cannot write the HTML report: " + dir.string() + " is not a directory");
}

// --html: the page of the bake, after every other output (it links them and embeds the glTF).
template <class Bake>
void write_html(const BakeArgs& args, const Bake& b, std::vector<WrittenFile>& written) {
  if (args.html.empty()) return;
  HtmlOptions ho;
  ho.path = args.html;
  ho.gltf = args.out_gltf;
  write_html_report(args.html, html_report(b, written, ho));
  written.push_back({args.html, "the HTML report"});
}

// --tile I/N, checked against the image height; a usage error naming the flag otherwise.
TileIndex tile_flag(const BakeArgs& args, int height) {
  try {
    const TileIndex tile = parse_tile(args.tile);
    tile_rows(tile, height);
    return tile;
  } catch (const Error& e) {
    throw UsageError{std::string("--tile ") + e.what()};
  }
}

// --tile I/N of a light bake: one band's texels, stored for `kiln merge` (kiln/pipeline/tiles.h).
int run_light_tile(const BakeArgs& args, LightBakeSettings settings, const OutputOptions& out,
                   const GlobalOptions& global) {
  const TileIndex tile = tile_flag(args, settings.height);
  if (!args.html.empty()) throw UsageError{"--tile: not with --html (write the page from an untiled bake)"};
  LightTile t = bake_light_tile(args.scene.scene, args.low, scene_options(args.scene), std::move(settings), out, tile);
  end_progress();
  for (const std::string& w : t.bake.warnings) warn(w);
  if (global.quiet) return 0;
  print_written(t.written);
  std::printf("tile %d of %d: %zu rays, %.3f s\n", tile.index, tile.count, t.report.rays, t.report.seconds);
  return 0;
}

// Irradiance and light maps of a lit scene (--scene, or the --low mesh alone under --env).
int run_light_bake(const BakeArgs& args, const std::vector<MapKind>& maps, const GlobalOptions& global) {
  if (args.udim || !args.split_by.empty())
    throw UsageError{std::string(args.udim ? "--udim" : "--split-by") +
                     ": only for geometry maps; a light bake (irradiance, lightmap) writes one atlas, or one image per "
                     "object with --per-object"};
  LightBakeSettings settings;
  static_cast<TexelSettings&>(settings) = texel_settings(args, global);
  settings.uv_set = args.uv_set_opt->count() ? args.uv_set : -1;
  settings.maps = maps;
  settings.samples = args.samples;
  settings.target_error = args.target_error;
  settings.target_rmse = args.target_rmse;
  settings.max_samples = args.max_samples;
  settings.min_samples = std::min(settings.min_samples, settings.max_samples);
  settings.error_map = args.error_map;
  apply_scene_flags(args.scene, settings);
  if (args.pack_orm) throw UsageError{"--pack-orm: only for geometry bakes with ao in --maps"};
  if (args.channels != 3) throw UsageError{"--channels: for the tangent-space normal map of geometry bakes"};
  const OutputOptions out = output_options(args);
  check_output_dir(out.dir);
  check_html_dir(args);

  if (!args.tile.empty() && settings.denoise)
    throw UsageError{"--denoise: not with --tile (the filter needs the whole image)"};
  if (!args.tile.empty() && settings.target_rmse > 0)
    throw UsageError{"--tile: takes --samples or --target-error, not --target-rmse (its allocation needs the whole map)"};
  if (settings.denoise && settings.target_error > 0)
    throw UsageError{"--denoise: takes --samples N or --target-rmse, not --target-error (its error comes from two halves of N)"};
  if (settings.denoise && settings.target_rmse <= 0 && settings.samples < 2) throw UsageError{"--denoise: needs --samples 2 or more"};
  if (settings.denoise && settings.target_rmse > 0 && settings.max_samples < 2)
    throw UsageError{"--denoise: needs --max-samples 2 or more (two halves)"};
  if (!args.tile.empty()) return run_light_tile(args, std::move(settings), out, global);
  LightBake b = bake_scene(load_scene_or_mesh(args.scene.scene, args.low, scene_options(args.scene)), settings);
  end_progress();
  for (const std::string& w : b.warnings) warn(w);
  std::vector<std::string> gltf_warnings;
  std::vector<WrittenFile> written = write_outputs(b, out, &gltf_warnings);
  for (const std::string& w : gltf_warnings) warn(w);
  write_html(args, b, written);
  if (global.quiet) return 0;
  std::printf("%s\n", cli_message(b.uvs.message).c_str());
  print_written(written);
  print_light_summary(b);
  return 0;
}

std::pair<double, double> parse_range(const std::string& text) {
  auto items = split_list(text);
  double v[2] = {0, 0};
  bool ok = items.size() == 2;
  for (int i = 0; ok && i < 2; ++i) {
    const char* b = items[i].data();
    const char* e = b + items[i].size();
    auto [ptr, ec] = std::from_chars(b, e, v[i]);
    ok = ec == std::errc() && ptr == e && std::isfinite(v[i]);
  }
  if (!ok || !(v[0] < v[1])) throw UsageError{"--height-range: expected LO,HI with LO < HI, got '" + text + "'"};
  return {v[0], v[1]};
}

RaySettings ray_settings(const BakeArgs& a) {
  bool extrusion = a.extrusion_opt->count() || a.max_distance_opt->count();
  bool front_back = a.front_opt->count() || a.back_opt->count();
  if (extrusion && front_back)
    throw UsageError{"--extrusion/--max-distance and --front/--back are two ways to bound rays: give one"};
  if (!a.cage.empty() && front_back) throw UsageError{"--cage bounds rays itself: --front/--back do not apply"};
  if (a.relative && (extrusion || !a.cage.empty())) throw UsageError{"--relative applies to --front/--back only"};
  RaySettings rs;
  rs.extrusion = a.extrusion;
  rs.max_distance = a.max_distance;
  rs.front = a.front;
  rs.back = a.back;
  rs.relative = a.relative || !front_back;  // the defaults are fractions of the high's diagonal
  rs.mode = !a.cage.empty() ? RayMode::Cage : extrusion ? RayMode::Extrusion : RayMode::FrontBack;
  return rs;
}

// The --maps list: known names, geometry and lighting maps not mixed.
std::vector<MapKind> parse_map_flag(const std::string& list) {
  std::vector<MapKind> maps;
  for (const std::string& m : split_list(list)) {
    auto k = find_map(m);
    if (!k) throw UsageError{"--maps: unknown map '" + m + "' (known: " + geometry_map_names() + ")"};
    maps.push_back(*k);
  }
  if (maps.empty()) throw UsageError{"--maps: no map named"};
  size_t lighting = std::count_if(maps.begin(), maps.end(), [](MapKind k) { return traits(k).lighting; });
  if (lighting && lighting < maps.size())
    throw UsageError{"--maps: bake lighting maps (irradiance, lightmap) and geometry maps in separate runs"};
  return maps;
}

SolidSettings solid_settings(const BakeArgs& a) {
  SolidSettings s = a.solid_settings;  // frequency, octaves, lacunarity, gain, seed
  s.pattern = parse_solid_pattern(a.solid);
  s.axis = parse_vec3(a.solid_axis, "--solid-axis");
  if (length(s.axis) == 0) throw UsageError{"--solid-axis: must not be the zero vector"};
  if (!a.solid_colors.empty()) {
    const size_t colon = a.solid_colors.find(':');
    if (colon == std::string::npos) throw UsageError{"--solid-colors: expected R,G,B:R,G,B, got '" + a.solid_colors + "'"};
    s.color_a = parse_vec3(a.solid_colors.substr(0, colon), "--solid-colors");
    s.color_b = parse_vec3(a.solid_colors.substr(colon + 1), "--solid-colors");
  }
  return s;
}

// --rd-*: the ranges of kiln/bake/reaction_diffusion.h, as usage errors naming the flag.
SurfaceRdSettings rd_settings(const BakeArgs& a) {
  const SurfaceRdSettings& s = a.rd_settings;
  auto number = [](double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%g", v);
    return std::string(text);
  };
  auto out_of = [&](const char* flag, double v, double hi) {
    return UsageError{std::string(flag) + ": must be within (0, " + number(hi) + "], got " + number(v)};
  };
  if (!(s.feed > 0 && s.feed <= kRdMaxFeed)) throw out_of("--rd-feed", s.feed, kRdMaxFeed);
  if (!(s.kill > 0 && s.kill <= kRdMaxKill)) throw out_of("--rd-kill", s.kill, kRdMaxKill);
  if (!(s.scale > 0) || !std::isfinite(s.scale))
    throw UsageError{"--rd-scale: must be a positive wavelength in world units, got " + number(s.scale)};
  return s;
}

// --channels 2: the tangent-space normal map only (its z >= 0 is rebuilt from x, y); glTF's
// normalTexture is RGB by the spec, so not with --out-gltf.
int normal_channels(const BakeArgs& args, const std::vector<MapKind>& maps) {
  if (args.channels == 3) return 3;
  const auto has = [&](MapKind k) { return std::find(maps.begin(), maps.end(), k) != maps.end(); };
  if (has(MapKind::NormalObject))
    throw UsageError{"--channels 2: tangent-space normal maps only; normal-object's z can be negative, so it keeps 3 channels"};
  if (!has(MapKind::Normal)) throw UsageError{"--channels 2: needs normal in --maps (the tangent-space normal map)"};
  if (!args.out_gltf.empty())
    throw UsageError{"--channels 2: not with --out-gltf (glTF's normalTexture is a 3-channel RGB image); bake the glTF's maps with 3 channels"};
  return 2;
}

BakeSettings geometry_settings(const BakeArgs& args, std::vector<MapKind> maps, const GlobalOptions& global) {
  if (args.high.empty()) {
    for (MapKind m : maps)
      if (traits(m).needs_high)
        throw UsageError{std::string("--maps ") + map_name(m) + ": needs --high (the mesh to trace rays to)"};
    if (!args.cage.empty()) throw UsageError{"--cage needs --high"};
    if (!args.pairs.empty()) throw UsageError{"--pair needs --high"};
  }
  BakeSettings settings;
  static_cast<TexelSettings&>(settings) = texel_settings(args, global);
  settings.maps = std::move(maps);
  settings.high_texture = args.high_texture;
  settings.texture_filter = args.filter == "nearest" ? Filter::Nearest : args.filter == "trilinear" ? Filter::Trilinear : Filter::Bilinear;
  settings.rays = ray_settings(args);
  settings.normal_y_down = args.normal_y == "-";
  settings.normal_channels = normal_channels(args, settings.maps);
  settings.high_normal_map = args.high_normal_map == "on";
  if (!args.height_range.empty()) settings.height_range = parse_range(args.height_range);
  settings.occlusion.distance = args.ao_distance;
  settings.occlusion.footprint = args.ao_footprint;
  settings.occlusion.samples = args.samples;
  settings.occlusion.target_error = args.target_error;
  settings.occlusion.target_rmse = args.target_rmse;
  settings.occlusion.max_samples = args.max_samples;
  settings.occlusion.min_samples = std::min(settings.occlusion.min_samples, args.max_samples);
  settings.occlusion.seed = args.scene.seed;
  settings.occlusion.denoise = args.scene.denoise;
  settings.error_map = args.error_map;
  settings.curvature_scale = args.curvature_scale;
  settings.id_source = parse_id_source(args.id_by);
  settings.solid = solid_settings(args);
  settings.reaction_diffusion = rd_settings(args);
  for (const std::string& p : args.pairs) {
    size_t eq = p.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == p.size())
      throw UsageError{"--pair: expected LOWNAME=HIGHNAME, got '" + p + "'"};
    settings.pairs.emplace_back(p.substr(0, eq), p.substr(eq + 1));
  }
  return settings;
}

// How the images are laid out: UDIM tiles, texture sets.
BakeLayout bake_layout(const BakeArgs& args) {
  BakeLayout layout;
  layout.udim = args.udim;
  if (!args.split_by.empty()) layout.split_by = *find_split_by(args.split_by);  // CLI11 checked the name
  if (!args.out_gltf.empty() && layout.udim)
    throw UsageError{"--out-gltf: glTF has no UDIM tiles; bake --udim without --out-gltf"};
  if (args.pack_orm && layout.split())
    throw UsageError{std::string("--pack-orm: not supported yet with ") + (layout.udim ? "--udim" : "--split-by")};
  return layout;
}

// The raster and ray totals, seams, and the per-map table (with a high mesh or rays; always
// when verbose) of one bake, or of one part of a split bake (`label`: "set wood, tile 1002").
void print_bake_summary(const BakeArgs& args, const GeometryBake& b, const std::string& label, size_t triangles,
                        const BakeResult& result, bool verbose) {
  const RasterStats& r = result.raster;
  if (!label.empty()) std::printf("%s (%zu triangles):\n", label.c_str(), triangles);
  std::printf("%dx%d, %d samples/texel: %zu covered texels, %zu triangles (%zu degenerate in UV, %zu wrapped), "
              "raster %.3f s, maps %.3f s\n",
              args.size, args.size, args.supersample, r.covered_texels, r.triangles, r.degenerate_uv, r.wrapped,
              result.seconds_raster, result.seconds_maps);
  if (b.high)
    std::printf("rays to %s: %zu primary rays, %zu of %zu covered samples missed (%zu texels), scene %.3f s, trace %.3f s\n",
                args.high.c_str(), result.primary_rays, result.missed_samples, result.covered_samples,
                result.missed_texels, result.seconds_scene, result.seconds_primary);
  for (const MapStats& m : result.stats)
    if (m.seams_before && m.seams_after)
      std::printf("seams of %s: %zu edges, mean difference %.4g -> %.4g, max %.4g -> %.4g\n", m.name.c_str(),
                  m.seams_before->edges, m.seams_before->mean, m.seams_after->mean, m.seams_before->max,
                  m.seams_after->max);
  const bool octaves = std::any_of(result.stats.begin(), result.stats.end(), [](const MapStats& m) { return m.octaves || m.reaction_diffusion; });
  if (!result.stats.empty() && (verbose || octaves || b.high || result.primary_rays || result.covered_samples))
    std::fputs(report_table(result).c_str(), stdout);
}

void print_geometry_summary(const BakeArgs& args, const GeometryBake& b, bool verbose) {
  if (b.parts.empty()) print_bake_summary(args, b, "", 0, b.result, verbose);
  for (const BakePart& p : b.parts) print_bake_summary(args, b, p.label(), p.triangles, p.result, verbose);
}

// --tile I/N: one band of the bake, stored raw for `kiln merge` (kiln/pipeline/tiles.h).
int run_tile_bake(const BakeArgs& args, BakeSettings settings, const BakeLayout& layout, const OutputOptions& out,
                  const GlobalOptions& global) {
  const TileIndex tile = tile_flag(args, settings.height);
  if (layout.split()) throw UsageError{std::string("--tile: not with ") + (layout.udim ? "--udim" : "--split-by")};
  if (!args.html.empty()) throw UsageError{"--tile: not with --html (write the page from an untiled bake)"};
  if (args.target_error > 0 || args.target_rmse > 0)
    throw UsageError{"--tile: takes a fixed --samples, not --target-error or --target-rmse (the adaptive pass needs the whole map)"};
  if (trilinear_transfer(settings))
    throw UsageError{"--tile: not with --filter trilinear (its MIP level reads the neighbouring texels, across the tile's edge)"};
  GeometryTile t = bake_geometry_tile(args.low, args.high, args.cage, std::move(settings), out, tile);
  end_progress();
  for (const std::string& w : t.bake.warnings) warn(w);
  if (global.quiet) return 0;
  print_written(t.written);
  std::printf("tile %d of %d: %zu rays, %.3f s\n", tile.index, tile.count, t.report.rays, t.report.seconds);
  return 0;
}

int run_bake(const BakeArgs& args, const GlobalOptions& global) {
  std::vector<MapKind> maps = parse_map_flag(args.maps);
  if (traits(maps[0]).lighting) return run_light_bake(args, maps, global);
  if (!args.scene.scene.empty()) throw UsageError{"--scene: only for the lighting maps irradiance and lightmap"};
  const bool occlusion = std::any_of(maps.begin(), maps.end(), [](MapKind k) { return k == MapKind::Ao || k == MapKind::BentNormal; });
  if (args.scene.denoise && !occlusion)
    throw UsageError{"--denoise: for ao (with bent-normal) and the lighting maps irradiance and lightmap"};
  if (args.scene.seed && !occlusion) throw UsageError{"--seed: for ao, bent-normal and the lighting maps"};
  if (args.scene.denoise && args.target_error > 0)
    throw UsageError{"--denoise: takes --samples N or --target-rmse, not --target-error (its error comes from two halves of N)"};
  if (args.scene.denoise && args.target_rmse <= 0 && args.samples < 2) throw UsageError{"--denoise: needs --samples 2 or more"};
  if (args.scene.denoise && args.target_rmse > 0 && args.max_samples < 2)
    throw UsageError{"--denoise: needs --max-samples 2 or more (two halves)"};
  if (args.scene.denoise && !args.tile.empty()) throw UsageError{"--denoise: not with --tile (the filter needs the whole image)"};
  if (args.low.empty()) throw UsageError{"--low: required for geometry maps"};
  if (args.pack_orm && std::find(maps.begin(), maps.end(), MapKind::Ao) == maps.end())
    throw UsageError{"--pack-orm: needs ao in --maps (the ORM image's R channel is the ambient occlusion)"};
  BakeSettings settings = geometry_settings(args, std::move(maps), global);
  const BakeLayout layout = bake_layout(args);
  const OutputOptions out = output_options(args);
  check_output_dir(out.dir);
  check_html_dir(args);

  if (!args.tile.empty()) return run_tile_bake(args, std::move(settings), layout, out, global);
  GeometryBake b = bake_geometry_files(args.low, args.high, args.cage, std::move(settings), layout);
  end_progress();
  for (const std::string& w : b.warnings) warn(w);
  std::vector<std::string> gltf_warnings;
  std::vector<WrittenFile> written = write_outputs(b, out, &gltf_warnings);
  for (const std::string& w : gltf_warnings) warn(w);
  write_html(args, b, written);
  if (global.quiet) return 0;
  print_written(written);
  print_geometry_summary(args, b, global.verbose);
  return 0;
}
}  // namespace

Command add_bake(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<BakeArgs>();
  auto* low = app.add_option("--low", args->low, "The mesh to bake into (needs UVs)");
  std::string known = geometry_map_names(",");
  known += "; lighting: irradiance,lightmap (with --scene, or --low and --env/--env-color)";
  app.add_option("--maps", args->maps, "Comma-separated maps: " + known)->required();
  app.add_option("--out", args->out, "Output directory; maps are written as <map>.<ext>")->required();
  app.add_option("--size", args->size, "Texture width and height in texels")->check(CLI::Range(1, 16384))->capture_default_str();
  app.add_option("--supersample", args->supersample, "Samples per texel (1 = texel center)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--padding", args->padding, "Texels of padding grown around charts (0 = none)")->check(CLI::Range(0, 16384))->capture_default_str();
  app.add_option("--padding-mode", args->padding_mode, "flood (nearest texel), jump (jump flooding, fast for large --padding) or push-pull (fills every empty texel smoothly)")->check(CLI::IsMember({"flood", "jump", "push-pull"}))->capture_default_str();
  app.add_option("--stitch-seams", args->stitch_seams, "Iterations of the pass that makes the two sides of UV seams agree (0 = off); the report gives the seam difference before and after")->check(CLI::Range(0, 1000))->capture_default_str();
  app.add_option("--format", args->format, "Override every map's file format")->check(CLI::IsMember({"png", "exr", "tif"}));
  args->uv_set_opt = app.add_option("--uv-set", args->uv_set, "UV set of the low mesh to bake into (lighting: default TEXCOORD_1 where present)")->check(CLI::Range(0, 7))->capture_default_str();

  app.add_option("--high", args->high, "High mesh to trace rays to (normal, height, miss; ao, position, normal-object, color then come from it)");
  app.add_option("--cage", args->cage, "Cage mesh with the low's topology: rays go from the cage toward the low");
  args->extrusion_opt = app.add_option("--extrusion", args->extrusion, "Rays start this far out along the low normal (Blender's cage extrusion)")->check(CLI::NonNegativeNumber);
  args->max_distance_opt = app.add_option("--max-distance", args->max_distance, "Rays travel at most this far (0 = unbounded)")->check(CLI::NonNegativeNumber);
  args->front_opt = app.add_option("--front", args->front, "Search this far outward from the low surface")->check(CLI::NonNegativeNumber)->capture_default_str();
  args->back_opt = app.add_option("--back", args->back, "Search this far inward from the low surface")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_flag("--relative", args->relative, "--front/--back are fractions of the high's bounding-box diagonal (the default when neither is given)");
  app.add_option("--normal-y", args->normal_y, "Green channel of the tangent-space normal map: + (OpenGL, glTF) or - (DirectX)")->check(CLI::IsMember({"+", "-"}))->capture_default_str();
  app.add_option("--channels", args->channels, "Channels of the tangent-space normal map: 3, or 2 (x, y; z = sqrt(1 - x^2 - y^2) rebuilt by the consumer): EXR keeps 2 channels, PNG/TIFF get RGB with B = 0")->check(CLI::IsMember({2, 3}))->capture_default_str();
  app.add_option("--high-normal-map", args->high_normal_map,
                 "normal, normal-object: composite the high's own normal maps (its materials' normalTexture) into its normals")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  app.add_option("--height-range", args->height_range, "LO,HI: the heights mapped to 0 and 1 (default: the baked min and max)");
  app.add_option("--ao-distance", args->ao_distance, "Length of AO and thickness rays (0 = unbounded for ao, the bbox diagonal for thickness)")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--ao-footprint", args->ao_footprint, "ao, bent-normal at --supersample 1: rays leave from points spread over this many texels, carried onto the surface hit, as Cycles bakes (0 = the texel centre's point)")->check(CLI::Range(0.0, 4.0))->capture_default_str();
  app.add_option("--samples", args->samples, "Hemisphere rays per texel (ao, bent-normal, thickness)")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  auto* target_error = app.add_option("--target-error", args->target_error, "Adaptive AO: each texel stops once its standard error is below this")->check(CLI::NonNegativeNumber);
  app.add_option("--target-rmse", args->target_rmse,
                 "Adaptive: the map's estimated RMS error below this (ao, bent-normal: absolute; irradiance, lightmap: over the map's mean), with samples where they lower it most; with --denoise, the denoised map's, in rounds")
      ->check(CLI::NonNegativeNumber)
      ->excludes(target_error);
  app.add_option("--max-samples", args->max_samples, "Adaptive: most rays (samples) per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_flag("--error-map", args->error_map, "Also write ao-error: the per-texel standard error of ao");
  app.add_option("--curvature-scale", args->curvature_scale,
                 "curvature: stored 0.5 + H * S for mean curvature H (1/length); 0 = the 99th percentile of |H| maps to 0 and 1")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--id-by", args->id_by, "id: one colour per object or per material")
      ->check(CLI::IsMember({"object", "material"}))->capture_default_str();
  app.add_option("--high-texture", args->high_texture, "texture map: the high's texture to re-lay onto the low (default: the high's baseColor texture)");
  app.add_option("--filter", args->filter, "texture map: how the high's texture is sampled")->check(CLI::IsMember({"nearest", "bilinear", "trilinear"}))->capture_default_str();
  app.add_option("--solid", args->solid, "solid: the 3D texture evaluated at each surface point (Perlin's improved noise)")
      ->check(CLI::IsMember({"noise", "fbm", "turbulence", "marble", "wood", "cells"}))->capture_default_str();
  app.add_option("--solid-frequency", args->solid_settings.frequency, "solid: cycles per world unit")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--solid-octaves", args->solid_settings.octaves, "solid: octaves of fbm, turbulence, marble and wood")
      ->check(CLI::Range(1, 32))->capture_default_str();
  app.add_option("--solid-lacunarity", args->solid_settings.lacunarity, "solid: frequency ratio of successive octaves")
      ->check(CLI::Range(1.0, 16.0))->capture_default_str();
  app.add_option("--solid-gain", args->solid_settings.gain, "solid: amplitude ratio of successive octaves")
      ->check(CLI::Range(0.0, 1.0))->capture_default_str();
  app.add_option("--solid-seed", args->solid_settings.seed, "solid: another seed, another texture")->capture_default_str();
  app.add_option("--solid-colors", args->solid_colors, "solid: R,G,B:R,G,B, the linear colours at the two ends of the ramp (default near black to near white)");
  app.add_option("--solid-axis", args->solid_axis, "solid: x,y,z, the axis of marble veins and wood rings")->capture_default_str();
  app.add_option("--rd-feed", args->rd_settings.feed, "reaction-diffusion: Gray-Scott feed rate F, within (0, 0.1]")->capture_default_str();
  app.add_option("--rd-kill", args->rd_settings.kill, "reaction-diffusion: Gray-Scott kill rate K, within (0, 0.1]")->capture_default_str();
  app.add_option("--rd-scale", args->rd_settings.scale,
                 "reaction-diffusion: the pattern's wavelength in world units (1 / its power-weighted mean spatial frequency)")
      ->capture_default_str();
  app.add_option("--rd-seed", args->rd_settings.seed, "reaction-diffusion: another seed, another pattern")->capture_default_str();
  app.add_option("--pair", args->pairs, "LOWNAME=HIGHNAME: this low object bakes from that high object (repeatable; default: x_low from x_high)");
  app.add_flag("--udim", args->udim,
               "Bake every occupied UDIM tile of the UV set (1001 + u + 10 v) into <map>.<tile>.<ext>, each padded on its own; "
               "a triangle across a tile border is refused");
  app.add_option("--split-by", args->split_by,
                 "material: one set of maps per material (texture sets), <material>/<map>.<ext>, each from that "
                 "material's triangles; triangles without one go to the set 'default'")
      ->check(CLI::IsMember({"material"}));
  app.add_option("--report", args->report, "Write a JSON report: per map samples, rays, seconds, rays/s, error, misses");
  app.add_option("--html", args->html,
                 "Write a self-contained HTML report (opens offline): the maps with coverage, miss, error and chart "
                 "overlays, the report's table, the light bake's plan, the error against samples, the asset in 3D");
  app.add_option("--out-gltf", args->out_gltf,
                 "Write a glTF asset (.glb, or .gltf with its images beside): the low mesh with its own materials and the "
                 "maps attached (normal with its tangents, ao, base-color/texture/color, emissive, orm); light bakes: the "
                 "receivers with the light map as MOZ_lightmap");
  app.add_flag("--pack-orm", args->pack_orm,
               "Also write orm.png: R ao, G roughness, B metallic (the baked roughness/metallic maps, else the low's "
               "material); the glTF's occlusion and metallicRoughness texture. Needs ao in --maps");
  app.add_option("--tile", args->tile,
                 "I/N: bake only tile I (0 .. N-1) of N, a band of rows, into DIR/tiles/ for `kiln merge DIR`");
  add_scene_flags(app, args->scene, false);
  low->excludes(app.get_option("--scene"));
  app.get_option("--scene")->excludes(low);
  return [args, &global, low] {
    if (!low->count() && args->scene.scene.empty()) throw UsageError{"--low or --scene is required"};
    return run_bake(*args, global);
  };
}

}  // namespace kiln::cli
