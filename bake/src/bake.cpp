// The bake run: one G-buffer of the low mesh, one Embree scene (of the high, or of the low for
// self-occlusion), one set of primary rays shared by every map read off the high.
#include "kiln/bake/bake.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <optional>
#include <thread>

#include "band_join.h"
#include "embree_scene.h"
#include "high_normal_map.h"
#include "kiln/bake/bump.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/timer.h"
#include "kiln/mesh/normals.h"
#include "kiln/mesh/tangents.h"
#include "material_maps.h"
#include "name_match.h"
#include "primary_rays.h"
#include "ray_maps.h"
#include "reaction_diffusion_map.h"
#include "solid_map.h"

namespace kiln {

namespace {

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


namespace {

bool has(const BakeSettings& s, MapKind k) { return std::find(s.maps.begin(), s.maps.end(), k) != s.maps.end(); }

// Two channels only for the tangent-space map, whose z is never negative (so it can be rebuilt).
void check_normal_channels(const BakeSettings& st) {
  if (st.normal_channels != 2 && st.normal_channels != 3)
    throw Error("normal map channels must be 2 or 3, not " + std::to_string(st.normal_channels));
  if (st.normal_channels == 3) return;
  const auto has = [&](MapKind k) { return std::find(st.maps.begin(), st.maps.end(), k) != st.maps.end(); };
  if (has(MapKind::NormalObject))
    throw Error("two-channel normal maps are tangent-space only: normal-object's z can be negative, so it keeps 3 channels");
  if (!has(MapKind::Normal)) throw Error("two-channel normal maps need the normal map in the maps");
}

void check_settings(const Model& low, const BakeSettings& settings) {
  for (MapKind m : settings.maps) {
    const MapTraits& t = traits(m);
    if (t.lighting) throw Error(std::string("map '") + t.name + "' is a lighting map: bake it with bake_lighting");
    if (t.needs_high && !settings.high && !settings.await_high)
      throw Error(std::string("map '") + t.name + "' needs a high mesh to trace rays to");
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
  if (settings.occlusion.denoise && settings.occlusion.target_error > 0)
    throw Error("denoise takes a sample count or a map RMS target (target_rmse), not a per-texel target error: its "
                "error comes from two halves of equal size");
  if (settings.occlusion.denoise && settings.occlusion.target_rmse <= 0 && settings.occlusion.samples < 2)
    throw Error("denoise needs at least 2 samples per texel (two halves)");
  if (settings.occlusion.denoise && settings.occlusion.target_rmse > 0 && settings.occlusion.max_samples < 2)
    throw Error("denoise needs at least 2 samples per texel (two halves): max samples is below 2");
  if (settings.occlusion.denoise && !settings.rows.whole())
    throw Error("denoise filters the whole image: it cannot run on a band of rows (a tile)");
  check_normal_channels(settings);
}

// What every map of a run shares: the G-buffer, the ray scene and the primary rays.
struct Shared {
  GBuffer g;
  std::unique_ptr<detail::EmbreeScene> scene;
  detail::PrimaryTrace trace;
  const Model* surface = nullptr;  // the high, or the low for maps of the low on itself
};

// The scene and the primary rays (when any map needs them); fills the ray totals of `result`.
void trace_for_maps(const Model& low, const BakeSettings& settings, Shared& sh, BakeResult& result) {
  const bool high = settings.high != nullptr;
  bool any_rays = false;
  for (MapKind m : settings.maps)
    any_rays = any_rays || traits(m).needs_high || traits(m).traces_rays || (high && traits(m).reads_hits);
  sh.surface = high ? settings.high : &low;
  if (!any_rays) return;
  Stopwatch scene_time;
  detail::ObjectMatch match;
  if (high) {
    match = detail::match_objects(low, *settings.high, settings.pairs);
    result.warnings.insert(result.warnings.end(), match.warnings.begin(), match.warnings.end());
    result.matched_pairs = match.matched_pairs;
  }
  if (!sh.scene) {  // a banded bake's later bands trace the first band's scene
    if (settings.progress) settings.progress("build ray scene", 0.0);
    // AO and bent normals trace most of a bake's rays, all of them occlusion queries.
    const bool hemisphere = has(settings, MapKind::Ao) || has(settings, MapKind::BentNormal);
    sh.scene = std::make_unique<detail::EmbreeScene>(*sh.surface, name_of(*sh.surface, high ? "high mesh" : "low mesh"),
                                                     match.matched_pairs ? match.high_mask : std::vector<unsigned>{},
                                                     hemisphere);
    result.seconds_scene = scene_time.seconds();
  }
  if (high) {
    RaySettings rs = settings.rays;
    if (rs.mode == RayMode::FrontBack && rs.relative) {
      double d = sh.scene->bounds().diagonal();
      rs.front *= d, rs.back *= d;
    }
    if (settings.progress) settings.progress("trace rays", 0.0);
    sh.trace = detail::trace_primary(low, sh.g, *sh.scene, rs, settings.cage,
                                     match.matched_pairs ? match.low_mask : std::vector<unsigned>{},
                                     has(settings, MapKind::Height));
  } else {
    sh.trace = detail::self_trace(sh.g);
  }
  result.primary_rays = sh.trace.rays;
  result.covered_samples = sh.trace.covered_samples;
  result.missed_samples = sh.trace.missed_samples;
  result.seconds_primary = sh.trace.seconds;
  if (high) {
    result.missed = std::move(sh.trace.missed_texels);
    result.missed_texels = sh.trace.missed_texel_count;
  }
}

// Evaluates the maps one by one over what they share, caching what several maps read.
class MapBaker {
 public:
  MapBaker(const Model& low, const BakeSettings& settings, const Shared& sh, const BakeResult& result)
      : low_(low), st_(settings), sh_(sh), result_(&result) {}

  // The next band of a banded bake: `sh` now holds its G-buffer and hits, `result` its figures.
  // What was derived from the last band's G-buffer is dropped; the low's tangents and the high's
  // normal textures are kept.
  void next_band(const BakeResult& result) {
    result_ = &result;
    mask_.clear();
    surface_hits_.reset();
  }

  // The map as evaluated (finish_map does the rest).
  UnfinishedMap bake(MapKind kind) {
    Stopwatch time;
    bool ray_map = true;
    UnfinishedMap um;
    detail::RayMap rm = evaluate(kind, ray_map, um);
    const MapTraits& t = traits(kind);
    rm.map.name = t.name;
    rm.map.extension = t.extension;
    // A linear-light texture keeps 16 bits; everything else is stored as its kind says.
    if (!(kind == MapKind::Texture && rm.map.image.color_space == ColorSpace::Linear)) rm.map.type = t.type;
    rm.map.pad = t.padded;
    if (!ray_map) rm.filled = covered();
    rm.stats.name = t.name;
    if (rm.stats.seconds == 0) rm.stats.seconds = time.seconds();  // ray maps timed themselves, with their tracing
    if (st_.high && t.reads_hits && !t.traces_rays) count_primary_rays(rm.stats);
    um.kind = kind;
    um.map = std::move(rm.map);
    um.filled = std::move(rm.filled);
    um.stats = std::move(rm.stats);
    if (!um.raw.empty()) um.map.image = Image();  // rebuilt from `raw` by finish_map
    return um;
  }

  const detail::OcclusionMaps* occlusion() const { return occlusion_.get(); }

 private:
  detail::RayMap evaluate(MapKind kind, bool& ray_map, UnfinishedMap& um) {
    const GBuffer& g = sh_.g;
    const detail::PrimaryTrace& trace = sh_.trace;
    const bool high = st_.high != nullptr;
    detail::RayMap rm;
    switch (kind) {
      case MapKind::Normal:
        if (!low_tangents_) low_tangents_ = std::make_unique<Model>(with_tangents(low_, st_.uv_set));
        rm = detail::bake_tangent_normal(*low_tangents_, g, trace, *st_.high, *sh_.scene, st_.normal_y_down,
                                         high_normal_map());
        note_high_normal_map(rm);
        return rm;
      case MapKind::Height: return detail::bake_height(g, trace, um.raw, um.raw_range);
      case MapKind::Ao:
      case MapKind::BentNormal:
        if (!occlusion_)
          occlusion_ = std::make_unique<detail::OcclusionMaps>(
              detail::bake_occlusion(*sh_.surface, *sh_.scene, low_, g, trace, st_.occlusion, st_.progress,
                                     st_.uv_set));
        return kind == MapKind::Ao ? occlusion_->ao : occlusion_->bent;
      case MapKind::Thickness: return detail::bake_thickness(*sh_.surface, *sh_.scene, g, trace, st_.occlusion);
      case MapKind::Miss:
        rm.map = detail::bake_miss(g, trace);
        rm.stats.misses = result_->missed_texels;
        ray_map = false;
        return rm;
      case MapKind::Texture: return detail::transfer_high_texture(g, trace, *st_.high, st_);
      case MapKind::BaseColor:
      case MapKind::Roughness:
      case MapKind::Metallic:
      case MapKind::Emissive: return detail::transfer_high_material(kind, g, trace, *st_.high, st_);
      case MapKind::Curvature:
      case MapKind::Id: return surface_label_map(kind, um);
      case MapKind::Solid: return detail::bake_solid(*sh_.surface, low_, g, hits_on_surface(), st_.solid, st_.uv_set);
      case MapKind::ReactionDiffusion:
        return detail::bake_reaction_diffusion(*sh_.surface, low_, g, hits_on_surface(), st_.reaction_diffusion,
                                               st_.uv_set, st_.progress);
      case MapKind::NormalObject:
        if (high) {
          rm = detail::bake_high_normal_object(low_, g, trace, *st_.high, *sh_.scene, high_normal_map());
          note_high_normal_map(rm);
          return rm;
        }
        break;
      case MapKind::Position:
        if (high) return detail::bake_high_position(g, trace, *sh_.scene);
        break;
      case MapKind::Color:
        if (high) return detail::bake_high_color(g, trace, *st_.high);
        break;
      default: break;
    }
    ray_map = false;
    rm.map = kind == MapKind::Position       ? bake_position(low_, g)
             : kind == MapKind::NormalObject ? bake_normal_object(low_, g)
             : kind == MapKind::Coverage     ? bake_coverage(g)
                                             : bake_vertex_color(low_, g);
    return rm;
  }

  // The high's own normal textures (decoded once, for normal and normal-object), or null when
  // off or when none of its materials has one.
  const detail::HighNormalMap* high_normal_map() {
    if (!st_.high || !st_.high_normal_map) return nullptr;
    if (!high_normal_map_) high_normal_map_ = std::make_unique<detail::HighNormalMap>(*st_.high);
    return high_normal_map_->empty() ? nullptr : high_normal_map_.get();
  }

  // What the report says of the high's normal maps in a map that reads the high's normals.
  void note_high_normal_map(detail::RayMap& rm) {
    const detail::HighNormalMap* m = high_normal_map();
    rm.stats.high_normal_materials = m ? m->materials() : std::vector<std::string>{};
    if (m) rm.map.warnings.insert(rm.map.warnings.end(), m->warnings().begin(), m->warnings().end());
  }

  // curvature, id: read where each sample lands on the surface (the high's hit, or the low's
  // sample); the primary rays they read are counted by count_primary_rays.
  detail::RayMap surface_label_map(MapKind kind, UnfinishedMap& um) {
    detail::RayMap rm;
    if (kind == MapKind::Curvature) {
      CurvatureValues cv = curvature_values(*sh_.surface, sh_.g, hits_on_surface());
      rm.map = {"curvature", Image(), PixelType::UInt16, ".png", true, {}};
      rm.filled = std::move(cv.filled);
      rm.stats.misses = cv.misses;
      um.raw = std::move(cv.k);
      return rm;
    }
    SurfaceMap sm = bake_id(*sh_.surface, sh_.g, hits_on_surface(), st_.id_source);
    rm.map = std::move(sm.map);
    rm.map.warnings.insert(rm.map.warnings.end(), sm.warnings.begin(), sm.warnings.end());
    rm.filled = std::move(sm.filled);
    rm.stats.misses = sm.misses;
    return rm;
  }

  // A map read off the primary rays' hits shows those rays and their time, marked as shared
  // with the other maps that read them (they are traced once).
  void count_primary_rays(MapStats& stats) {
    const detail::PrimaryTrace& trace = sh_.trace;
    stats.primary_shared = true;
    if (stats.rays) return;  // the map counted them itself
    size_t texels = std::count(covered().begin(), covered().end(), uint8_t(1));
    stats.rays = trace.rays;
    stats.samples_mean = texels ? double(trace.rays) / texels : 0;
    stats.samples_max = trace.covered_samples ? sh_.g.samples_per_texel * (trace.rays > trace.covered_samples ? 2 : 1) : 0;
    stats.seconds += trace.seconds;
  }

  // Covered texels, for the maps that do not report their own.
  const std::vector<uint8_t>& covered() {
    if (mask_.empty()) mask_ = covered_mask(sh_.g);
    return mask_;
  }

  const std::vector<TexelSample>& hits_on_surface() {
    if (!st_.high) return sh_.g.samples;
    if (!surface_hits_) surface_hits_ = std::make_unique<std::vector<TexelSample>>(sh_.trace.hits.as_samples());
    return *surface_hits_;
  }

  const Model& low_;
  const BakeSettings& st_;
  const Shared& sh_;
  const BakeResult* result_;
  std::vector<uint8_t> mask_;
  std::unique_ptr<Model> low_tangents_;
  std::unique_ptr<detail::HighNormalMap> high_normal_map_;
  std::unique_ptr<detail::OcclusionMaps> occlusion_;
  std::unique_ptr<std::vector<TexelSample>> surface_hits_;
};

// Finishes one map as the whole bake's last steps: the encoding that needs the whole image
// (height's range, curvature's scale), padding, seam stitching (seams found once, in `seams`).
void finish_map(const Model& low, const BakeSettings& st, UnfinishedMap& um,
                std::unique_ptr<std::vector<SeamEdge>>& seams, BakedMap& map, MapStats& stats) {
  map = std::move(um.map);
  stats = std::move(um.stats);
  if (!um.kind) return;  // ao-error: as evaluated
  const MapKind kind = *um.kind;
  const MapTraits& t = traits(kind);
  if (kind == MapKind::Height) {
    const std::pair<double, double> range = st.height_range ? *st.height_range : detail::height_range(um.raw_range);
    map.image = Image(st.width, st.height, 1);
    detail::encode_height(map, um.raw, um.filled, range);
    stats.range = range;
  } else if (kind == MapKind::Curvature) {
    CurvatureMap cm = encode_curvature({std::move(um.raw), std::move(um.filled), 0}, st.width, st.height,
                                       st.curvature_scale);
    map.image = std::move(cm.map.image);
    um.filled = std::move(cm.filled);
    stats.range = std::pair{-0.5 / cm.scale, 0.5 / cm.scale};
  }
  Stopwatch time;
  // id values are labels: padding copies the nearest one (jump flooding), never a mean.
  const PaddingMode mode = kind == MapKind::Id ? PaddingMode::Jump : st.padding_mode;
  if (t.padded && st.padding > 0) pad(map.image, um.filled, st.padding, mode);
  if (st.stitch_seams > 0 && t.stitchable) {
    if (!seams) seams = std::make_unique<std::vector<SeamEdge>>(find_seams(low, st.uv_set));
    stats.seams_before = measure_seams(map.image, *seams);
    stats.seams_after = stitch_seams(map.image, *seams, st.stitch_seams);
  }
  if (kind == MapKind::Normal && st.normal_channels == 2) map.image = two_channel_normal(map.image);
  stats.seconds += time.seconds();
  if (stats.seconds > 0) stats.rays_per_second = double(stats.rays) / stats.seconds;
}

void finish_in_this_arena(const Model& low, const BakeSettings& settings, BakeResult& result) {
  std::unique_ptr<std::vector<SeamEdge>> seams;
  result.maps.resize(result.unfinished.size());
  result.stats.resize(result.unfinished.size());
  for (size_t i = 0; i < result.unfinished.size(); ++i) {
    finish_map(low, settings, result.unfinished[i], seams, result.maps[i], result.stats[i]);
    result.unfinished[i] = UnfinishedMap();  // frees it before the next map is padded
  }
  result.unfinished.clear();
}

// The settings with a high that was still loading (BakeSettings::await_high) waited for and
// in place, held in `with_high`; `settings` itself when there is none to wait for.
const BakeSettings& awaited_high(const Model& low, const BakeSettings& settings,
                                 std::optional<BakeSettings>& with_high) {
  if (!settings.await_high) return settings;
  with_high = settings;
  with_high->high = settings.await_high();
  with_high->await_high = nullptr;
  check_settings(low, *with_high);
  return *with_high;
}

RasterOptions raster_options(const BakeSettings& settings) {
  RasterOptions ro;
  ro.width = settings.width;
  ro.height = settings.height;
  ro.supersample = settings.supersample;
  ro.uv_set = settings.uv_set;
  return ro;
}

// A map whose texels depend on their own samples and hits alone, so that it can be baked band by
// band and come out the same.
bool per_texel(MapKind kind) {
  switch (kind) {
    case MapKind::Normal:
    case MapKind::NormalObject:
    case MapKind::Height:
    case MapKind::Position:
    case MapKind::Coverage:
    case MapKind::Color: return true;
    default: return false;
  }
}

// Rows per band for a whole bake of per-texel maps (BakeSettings::band_rows), else 0 (one
// pass). Banded, a large bake's G-buffer and hits are a band's: the golden bunny's 8192² normal
// map peaked at 1.13 GB against 2.46 GB in one pass, in the same time (4.20 / 4.43 s against
// 4.28 / 4.50 s); at 4096² with 4 samples, 0.40 GB against 1.72 GB, in 3.16-3.38 s against
// 2.87-3.21 s. Smaller bakes stay in one pass: each band's buffers are new memory (glibc maps
// and unmaps blocks this large), and at 2048² the bands took 0.47-0.59 s against 0.43-0.52 s.
// At most kMaxBands: every band sets up and bins all of the low's triangles again.
int band_rows(const BakeSettings& settings) {
  constexpr double kBandBytes = 64 << 20, kMinBytes = double(1 << 30);
  constexpr int kMaxBands = 16;
  if (!settings.rows.whole() || settings.error_map || settings.band_rows == 0) return 0;
  for (MapKind m : settings.maps)
    if (!per_texel(m)) return 0;
  if (settings.band_rows > 0) return std::min(settings.band_rows, settings.height);
  const double bytes = double(settings.width) * settings.height * settings.supersample * sizeof(TexelSample);
  if (bytes < kMinBytes) return 0;
  const int bands = int(std::clamp<double>(std::ceil(bytes / kBandBytes), 2, kMaxBands));
  return (settings.height + bands - 1) / bands;
}

// The whole image band by band (band_rows), the ray scene built once, the bands joined into
// what one pass would have left, then finished as one image.
BakeResult bake_in_bands(const Model& low, const BakeSettings& settings, int rows, size_t objects_without_uvs) {
  detail::BandJoin join(settings.width, settings.height);
  Shared sh;
  std::optional<BakeSettings> with_high;
  const BakeSettings* st = &settings;
  std::optional<MapBaker> baker;
  for (int y0 = 0; y0 < settings.height; y0 += rows) {
    BakeResult band;
    band.objects_without_uvs = objects_without_uvs;
    Stopwatch time;
    RasterOptions ro = raster_options(settings);
    ro.row_begin = y0, ro.row_end = std::min(settings.height, y0 + rows);
    // The last band's buffers are freed first: two bands' at once would raise the peak.
    sh.g = GBuffer();
    sh.trace = detail::PrimaryTrace();
    sh.g = rasterize(low, ro);
    band.raster = sh.g.stats;
    band.seconds_raster = time.seconds();
    if (y0 == 0) st = &awaited_high(low, settings, with_high);  // at its first use, as in one pass
    trace_for_maps(low, *st, sh, band);
    time.restart();
    if (baker)
      baker->next_band(band);
    else
      baker.emplace(low, *st, sh, band);
    for (MapKind m : st->maps) band.unfinished.push_back(baker->bake(m));
    band.seconds_maps = time.seconds();
    join.add(std::move(band), y0);
    if (st->progress) st->progress("bake", 0.95 * ro.row_end / settings.height);
  }
  BakeResult result = join.take();
  Stopwatch time;
  finish_in_this_arena(low, *st, result);
  result.seconds_maps += time.seconds();
  if (st->progress) st->progress("bake", 1.0);
  return result;
}

// Unmapping a 2048² bake's G-buffer and hits (91 MB) takes 9-14 ms on this project's machine,
// page by page in the kernel. A thread of its own does it while the caller writes the maps.
// - Its pages go back in 2 MiB steps (release_pages): one munmap of the whole G-buffer held the
//   address space's lock until it was done, and the ray scene's frees after it waited 9-10 ms.
//   Golden 2048² normal map, against one munmap: 6.7 / 4.3 ms less (medians of 40 paired runs,
//   30 / 27 of 40 faster).
// - At normal priority. At idle priority (SCHED_IDLE: 7.8 / 11.1 ms less; nice 19: 6.3) it
//   would leave the deflate its CPU, but on a busy machine a starved thread could be preempted
//   holding that lock (before Linux 6.4 page faults take it too, and a waiting writer blocks
//   them).
// - One such free at a time: a bake that finds the last one still running frees here instead,
//   so the memory held back stays one bake's.
// Plain memory only (no Embree objects), so the process may exit while it runs.
void free_in_background(GBuffer g, detail::PrimaryTrace trace) {
  static std::atomic<bool> running{false};
  if (g.samples.size() < (size_t(1) << 20) || running.exchange(true)) return;  // freed as they go out of scope
  std::thread([g = std::move(g), trace = std::move(trace)]() mutable {
    release_pages(g.samples.data(), g.samples.size() * sizeof(TexelSample));
    trace.hits.release_pages();
    g = GBuffer();
    trace = detail::PrimaryTrace();
    running = false;
  }).detach();
}

BakeResult bake_in_this_arena(const Model& low, const BakeSettings& settings) {
  check_settings(low, settings);
  BakeResult result;
  for (const Object& o : low.objects)
    if (!o.has_uvs(settings.uv_set)) ++result.objects_without_uvs;
  if (result.objects_without_uvs == low.objects.size())
    throw Error(name_of(low, "low mesh") + ": no UV set " + std::to_string(settings.uv_set) +
                " to bake into (give the mesh UVs first, e.g. kiln param --method spherical)");

  if (const int rows = band_rows(settings)) return bake_in_bands(low, settings, rows, result.objects_without_uvs);

  Stopwatch time;
  RasterOptions ro = raster_options(settings);
  // A band bake rasterizes, traces and holds only its rows (the G-buffer, hits and maps are the
  // band's), with the whole image's sample points.
  if (!settings.rows.whole()) {
    if (settings.rows.begin < 0 || settings.rows.end > settings.height)
      throw Error("bake rows " + std::to_string(settings.rows.begin) + ".." + std::to_string(settings.rows.end) +
                  " are outside the image's " + std::to_string(settings.height));
    ro.row_begin = settings.rows.begin, ro.row_end = settings.rows.end;
  }
  Shared sh{rasterize(low, ro, settings.progress), {}, {}, nullptr};
  result.raster = sh.g.stats;
  result.seconds_raster = time.seconds();
  // A high still loading is waited for here, the first use of it.
  std::optional<BakeSettings> with_high;
  const BakeSettings& st = awaited_high(low, settings, with_high);
  trace_for_maps(low, st, sh, result);

  time.restart();
  MapBaker baker(low, st, sh, result);
  for (size_t i = 0; i < st.maps.size(); ++i) {
    if (st.progress)
      st.progress(std::string("bake ") + map_name(st.maps[i]), double(i) / st.maps.size());
    result.unfinished.push_back(baker.bake(st.maps[i]));
  }
  if (st.error_map && baker.occlusion()) {
    UnfinishedMap e;
    e.stats = baker.occlusion()->ao.stats;
    e.stats.name = "ao-error";
    e.stats.seconds = 0;
    e.map = baker.occlusion()->error;
    result.unfinished.push_back(std::move(e));
  }
  if (st.rows.whole()) finish_in_this_arena(low, st, result);
  if (st.progress) st.progress("bake", 1.0);
  result.seconds_maps = time.seconds();
  sh.scene.reset();  // freed before the background free takes the address space's lock
  free_in_background(std::move(sh.g), std::move(sh.trace));
  return result;
}

}  // namespace

BakeResult bake(const Model& low, const BakeSettings& settings) {
  if (settings.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
  if (settings.threads == 0) return bake_in_this_arena(low, settings);
  // An arena of its own, so concurrent runs with different thread counts do not interfere.
  tbb::task_arena arena(settings.threads);
  return arena.execute([&] { return bake_in_this_arena(low, settings); });
}

void finish_bake(const Model& low, const BakeSettings& settings, BakeResult& result) {
  if (settings.threads < 0) throw Error("threads must be >= 0 (0 = all cores)");
  for (const UnfinishedMap& um : result.unfinished)
    if ((um.map.image.width != settings.width || um.map.image.height != settings.height) &&
        !(um.map.image.pixels.empty() && um.raw.size() == size_t(settings.width) * settings.height))
      throw Error("map '" + um.map.name + "': not of the bake's size " + std::to_string(settings.width) + "x" +
                  std::to_string(settings.height));
  if (settings.threads == 0) return finish_in_this_arena(low, settings, result);
  tbb::task_arena arena(settings.threads);
  arena.execute([&] { finish_in_this_arena(low, settings, result); });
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
  if (map.image.channels == 2 && map.name.rfind("normal", 0) == 0)
    write_image(two_channel_normal_file(map.image, path), path, options);
  else
    write_image(map.image, path, options);
  return path;
}

}  // namespace kiln
