// Scene loading by file type, environment and light validation (see kiln/bake/scene.h).
#include "kiln/bake/scene.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "kiln/mesh/error.h"
#include "kiln/mesh/io.h"
#include "kiln/raster/texture.h"
#include "scene_io.h"

namespace kiln {

namespace detail {

std::string lower_extension(const std::filesystem::path& path) {
  std::string e = path.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// A texture that cannot be read leaves its factor alone, with a warning naming the image.
void load_material_textures(Scene& scene) {
  for (const Material& m : scene.model.materials)
    for (auto [slot, role] : {std::pair{&m.base_color_texture, "baseColor"}, std::pair{&m.emissive_texture, "emissive"}}) {
      const std::string key = texture_key(*slot);
      if (slot->empty() || scene.textures.count(key)) continue;
      try {
        scene.textures.emplace(key, read_texture(scene.model, m, *slot, role));
      } catch (const Error& e) {
        scene.warnings.push_back(std::string(e.what()) + "; its factor is used alone");
      }
    }
}

}  // namespace detail

std::string texture_key(const TextureSlot& slot) {
  return slot.embedded >= 0 ? "embedded:" + std::to_string(slot.embedded) : slot.uri;
}

void check_environment_image(const Image& image, const std::string& what) {
  if (image.width < 1 || image.height < 1 || image.empty()) throw Error(what + ": environment image has zero size");
  if (image.channels < 1) throw Error(what + ": environment image has no channels");
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x)
      for (int c = 0; c < std::min(image.channels, 3); ++c) {
        float v = image.at(x, y)[c];
        if (!std::isfinite(v))
          throw Error(what + ": texel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                      std::to_string(c) + " is not finite");
        if (v < 0)
          throw Error(what + ": texel (" + std::to_string(x) + ", " + std::to_string(y) + ") channel " +
                      std::to_string(c) + " is negative (" + std::to_string(v) + ")");
      }
}

namespace {

std::string light_where(const Scene& s, size_t i) {
  return (s.source.empty() ? std::string("scene") : s.source.string()) + ": light " + std::to_string(i) + " ('" +
         s.lights[i].name + "')";
}

bool nonneg_finite(Vec3 v) { return isfinite(v) && v.x >= 0 && v.y >= 0 && v.z >= 0; }

void validate_projector(const Light& l, const std::string& where) {
  const Light::Projector& p = *l.projector;
  const std::string what = where + ": projector";
  if (l.type != LightType::Spot) throw Error(what + ": only spot lights carry a projector");
  if (!(p.fov_deg > 0 && p.fov_deg < 180))
    throw Error(what + ": fov must be in (0, 180) degrees (it is " + std::to_string(p.fov_deg) + ")");
  if (!isfinite(p.up) || length(cross(p.up, l.direction)) < 1e-9 * length(p.up))
    throw Error(what + ": up must be finite and not along the light's direction");
  const Image& im = p.slide;
  if (im.empty() || im.width < 1 || im.height < 1 || im.channels < 1)
    throw Error(what + ": image '" + p.image + "' is empty or was not read");
  for (float v : im.pixels)
    if (!std::isfinite(v) || v < 0) throw Error(what + ": image '" + p.image + "' has a negative or non-finite texel");
}

}  // namespace

void validate_scene(const Scene& s) {
  const std::string file = s.source.empty() ? std::string("scene") : s.source.string();
  for (size_t i = 0; i < s.lights.size(); ++i) {
    const Light& l = s.lights[i];
    const std::string where = light_where(s, i);
    if (!std::isfinite(l.intensity)) throw Error(where + ": intensity is not finite");
    if (l.intensity < 0) throw Error(where + ": negative intensity " + std::to_string(l.intensity));
    if (!nonneg_finite(l.color)) throw Error(where + ": color must be finite and non-negative");
    if (!std::isfinite(l.range) || l.range < 0) throw Error(where + ": range must be finite and non-negative (0 = infinite)");
    if (!isfinite(l.position)) throw Error(where + ": position is not finite");
    if (l.type != LightType::Point && !(std::abs(length(l.direction) - 1) < 1e-6))
      throw Error(where + ": direction is not a unit vector");
    if (l.type == LightType::Spot &&
        !(l.inner_cone >= 0 && l.inner_cone < l.outer_cone && l.outer_cone <= M_PI / 2))
      throw Error(where + ": spot cones need 0 <= inner < outer <= pi/2 (inner " + std::to_string(l.inner_cone) +
                  ", outer " + std::to_string(l.outer_cone) + ")");
    if (l.projector) validate_projector(l, where);
  }
  for (size_t o = 0; o < s.model.objects.size(); ++o)
    for (double v : s.model.objects[o].transform.m)
      if (!std::isfinite(v))
        throw Error(file + ": object " + std::to_string(o) + " ('" + s.model.objects[o].name +
                    "'): transform is not finite");
  for (size_t i = 0; i < s.model.materials.size(); ++i) {
    const Material& m = s.model.materials[i];
    if (!nonneg_finite(m.emissive) || !std::isfinite(m.emissive_strength) || m.emissive_strength < 0)
      throw Error(file + ": material " + std::to_string(i) + " ('" + m.name +
                  "'): emission must be finite and non-negative");
  }
  if (s.env.present) {
    if (!std::isfinite(s.env.intensity) || s.env.intensity < 0)
      throw Error(file + ": environment intensity must be finite and non-negative");
    if (!std::isfinite(s.env.rotation_deg)) throw Error(file + ": environment rotation is not finite");
    if (s.env.uniform() && !nonneg_finite(s.env.color))
      throw Error(file + ": environment color must be finite and non-negative");
  }
}

void apply_scene_options(Scene& scene, const SceneOptions& o) {
  if (o.env && o.env_color) throw Error("an environment file and an environment colour are two environments: give one");
  if (o.env) {
    scene.env.present = true;
    scene.env.file = *o.env;
    scene.env.image = Image();
  }
  if (o.env_color) {
    scene.env.present = true;
    scene.env.file.clear();
    scene.env.image = Image();
    scene.env.color = *o.env_color;
  }
  if (o.env_intensity) scene.env.intensity = *o.env_intensity;
  if (o.env_rotation_deg) scene.env.rotation_deg = *o.env_rotation_deg;
  if (scene.env.present && !scene.env.uniform() && scene.env.image.empty()) {
    const std::string what = (scene.source.empty() ? std::string() : scene.source.string() + ": env: ") + scene.env.file.string();
    if (!std::filesystem::exists(scene.env.file)) throw Error(what + ": environment file not found");
    try {
      scene.env.image = read_image(scene.env.file);
    } catch (const Error& e) {
      throw Error(scene.source.empty() ? std::string(e.what()) : scene.source.string() + ": env: " + e.what());
    }
    check_environment_image(scene.env.image, what);
  }
  validate_scene(scene);
}

Scene scene_from_model(Model model) {
  Scene s;
  s.source = model.source;
  const size_t n = model.objects.size();
  s.receive.assign(n, 1);
  s.cast.assign(n, 1);
  s.albedo_override.assign(n, Vec3{NAN, 0, 0});
  s.emission_override.assign(n, Vec3{NAN, 0, 0});
  for (const Material& m : model.materials) s.double_sided.push_back(m.double_sided);
  s.warnings = model.warnings;
  s.model = std::move(model);
  return s;
}

Scene load_scene(const std::filesystem::path& path, const SceneOptions& options) {
  const std::string ext = detail::lower_extension(path);
  Scene scene;
  if (ext == ".json") {
    scene = detail::read_json_scene(path);
  } else {
    scene = scene_from_model(load_mesh(path));
    if (ext == ".gltf" || ext == ".glb") {
      nlohmann::json j = detail::read_gltf_json(path);
      scene.lights = detail::gltf_lights(j, Mat4::identity(), path.string());
    }
  }
  // JSON scenes hold absolute texture paths already (each relative to its own mesh file).
  if (options.load_textures) detail::load_material_textures(scene);
  scene.source = path;
  load_projector_images(scene);
  apply_scene_options(scene, options);
  return scene;
}

}  // namespace kiln
