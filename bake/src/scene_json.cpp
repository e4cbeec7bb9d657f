// The JSON scene file (schema in kiln/bake/scene.h): meshes with transforms and roles, lights,
// environment. Every error names the file and the element ("s.json: objects[1]: scale ...").
#include <cmath>
#include <fstream>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "scene_io.h"

namespace kiln::detail {

namespace {

using nlohmann::json;

Vec3 vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw Error(where + ": needs an array of 3 numbers");
  Vec3 v;
  for (int i = 0; i < 3; ++i) {
    if (!j[size_t(i)].is_number()) throw Error(where + ": needs an array of 3 numbers");
    v[i] = j[size_t(i)].get<double>();
  }
  if (!isfinite(v)) throw Error(where + ": is not finite");
  return v;
}

bool flag(const json& obj, const char* key, bool fallback, const std::string& where) {
  auto it = obj.find(key);
  if (it == obj.end()) return fallback;
  if (!it->is_boolean()) throw Error(where + ": " + key + " is not true or false");
  return it->get<bool>();
}

void check_keys(const json& obj, std::initializer_list<const char*> known, const std::string& where) {
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    bool ok = false;
    for (const char* k : known) ok = ok || it.key() == k;
    if (!ok) throw Error(where + ": unknown key '" + it.key() + "'");
  }
}

std::filesystem::path resolve(const std::filesystem::path& base, const std::string& p) {
  std::filesystem::path q = p;
  return q.is_relative() ? base / q : q;
}

// Appends `m` (placed by `placement`) to the scene, its materials re-indexed and their texture
// paths made absolute (they were relative to m's own file).
void append_model(Scene& scene, Model m, const Mat4& placement, const json& entry, const std::string& where,
                  const std::vector<uint8_t>& double_sided) {
  const int32_t material_base = int32_t(scene.model.materials.size());
  const int image_base = int(scene.model.images.size());
  const std::filesystem::path dir = m.source.parent_path();
  for (EmbeddedImage& image : m.images) scene.model.images.push_back(std::move(image));
  for (size_t i = 0; i < m.materials.size(); ++i) {
    Material mat = m.materials[i];
    for (TextureSlot* t : {&mat.base_color_texture, &mat.metallic_roughness_texture, &mat.emissive_texture,
                           &mat.normal_texture, &mat.occlusion_texture}) {
      if (t->embedded >= 0) t->embedded += image_base;
      else if (!t->uri.empty()) t->uri = resolve(dir, t->uri).lexically_normal().string();
    }
    scene.model.materials.push_back(mat);
    scene.double_sided.push_back(i < double_sided.size() ? double_sided[i] : 0);
  }
  const bool receive = flag(entry, "receive", true, where), cast = flag(entry, "cast", true, where);
  Vec3 albedo{NAN, 0, 0}, emission{NAN, 0, 0};
  if (entry.contains("albedo")) albedo = vec3(entry["albedo"], where + ": albedo");
  if (entry.contains("emission")) emission = vec3(entry["emission"], where + ": emission");
  if ((!std::isnan(albedo.x) && (albedo.x < 0 || albedo.y < 0 || albedo.z < 0)) ||
      (!std::isnan(emission.x) && (emission.x < 0 || emission.y < 0 || emission.z < 0)))
    throw Error(where + ": albedo and emission must be non-negative");
  const std::string name = entry.contains("name") && entry["name"].is_string() ? entry["name"].get<std::string>() : "";
  for (Object& o : m.objects) {
    for (int32_t& mi : o.materials)
      if (mi != kNoMaterial) mi += material_base;
    o.transform = placement * o.transform;
    if (!name.empty()) o.name = m.objects.size() == 1 ? name : name + "/" + o.name;
    scene.model.objects.push_back(std::move(o));
    scene.receive.push_back(receive);
    scene.cast.push_back(cast);
    scene.albedo_override.push_back(albedo);
    scene.emission_override.push_back(emission);
  }
  for (auto& w : m.warnings) scene.warnings.push_back(w);
}

}  // namespace

Scene read_json_scene(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw Error(file + ": cannot open");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    throw Error(file + ": invalid JSON: " + e.what());
  }
  if (!j.is_object()) throw Error(file + ": a scene file is a JSON object");
  check_keys(j, {"objects", "lights", "env", "env_intensity", "env_rotation", "env_color"}, file);
  const std::filesystem::path base = path.parent_path();
  Scene scene;
  scene.source = path;
  scene.model.source = path;
  if (!j.contains("objects") || !j["objects"].is_array() || j["objects"].empty())
    throw Error(file + ": objects: needs a non-empty array of {\"file\": ...}");
  for (size_t i = 0; i < j["objects"].size(); ++i) {
    const json& e = j["objects"][i];
    const std::string where = file + ": objects[" + std::to_string(i) + "]";
    if (!e.is_object()) throw Error(where + ": is not an object");
    check_keys(e, {"file", "name", "translation", "rotation", "scale", "matrix", "receive", "cast", "albedo", "emission"},
               where);
    if (!e.contains("file") || !e["file"].is_string()) throw Error(where + ": has no \"file\"");
    if (e.contains("matrix") && (e.contains("translation") || e.contains("rotation") || e.contains("scale")))
      throw Error(where + ": give matrix or translation/rotation/scale, not both");
    Mat4 placement = node_matrix(e, where);
    std::filesystem::path mesh = resolve(base, e["file"].get<std::string>());
    Model m = load_mesh(mesh);
    std::vector<uint8_t> ds;
    for (const Material& mat : m.materials) ds.push_back(mat.double_sided);
    std::string ext = lower_extension(mesh);
    if (ext == ".gltf" || ext == ".glb") {
      json g = read_gltf_json(mesh);
      for (Light& l : gltf_lights(g, placement, mesh.string())) scene.lights.push_back(l);
    }
    append_model(scene, std::move(m), placement, e, where, ds);
  }
  if (j.contains("lights")) {
    if (!j["lights"].is_array()) throw Error(file + ": lights is not an array");
    for (size_t i = 0; i < j["lights"].size(); ++i) {
      const std::string where = file + ": lights[" + std::to_string(i) + "]";
      if (j["lights"][i].is_object())
        check_keys(j["lights"][i], {"type", "name", "color", "intensity", "position", "direction", "range",
                                    "inner_cone_angle", "outer_cone_angle", "projector"}, where);
      Light l = json_light(j["lights"][i], where);
      if (j["lights"][i].contains("projector"))
        l.projector = projector_of(j["lights"][i]["projector"], base, l.direction, true, where);
      if (l.name.empty()) l.name = "light" + std::to_string(scene.lights.size());
      scene.lights.push_back(l);
    }
  }
  if (j.contains("env") && j.contains("env_color")) throw Error(file + ": env and env_color: give one");
  if (j.contains("env")) {
    if (!j["env"].is_string()) throw Error(file + ": env is not a file name");
    scene.env.present = true;
    scene.env.file = resolve(base, j["env"].get<std::string>());
  }
  if (j.contains("env_color")) {
    scene.env.present = true;
    scene.env.color = vec3(j["env_color"], file + ": env_color");
  }
  for (auto [key, target] : {std::pair{"env_intensity", &scene.env.intensity}, std::pair{"env_rotation", &scene.env.rotation_deg}})
    if (j.contains(key)) {
      if (!j[key].is_number()) throw Error(file + ": " + key + " is not a number");
      *target = j[key].get<double>();
    }
  return scene;
}

}  // namespace kiln::detail
