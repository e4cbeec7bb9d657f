// Pieces of scene loading shared by the glTF and JSON scene readers (private to kiln_bake).
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "kiln/bake/scene.h"

namespace kiln::detail {

// The JSON document of a .gltf, or the JSON chunk of a .glb. Throws kiln::Error naming the file.
nlohmann::json read_gltf_json(const std::filesystem::path& path);

// A node's local matrix from "matrix" or T*R*S (glTF 2.0 §3.5.3). `where` names the node.
Mat4 node_matrix(const nlohmann::json& node, const std::string& where);

// KHR_lights_punctual lights placed by the nodes of the glTF's default scene, each transformed
// by `parent`. Throws kiln::Error naming `file` and the light or node at fault.
std::vector<Light> gltf_lights(const nlohmann::json& gltf, const Mat4& parent, const std::string& file);

// A light object of the JSON scene schema (scene.h). `where` is "scene.json: lights[2]".
Light json_light(const nlohmann::json& j, const std::string& where);

// A projector object {"image", "fov"[, "up"]} (kiln/bake/scene.h, "Projectors"); the image
// resolved against `base`. "up" only where `up_allowed` (JSON scenes; glTF takes the node's +Y),
// else the default for `direction`. The slide is read later (load_projector_images).
Light::Projector projector_of(const nlohmann::json& j, const std::filesystem::path& base, Vec3 direction,
                              bool up_allowed, const std::string& where);

// Loads the JSON scene file (schema in scene.h) without options or validation.
Scene read_json_scene(const std::filesystem::path& path);

// Reads the base-color and emissive textures the scene's materials name (files relative to
// scene.model.source, embedded images); one that cannot be read becomes a warning naming the
// material and image, and its factor is used alone.
void load_material_textures(Scene& scene);

// Lower-case extension with the dot.
std::string lower_extension(const std::filesystem::path& path);

}  // namespace kiln::detail
