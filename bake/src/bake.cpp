// The bake run: one G-buffer of the low mesh, one Embree scene (of the high, or of the low for
// self-occlusion), one set of primary rays shared by every map read off the high.
#include "kiln/bake/bake.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>

#include "embree_scene.h"
#include "kiln/mesh/error.h"
#include "kiln/raster/mip.h"
#include "kiln/raster/transfer.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "name_match.h"
#include "primary_rays.h"
#include "ray_maps.h"

namespace kiln {

namespace {
double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Texels with at least one covered sample hold a value; padding grows from them.
std::vector<uint8_t> covered_mask(const GBuffer& g) {
  std::vector<uint8_t> mask(size_t(g.width) * g.height, 0);
  tbb::parallel_for(0, g.height, [&](int y) {
    for (int x = 0; x < g.width; ++x)
      for (int s = 0; s < g.samples_per_texel; ++s)
        if (g.sample(x, y, s).covered()) {
          mask[size_t(y) * g.width + x] = 1;
          break;
        }
  });
  return mask;
}

bool needs_high(const std::string& m) { return m == "normal" || m == "height" || m == "miss" || m == "texture"; }
bool is_occlusion_map(const std::string& m) { return m == "ao" || m == "bent-normal" || m == "thickness"; }

std::string name_of(const Model& m, const char* fallback) {
  return m.source.empty() ? std::string(fallback) : m.source.string();
}

void check_cage(const Model& low, const Model& cage) {
  const std::string what = name_of(cage, "cage");
  if (cage.objects.size() != low.objects.size())
    throw Error(what + ": cage has " + std::to_string(cage.objects.size()) + " objects, the low mesh " +
                std::to_string(low.objects.size()) + " (a cage needs the low's topology)");
  for (size_t o = 0; o < low.objects.size(); ++o) {
    const Object &a = low.objects[o], &b = cage.objects[o];
    if (a.positions.size() != b.positions.size() || a.triangles != b.triangles)
      throw Error(what + ": object " + std::to_string(o) + " ('" + b.name + "'): " +
                  std::to_string(b.positions.size()) + " vertices and " + std::to_string(b.triangles.size()) +
                  " triangles, the low has " + std::to_string(a.positions.size()) + " and " +
                  std::to_string(a.triangles.size()) + " or they are connected differently (a cage needs the low's topology)");
  }
}

// The low with a tangent frame on every object that has the UV set: the file's tangents when it
// has them (glTF TANGENT), else MikkTSpace.
Model with_tangents(const Model& low, int uv_set) {
  Model m = low;
  for (Object& o : m.objects) {
    if (!o.has_uvs(uv_set)) continue;
    if (o.normals.empty()) compute_vertex_normals(o);
    if (o.tangents.empty() || uv_set != 0) compute_tangents(o, uv_set);
  }
  return m;
}

}  // namespace

const std::vector<std::string>& known_maps() {
  static const std::vector<std::string> names{"position", "normal-object", "coverage",  "color",
                                              "normal",   "height",        "ao",        "bent-normal",
                                              "thickness", "miss",         "texture",   "curvature",
                                              "id"};
  return names;
}

bool is_known_map(const std::string& name) {
  const auto& k = known_maps();
  return std::find(k.begin(), k.end(), name) != k.end();
}

namespace {
// texture: the high's texture sampled at each sample's hit (raster/transfer.h), padded from the
// texels whose rays hit. The image is --high-texture, else the high's first baseColor texture.
detail::RayMap transfer_high_texture(const GBuffer& g, const detail::PrimaryTrace& trace, const Model& high,
                                     const BakeSettings& settings) {
  std::filesystem::path file = settings.high_texture;
  if (file.empty()) {
    for (const Material& m : high.materials)
      if (!m.base_color_texture.empty()) {
        file = m.base_color_texture;
        break;
      }
    if (file.empty()) throw Error(name_of(high, "high mesh") + ": no baseColor texture to transfer (give --high-texture)");
    if (file.string().rfind("embedded:", 0) == 0)
      throw Error(name_of(high, "high mesh") + ": its baseColor texture is embedded in the file; give --high-texture");
    if (file.is_relative()) file = high.source.parent_path() / file;
  }
  Image texture = read_image(file);
  std::vector<Image> levels =
      settings.texture_filter == Filter::Trilinear ? build_mip_chain(texture) : std::vector<Image>{texture};
  const std::vector<SurfaceHit> hits = trace.hits.as_samples();
  SampleOptions options;
  options.filter = settings.texture_filter;
  TransferResult r = transfer_texture(g, hits, high, 0, levels, options);
  detail::RayMap rm;
  rm.map = {"texture", std::move(r.image), PixelType::UInt8, ".png", true, {}};
  if (rm.map.image.color_space == ColorSpace::Linear) rm.map.type = PixelType::UInt16;
  rm.filled = std::move(r.filled);
  rm.stats.misses = r.missed_samples;
  return rm;
}
}  // namespace

BakeResult bake(const Model& low, const BakeSettings& settings) {
  for (const std::string& m : settings.maps) {
    if (!is_known_map(m)) throw Error("unknown map '" + m + "'");
    if (needs_high(m) && !settings.high) throw Error("map '" + m + "' needs a high mesh to trace rays to (--high)");
  }
  if (settings.rays.mode == RayMode::Cage) {
    if (!settings.cage) throw Error("cage ray mode without a cage mesh");
    check_cage(low, *settings.cage);
  }
  if (settings.occlusion.samples < 1 || settings.occlusion.max_samples < 1)
    throw Error("occlusion samples must be at least 1");
  for (double e : {settings.occlusion.target_error, settings.occlusion.target_rmse})
    if (!std::isfinite(e) || e < 0) throw Error("occlusion target error must be finite and >= 0");
  if (settings.occlusion.target_error > 0 && settings.occlusion.target_rmse > 0)
    throw Error("occlusion takes a per-texel target error or a map RMS target, not both");
  BakeResult result;
  for (const Object& o : low.objects)
    if (!o.has_uvs(settings.uv_set)) ++result.objects_without_uvs;
  if (result.objects_without_uvs == low.objects.size())
    throw Error(name_of(low, "low mesh") + ": no UV set " + std::to_string(settings.uv_set) +
                " to bake into (give the mesh UVs first, e.g. kiln param --method spherical)");

  auto t0 = std::chrono::steady_clock::now();
  RasterOptions ro;
  ro.width = settings.width;
  ro.height = settings.height;
  ro.supersample = settings.supersample;
  ro.uv_set = settings.uv_set;
  GBuffer g = rasterize(low, ro, settings.progress);
  result.raster = g.stats;
  result.seconds_raster = seconds_since(t0);

  // The scene and the primary rays, when any map needs them.
  const bool high = settings.high != nullptr;
  bool any_rays = false;
  for (const std::string& m : settings.maps)
    any_rays = any_rays || needs_high(m) || is_occlusion_map(m) ||
               (high && (m == "position" || m == "normal-object" || m == "color" || m == "curvature" || m == "id"));
  std::unique_ptr<detail::EmbreeScene> scene;
  detail::PrimaryTrace trace;
  const Model& surface = high ? *settings.high : low;
  if (any_rays) {
    t0 = std::chrono::steady_clock::now();
    if (settings.progress) settings.progress("build ray scene", 0.0);
    detail::ObjectMatch match;
    if (high) {
      match = detail::match_objects(low, *settings.high, settings.pairs);
      result.warnings.insert(result.warnings.end(), match.warnings.begin(), match.warnings.end());
      result.matched_pairs = match.matched_pairs;
    }
    // AO and bent normals trace most of a bake's rays, all of them occlusion queries.
    const bool hemisphere = std::any_of(settings.maps.begin(), settings.maps.end(),
                                        [](const std::string& m) { return m == "ao" || m == "bent-normal"; });
    scene = std::make_unique<detail::EmbreeScene>(surface, name_of(surface, high ? "high mesh" : "low mesh"),
                                                  match.matched_pairs ? match.high_mask : std::vector<unsigned>{},
                                                  hemisphere);
    result.seconds_scene = seconds_since(t0);
    if (high) {
      RaySettings rs = settings.rays;
      if (rs.mode == RayMode::FrontBack && rs.relative) {
        double d = scene->bounds().diagonal();
        rs.front *= d, rs.back *= d;
      }
      if (settings.progress) settings.progress("trace rays", 0.0);
      const bool heights = std::find(settings.maps.begin(), settings.maps.end(), "height") != settings.maps.end();
      trace = detail::trace_primary(low, g, *scene, rs, settings.cage,
                                    match.matched_pairs ? match.low_mask : std::vector<unsigned>{}, heights);
    } else {
      trace = detail::self_trace(g);
    }
    result.primary_rays = trace.rays;
    result.covered_samples = trace.covered_samples;
    result.missed_samples = trace.missed_samples;
    result.seconds_primary = trace.seconds;
    std::vector<size_t> row_missed(g.height, 0);
    const int spp = g.samples_per_texel;
    tbb::parallel_for(0, g.height, [&](int y) {
      const size_t row = size_t(y) * g.width * spp;
      size_t slot = trace.hits.slot_from(row);
      for (int x = 0; x < g.width; ++x) {
        bool covered = false, hit = false;
        for (size_t i = row + size_t(x) * spp; i < row + size_t(x + 1) * spp; ++i)
          if (trace.hits.is_covered(i)) covered = true, hit = trace.hits.hit_at(slot++).hit() || hit;
        if (covered && !hit) ++row_missed[y];
      }
    });
    for (size_t m : row_missed) result.missed_texels += m;
  }

  t0 = std::chrono::steady_clock::now();
  std::vector<uint8_t> mask;  // covered texels, for the maps that do not report their own
  auto covered = [&]() -> const std::vector<uint8_t>& {
    if (mask.empty()) mask = covered_mask(g);
    return mask;
  };
  std::unique_ptr<Model> low_tangents;
  std::unique_ptr<detail::OcclusionMaps> occlusion;
  std::unique_ptr<std::vector<SeamEdge>> seams;  // found once, for every map that stitches
  // curvature, id: where each sample lands on the surface (the high's hit, or the low's sample).
  std::unique_ptr<std::vector<TexelSample>> surface_hits;
  auto hits_on_surface = [&]() -> const std::vector<TexelSample>& {
    if (!high) return g.samples;
    if (!surface_hits) surface_hits = std::make_unique<std::vector<TexelSample>>(trace.hits.as_samples());
    return *surface_hits;
  };
  for (size_t i = 0; i < settings.maps.size(); ++i) {
    const std::string& name = settings.maps[i];
    if (settings.progress) settings.progress("bake " + name, double(i) / settings.maps.size());
    auto tm = std::chrono::steady_clock::now();
    detail::RayMap rm;
    bool ray_map = true;
    if (name == "normal") {
      if (!low_tangents) low_tangents = std::make_unique<Model>(with_tangents(low, settings.uv_set));
      rm = detail::bake_tangent_normal(*low_tangents, g, trace, *settings.high, *scene, settings.normal_y_down);
    } else if (name == "height") {
      rm = detail::bake_height(g, trace, settings.height_range);
    } else if (name == "ao" || name == "bent-normal") {
      if (!occlusion)
        occlusion = std::make_unique<detail::OcclusionMaps>(
            detail::bake_occlusion(surface, *scene, low, g, trace, settings.occlusion));
      rm = name == "ao" ? occlusion->ao : occlusion->bent;
    } else if (name == "thickness") {
      rm = detail::bake_thickness(surface, *scene, g, trace, settings.occlusion);
    } else if (name == "miss") {
      rm.map = detail::bake_miss(g, trace);
      rm.stats.misses = result.missed_texels;
      ray_map = false;
    } else if (name == "texture") {
      rm = transfer_high_texture(g, trace, *settings.high, settings);
    } else if (name == "curvature" || name == "id") {
      SurfaceMap sm;
      if (name == "curvature") {
        CurvatureMap cm = bake_curvature(surface, g, hits_on_surface(), settings.curvature_scale);
        rm.stats.range = std::pair{-0.5 / cm.scale, 0.5 / cm.scale};
        sm = std::move(cm);
      } else {
        sm = bake_id(surface, g, hits_on_surface(), settings.id_source);
      }
      rm.map = std::move(sm.map);
      rm.map.warnings.insert(rm.map.warnings.end(), sm.warnings.begin(), sm.warnings.end());
      rm.filled = std::move(sm.filled);
      rm.stats.misses = sm.misses;
      size_t texels = std::count(covered().begin(), covered().end(), uint8_t(1));
      rm.stats.rays = high ? trace.rays : 0;  // the primary rays it reads
      rm.stats.samples_mean = texels ? double(rm.stats.rays) / texels : 0;
      rm.stats.samples_max =
          high && trace.covered_samples ? g.samples_per_texel * (trace.rays > trace.covered_samples ? 2 : 1) : 0;
      rm.stats.seconds = (high ? trace.seconds : 0) + seconds_since(tm);
    } else if (high && name == "normal-object") {
      rm = detail::bake_high_normal_object(low, g, trace, *settings.high, *scene);
    } else if (high && name == "position") {
      rm = detail::bake_high_position(g, trace, *scene);
    } else if (high && name == "color") {
      rm = detail::bake_high_color(g, trace, *settings.high);
    } else {
      ray_map = false;
      rm.map = name == "position"        ? bake_position(low, g)
               : name == "normal-object" ? bake_normal_object(low, g)
               : name == "coverage"      ? bake_coverage(g)
                                         : bake_vertex_color(low, g);
    }
    if (!ray_map) rm.filled = covered();
    // id values are labels: padding copies the nearest one (jump flooding), never a mean.
    const PaddingMode mode = name == "id" ? PaddingMode::Jump : settings.padding_mode;
    if (rm.map.pad && settings.padding > 0) pad(rm.map.image, rm.filled, settings.padding, mode);
    // Stitching blends the two sides of a seam: not for labels.
    if (settings.stitch_seams > 0 && rm.map.pad && name != "normal" && name != "id") {
      if (!seams) seams = std::make_unique<std::vector<SeamEdge>>(find_seams(low, settings.uv_set));
      rm.stats.seams_before = measure_seams(rm.map.image, *seams);
      rm.stats.seams_after = stitch_seams(rm.map.image, *seams, settings.stitch_seams);
    }
    rm.stats.name = name;
    if (!ray_map) rm.stats.seconds = seconds_since(tm);  // ray maps timed themselves
    if (rm.stats.seconds > 0) rm.stats.rays_per_second = double(rm.stats.rays) / rm.stats.seconds;
    result.maps.push_back(std::move(rm.map));
    result.stats.push_back(rm.stats);
  }
  if (settings.error_map && occlusion) {
    MapStats s = occlusion->ao.stats;
    s.name = "ao-error";
    s.seconds = 0;
    result.maps.push_back(occlusion->error);
    result.stats.push_back(s);
  }
  if (settings.progress) settings.progress("bake", 1.0);
  result.seconds_maps = seconds_since(t0);
  return result;
}

std::filesystem::path write_map(const BakedMap& map, const std::filesystem::path& dir,
                                const std::optional<std::string>& format) {
  std::string ext = format ? "." + *format : map.extension;
  ImageWriteOptions options;
  options.type = map.type;
  // A data map forced into an integer format keeps 16 bits; a float map into EXR/TIFF stays float.
  if (format) {
    bool integer_format = ext == ".png";
    if (integer_format && (options.type == PixelType::Float || options.type == PixelType::Half))
      options.type = PixelType::UInt16;
    if (ext == ".exr" && (options.type == PixelType::UInt8 || options.type == PixelType::UInt16))
      options.type = PixelType::Float;
  }
  std::filesystem::path path = dir / (map.name + ext);
  write_image(map.image, path, options);
  return path;
}

}  // namespace kiln
