// The --report of a lighting bake: the plan that ran, the rays each pass cost, the error reached.
#include <nlohmann/json.hpp>

#include <fstream>

#include "kiln/bake/lighting.h"
#include "kiln/bake/plan.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

namespace kiln {

std::string light_report_json(const LightBakeResult& result, const Scene& scene) {
  nlohmann::ordered_json j;
  j["plan"] = nlohmann::json::parse(plan_json(result.plan, scene));
  j["passes"] = nlohmann::json::array();
  for (const LightPassStats& p : result.passes) {
    nlohmann::ordered_json e{{"name", p.name}, {"rays", p.rays}};
    if (p.shared_rays) {
      // Counted once, in the pass it is shared with; `rays` (the total) does not add them again.
      e["shared_rays"] = p.shared_rays;
      e["shared_with"] = p.shared_with;
      e["note"] = "the receiver's cosine ray of each " + p.shared_with + " path also estimates this source (BSDF sampling); counted under " + p.shared_with;
    }
    j["passes"].push_back(e);
  }
  j["leaks"] = {{"rays", result.leaks.rays},
                {"points_moved", result.leaks.points_moved},
                {"points_discarded", result.leaks.points_discarded},
                {"texels_moved", result.leaks.texels_moved},
                {"texels_discarded", result.leaks.texels_discarded}};
  j["rays"] = result.rays;
  j["seconds"] = result.seconds;
  j["rays_per_second"] = result.seconds > 0 ? double(result.rays) / result.seconds : 0.0;
  j["samples_per_texel"] = {{"mean", result.samples_mean}, {"max", result.samples_max}};
  j["rms_relative_error"] = result.rms_relative_error;
  j["normalized_rmse"] = result.normalized_rmse;  // RMS error over the mean luminance, from the samples' variance
  // target_rmse: after the pilot and each pass, [samples per texel, the halves' estimate].
  if (!result.target_passes.empty()) j["target_passes"] = result.target_passes;
  if (result.denoise.ran) {
    const DenoiseStats& d = result.denoise;
    j["denoise"] = {{"samples", {d.samples[0], d.samples[1]}},
                    {"seeds", {d.seeds[0], d.seeds[1]}},
                    {"rms_relative_error_before", d.rms_relative_error_before},
                    {"rms_relative_error_after", d.rms_relative_error_after},
                    {"normalized_rmse_before", d.normalized_rmse_before},
                    {"normalized_rmse_after", d.normalized_rmse_after},
                    {"seconds", d.seconds}};
    // target_rmse: per round, [samples per texel, estimated normalized RMSE after denoising].
    if (!d.rounds.empty()) j["denoise"]["rounds"] = d.rounds;
  }
  j["convergence"] = nlohmann::json::array();  // (samples per texel, estimated RMS relative error)
  for (const auto& [n, err] : result.convergence) j["convergence"].push_back({n, err});
  j["covered_texels"] = result.raster.covered_texels;
  if (!result.seams.empty()) {
    auto& seams = j["seams"] = nlohmann::json::array();
    for (const LightSeamStats& s : result.seams)
      seams.push_back({{"map", s.map}, {"edges", s.before.edges}, {"mean_before", s.before.mean},
                       {"mean_after", s.after.mean}, {"max_before", s.before.max}, {"max_after", s.after.max}});
  }
  j["maps"] = nlohmann::json::array();
  for (const BakedMap& m : result.maps) j["maps"].push_back(m.name);
  return j.dump(2) + "\n";
}

void write_light_report(const LightBakeResult& result, const Scene& scene, const std::filesystem::path& path) {
  write_text_atomically(path, light_report_json(result, scene), "the report");
}

}  // namespace kiln
