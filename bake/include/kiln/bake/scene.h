// A lit scene for the lighting bakes (irradiance, lightmap): geometry, lights, environment.
//
// Units are glTF's, one to one (KHR_lights_punctual): a directional light's intensity is its
// illuminance in lux (lm/m²) on a surface facing it; a point or spot light's intensity is its
// luminous intensity in candela (lm/sr), so it lights a surface at distance d and incidence θ
// with I·cos θ / d² lux; emissive surfaces and the environment are radiances in cd/m² (nits):
// emissiveFactor × emissiveTexture × KHR_materials_emissive_strength, and env texel × intensity.
// Irradiance maps are therefore in lux. There is no photometric 683 lm/W conversion anywhere:
// an RGB "color" scales each channel of the one luminous quantity.
//
// World space is glTF's: +Y up, lights shine along their node's -Z.
//
// Environment maps are equirectangular, top row = +Y (up). A world direction d (after undoing
// the rotation) maps to u = 0.5 + atan2(d.x, -d.z) / 2π (the image centre looks along -Z),
// v = acos(d.y) / π counted from the top row. `rotation_deg` turns the environment about +Y,
// counter-clockwise seen from above.
//
// Sources:
// - a glTF file (.gltf/.glb): meshes through kiln::load_mesh; KHR_lights_punctual lights and
//   material doubleSided read from the glTF JSON here, with node transforms of the default scene;
// - a JSON scene file (.json), schema (every key optional except "objects"):
//     {
//       "objects": [ {"file": "floor.obj", "name": "floor",          // glTF, OBJ, PLY, ...
//                     "translation": [x,y,z], "rotation": [qx,qy,qz,qw], "scale": [sx,sy,sz],
//                     "matrix": [16 column-major numbers],            // instead of T/R/S
//                     "receive": true, "cast": true,
//                     "albedo": [r,g,b],                              // overrides the materials
//                     "emission": [r,g,b]                             // cd/m², overrides too
//                   } ],
//       "lights": [ {"type": "directional"|"point"|"spot", "name": "sun",
//                    "color": [r,g,b], "intensity": lux|cd,
//                    "position": [x,y,z], "direction": [x,y,z],      // direction of travel
//                    "range": m, "inner_cone_angle": rad, "outer_cone_angle": rad,
//                    "projector": {"image": "slide.png", "fov": deg,       // spot lights only
//                                  "up": [x,y,z]} } ],                    // image up, optional
//       "env": "sky.hdr", "env_intensity": 1, "env_rotation": 0,      // degrees
//       "env_color": [r,g,b]                                          // uniform, instead of env
//     }
//   Relative paths are relative to the scene file. Lights of glTF objects listed there are
//   read too (transformed by the object's transform).
//
// Projectors (a gobo or slide in front of a spot light: light through a translucent surface
// whose colour is an image). JSON: the light's "projector"; glTF: the same object under
// "extras" of the KHR_lights_punctual light, else under "extras" of the node that places it
// (the light's wins when both have one); its image is relative to the file that names it.
// The light's direction is the optical axis; `fov` (degrees, in (0, 180)) is the full angle
// across the image's width, the height's follows from the image's aspect. Image up is the
// light node's local +Y in glTF; in JSON "up" (a world vector, default +Y; for a light
// pointing straight down or up, -Z or +Z: the glTF node turned about X), made orthogonal to the
// direction. The image shows as a slide projector shows it on a wall in front: seen from behind
// the light, its top row toward up and its left column on the left. A point x is lit through
// the slide at the perspective projection of x onto the image plane, bilinearly filtered
// (edge texels clamped); outside the image's rectangle (and behind the light) no light passes,
// as a slide's opaque frame. The tint is the image's RGB (a grey image tints all three
// channels alike, alpha is ignored), linear: 8-bit and 16-bit files decoded from sRGB or not by
// their own tag (kiln::read_image). It multiplies the light's emission towards x, so the cone
// falloff, per-light maps and the light reflected by indirect bounces all carry it.
// - a bare mesh (--low): one object, no lights.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "kiln/mesh/model.h"
#include "kiln/raster/image.h"

namespace kiln {

enum class LightType { Directional, Point, Spot };

struct Light {
  LightType type = LightType::Point;
  std::string name;          // for messages, plans and per-light map names
  Vec3 color{1, 1, 1};       // linear RGB multiplier
  double intensity = 1;      // lux (directional) or candela (point, spot)
  Vec3 position;             // world (point, spot)
  Vec3 direction{0, 0, -1};  // unit, world: the direction the light travels (directional, spot)
  double range = 0;          // 0 = infinite; else glTF's recommended window (1 - (d/range)^4) clamped to [0,1]
  double inner_cone = 0;     // spot, radians, glTF defaults
  double outer_cone = 0.7853981633974483;
  // A projected slide (spot lights; see "Projectors" above).
  struct Projector {
    std::string image;           // as the scene file names it (messages, the plan)
    std::filesystem::path file;  // resolved
    double fov_deg = 0;          // full angle across the image's width
    Vec3 up{0, 1, 0};            // world: image up (its part orthogonal to the direction)
    Image slide;                 // linear; read by load_scene (load_projector_images)
  };
  std::optional<Projector> projector;
};

struct Environment {
  bool present = false;
  std::filesystem::path file;  // empty: uniform `color`
  Image image;                 // equirect radiance (RGB), when file is set
  Vec3 color{0, 0, 0};         // uniform radiance when no file
  double intensity = 1;
  double rotation_deg = 0;
  bool uniform() const { return file.empty(); }
};

struct Scene {
  Model model;                       // world transforms in Object::transform
  std::vector<uint8_t> receive;      // per object: bakes into the lightmap
  std::vector<uint8_t> cast;         // per object: blocks and reflects light
  std::vector<uint8_t> double_sided; // per material (Model::materials): emits and is lit from both sides
  // Per-object overrides from a JSON scene (NaN x = none).
  std::vector<Vec3> albedo_override, emission_override;
  std::vector<Light> lights;
  Environment env;
  // Textures the materials use (base color, emissive), by texture_key of their slot.
  std::map<std::string, Image> textures;
  std::filesystem::path source;
  std::vector<std::string> warnings;
};

// The key of a texture slot's image in Scene::textures: its URI, or "embedded:N" for
// Model::images[N].
std::string texture_key(const TextureSlot& slot);

// Command-line additions to a scene (they override the file's environment).
struct SceneOptions {
  std::optional<std::filesystem::path> env;  // equirect .hdr / .exr
  std::optional<Vec3> env_color;
  std::optional<double> env_intensity, env_rotation_deg;
  bool load_textures = true;
};

// Loads .gltf/.glb (lights from KHR_lights_punctual), .json (schema above), or any mesh kiln
// reads (no lights). Throws kiln::Error naming the file and element: unknown light type,
// negative or non-finite intensity/color/range/cone, missing env file, an env map with NaN/Inf
// or negative texels or zero size, NaN transform, unknown scene keys of the wrong type.
Scene load_scene(const std::filesystem::path& path, const SceneOptions& options = {});

// A scene of one model, every object receiving and casting, no lights (the --low case).
Scene scene_from_model(Model model);

// Reads every projector's slide (Light::Projector::file) not read yet. Throws kiln::Error
// "<scene file>: light N ('name'): projector image '<image>': <problem>" for a missing or
// undecodable file.
void load_projector_images(Scene& scene);

// Where the ray from a projector light to x crosses its slide, in kiln UVs (v up; see
// kiln/raster/sample.h), or nothing when x is behind the light or outside the image's rectangle.
std::optional<Vec2> projector_uv(const Light& light, Vec3 x);
// The projector's linear RGB tint towards x (bilinear; 0 outside), (1, 1, 1) without one.
Vec3 projector_tint(const Light& light, Vec3 x);

// Applies options (env) to a scene and validates it; load_scene calls this. Throws kiln::Error.
void apply_scene_options(Scene& scene, const SceneOptions& options);

// Checks lights and environment (finite, non-negative, cones ordered; projectors on spot
// lights only, fov in (0, 180), up not along the direction, a non-empty finite, non-negative slide). Throws kiln::Error
// naming `scene.source` and the light.
void validate_scene(const Scene& scene);

// Equirect image checks shared with env-irradiance: RGB(A), non-empty, finite, non-negative.
void check_environment_image(const Image& image, const std::string& what);

}  // namespace kiln
