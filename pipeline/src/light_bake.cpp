#include "kiln/pipeline/light_bake.h"

#include <algorithm>

#include "files.h"
#include "gltf_outputs.h"
#include "kiln/mesh/atomic_file.h"
#include "kiln/bake/bake.h"
#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "model_parts.h"

namespace kiln {

Scene load_scene_or_mesh(const std::filesystem::path& scene, const std::filesystem::path& mesh,
                         const SceneOptions& options) {
  if (options.env && options.env_color) throw Error("an environment file and an environment colour: give one");
  if (!scene.empty()) return load_scene(scene, options);
  if (mesh.empty()) throw Error("no scene and no mesh to light");
  Scene s = scene_from_model(load_mesh(mesh));
  apply_scene_options(s, options);
  return s;
}

namespace {

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < 8; ++i) out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 8) out += ", ... (" + std::to_string(names.size()) + " objects)";
  return out;
}

// Builds UV set 1 of scene objects `which` as one atlas (param's lightmap mode).
AtlasReport generate_uv1(Scene& scene, const std::vector<uint32_t>& which, const LightBakeSettings& st) {
  Model work;
  for (uint32_t o : which) work.objects.push_back(detail::geometry_of(scene.model.objects[o]));
  AtlasOptions options;
  options.uv_set = 1;
  options.width = options.height = st.width;
  // Texels between charts: the bake's padding, but not more than 1/32 of the map.
  options.padding = std::max(1, std::min(st.padding, st.width / 32));
  options.reparam = true;
  AtlasReport report = build_atlas(work, options);
  for (size_t k = 0; k < which.size(); ++k) {
    Object& dst = scene.model.objects[which[k]];
    if (dst.uvs.size() < 2) dst.uvs.resize(2);
    dst.uvs[1] = std::move(work.objects[k].uvs[1]);
  }
  return report;
}

}  // namespace

Model lightmap_uv_model(const Scene& scene, const std::vector<uint32_t>& receivers) {
  Model m;
  m.source = scene.model.source;
  for (uint32_t r : receivers) {
    const Object& src = scene.model.objects[r];
    Object c = detail::geometry_of(src);
    c.uvs = src.uvs;
    c.source_faces = src.source_faces;
    for (size_t s = 1; s < c.uvs.size(); ++s)
      for (size_t k = 0; k < s; ++k)
        if (c.uvs[k].empty()) c.uvs[k] = c.uvs[s];
    m.objects.push_back(std::move(c));
  }
  return m;
}

LightmapUvs choose_lightmap_uvs(Scene& scene, const LightBakeSettings& st) {
  LightmapUvs out;
  std::vector<uint32_t> receivers, missing;
  for (uint32_t o = 0; o < scene.model.objects.size(); ++o)
    if (o < scene.receive.size() && scene.receive[o] && !scene.model.objects[o].triangles.empty()) {
      receivers.push_back(o);
      if (!scene.model.objects[o].has_uvs(1)) missing.push_back(o);
    }
  if (st.uv_set >= 0) {
    out.uv_set = st.uv_set;
    out.message = "lightmap UVs: UV set " + std::to_string(st.uv_set) + " (as asked), not generated";
    return out;
  }
  if (missing.empty()) {
    out.uv_set = 1;
    out.message = "lightmap UVs: UV set 1 (TEXCOORD_1) of every receiver, not generated";
    return out;
  }
  // One atlas must be one layout: when some receivers lack TEXCOORD_1, all are laid out anew
  // (their own TEXCOORD_1 would overlap the new charts). Per object, each keeps its own.
  const std::vector<uint32_t>& which = st.per_object ? missing : receivers;
  std::vector<std::string> names;
  for (uint32_t o : which) names.push_back(scene.model.objects[o].name);
  try {
    size_t charts = 0;
    if (st.per_object)
      for (uint32_t o : which) charts += generate_uv1(scene, {o}, st).charts;
    else
      charts = generate_uv1(scene, which, st).charts;
    out.uv_set = 1;
    out.generated = true;
    out.objects = names;
    out.message = "lightmap UVs: UV set 1 generated (param's lightmap mode: LSCM atlas, " + std::to_string(charts) +
                  " charts" + (st.per_object ? ", one per object" : "") + ") for " + quoted_list(names);
    if (which.size() > missing.size())
      out.message += " (one atlas for all receivers: the TEXCOORD_1 of the others is not used; per-object images keep it)";
  } catch (const Error& e) {
    out.uv_set = 0;
    out.message = std::string("lightmap UVs: UV set 0 (TEXCOORD_0), not generated: generating UV set 1 failed: ") + e.what();
  }
  return out;
}

ScenePlan plan_scene(Scene& scene, LightBakeSettings settings) {
  ScenePlan p;
  p.uvs = choose_lightmap_uvs(scene, settings);
  settings.uv_set = p.uvs.uv_set;
  p.plan = pilot_plan(scene, settings);
  return p;
}

namespace {

// Chooses the UVs, then `run` bakes (or assembles) the maps.
template <class Run>
LightBake scene_bake(Scene scene, LightBakeSettings settings, const Run& run) {
  LightBake b;
  b.warnings = scene.warnings;
  auto own = std::make_shared<Scene>(std::move(scene));
  b.uvs = choose_lightmap_uvs(*own, settings);
  settings.uv_set = b.uvs.uv_set;
  b.result = run(*own, settings);
  b.settings = std::move(settings);
  for (const std::string& w : b.result.warnings)
    if (std::find(b.warnings.begin(), b.warnings.end(), w) == b.warnings.end()) b.warnings.push_back(w);
  b.scene = std::move(own);
  return b;
}

}  // namespace

LightBake bake_scene(Scene scene, LightBakeSettings settings) {
  return scene_bake(std::move(scene), std::move(settings),
                    [](const Scene& s, const LightBakeSettings& st) { return bake_lighting(s, st); });
}

LightBake finish_scene_bake(Scene scene, LightBakeSettings settings, const std::vector<std::vector<std::string>>& bands) {
  return scene_bake(std::move(scene), std::move(settings),
                    [&](const Scene& s, const LightBakeSettings& st) { return finish_lighting(s, st, bands); });
}

std::vector<WrittenFile> write_outputs(const LightBake& b, const OutputOptions& out, std::vector<std::string>* warnings) {
  if (out.pack_orm) throw Error("orm: packing occlusion, roughness and metallic is for geometry bakes with an ao map");
  std::vector<WrittenFile> written;
  detail::create_output_dir(out.dir);
  for (const BakedMap& map : b.result.maps) written.push_back({write_map(map, out.dir, out.format), ""});
  if (b.uvs.generated) {
    // The maps are only usable with the UVs they were baked into.
    std::filesystem::path mesh = out.dir / "lightmap-uvs.glb";
    save_mesh(lightmap_uv_model(*b.scene, b.result.plan.receivers), mesh);
    written.push_back({mesh, "the receivers with the generated TEXCOORD_1"});
  }
  if (!out.gltf.empty()) {
    std::vector<std::string> lines;
    detail::write_light_gltf(b, out, written, lines);
    if (warnings) warnings->insert(warnings->end(), lines.begin(), lines.end());
  }
  if (!out.report.empty()) {
    write_text_atomically(out.report, report_json(b), "the report");
    written.push_back({out.report, "report"});
  }
  return written;
}

std::string report_json(const LightBake& b) { return light_report_json(b.result, *b.scene); }

}  // namespace kiln
