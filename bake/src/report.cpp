// --report: what each map cost and how accurate it is estimated to be, as JSON and as a table.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

#include "kiln/bake/bake.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/mesh/error.h"

namespace kiln {

namespace {

// (count, error) pairs as a report line reads them, "32: 0.0081, 64: 0.0057" with fmt "%d: %.4f".
template <class N>
std::string pairs_text(const std::vector<std::pair<N, double>>& pairs, const char* fmt) {
  std::string out;
  char buf[64];
  for (const auto& [n, e] : pairs) {
    std::snprintf(buf, sizeof buf, fmt, n, e);
    out += (out.empty() ? "" : ", ") + std::string(buf);
  }
  return out;
}

const char* mode_name(RayMode m) {
  return m == RayMode::Extrusion ? "extrusion" : m == RayMode::FrontBack ? "front-back" : "cage";
}
}  // namespace

std::string report_json(const BakeResult& r, const BakeSettings& s) {
  nlohmann::json j;
  j["size"] = {s.width, s.height};
  j["supersample"] = s.supersample;
  j["padding"] = s.padding;
  j["stitch_seams"] = s.stitch_seams;
  j["raster"] = {{"triangles", r.raster.triangles},
                 {"covered_texels", r.raster.covered_texels},
                 {"degenerate_uv", r.raster.degenerate_uv},
                 {"overlapping_samples", r.raster.overlapping_samples},
                 {"seconds", r.seconds_raster}};
  if (s.high) {
    nlohmann::json rays{{"mode", mode_name(s.rays.mode)},
                        {"rays", r.primary_rays},
                        {"covered_samples", r.covered_samples},
                        {"missed_samples", r.missed_samples},
                        {"missed_texels", r.missed_texels},
                        {"seconds", r.seconds_primary},
                        {"scene_seconds", r.seconds_scene}};
    if (s.rays.mode == RayMode::FrontBack)
      rays["front"] = s.rays.front, rays["back"] = s.rays.back, rays["relative"] = s.rays.relative;
    else
      rays["extrusion"] = s.rays.extrusion, rays["max_distance"] = s.rays.max_distance;
    j["primary_rays"] = rays;
  }
  nlohmann::json maps = nlohmann::json::array();
  for (const MapStats& m : r.stats) {
    nlohmann::json e{{"name", m.name},
                     {"samples_per_texel_mean", m.samples_mean},
                     {"samples_per_texel_max", m.samples_max},
                     {"rays", m.rays},
                     {"seconds", m.seconds},
                     {"rays_per_second", m.rays_per_second},
                     {"rms_error_estimate", m.rms_error},
                     {"misses", m.misses}};
    if (!m.convergence.empty()) {
      // After each sampling pass (pilot, adaptive): [mean rays per texel, estimated RMS error].
      nlohmann::json c = nlohmann::json::array();
      for (const auto& [n, err] : m.convergence) c.push_back({n, err});
      e["convergence"] = c;
    }
    // --target-rmse: after the pilot and each pass, [mean rays per texel, the halves' estimate].
    if (!m.target_passes.empty()) e["target_passes"] = m.target_passes;
    if (const auto& d = m.denoise)
      e["denoise"] = {{"samples", {d->samples[0], d->samples[1]}},
                      {"seeds", {d->seeds[0], d->seeds[1]}},
                      {"rms_error_before", d->rms_error_before},
                      {"rms_error_after", d->rms_error_after},
                      {"seconds", d->seconds}};
    if (m.denoise && !m.denoise->rounds.empty()) {
      // --target-rmse with --denoise: per round, [rays per texel, estimated RMS error after].
      e["denoise"]["target_rmse"] = s.occlusion.target_rmse;
      e["denoise"]["rounds"] = m.denoise->rounds;
    }
    if (m.primary_shared) e["shared_with"] = "primary rays";  // `rays` are the primary rays, counted once in primary_rays
    if (m.range) e["range"] = {m.range->first, m.range->second};
    if (m.high_normal_materials) {
      // Whether the high's own normal maps were composited into this map, and whose.
      e["high_normal_map"] = !m.high_normal_materials->empty();
      if (!m.high_normal_materials->empty()) e["high_normal_map_materials"] = *m.high_normal_materials;
    }
    if (m.octaves) e["octaves"] = {{"requested", s.solid.octaves}, {"mean", m.octaves->first}, {"fewest", m.octaves->second}};
    if (const auto& rd = m.reaction_diffusion)
      e["reaction_diffusion"] = {{"vertices", rd->vertices},       {"triangles", rd->triangles},
                                 {"refinements", rd->refinements}, {"edge_length", rd->edge_length},
                                 {"steps", rd->steps},             {"dt", rd->dt},
                                 {"diffusion_u", rd->diffusion_u}, {"grid_wavelength_cells", rd->grid_wavelength},
                                 {"wavelength", rd->scale},        {"v_range", {rd->v_min, rd->v_max}}};
    if (m.seams_before && m.seams_after)
      e["seams"] = {{"edges", m.seams_before->edges},
                    {"before", {{"mean", m.seams_before->mean}, {"max", m.seams_before->max}}},
                    {"after", {{"mean", m.seams_after->mean}, {"max", m.seams_after->max}}}};
    maps.push_back(e);
  }
  j["maps"] = maps;
  return j.dump(2) + "\n";
}

void write_report(const BakeResult& r, const BakeSettings& s, const std::filesystem::path& path) {
  write_text_atomically(path, report_json(r, s), "the report");
}

std::string report_table(const BakeResult& r) {
  std::string out;
  char line[256];
  std::snprintf(line, sizeof line, "%-14s %10s %8s %12s %9s %10s %10s %8s\n", "map", "spp mean", "spp max", "rays",
                "seconds", "Mrays/s", "rms error", "misses");
  out += line;
  bool shared = false;
  for (const MapStats& m : r.stats) {
    std::snprintf(line, sizeof line, "%-14s %10.1f %8d %11zu%c %9.3f %10.2f %10.5f %8zu\n", m.name.c_str(),
                  m.samples_mean, m.samples_max, m.rays, m.primary_shared ? '*' : ' ', m.seconds,
                  m.rays_per_second * 1e-6, m.rms_error, m.misses);
    out += line;
    shared = shared || m.primary_shared;
    if (m.range) {
      std::snprintf(line, sizeof line, "  %s range: %.6g .. %.6g (mapped to 0 .. 1)\n", m.name.c_str(), m.range->first,
                    m.range->second);
      out += line;
    }
    if (m.high_normal_materials && !m.high_normal_materials->empty()) {
      std::string names;
      for (const std::string& n : *m.high_normal_materials) names += (names.empty() ? "" : ", ") + n;
      out += "  " + m.name + ": the high's normal maps composited (" + names + ")\n";
    }
    if (!m.target_passes.empty())
      out += "  " + m.name + " passes to the target (rays/texel: RMS error from two halves): " +
             pairs_text(m.target_passes, "%.1f: %.5f") + "\n";
    if (const auto& d = m.denoise) {
      std::snprintf(line, sizeof line,
                    "  %s denoised in %.3f s: RMS error %.5f -> %.5f, estimated from two halves of %d and %d rays\n",
                    m.name.c_str(), d->seconds, d->rms_error_before, d->rms_error_after, d->samples[0], d->samples[1]);
      out += line;
      if (!d->rounds.empty())
        out += "  " + m.name + " rounds to the target (rays: error after): " + pairs_text(d->rounds, "%d: %.5f") + "\n";
    }
    if (m.octaves) {
      std::snprintf(line, sizeof line, "  %s octaves after frequency clamping: mean %.2f, fewest %.2f\n", m.name.c_str(),
                    m.octaves->first, m.octaves->second);
      out += line;
    }
    if (const auto& rd = m.reaction_diffusion) {
      std::snprintf(line, sizeof line, "  %s: %zu vertices (edges <= %.4g), %d steps of dt %.4g, wavelength %.4g\n",
                    m.name.c_str(), rd->vertices, rd->edge_length, rd->steps, rd->dt, rd->scale);
      out += line;
    }
  }
  if (shared) out += "* the primary rays (and their seconds), traced once and shared by the maps marked\n";
  return out;
}

}  // namespace kiln
