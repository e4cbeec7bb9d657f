// A bake run: rasterize the low mesh once, build one Embree scene of the high mesh (when there is
// one), evaluate every requested map over the shared G-buffer and rays, pad, and hand back
// images for the caller to write.
#pragma once

#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kiln/bake/geometry_maps.h"
#include "kiln/bake/maps.h"
#include "kiln/bake/reaction_diffusion.h"
#include "kiln/bake/settings.h"
#include "kiln/bake/solid.h"
#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"
#include "kiln/raster/padding.h"
#include "kiln/raster/sample.h"
#include "kiln/raster/seams.h"
#include "kiln/raster/rasterize.h"

namespace kiln {

// How rays from the low mesh look for the high mesh (see bake/src/primary_rays.h).
enum class RayMode {
  Extrusion,  // Blender selected-to-active: start at p + extrusion * n, go along -n at most max_distance; first hit
  FrontBack,  // from p, outward up to `front` and inward up to `back`; nearest hit
  Cage,       // from the cage point toward the low point, at most max_distance (0: twice the cage distance)
};

struct RaySettings {
  RayMode mode = RayMode::FrontBack;
  double extrusion = 0;     // Extrusion
  double max_distance = 0;  // Extrusion, Cage; 0 = unbounded
  double front = 0.02, back = 0.02;  // FrontBack
  bool relative = true;     // front/back are fractions of the high's bounding-box diagonal
};

// Hemisphere sampling for ao, bent-normal and thickness (bake/src/sampling.h: Owen-scrambled
// Sobol points seeded by a hash of the texel, cosine-weighted directions).
struct OcclusionSettings {
  double distance = 0;      // ray length in world units; 0 = unbounded (ao) / the bbox diagonal (thickness)
  int samples = 64;         // rays per texel when neither target is set
  double target_error = 0;  // > 0: adaptive; a texel stops once its standard error is below this
  // > 0: adaptive; the map's RMS error below this with the fewest rays, judged from two halves
  // of every texel's rays under independent seeds (MapStats::target_passes)
  double target_rmse = 0;
  int min_samples = 32;     // adaptive: never judge a texel on fewer rays
  int max_samples = 1024;   // adaptive: upper bound per texel
  uint32_t seed = 0;        // scrambling of the rays (0: kiln's sequence); another seed, independent noise
  // ao and bent-normal: each texel's rays in two halves under independent seeds, the ao map
  // denoised (kiln/raster/denoise.h), its error before and after estimated from the halves'
  // difference (MapStats::denoise). With `samples` (at least 2) as given; with target_rmse, in
  // rounds from min_samples until the denoised map's estimated RMS error is below it (or
  // max_samples is reached). Not with target_error.
  bool denoise = false;
  // ao and bent-normal at one sample per texel: the rays leave from points spread over the
  // texel's footprint, carried onto the surface each texel's primary ray hit (Cycles' bake, see
  // occlusion_maps.cpp), this many texels wide; 0 = every ray from the texel centre's point.
  double footprint = 0.5;
};

struct BakeSettings : TexelSettings {
  std::vector<MapKind> maps;  // in output order (kiln/bake/maps.h)

  // The high mesh rays look for; null: maps of the low alone (ao, bent-normal, thickness of the
  // low on itself; normal, height, miss need a high mesh).
  const Model* high = nullptr;
  // A high mesh still being read (bake_geometry_files reads it while the low rasterizes): when
  // set, bake() calls it once, after rasterizing and before anything reads the high, and bakes
  // from the model it returns in place of `high`. What it throws, bake() throws.
  std::function<const Model*()> await_high;
  const Model* cage = nullptr;    // RayMode::Cage: same objects, positions and triangles as the low
  RaySettings rays;
  bool normal_y_down = false;     // DirectX green channel (tangent-space normal map)
  // normal: 3 channels (x, y, z), or 2 (x, y; z rebuilt by the consumer: kiln/bake/bump.h,
  // "Two-channel normal maps"). 2 needs `normal` in maps and refuses normal-object.
  int normal_channels = 3;
  // normal, normal-object: composite the high's own normal maps (each material's glTF
  // normalTexture, in the high's tangent frame) into its normal at each hit. A missing or
  // undecodable texture then stops the bake (kiln::Error naming it).
  bool high_normal_map = true;
  OcclusionSettings occlusion;
  std::optional<std::pair<double, double>> height_range;  // maps to [0,1]; default: the baked min..max
  bool error_map = false;         // also write "ao-error": per-texel standard error of ao
  // A whole bake whose G-buffer would take 1 GB or more (8192² at one sample, 4096² at four),
  // of maps that each texel's own samples decide (normal, normal-object, height, position,
  // coverage, color), runs in bands of rows (at most 16, of about 64 MB of samples), so that its
  // G-buffer and hits are a band's; the maps and figures are the same either way. -1: so;
  // 0: one pass over the whole image; N > 0: bands of N rows for any such bake.
  int band_rows = -1;
  std::filesystem::path high_texture;         // texture: the image to transfer ("" = the high's baseColor texture)
  Filter texture_filter = Filter::Bilinear;   // texture: how it is sampled at each hit
  // Several objects: low object LOW bakes from high object HIGH. Without pairs, "x_low" bakes
  // from "x_high" (or "x"); when nothing matches, every low object sees the whole high mesh.
  std::vector<std::pair<std::string, std::string>> pairs;
  // curvature: encoded 0.5 + H * curvature_scale (H the mean curvature, 1/length); 0 = automatic
  // (the 99th percentile of |H| over covered texels maps to 0 and 1). The scale used is in
  // MapStats::range as the curvatures mapped to 0 and 1 (-0.5 / scale, 0.5 / scale).
  double curvature_scale = 0;
  IdSource id_source = IdSource::Object;  // id: what a colour stands for (geometry_maps.h)
  SolidSettings solid;                    // solid: the pattern and its parameters (solid.h)
  SurfaceRdSettings reaction_diffusion;   // reaction-diffusion: feed, kill, wavelength, seed (reaction_diffusion.h)
};

// Cost and accuracy of one map, for --report.
// A denoised map's error, from the two halves of its samples (absolute RMS over covered texels):
// before, of their mean, as |A - B| / 2; after, of the denoised map, as |D(A) - D(B)| / 2 (the
// filter's bias unseen).
struct DenoiseFigures {
  int samples[2] = {0, 0};
  uint32_t seeds[2] = {0, 0};
  double rms_error_before = 0, rms_error_after = 0;
  double seconds = 0;  // filtering, every round
  // With a target: per round, (rays per texel of both halves, estimated RMS error after).
  std::vector<std::pair<int, double>> rounds;
};

struct MapStats {
  std::string name;
  double samples_mean = 0;  // rays per covered texel that this map used (primary rays are shared)
  int samples_max = 0;
  size_t rays = 0;
  double seconds = 0;       // tracing and evaluation of this map (primary tracing counted in each map using it)
  double rays_per_second = 0;
  double rms_error = 0;     // estimated RMS standard error over covered texels (sampled maps), else 0
  std::optional<DenoiseFigures> denoise;  // ao with OcclusionSettings::denoise
  size_t misses = 0;        // covered texels whose rays all missed the high mesh
  // The rays are the primary rays, traced once and shared by every map read off their hits
  // (normal, height, position, texture, ... with a high mesh); seconds include their tracing.
  bool primary_shared = false;
  std::optional<std::pair<double, double>> range;  // height: the distances mapped to 0 and 1; curvature: the curvatures
  // solid: the effective octave count after frequency clamping (solid.h), mean and fewest over
  // the covered texels, of `solid.octaves` asked for.
  std::optional<std::pair<double, double>> octaves;
  // reaction-diffusion: the simulation mesh, steps, dt and diffusion (reaction_diffusion.h).
  std::optional<SurfaceRdStats> reaction_diffusion;
  // normal, normal-object with a high mesh: the high's materials whose normal textures were
  // composited (BakeSettings::high_normal_map); empty when off or none has one.
  std::optional<std::vector<std::string>> high_normal_materials;
  // With stitch_seams: the seams' mean and max difference of the two sides' bilinear samples,
  // before and after stitching (raster/seams.h).
  std::optional<SeamStats> seams_before, seams_after;
  // Sampled maps (ao, bent-normal): after each sampling pass (the pilot, then the adaptive one),
  // the mean rays per covered texel and the map's estimated RMS standard error then, in pass
  // order; one point for a fixed sample count. Empty for other maps.
  std::vector<std::pair<double, double>> convergence;
  // ao, bent-normal with target_rmse and without denoise: after the pilot and each pass, the
  // mean rays per covered texel and the map's RMS error estimated from two halves of every
  // texel's rays under independent seeds (what the target judges; rms_error, from each texel's
  // own rays, overstates a stratified map's error).
  std::vector<std::pair<double, double>> target_passes;
};

// A map as evaluated, before the steps that need the whole image: normalising height and
// curvature, padding, seam stitching. A band bake (TexelSettings::rows) stops here, so that the
// bands of one image, assembled, finish exactly as the whole bake would (kiln/pipeline/tiles.h).
struct UnfinishedMap {
  std::optional<MapKind> kind;  // nullopt: ao-error (written as it is)
  BakedMap map;                 // height and curvature: left empty, rebuilt from `raw`
  std::vector<uint8_t> filled;  // texels padding grows from (row-major, the map's size)
  // height, curvature: each filled texel's mean distance / mean curvature H, before encoding.
  std::vector<double> raw;
  // height: the least and largest sample distance (+inf, -inf when nothing was hit).
  std::pair<double, double> raw_range{INFINITY, -INFINITY};
  MapStats stats;               // seconds: evaluation only
};

struct BakeResult {
  std::vector<BakedMap> maps;
  std::vector<MapStats> stats;  // parallel to maps
  RasterStats raster;
  size_t objects_without_uvs = 0;  // skipped: they have no UV set `uv_set`
  double seconds_raster = 0, seconds_scene = 0, seconds_maps = 0;
  // Primary rays (shared by the maps read off the high's hit points).
  size_t primary_rays = 0, covered_samples = 0, missed_samples = 0, missed_texels = 0;
  // With a high mesh: per texel (row-major, the maps' size), 1 where the texel is covered and
  // none of its rays hit the high (what the miss map shows); empty without a high.
  std::vector<uint8_t> missed;
  double seconds_primary = 0;
  size_t matched_pairs = 0;           // low objects baked from name-matched high objects
  std::vector<std::string> warnings;  // run-level (matching); map-level ones are in BakedMap
  // A band bake (settings.rows): the band's rows of the maps before finish_bake, parallel to
  // settings.maps (then ao-error); `maps` and `stats` are empty, `missed` and `raster` are the
  // band's. Empty after a whole bake.
  std::vector<UnfinishedMap> unfinished;
};

// Throws kiln::Error when no object of `low` has the UV set, for a lighting map, a map that
// needs a high mesh without one, or a cage whose topology differs from the low's; kiln::Cancelled
// when settings.progress cancels.
BakeResult bake(const Model& low, const BakeSettings& settings);

// Finishes result.unfinished into result.maps and result.stats as bake() does for a whole
// image: height mapped from settings.height_range or the samples' range, curvature by
// settings.curvature_scale or the 99th percentile, padding, seam stitching of the low's seams.
// `low` is the mesh baked into. The unfinished maps must have the settings' image size.
void finish_bake(const Model& low, const BakeSettings& settings, BakeResult& result);

// One map's figures over the whole image from its figures over bands of rows (tiles), as the
// bake of the whole image counts them: sums of rays, misses and seconds, means over texels. A
// band's texel count is read back from its mean (rays / mean, rounded: exact for integer rays),
// so means of rays are the whole bake's to the last bit; RMS errors are combined from the
// bands' and agree to rounding.
MapStats merge_band_stats(const std::vector<MapStats>& bands);

// Writes `map` to dir/<name><ext>, where ext is the map's default or `format` ("png", "exr",
// "tif"); a two-channel normal map in the layout of two_channel_normal_file (bump.h). Atomic.
// Returns the path written.
std::filesystem::path write_map(const BakedMap& map, const std::filesystem::path& dir,
                                const std::optional<std::string>& format = std::nullopt);

// The report of a run as JSON (per map: samples per texel mean/max, rays, seconds, rays/s,
// estimated RMS error, misses; plus the raster and primary-ray totals). Atomic.
void write_report(const BakeResult& result, const BakeSettings& settings, const std::filesystem::path& path);
// The same JSON as text.
std::string report_json(const BakeResult& result, const BakeSettings& settings);
// The same as a plain-text table, one map per line.
std::string report_table(const BakeResult& result);

}  // namespace kiln
