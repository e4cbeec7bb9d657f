#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"
#include "kiln/bake/bake.h"
#include "kiln/bake/lighting.h"
#include "kiln/bake/plan.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "load.h"
#include "parse.h"
#include "scene_args.h"
#include "terminal.h"

namespace kiln::cli {

namespace {
struct BakeArgs {
  std::string low, maps, out, format, padding_mode = "flood", high_texture, filter = "bilinear";
  int size = 1024, supersample = 1, padding = kDefaultPadding, uv_set = 0, stitch_seams = 0;
  // Rays to a high mesh.
  std::string high, cage, normal_y = "+", height_range, report, out_gltf;
  double extrusion = 0, max_distance = 0, front = 0.02, back = 0.02;
  bool relative = false;
  // Hemisphere sampling.
  double ao_distance = 0, target_error = 0, target_rmse = 0, curvature_scale = 0;
  std::string id_by = "object";
  int samples = 64, max_samples = 1024;
  bool error_map = false;
  std::vector<std::string> pairs;
  CLI::Option *extrusion_opt = nullptr, *max_distance_opt = nullptr, *front_opt = nullptr, *back_opt = nullptr;
  CLI::Option* uv_set_opt = nullptr;
  // Lit scenes (irradiance, lightmap).
  SceneArgs scene;
};

bool is_lighting_map(const std::string& m) { return m == "irradiance" || m == "lightmap"; }

std::filesystem::path prepare_out_dir(const std::string& dir) {
  std::filesystem::path out = dir;
  if (std::filesystem::exists(out) && !std::filesystem::is_directory(out))
    throw Error(out.string() + ": exists and is not a directory");
  return out;
}

void create_out_dir(const std::filesystem::path& out) {
  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create directory: " + ec.message());
}

// Irradiance and light maps of a lit scene (--scene, or the --low mesh alone under --env).
int run_light_bake(const BakeArgs& args, const GlobalOptions& global) {
  SceneArgs a = args.scene;  // the shape of the bake comes from bake's own flags
  a.maps = args.maps;
  a.size = args.size;
  a.supersample = args.supersample;
  a.padding = args.padding;
  a.uv_set = args.uv_set_opt->count() ? args.uv_set : -1;
  a.samples = args.samples;
  if (args.target_rmse > 0) throw UsageError{"--target-rmse applies to ao and bent-normal; lit maps take --target-error"};
  a.target_error = args.target_error;
  a.max_samples = args.max_samples;
  a.error_map = args.error_map;
  LightBakeSettings settings = light_settings(a);
  settings.stitch_seams = args.stitch_seams;
  settings.progress = terminal_progress(global.quiet);
  std::filesystem::path out = prepare_out_dir(args.out);

  Scene scene = load_scene_from(a, args.low);
  for (const std::string& w : scene.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());
  LightmapUvs uvs = choose_lightmap_uvs(scene, a);
  settings.uv_set = uvs.uv_set;
  std::printf("%s\n", uvs.message.c_str());
  LightBakeResult result = bake_lighting(scene, settings);
  end_progress();
  for (const std::string& w : result.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());

  create_out_dir(out);
  std::optional<std::string> format;
  if (!args.format.empty()) format = args.format;
  for (const BakedMap& map : result.maps) std::printf("wrote %s\n", write_map(map, out, format).string().c_str());
  if (uvs.generated) {
    // The maps are only usable with the UVs they were baked into.
    std::filesystem::path mesh = out / "lightmap-uvs.glb";
    save_mesh(lightmap_uv_model(scene, result.plan.receivers), mesh);
    std::printf("wrote %s (the receivers with the generated TEXCOORD_1)\n", mesh.string().c_str());
  }
  std::fputs(plan_text(result.plan, scene).c_str(), stdout);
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
  std::printf("%zu rays in %.3f s, %.1f samples/texel (max %d), estimated RMS relative error %.4f\n", result.rays,
              result.seconds, result.samples_mean, result.samples_max, result.rms_relative_error);
  if (!args.report.empty()) {
    write_light_report(result, scene, args.report);
    std::printf("wrote %s\n", args.report.c_str());
  }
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

int run_bake(const BakeArgs& args, const GlobalOptions& global) {
  BakeSettings settings;
  settings.maps = split_list(args.maps);
  if (settings.maps.empty()) throw UsageError{"--maps: no map named"};
  size_t lighting = std::count_if(settings.maps.begin(), settings.maps.end(), is_lighting_map);
  if (lighting && lighting < settings.maps.size())
    throw UsageError{"--maps: bake lighting maps (irradiance, lightmap) and geometry maps in separate runs"};
  if (lighting) return run_light_bake(args, global);
  if (!args.scene.scene.empty()) throw UsageError{"--scene: only for the lighting maps irradiance and lightmap"};
  if (args.low.empty()) throw UsageError{"--low: required for geometry maps"};
  for (const std::string& m : settings.maps)
    if (!is_known_map(m)) {
      std::string known;
      for (const auto& k : known_maps()) known += (known.empty() ? "" : ", ") + k;
      throw UsageError{"--maps: unknown map '" + m + "' (known: " + known + ")"};
    }
  if (args.padding > args.size) throw UsageError{"--padding " + std::to_string(args.padding) + " is larger than --size " + std::to_string(args.size)};
  if (args.high.empty()) {
    for (const std::string& m : settings.maps)
      if (m == "normal" || m == "height" || m == "miss" || m == "texture")
        throw UsageError{"--maps " + m + ": needs --high (the mesh to trace rays to)"};
    if (!args.cage.empty()) throw UsageError{"--cage needs --high"};
  }
  settings.width = settings.height = args.size;
  settings.supersample = args.supersample;
  settings.padding = args.padding;
  settings.padding_mode = parse_padding_mode(args.padding_mode);
  settings.high_texture = args.high_texture;
  settings.stitch_seams = args.stitch_seams;
  settings.texture_filter = args.filter == "nearest" ? Filter::Nearest : args.filter == "trilinear" ? Filter::Trilinear : Filter::Bilinear;
  settings.uv_set = args.uv_set;
  settings.rays = ray_settings(args);
  settings.normal_y_down = args.normal_y == "-";
  if (!args.height_range.empty()) settings.height_range = parse_range(args.height_range);
  settings.occlusion.distance = args.ao_distance;
  settings.occlusion.samples = args.samples;
  settings.occlusion.target_error = args.target_error;
  settings.occlusion.target_rmse = args.target_rmse;
  settings.occlusion.max_samples = args.max_samples;
  settings.occlusion.min_samples = std::min(settings.occlusion.min_samples, args.max_samples);
  settings.error_map = args.error_map;
  settings.curvature_scale = args.curvature_scale;
  settings.id_source = parse_id_source(args.id_by);
  for (const std::string& p : args.pairs) {
    size_t eq = p.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == p.size())
      throw UsageError{"--pair: expected LOWNAME=HIGHNAME, got '" + p + "'"};
    settings.pairs.emplace_back(p.substr(0, eq), p.substr(eq + 1));
  }
  if (!settings.pairs.empty() && args.high.empty()) throw UsageError{"--pair needs --high"};
  settings.progress = terminal_progress(global.quiet);

  std::filesystem::path out = prepare_out_dir(args.out);

  Model low = load_mesh_reporting(args.low);
  Model high, cage;
  if (!args.high.empty()) {
    high = load_mesh_reporting(args.high);
    settings.high = &high;
  }
  if (!args.cage.empty()) {
    cage = load_mesh_reporting(args.cage);
    settings.cage = &cage;
  }
  BakeResult result = bake(low, settings);
  end_progress();
  for (const auto& w : result.warnings) std::fprintf(stderr, "kiln: warning: %s\n", w.c_str());
  if (result.objects_without_uvs)
    std::fprintf(stderr, "kiln: warning: %s: %zu objects have no UV set %d and were not baked\n", args.low.c_str(),
                 result.objects_without_uvs, args.uv_set);

  create_out_dir(out);
  std::optional<std::string> format;
  if (!args.format.empty()) format = args.format;
  GltfTextures textures;
  for (const BakedMap& map : result.maps) {
    for (const auto& w : map.warnings) std::fprintf(stderr, "kiln: warning: %s: %s\n", args.low.c_str(), w.c_str());
    auto path = write_map(map, out, format);
    std::printf("wrote %s\n", path.string().c_str());
    bool image_ok = path.extension() == ".png";  // what glTF viewers read
    if (!image_ok) continue;
    if (map.name == "normal") textures.normal = path;
    if (map.name == "ao") textures.occlusion = path;
    if (map.name == "color") textures.base_color = path;
  }
  const RasterStats& r = result.raster;
  std::printf("%dx%d, %d samples/texel: %zu covered texels, %zu triangles (%zu degenerate in UV, %zu wrapped), "
              "raster %.3f s, maps %.3f s\n",
              args.size, args.size, args.supersample, r.covered_texels, r.triangles, r.degenerate_uv, r.wrapped,
              result.seconds_raster, result.seconds_maps);
  if (settings.high)
    std::printf("rays to %s: %zu primary rays, %zu of %zu covered samples missed (%zu texels), scene %.3f s, trace %.3f s\n",
                args.high.c_str(), result.primary_rays, result.missed_samples, result.covered_samples,
                result.missed_texels, result.seconds_scene, result.seconds_primary);
  for (const MapStats& m : result.stats)
    if (m.seams_before && m.seams_after)
      std::printf("seams of %s: %zu edges, mean difference %.4g -> %.4g, max %.4g -> %.4g\n", m.name.c_str(),
                  m.seams_before->edges, m.seams_before->mean, m.seams_after->mean, m.seams_before->max,
                  m.seams_after->max);
  if (!result.stats.empty() && (settings.high || result.primary_rays || result.covered_samples))
    std::fputs(report_table(result).c_str(), stdout);
  if (r.overlapping_samples)
    std::fprintf(stderr, "kiln: warning: %s: overlapping UVs: %zu samples claimed by more than one triangle\n",
                 args.low.c_str(), r.overlapping_samples);
  if (result.missed_texels)
    std::fprintf(stderr, "kiln: warning: %s: %zu covered texels found no high surface (filled by padding)\n",
                 args.low.c_str(), result.missed_texels);
  if (!args.report.empty()) {
    write_report(result, settings, args.report);
    std::printf("wrote %s\n", args.report.c_str());
  }
  if (!args.out_gltf.empty()) {
    if (settings.normal_y_down && !textures.normal.empty())
      std::fprintf(stderr, "kiln: warning: %s: the normal map has DirectX green (--normal-y -); glTF expects OpenGL\n",
                   args.out_gltf.c_str());
    // The maps attach to every material; a low without any gets one, on every triangle.
    if (low.materials.empty()) {
      Material baked;
      baked.name = "baked";
      low.materials.push_back(baked);
      for (Object& o : low.objects) o.materials.assign(o.triangles.size(), 0);
    }
    save_gltf(low, args.out_gltf, textures);
    std::printf("wrote %s\n", args.out_gltf.c_str());
  }
  return 0;
}
}  // namespace

Command add_bake(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<BakeArgs>();
  auto* low = app.add_option("--low", args->low, "The mesh to bake into (needs UVs)");
  std::string known;
  for (const auto& k : known_maps()) known += (known.empty() ? "" : ",") + k;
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
  app.add_option("--height-range", args->height_range, "LO,HI: the heights mapped to 0 and 1 (default: the baked min and max)");
  app.add_option("--ao-distance", args->ao_distance, "Length of AO and thickness rays (0 = unbounded for ao, the bbox diagonal for thickness)")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--samples", args->samples, "Hemisphere rays per texel (ao, bent-normal, thickness)")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  auto* target_error = app.add_option("--target-error", args->target_error, "Adaptive AO: each texel stops once its standard error is below this")->check(CLI::NonNegativeNumber);
  app.add_option("--target-rmse", args->target_rmse,
                 "Adaptive AO: the map's RMS standard error below this, with rays where they lower it most")
      ->check(CLI::NonNegativeNumber)
      ->excludes(target_error);
  app.add_option("--max-samples", args->max_samples, "Adaptive AO: most rays per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_flag("--error-map", args->error_map, "Also write ao-error: the per-texel standard error of ao");
  app.add_option("--curvature-scale", args->curvature_scale,
                 "curvature: stored 0.5 + H * S for mean curvature H (1/length); 0 = the 99th percentile of |H| maps to 0 and 1")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--id-by", args->id_by, "id: one colour per object or per material")
      ->check(CLI::IsMember({"object", "material"}))->capture_default_str();
  app.add_option("--high-texture", args->high_texture, "texture map: the high's texture to re-lay onto the low (default: the high's baseColor texture)");
  app.add_option("--filter", args->filter, "texture map: how the high's texture is sampled")->check(CLI::IsMember({"nearest", "bilinear", "trilinear"}))->capture_default_str();
  app.add_option("--pair", args->pairs, "LOWNAME=HIGHNAME: this low object bakes from that high object (repeatable; default: x_low from x_high)");
  app.add_option("--report", args->report, "Write a JSON report: per map samples, rays, seconds, rays/s, error, misses");
  app.add_option("--out-gltf", args->out_gltf, "Write the low mesh with the maps attached (normal, ao, color) as .glb/.gltf");
  add_scene_flags(app, args->scene, false);
  low->excludes(app.get_option("--scene"));
  app.get_option("--scene")->excludes(low);
  return [args, &global, low] {
    if (!low->count() && args->scene.scene.empty()) throw UsageError{"--low or --scene is required"};
    return run_bake(*args, global);
  };
}

}  // namespace kiln::cli
