// Lighting bakes: irradiance and light maps of a lit scene (kiln/bake/scene.h), planned by
// kiln/bake/plan.h and executed as planned.
//
// irradiance: E = ∫ L_i cos θ dω over the hemisphere of each texel's surface point, in lux (RGB
//   float EXR). Punctual lights are evaluated exactly (one shadow ray per surface point when the
//   plan asks for it); the environment and emissive triangles are importance-sampled and
//   combined with cosine (BSDF) sampling by multiple importance sampling with the power
//   heuristic (Veach & Guibas 1995); indirect light is path traced through diffuse surfaces of
//   their albedo, `bounces` reflections at most, with Russian roulette from the second bounce on.
// lightmap: the outgoing diffuse radiance E × albedo / π (cd/m²) of the receiver.
//
// Directional lightmaps (settings.directional), for normal-mapped surfaces. For each map M
// (irradiance, lightmap) two more images:
//   M_sh.exr  12 float channels, in this order: L0.r L0.g L0.b, L1x.r L1x.g L1x.b,
//             L1y.r L1y.g L1y.b, L1z.r L1z.g L1z.b — the real L1 spherical-harmonic projection
//             (Y00 = 1/(2√π), Y1(ω) = √(3/(4π)) (ω.x, ω.y, ω.z), world axes) of the cosine-weighted
//             incident radiance f(ω) = L(ω) max(0, n·ω) over the surface's hemisphere, n the
//             texel's shading normal: L0 = ∫ f Y00 dω, L1j = ∫ f Y1j dω. (lightmap: × albedo/π.)
//   M_dir.exr RGBA: xyz the unit dominant direction d = L1 / |L1| of the luminance
//             (0.2126 r + 0.7152 g + 0.0722 b) of the L1 vectors, world space (not biased to 0..1);
//             a the directionality |L1| / (√3 L0) of luminance in [0, 1]: 1 for light from one
//             direction, 2/3 for a uniform sky over a plane, 0 where nothing arrives.
// What is exact: E(n) = 2√π L0 for any lighting (the same value as M.exr); for light from a
// single direction ωl (a delta light), d = ωl and E(n') = E(n) max(0, d·n') / (d·n) for every
// perturbed normal n' (the renderer's reconstruction; for wider lighting it is the usual
// dominant-direction approximation). The cosine weighting is what makes the projection finite
// under cosine sampling (the plain radiance projection ∫ L Y dω has infinite variance there);
// and the textbook L1 irradiance formula applied to radiance SH, E(n) = π L00 Y00 + 2π/3 L1·Y1(n),
// is not exact for a delta light: it gives E0 (1/4 + cos θ / 2) instead of E0 cos θ.
//
// Each texel's samples are seeded by a hash of (seed, texel, surface point) (bake/src/sampling.h),
// so a bake is the same for any thread count, and which maps are requested (per-light or not)
// does not change the paths: the per-light maps sum to the all-lights map to float precision.
#pragma once

#include <filesystem>

#include <cstdint>
#include <string>
#include <vector>

#include "kiln/bake/geometry_maps.h"
#include "kiln/bake/plan.h"
#include "kiln/bake/scene.h"
#include "kiln/mesh/progress.h"
#include "kiln/raster/rasterize.h"
#include "kiln/raster/seams.h"

namespace kiln {

struct LightPassStats {
  std::string name;   // "light 'sun'", "environment", "emission", "indirect"
  size_t rays = 0;    // rays this pass traced (counted here only)
  // Rays of another pass this one also used: when the indirect pass runs, the receiver's cosine
  // ray that starts each path also estimates the environment and the emitters by BSDF sampling
  // (the MIS partner of their light samples); it is counted once, under `shared_with`.
  size_t shared_rays = 0;
  std::string shared_with;
};

// Two receivers of one atlas whose lightmap UVs claim the same texel samples.
struct UvOverlap {
  std::string a, b;     // object names
  size_t samples = 0;   // texel samples both cover
};

// With stitch_seams: a map's seam difference before and after the pass.
struct LightSeamStats {
  std::string map;
  SeamStats before, after;
};

// Receiver points found inside or under geometry (LightBakeSettings::leaks).
struct LeakStats {
  size_t rays = 0;                 // probe rays
  size_t points_moved = 0, points_discarded = 0;
  size_t texels_moved = 0;         // texels with a moved point (and some point left)
  size_t texels_discarded = 0;     // texels whose every point was discarded: uncovered, filled by padding
};

// With LightBakeSettings::denoise: the two halves and the RMS relative error of the irradiance
// luminance over covered texels, estimated from the halves' difference: before denoising, of
// their mean, as |A - B| / 2; after, of the denoised maps, as |D(A) - D(B)| / 2. The second
// does not see the filter's bias (what it blurs away of the signal itself), and neither sees
// light that both halves missed (rare paths into dark corners).
struct DenoiseStats {
  bool ran = false;
  int samples[2] = {0, 0};
  uint32_t seeds[2] = {0, 0};
  double rms_relative_error_before = 0, rms_relative_error_after = 0;
  // The same difference as an RMS error over the map's mean luminance: per-texel relative
  // errors are ruled by the darkest texels (a point under an object that light reaches by rare
  // paths), this by what the map shows.
  double normalized_rmse_before = 0, normalized_rmse_after = 0;
  double seconds = 0;  // filtering, every round
  // With target_rmse: per round, (samples per texel of both halves, normalized_rmse_after);
  // with per_object, each image's rounds in turn.
  std::vector<std::pair<int, double>> rounds;
  // The texels with samples the figures are over. With per_object, the images' figures pooled
  // by these counts (an image whose every term is exact adds none).
  size_t texels = 0;
};

struct LightBakeResult {
  BakePlan plan;                     // what ran
  std::vector<BakedMap> maps;        // irradiance, lightmap, their per-light versions, errors
  std::vector<LightPassStats> passes;
  size_t rays = 0;                   // all rays traced (the sum over passes)
  double samples_mean = 0;           // stochastic samples per covered texel (0: nothing sampled)
  int samples_max = 0;
  double rms_relative_error = 0;     // estimated RMS relative standard error of irradiance over covered texels
  // Estimated RMS standard error of irradiance's luminance over covered texels, over their mean
  // luminance, from each texel's own samples (which overstates the error of stratified samples;
  // target_rmse judges by two halves instead: target_passes, DenoiseStats).
  double normalized_rmse = 0;
  // With target_rmse and without denoise: after the pilot's two steps and each pass, (samples
  // per covered texel, the map's normalized RMS error estimated from the two halves'
  // difference); with per_object, each image's passes in turn.
  std::vector<std::pair<double, double>> target_passes;
  // What accuracy costs: (samples per texel, estimated RMS relative error of irradiance over
  // the texels sampled that far) at 16, 32, 64, ... samples, read off each texel's own samples
  // as the bake takes them (with a target error, texels that stopped earlier are not counted).
  std::vector<std::pair<double, double>> convergence;
  RasterStats raster;                // summed over the images (one atlas, or one per object)
  std::vector<UvOverlap> overlaps;   // one atlas: receivers whose UVs overlap (each also a warning)
  std::vector<LightSeamStats> seams; // with stitch_seams, per stitched map
  LeakStats leaks;
  DenoiseStats denoise;
  double seconds = 0;
  std::vector<std::string> warnings;
  // A band bake (settings.rows, kiln/pipeline/tiles.h): no maps, but per image (one atlas, or
  // one per receiver) the band's texels as evaluated, opaque bytes for finish_lighting. The
  // figures above (rays, samples, errors) are the band's.
  std::vector<std::string> bands;
};

// Bakes the maps of settings.maps ("irradiance", "lightmap") into one atlas of the receivers,
// or with settings.per_object into one image per receiver (maps <object>_<map>).
// Throws kiln::Error for unknown maps, no receiver with the UV set, bad settings.
// A whole-image bake first runs the pilot of pilot_plan with its own ray scene (a few per cent
// of its rays), so result.plan's estimates are the pilot's, to set beside result.rays and
// result.seconds (which include the pilot's time, not its rays).
LightBakeResult bake_lighting(const Scene& scene, const LightBakeSettings& settings);

// The plan with estimates measured rather than guessed: the same bake at an eighth of the
// resolution each way (at least 64 texels a side) is traced with the real ray scene and
// samplers, and its rays (per pass) and seconds scale by the ratio of texels; setup (plan,
// ray scene) is timed as it is. Where the pilot would be the bake itself (images of 64 texels
// a side or less), the analytic estimates of plan_lighting stay. Throws as bake_lighting.
BakePlan pilot_plan(const Scene& scene, const LightBakeSettings& settings);

// The bake of `settings` (rows: the whole image) made from band bakes instead of tracing: each
// bands[k] is the `bands` of a bake of the same scene and settings but for rows, and together
// they hold every row once. Each texel's samples depend only on the seed and the texel, so the
// maps are the untiled bake's bytes; seams, padding and the figures are computed as bake_lighting
// does (rays and samples are the bands' sums). Throws kiln::Error for a missing or doubled row,
// or bands of another image size or source count.
LightBakeResult finish_lighting(const Scene& scene, const LightBakeSettings& settings,
                                const std::vector<std::vector<std::string>>& bands);

// The JSON report of a lighting bake (--report): the plan, rays per pass, samples, error, time.
void write_light_report(const LightBakeResult& result, const Scene& scene, const std::filesystem::path& path);
// The same JSON as text.
std::string light_report_json(const LightBakeResult& result, const Scene& scene);

// Weighted sum of images of one size and channel count (kiln combine). Throws kiln::Error
// naming `names[i]` when sizes differ or a weight is not finite.
Image combine_images(const std::vector<Image>& images, const std::vector<double>& weights,
                     const std::vector<std::string>& names);

}  // namespace kiln
