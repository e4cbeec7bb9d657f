// kiln.Scene, kiln.load_scene and kiln.bake_scene (light bakes, pipeline/light_bake.h).
#include "result.h"

namespace kiln::python {

TexelSettings texel_settings(const py::dict& d, int default_uv_set);  // bake.cpp
std::vector<MapKind> lighting_maps(const py::handle& maps);            // bake.cpp

namespace {

struct PyScene {
  std::shared_ptr<const Scene> scene;
};

// cli/scene_args.cpp's scene_options.
SceneOptions scene_options(const py::dict& d) {
  SceneOptions o;
  if (given(d, "env")) o.env = to_path(d["env"], "env");
  if (given(d, "env_color")) o.env_color = parse_vec3(d["env_color"], "env_color");
  if (given(d, "env_intensity")) {
    o.env_intensity = get<double>(d, "env_intensity", 1);
    check_non_negative(*o.env_intensity, "env_intensity");
  }
  if (given(d, "env_rotation")) o.env_rotation_deg = get<double>(d, "env_rotation", 0);
  if (o.env && o.env_color) throw py::value_error("env and env_color are two environments: give one");
  return o;
}

bool any_scene_option(const SceneOptions& o) { return o.env || o.env_color || o.env_intensity || o.env_rotation_deg; }

bool is_scene_file(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".json" || ext == ".gltf" || ext == ".glb";
}

// A scene argument: a kiln.Scene (copied), a kiln.Model (every object receives and casts, no
// lights: `kiln bake --low`), or a path: a scene file (.json, .gltf, .glb: `kiln bake --scene`) or
// any other mesh (`kiln bake --low`). `options` (the environment) applied.
Scene scene_arg(const py::handle& h, const SceneOptions& options) {
  if (py::isinstance<PyScene>(h)) {
    Scene s = *h.cast<const PyScene&>().scene;
    if (any_scene_option(options)) run_released([&] { apply_scene_options(s, options); });
    return s;
  }
  if (py::isinstance<PyModel>(h)) {
    Model m = *h.cast<const PyModel&>().model;
    return run_released([&] {
      Scene s = scene_from_model(std::move(m));
      apply_scene_options(s, options);
      return s;
    });
  }
  std::filesystem::path p = to_path(h, "scene");
  return run_released([&] {
    return is_scene_file(p) ? load_scene_or_mesh(p, "", options) : load_scene_or_mesh("", p, options);
  });
}

const char* light_type(LightType t) {
  return t == LightType::Directional ? "directional" : t == LightType::Spot ? "spot" : "point";
}

// cli/cmd_bake.cpp's run_light_bake and cli/scene_args.cpp's apply_scene_flags.
LightBakeSettings light_settings(const py::dict& d, std::vector<MapKind> maps) {
  LightBakeSettings s;
  static_cast<TexelSettings&>(s) = texel_settings(d, -1);  // -1: TEXCOORD_1 where present, else 0
  s.maps = std::move(maps);
  s.samples = get<int>(d, "samples", 64);
  check_range(s.samples, 1, 1 << 20, "samples");
  if (given(d, "target_error") && given(d, "target_rmse"))
    throw py::value_error("target_error and target_rmse are two adaptive targets: give one");
  s.target_error = get<double>(d, "target_error", 0);
  check_non_negative(s.target_error, "target_error");
  s.target_rmse = get<double>(d, "target_rmse", 0);
  check_non_negative(s.target_rmse, "target_rmse");
  s.max_samples = get<int>(d, "max_samples", 1024);  // kiln bake's --max-samples default
  check_range(s.max_samples, 1, 1 << 20, "max_samples");
  s.min_samples = std::min(s.min_samples, s.max_samples);
  s.error_map = get<bool>(d, "error_map", false);
  const bool direct_only = get<bool>(d, "direct_only", false), indirect_only = get<bool>(d, "indirect_only", false);
  if (direct_only && indirect_only) throw py::value_error("direct_only and indirect_only exclude each other");
  s.bounces = get<int>(d, "bounces", 2);
  check_range(s.bounces, 0, 1024, "bounces");
  s.direct = !indirect_only;
  s.indirect = !direct_only;
  s.per_light = get<bool>(d, "per_light", false);
  s.per_object = get<bool>(d, "per_object", false);
  s.directional = get<bool>(d, "directional", false);
  std::string leaks = get<std::string>(d, "leaks", "move");
  check_choice(leaks, "leaks", {"move", "discard", "off"});
  s.leaks = leaks == "off" ? LeakMode::Off : leaks == "discard" ? LeakMode::Discard : LeakMode::Move;
  s.leak_distance = get<double>(d, "leak_distance", 1.0);
  if (!(s.leak_distance >= 0 && s.leak_distance <= 1e6)) throw py::value_error("leak_distance: must be within 0..1e6");
  const long long seed = get<long long>(d, "seed", 0);
  if (seed < 0 || seed > 0xffffffffLL) throw py::value_error("seed: must be within 0..4294967295");
  s.seed = uint32_t(seed);
  s.denoise = get<bool>(d, "denoise", false);
  s.footprint = get<double>(d, "footprint", LightBakeSettings().footprint);
  if (!(s.footprint >= 0 && s.footprint <= 4)) throw py::value_error("footprint: must be within 0..4 (texels)");
  if (s.denoise && s.target_error > 0)
    throw py::value_error("denoise: takes samples or target_rmse, not target_error (its error comes from two halves of them)");
  if (s.denoise && s.target_rmse <= 0 && s.samples < 2) throw py::value_error("denoise: needs samples of 2 or more");
  return s;
}

PyBakeResult bake_scene_py(const py::object& scene, const py::object& maps, const py::dict& d) {
  LightBakeSettings settings = light_settings(d, lighting_maps(maps));
  SceneOptions options = scene_options(d);
  Progress progress(given(d, "progress") ? py::object(d["progress"]) : py::none());
  settings.progress = progress.function();
  Scene s = scene_arg(scene, options);
  const int threads = settings.threads;
  auto b = run_released(progress, [&] {
    return in_arena(threads, [&] {
      auto l = std::make_shared<LightBake>(bake_scene(std::move(s), std::move(settings)));
      l->settings.progress = nullptr;  // the callable is not kept by the result
      return l;
    });
  });
  PyBakeResult r;
  r.threads = threads;
  r.warnings = b->warnings;
  r.light = std::move(b);
  return r;
}

}  // namespace

void bind_light(py::module_& m) {
  py::class_<PyScene>(m, "Scene", "A lit scene: geometry, lights, environment (kiln/bake/scene.h).")
      .def_property_readonly("model", [](const PyScene& s) { return PyModel{std::make_shared<const Model>(s.scene->model)}; },
                             "a copy of the scene's geometry (world transforms in the objects)")
      .def_property_readonly("objects",
                             [](const PyScene& s) {
                               std::vector<std::string> names;
                               for (const Object& o : s.scene->model.objects) names.push_back(o.name);
                               return names;
                             })
      .def_property_readonly("lights",
                             [](const PyScene& s) {
                               py::list out;
                               for (const Light& l : s.scene->lights) {
                                 py::dict d;
                                 d["name"] = l.name;
                                 d["type"] = light_type(l.type);
                                 d["intensity"] = l.intensity;
                                 d["color"] = py::make_tuple(l.color.x, l.color.y, l.color.z);
                                 d["position"] = py::make_tuple(l.position.x, l.position.y, l.position.z);
                                 d["direction"] = py::make_tuple(l.direction.x, l.direction.y, l.direction.z);
                                 out.append(d);
                               }
                               return out;
                             })
      .def_property_readonly("source", [](const PyScene& s) { return s.scene->source.string(); })
      .def_property_readonly("warnings", [](const PyScene& s) { return s.scene->warnings; })
      .def("__repr__", [](const PyScene& s) {
        return "<kiln.Scene '" + s.scene->source.string() + "': " + std::to_string(s.scene->model.objects.size()) +
               " objects, " + std::to_string(s.scene->lights.size()) + " lights>";
      });
  m.def(
      "_load_scene",
      [](const py::object& path, const py::dict& d) {
        SceneOptions options = scene_options(d);
        return PyScene{std::make_shared<const Scene>(scene_arg(path, options))};
      },
      py::arg("path"), py::arg("options"));
  m.def("_bake_scene", &bake_scene_py, py::arg("scene"), py::arg("maps"), py::arg("options"));
}

}  // namespace kiln::python
