#include "scene_args.h"

#include <algorithm>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/param/atlas.h"
#include "parse.h"
#include "terminal.h"

namespace kiln::cli {

void add_scene_flags(CLI::App& app, SceneArgs& a, bool scene_required) {
  auto* s = app.add_option("--scene", a.scene, "Lit scene: .gltf/.glb (KHR_lights_punctual) or .json scene file");
  if (scene_required) s->required();
  app.add_option("--env", a.env, "Equirectangular environment (.hdr, .exr), radiance in cd/m²");
  app.add_option("--env-color", a.env_color, "Uniform environment radiance R,G,B (cd/m²)");
  a.env_intensity_opt = app.add_option("--env-intensity", a.env_intensity, "Environment multiplier")->check(CLI::NonNegativeNumber);
  a.env_rotation_opt = app.add_option("--env-rotation", a.env_rotation, "Environment rotation about +Y, degrees");
  app.add_option("--bounces", a.bounces, "Diffuse bounces of indirect light")->check(CLI::Range(0, 1024))->capture_default_str();
  app.add_flag("--direct-only", a.direct_only, "Direct light only");
  app.add_flag("--indirect-only", a.indirect_only, "Indirect light only");
  app.add_flag("--per-light", a.per_light, "Also one map per light source (<map>_<source>)");
  app.add_option("--leaks", a.leaks, "Receiver points inside or under geometry (found by probe rays hitting back faces): move them out, discard them (padding fills their texels), or off")->check(CLI::IsMember({"move", "discard", "off"}))->capture_default_str();
  app.add_option("--leak-distance", a.leak_distance, "Length of the leak probe rays, in texels")->check(CLI::Range(0.0, 1e6))->capture_default_str();
  app.add_flag("--directional", a.directional, "Directional lightmaps for normal-mapped surfaces: also <map>_sh.exr (L1 spherical harmonics, 12 channels: L0 rgb, L1x rgb, L1y rgb, L1z rgb) and <map>_dir.exr (dominant direction xyz, directionality)");
  app.add_flag("--per-object", a.per_object, "Each receiver into an image of its own, <object>_<map> (for objects with UV layouts of their own); default: one atlas of all receivers");
}

void add_light_bake_flags(CLI::App& app, SceneArgs& a) {
  app.add_option("--maps", a.maps, "Lighting maps: irradiance,lightmap")->capture_default_str();
  app.add_option("--size", a.size, "Texture width and height")->check(CLI::Range(1, 16384))->capture_default_str();
  app.add_option("--supersample", a.supersample, "Surface points per texel")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_option("--padding", a.padding, "Texels of padding")->check(CLI::Range(0, 16384))->capture_default_str();
  app.add_option("--uv-set", a.uv_set, "Lightmap UV set (default: TEXCOORD_1 where every receiver has it, else 0)")->check(CLI::Range(0, 7));
  app.add_option("--samples", a.samples, "Samples per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_option("--target-error", a.target_error, "Adaptive: relative standard error per texel")->check(CLI::NonNegativeNumber);
  app.add_option("--max-samples", a.max_samples, "Adaptive: most samples per texel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_flag("--error-map", a.error_map, "Also irradiance-error: per-texel standard error");
}

Scene load_scene_from(const SceneArgs& a, const std::string& low) {
  SceneOptions o;
  if (!a.env.empty()) o.env = a.env;
  if (!a.env_color.empty()) o.env_color = parse_vec3(a.env_color, "--env-color");
  if (a.env_intensity_opt && a.env_intensity_opt->count()) o.env_intensity = a.env_intensity;
  if (a.env_rotation_opt && a.env_rotation_opt->count()) o.env_rotation_deg = a.env_rotation;
  if (o.env && o.env_color) throw UsageError{"--env and --env-color are two environments: give one"};
  if (!a.scene.empty()) return load_scene(a.scene, o);
  Scene scene = scene_from_model(load_mesh(low));
  apply_scene_options(scene, o);
  return scene;
}

LightBakeSettings light_settings(const SceneArgs& a) {
  if (a.direct_only && a.indirect_only) throw UsageError{"--direct-only and --indirect-only exclude each other"};
  LightBakeSettings s;
  s.maps = split_list(a.maps);
  for (const std::string& m : s.maps)
    if (m != "irradiance" && m != "lightmap") throw UsageError{"--maps: unknown lighting map '" + m + "' (irradiance, lightmap)"};
  s.width = s.height = a.size;
  s.supersample = a.supersample;
  s.padding = a.padding;
  s.uv_set = a.uv_set;
  s.bounces = a.bounces;
  s.samples = a.samples;
  s.target_error = a.target_error;
  s.max_samples = a.max_samples;
  s.min_samples = std::min(s.min_samples, a.max_samples);
  s.direct = !a.indirect_only;
  s.indirect = !a.direct_only;
  s.per_light = a.per_light;
  s.per_object = a.per_object;
  s.directional = a.directional;
  s.leaks = a.leaks == "off" ? LeakMode::Off : a.leaks == "discard" ? LeakMode::Discard : LeakMode::Move;
  s.leak_distance = a.leak_distance;
  s.error_map = a.error_map;
  return s;
}

namespace {

std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size() && i < 8; ++i) out += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > 8) out += ", ... (" + std::to_string(names.size()) + " objects)";
  return out;
}

// An object's geometry (name, positions, triangles, normals, transform), without its attributes.
Object geometry_of(const Object& src) {
  Object c;
  c.name = src.name;
  c.positions = src.positions;
  c.triangles = src.triangles;
  c.normals = src.normals;
  c.transform = src.transform;
  return c;
}

// Builds UV set 1 of scene objects `which` as one atlas (param's lightmap mode).
AtlasReport generate_uv1(Scene& scene, const std::vector<uint32_t>& which, const SceneArgs& a) {
  Model work;
  for (uint32_t o : which) work.objects.push_back(geometry_of(scene.model.objects[o]));
  AtlasOptions options;
  options.uv_set = 1;
  options.width = options.height = a.size;
  // Texels between charts: the bake's padding, but not more than 1/32 of the map.
  options.padding = std::max(1, std::min(a.padding, a.size / 32));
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
    Object c = geometry_of(src);
    c.uvs = src.uvs;
    c.source_faces = src.source_faces;
    for (size_t s = 1; s < c.uvs.size(); ++s)
      for (size_t k = 0; k < s; ++k)
        if (c.uvs[k].empty()) c.uvs[k] = c.uvs[s];
    m.objects.push_back(std::move(c));
  }
  return m;
}

LightmapUvs choose_lightmap_uvs(Scene& scene, const SceneArgs& a) {
  LightmapUvs out;
  std::vector<uint32_t> receivers, missing;
  for (uint32_t o = 0; o < scene.model.objects.size(); ++o)
    if (o < scene.receive.size() && scene.receive[o] && !scene.model.objects[o].triangles.empty()) {
      receivers.push_back(o);
      if (!scene.model.objects[o].has_uvs(1)) missing.push_back(o);
    }
  if (a.uv_set >= 0) {
    out.uv_set = a.uv_set;
    out.message = "lightmap UVs: UV set " + std::to_string(a.uv_set) + " (--uv-set), not generated";
    return out;
  }
  if (missing.empty()) {
    out.uv_set = 1;
    out.message = "lightmap UVs: UV set 1 (TEXCOORD_1) of every receiver, not generated";
    return out;
  }
  // One atlas must be one layout: when some receivers lack TEXCOORD_1, all are laid out anew
  // (their own TEXCOORD_1 would overlap the new charts). Per object, each keeps its own.
  const std::vector<uint32_t>& which = a.per_object ? missing : receivers;
  std::vector<std::string> names;
  for (uint32_t o : which) names.push_back(scene.model.objects[o].name);
  try {
    size_t charts = 0;
    if (a.per_object)
      for (uint32_t o : which) charts += generate_uv1(scene, {o}, a).charts;
    else
      charts = generate_uv1(scene, which, a).charts;
    out.uv_set = 1;
    out.generated = true;
    out.objects = names;
    out.message = "lightmap UVs: UV set 1 generated (param's lightmap mode: LSCM atlas, " + std::to_string(charts) +
                  " charts" + (a.per_object ? ", one per object" : "") + ") for " + quoted_list(names);
    if (which.size() > missing.size())
      out.message += " (one atlas for all receivers: the TEXCOORD_1 of the others is not used; --per-object keeps it)";
  } catch (const Error& e) {
    out.uv_set = 0;
    out.message = std::string("lightmap UVs: UV set 0 (TEXCOORD_0), not generated: generating UV set 1 failed: ") + e.what();
  }
  return out;
}

}  // namespace kiln::cli
