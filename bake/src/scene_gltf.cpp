// Lights and material flags of a glTF scene, read from the glTF JSON (the mesh loader in mesh/
// reads geometry and materials; KHR_lights_punctual is a scene matter and lives here).
//
// KHR_lights_punctual (Khronos, glTF 2.0 extension): lights are defined in
// extensions.KHR_lights_punctual.lights and placed by nodes that reference them; a light sits at
// its node's origin and shines along the node's -Z. Intensities: directional in lux, point and
// spot in candela. Spot cones default to inner 0, outer π/4; range 0/absent = infinite.
#include <cmath>
#include <cstring>

#include "kiln/mesh/error.h"
#include "kiln/mesh/file.h"
#include "kiln/mesh/trs.h"
#include "scene_io.h"

namespace kiln::detail {

namespace {

using nlohmann::json;

uint32_t le32(const char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;  // glTF is little-endian, as every platform kiln builds on
}

std::vector<double> numbers(const json& j, size_t n, const std::string& where) {
  if (!j.is_array() || j.size() != n) throw Error(where + ": needs an array of " + std::to_string(n) + " numbers");
  std::vector<double> v;
  for (const json& x : j) {
    if (!x.is_number()) throw Error(where + ": needs an array of " + std::to_string(n) + " numbers");
    double d = x.get<double>();
    if (!std::isfinite(d)) throw Error(where + ": is not finite");
    v.push_back(d);
  }
  return v;
}

double number(const json& obj, const char* key, double fallback, const std::string& where) {
  auto it = obj.find(key);
  if (it == obj.end()) return fallback;
  if (!it->is_number()) throw Error(where + ": " + key + " is not a number");
  double d = it->get<double>();
  if (!std::isfinite(d)) throw Error(where + ": " + key + " is not finite");
  return d;
}

}  // namespace

json read_gltf_json(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::string bytes;
  if (read_file(path, bytes) == ReadStatus::CannotOpen) throw Error(file + ": cannot open");
  try {
    if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
      // GLB: 12-byte header, then chunk 0 = (length, 'JSON', data).
      if (bytes.size() < 20) throw Error(file + ": GLB header truncated");
      uint32_t len = le32(bytes.data() + 12);
      if (std::memcmp(bytes.data() + 16, "JSON", 4) != 0) throw Error(file + ": GLB's first chunk is not JSON");
      if (size_t(len) > bytes.size() - 20) throw Error(file + ": GLB JSON chunk runs past the end of the file");
      return json::parse(bytes.begin() + 20, bytes.begin() + 20 + len);
    }
    return json::parse(bytes.begin(), bytes.end());
  } catch (const json::exception& e) {
    throw Error(file + ": invalid JSON: " + e.what());
  }
}

Mat4 node_matrix(const json& node, const std::string& where) {
  Mat4 m;
  if (node.contains("matrix")) {
    std::vector<double> v = numbers(node["matrix"], 16, where + ": matrix");
    for (int i = 0; i < 16; ++i) m.m[size_t(i)] = v[size_t(i)];
    return m;
  }
  std::vector<double> t{0, 0, 0}, r{0, 0, 0, 1}, s{1, 1, 1};
  if (node.contains("translation")) t = numbers(node["translation"], 3, where + ": translation");
  if (node.contains("rotation")) r = numbers(node["rotation"], 4, where + ": rotation");
  if (node.contains("scale")) s = numbers(node["scale"], 3, where + ": scale");
  if (!trs_matrix(t.data(), r.data(), s.data(), m)) throw Error(where + ": rotation is a zero quaternion");
  return m;
}

Light json_light(const json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + ": is not an object");
  Light l;
  if (!j.contains("type") || !j["type"].is_string()) throw Error(where + ": has no type (directional, point or spot)");
  std::string type = j["type"].get<std::string>();
  if (type == "directional") l.type = LightType::Directional;
  else if (type == "point") l.type = LightType::Point;
  else if (type == "spot") l.type = LightType::Spot;
  else throw Error(where + ": unknown light type '" + type + "' (directional, point or spot)");
  if (j.contains("name")) {
    if (!j["name"].is_string()) throw Error(where + ": name is not a string");
    l.name = j["name"].get<std::string>();
  }
  if (j.contains("color")) {
    auto c = numbers(j["color"], 3, where + ": color");
    l.color = {c[0], c[1], c[2]};
  }
  l.intensity = number(j, "intensity", 1.0, where);
  l.range = number(j, "range", 0.0, where);
  // glTF keeps cone angles in the "spot" sub-object; the JSON scene schema allows them flat too.
  const json& spot = j.contains("spot") && j["spot"].is_object() ? j["spot"] : j;
  std::string spot_where = &spot == &j ? where : where + ": spot";
  l.inner_cone = number(spot, "innerConeAngle", number(spot, "inner_cone_angle", 0.0, spot_where), spot_where);
  l.outer_cone = number(spot, "outerConeAngle", number(spot, "outer_cone_angle", M_PI / 4, spot_where), spot_where);
  if (j.contains("position")) {
    auto p = numbers(j["position"], 3, where + ": position");
    l.position = {p[0], p[1], p[2]};
  }
  if (j.contains("direction")) {
    auto d = numbers(j["direction"], 3, where + ": direction");
    l.direction = normalize(Vec3{d[0], d[1], d[2]});
    if (l.direction == Vec3{}) throw Error(where + ": direction is zero");
  }
  return l;
}

Light::Projector projector_of(const json& j, const std::filesystem::path& base, Vec3 direction, bool up_allowed,
                              const std::string& where) {
  const std::string what = where + ": projector";
  if (!j.is_object()) throw Error(what + ": is not an object {\"image\": ..., \"fov\": degrees}");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (it.key() != "image" && it.key() != "fov" && !(up_allowed && it.key() == "up"))
      throw Error(what + ": unknown key '" + it.key() + "'" +
                  (it.key() == "up" ? " (in glTF the light node's +Y is image up)" : ""));
  Light::Projector p;
  if (!j.contains("image") || !j["image"].is_string() || j["image"].get<std::string>().empty())
    throw Error(what + ": has no \"image\" file name");
  p.image = j["image"].get<std::string>();
  std::filesystem::path file = p.image;
  p.file = file.is_relative() ? base / file : file;
  if (!j.contains("fov")) throw Error(what + ": has no \"fov\" (full angle across the image's width, degrees)");
  p.fov_deg = number(j, "fov", 0.0, what);
  // The up of a light turned from -Z to `direction` without roll: +Y, or for a light straight
  // down or up -Z or +Z (as a glTF node turned about X).
  p.up = length(cross(direction, Vec3{0, 1, 0})) > 1e-6 ? Vec3{0, 1, 0}
         : direction.y < 0                             ? Vec3{0, 0, -1}
                                                       : Vec3{0, 0, 1};
  if (j.contains("up")) {
    auto u = numbers(j["up"], 3, what + ": up");
    p.up = normalize(Vec3{u[0], u[1], u[2]});
  }
  return p;
}

std::vector<Light> gltf_lights(const json& gltf, const Mat4& parent, const std::string& file) {
  std::vector<Light> defs;
  std::vector<const json*> projectors;  // per light: its extras.projector, or null
  std::vector<char> unnamed;  // the light has no name of its own: its node's name is used
  const json* ext = nullptr;
  if (gltf.contains("extensions") && gltf["extensions"].is_object() &&
      gltf["extensions"].contains("KHR_lights_punctual"))
    ext = &gltf["extensions"]["KHR_lights_punctual"];
  if (ext && ext->contains("lights")) {
    const json& lights = (*ext)["lights"];
    if (!lights.is_array()) throw Error(file + ": KHR_lights_punctual.lights is not an array");
    for (size_t i = 0; i < lights.size(); ++i) {
      std::string where = file + ": KHR_lights_punctual light " + std::to_string(i);
      Light l = json_light(lights[i], where);
      if (lights[i].contains("position") || lights[i].contains("direction"))
        throw Error(where + ": glTF lights are placed by nodes, not by position/direction");
      unnamed.push_back(l.name.empty());
      if (l.name.empty()) l.name = "light" + std::to_string(i);
      defs.push_back(l);
      const json* extras = lights[i].contains("extras") && lights[i]["extras"].is_object() ? &lights[i]["extras"] : nullptr;
      projectors.push_back(extras && extras->contains("projector") ? &(*extras)["projector"] : nullptr);
    }
  }
  std::vector<Light> out;
  const json nodes = gltf.value("nodes", json::array());
  if (!nodes.is_array()) throw Error(file + ": nodes is not an array");
  // The default scene's roots (else scene 0, else every node that is nobody's child), as the
  // mesh loader walks them, so lights and meshes share one hierarchy.
  std::vector<size_t> roots;
  const json scenes = gltf.value("scenes", json::array());
  if (scenes.is_array() && !scenes.empty()) {
    size_t s = gltf.contains("scene") && gltf["scene"].is_number_unsigned() ? gltf["scene"].get<size_t>() : 0;
    if (s >= scenes.size()) throw Error(file + ": scene " + std::to_string(s) + " out of range");
    for (const json& r : scenes[s].value("nodes", json::array()))
      if (r.is_number_unsigned()) roots.push_back(r.get<size_t>());
  } else {
    std::vector<char> child(nodes.size(), 0);
    for (const json& n : nodes)
      for (const json& c : n.value("children", json::array()))
        if (c.is_number_unsigned() && c.get<size_t>() < child.size()) child[c.get<size_t>()] = 1;
    for (size_t i = 0; i < nodes.size(); ++i)
      if (!child[i]) roots.push_back(i);
  }
  std::vector<char> visited(nodes.size(), 0);
  std::vector<std::pair<size_t, Mat4>> stack;
  for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, parent});
  while (!stack.empty()) {
    auto [index, up] = stack.back();
    stack.pop_back();
    std::string where = file + ": node " + std::to_string(index);
    if (index >= nodes.size()) throw Error(where + " out of range (" + std::to_string(nodes.size()) + " nodes)");
    if (visited[index]) continue;  // cycles and shared children: each node once
    visited[index] = 1;
    const json& node = nodes[index];
    Mat4 m = up * node_matrix(node, where);
    if (node.contains("extensions") && node["extensions"].contains("KHR_lights_punctual")) {
      const json& ref = node["extensions"]["KHR_lights_punctual"];
      if (!ref.contains("light") || !ref["light"].is_number_unsigned() || ref["light"].get<size_t>() >= defs.size())
        throw Error(where + ": KHR_lights_punctual.light is not an index into the " + std::to_string(defs.size()) +
                    " lights");
      size_t li = ref["light"].get<size_t>();
      Light l = defs[li];
      l.position = transform_point(m, {0, 0, 0});
      l.direction = normalize(transform_vector(m, {0, 0, -1}));
      if (!isfinite(l.position) || (l.type != LightType::Point && l.direction == Vec3{}))
        throw Error(where + ": light '" + l.name + "' has a degenerate or non-finite transform");
      if (unnamed[li] && node.contains("name") && node["name"].is_string() && !node["name"].get<std::string>().empty())
        l.name = node["name"].get<std::string>();
      // The light's own projector, else its node's (scene.h, "Projectors").
      const json* projector = projectors[li];
      std::string projector_where = file + ": KHR_lights_punctual light " + std::to_string(li) + " ('" + l.name + "')";
      if (!projector && node.contains("extras") && node["extras"].is_object() && node["extras"].contains("projector"))
        projector = &node["extras"]["projector"], projector_where = where + " ('" + l.name + "')";
      if (projector) {
        l.projector = projector_of(*projector, std::filesystem::path(file).parent_path(), l.direction, false, projector_where);
        l.projector->up = normalize(transform_vector(m, {0, 1, 0}));
      }
      out.push_back(l);
    }
    const json children = node.value("children", json::array());
    for (auto it = children.rbegin(); it != children.rend(); ++it)
      if (it->is_number_unsigned()) stack.push_back({it->get<size_t>(), m});
  }
  return out;
}

}  // namespace kiln::detail
