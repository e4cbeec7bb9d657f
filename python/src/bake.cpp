// kiln.bake (geometry maps, pipeline/geometry_bake.h) and kiln.BakeResult.
#include <cmath>

#include "kiln/pipeline/html_report.h"
#include "result.h"

namespace kiln::python {

namespace {

// The map list: known names (parse_map: kiln.Error otherwise), geometry and lighting not mixed.
std::vector<MapKind> map_kinds(const py::handle& maps, bool lighting) {
  std::vector<MapKind> kinds;
  for (const std::string& name : name_list(maps, "maps")) kinds.push_back(parse_map(name));
  if (kinds.empty()) throw py::value_error("maps: no map named");
  for (MapKind k : kinds)
    if (traits(k).lighting != lighting)
      throw py::value_error(std::string("maps: ") + map_name(k) +
                            (lighting ? " is a geometry map: bake it with kiln.bake"
                                      : " is a lighting map: bake it with kiln.bake_scene"));
  return kinds;
}

}  // namespace

// What geometry and light bakes share (cli/cmd_bake.cpp's texel_settings).
TexelSettings texel_settings(const py::dict& d, int default_uv_set) {
  TexelSettings t;
  std::tie(t.width, t.height) = parse_size(given(d, "size") ? py::object(d["size"]) : py::int_(1024), "size");
  t.supersample = get<int>(d, "supersample", 1);
  check_range(t.supersample, 1, 256, "supersample");
  t.padding = get<int>(d, "padding", kDefaultPadding);
  check_range(t.padding, 0, 16384, "padding");
  if (t.padding > std::min(t.width, t.height))
    throw py::value_error("padding " + std::to_string(t.padding) + " is larger than size " +
                          std::to_string(std::min(t.width, t.height)));
  std::string mode = get<std::string>(d, "padding_mode", "flood");
  check_choice(mode, "padding_mode", {"flood", "jump", "push-pull"});
  t.padding_mode = parse_padding_mode(mode);
  t.stitch_seams = get<int>(d, "stitch_seams", 0);
  check_range(t.stitch_seams, 0, 1000, "stitch_seams");
  t.uv_set = get<int>(d, "uv_set", default_uv_set);
  if (given(d, "uv_set")) check_range(t.uv_set, 0, 7, "uv_set");
  t.threads = get<int>(d, "threads", 0);
  check_range(t.threads, 0, 1024, "threads");
  return t;
}

std::vector<MapKind> geometry_maps(const py::handle& maps) { return map_kinds(maps, false); }
std::vector<MapKind> lighting_maps(const py::handle& maps) { return map_kinds(maps, true); }

namespace {

// cli/cmd_bake.cpp's solid_settings: --solid, --solid-frequency, ..., --solid-colors, --solid-axis.
SolidSettings solid_settings(const py::dict& d) {
  SolidSettings s;
  std::string pattern = get<std::string>(d, "solid", "fbm");
  check_choice(pattern, "solid", {"noise", "fbm", "turbulence", "marble", "wood", "cells"});
  s.pattern = parse_solid_pattern(pattern);
  s.frequency = get<double>(d, "solid_frequency", s.frequency);
  if (!(s.frequency > 0) || !std::isfinite(s.frequency)) throw py::value_error("solid_frequency must be > 0");
  s.octaves = get<int>(d, "solid_octaves", s.octaves);
  check_range(s.octaves, 1, 32, "solid_octaves");
  s.lacunarity = get<double>(d, "solid_lacunarity", s.lacunarity);
  if (!(s.lacunarity >= 1 && s.lacunarity <= 16)) throw py::value_error("solid_lacunarity must be within 1..16");
  s.gain = get<double>(d, "solid_gain", s.gain);
  if (!(s.gain >= 0 && s.gain <= 1)) throw py::value_error("solid_gain must be within 0..1");
  s.seed = get<uint32_t>(d, "solid_seed", 0);
  if (given(d, "solid_colors")) {
    std::vector<py::object> ends = py::cast<std::vector<py::object>>(d["solid_colors"]);
    if (ends.size() != 2) throw py::value_error("solid_colors must be two (r, g, b) colours");
    s.color_a = parse_vec3(ends[0], "solid_colors");
    s.color_b = parse_vec3(ends[1], "solid_colors");
  }
  if (given(d, "solid_axis")) s.axis = parse_vec3(d["solid_axis"], "solid_axis");
  if (length(s.axis) == 0) throw py::value_error("solid_axis must not be the zero vector");
  return s;
}

// cli/cmd_bake.cpp's rd_settings: --rd-feed, --rd-kill, --rd-scale, --rd-seed.
SurfaceRdSettings rd_settings(const py::dict& d) {
  SurfaceRdSettings s;
  s.feed = get<double>(d, "rd_feed", s.feed);
  if (!(s.feed > 0 && s.feed <= kRdMaxFeed)) throw py::value_error("rd_feed must be within (0, 0.1]");
  s.kill = get<double>(d, "rd_kill", s.kill);
  if (!(s.kill > 0 && s.kill <= kRdMaxKill)) throw py::value_error("rd_kill must be within (0, 0.1]");
  s.scale = get<double>(d, "rd_scale", s.scale);
  if (!(s.scale > 0) || !std::isfinite(s.scale)) throw py::value_error("rd_scale must be a positive wavelength");
  s.seed = get<uint32_t>(d, "rd_seed", 0);
  return s;
}

// cli/cmd_bake.cpp's ray_settings: extrusion/max_distance, front/back or a cage, never two.
RaySettings ray_settings(const py::dict& d, bool cage) {
  const bool extrusion = given(d, "extrusion") || given(d, "max_distance");
  const bool front_back = given(d, "front") || given(d, "back");
  const bool relative = get<bool>(d, "relative", false);
  if (extrusion && front_back)
    throw py::value_error("extrusion/max_distance and front/back are two ways to bound rays: give one");
  if (cage && front_back) throw py::value_error("cage bounds rays itself: front/back do not apply");
  if (relative && (extrusion || cage)) throw py::value_error("relative applies to front/back only");
  RaySettings rs;
  rs.extrusion = get<double>(d, "extrusion", 0);
  rs.max_distance = get<double>(d, "max_distance", 0);
  rs.front = get<double>(d, "front", 0.02);
  rs.back = get<double>(d, "back", 0.02);
  check_non_negative(rs.extrusion, "extrusion");
  check_non_negative(rs.max_distance, "max_distance");
  check_non_negative(rs.front, "front");
  check_non_negative(rs.back, "back");
  rs.relative = relative || !front_back;  // the defaults are fractions of the high's diagonal
  rs.mode = cage ? RayMode::Cage : extrusion ? RayMode::Extrusion : RayMode::FrontBack;
  return rs;
}

std::pair<double, double> height_range(const py::handle& v) {
  std::vector<double> r;
  if (py::isinstance<py::str>(v)) {
    for (const std::string& item : name_list(v, "height_range")) {
      try {
        size_t used = 0;
        r.push_back(std::stod(item, &used));
        if (used != item.size()) r.push_back(NAN);
      } catch (const std::logic_error&) {
        r.push_back(NAN);
      }
    }
  } else {
    try {
      r = v.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
    }
  }
  if (r.size() != 2 || !std::isfinite(r[0]) || !std::isfinite(r[1]) || !(r[0] < r[1]))
    throw py::value_error("height_range: expected (lo, hi) with lo < hi, got " + std::string(py::repr(v)));
  return {r[0], r[1]};
}

// --high-normal-map on|off: "on"/"off", or a bool.
bool high_normal_map(const py::dict& d) {
  if (!given(d, "high_normal_map")) return true;
  py::object v = d["high_normal_map"];
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>();
  std::string text = get<std::string>(d, "high_normal_map", "on");
  check_choice(text, "high_normal_map", {"on", "off"});
  return text == "on";
}

// cli/cmd_bake.cpp's geometry_settings, from the keywords of kiln.bake.
BakeSettings geometry_settings(const py::dict& d, std::vector<MapKind> maps, bool high, bool cage) {
  if (!high) {
    for (MapKind m : maps)
      if (traits(m).needs_high)
        throw py::value_error(std::string("maps: ") + map_name(m) + " needs high (the mesh to trace rays to)");
    if (cage) throw py::value_error("cage needs high");
    if (given(d, "pairs") && py::len(d["pairs"]) > 0) throw py::value_error("pairs needs high");
  }
  if (given(d, "target_error") && given(d, "target_rmse"))
    throw py::value_error("target_error and target_rmse are two adaptive targets: give one");
  BakeSettings s;
  static_cast<TexelSettings&>(s) = texel_settings(d, 0);
  s.maps = std::move(maps);
  if (given(d, "high_texture")) s.high_texture = to_path(d["high_texture"], "high_texture");
  std::string filter = get<std::string>(d, "filter", "bilinear");
  check_choice(filter, "filter", {"nearest", "bilinear", "trilinear"});
  s.texture_filter = filter == "nearest" ? Filter::Nearest : filter == "trilinear" ? Filter::Trilinear : Filter::Bilinear;
  s.rays = ray_settings(d, cage);
  std::string normal_y = get<std::string>(d, "normal_y", "+");
  check_choice(normal_y, "normal_y", {"+", "-"});
  s.normal_y_down = normal_y == "-";
  s.normal_channels = get<int>(d, "channels", 3);
  if (s.normal_channels != 2 && s.normal_channels != 3) throw py::value_error("channels: 2 or 3 (of the tangent-space normal map)");
  s.high_normal_map = high_normal_map(d);
  if (given(d, "height_range")) s.height_range = height_range(d["height_range"]);
  s.occlusion.distance = get<double>(d, "ao_distance", 0);
  check_non_negative(s.occlusion.distance, "ao_distance");
  s.occlusion.footprint = get<double>(d, "ao_footprint", OcclusionSettings().footprint);
  if (!(s.occlusion.footprint >= 0 && s.occlusion.footprint <= 4))
    throw py::value_error("ao_footprint: must be within 0..4 (texels)");
  s.occlusion.samples = get<int>(d, "samples", 64);
  check_range(s.occlusion.samples, 1, 1 << 20, "samples");
  s.occlusion.target_error = get<double>(d, "target_error", 0);
  check_non_negative(s.occlusion.target_error, "target_error");
  s.occlusion.target_rmse = get<double>(d, "target_rmse", 0);
  check_non_negative(s.occlusion.target_rmse, "target_rmse");
  const int max_samples = get<int>(d, "max_samples", 1024);
  check_range(max_samples, 1, 1 << 20, "max_samples");
  s.occlusion.max_samples = max_samples;
  s.occlusion.min_samples = std::min(s.occlusion.min_samples, max_samples);
  const long long seed = get<long long>(d, "seed", 0);
  if (seed < 0 || seed > 0xffffffffLL) throw py::value_error("seed: must be within 0..4294967295");
  s.occlusion.seed = uint32_t(seed);
  s.occlusion.denoise = get<bool>(d, "denoise", false);
  if (s.occlusion.denoise && s.occlusion.target_error > 0)
    throw py::value_error("denoise: takes samples or target_rmse, not target_error (its error comes from two halves of them)");
  if (s.occlusion.denoise && s.occlusion.target_rmse <= 0 && s.occlusion.samples < 2)
    throw py::value_error("denoise: needs samples of 2 or more");
  s.error_map = get<bool>(d, "error_map", false);
  s.curvature_scale = get<double>(d, "curvature_scale", 0);
  check_non_negative(s.curvature_scale, "curvature_scale");
  std::string id_by = get<std::string>(d, "id_by", "object");
  check_choice(id_by, "id_by", {"object", "material"});
  s.id_source = parse_id_source(id_by);
  s.solid = solid_settings(d);
  s.reaction_diffusion = rd_settings(d);
  if (given(d, "pairs")) {
    for (const py::handle& p : py::reinterpret_borrow<py::iterable>(d["pairs"])) {
      std::string low, hi;
      if (py::isinstance<py::str>(p)) {
        std::string text = p.cast<std::string>();
        size_t eq = text.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
          throw py::value_error("pairs: expected 'LOWNAME=HIGHNAME' or (low, high), got '" + text + "'");
        low = text.substr(0, eq);
        hi = text.substr(eq + 1);
      } else {
        try {
          std::tie(low, hi) = p.cast<std::pair<std::string, std::string>>();
        } catch (const py::cast_error&) {
          throw py::value_error("pairs: expected 'LOWNAME=HIGHNAME' or (low, high), got " + std::string(py::repr(p)));
        }
        if (low.empty() || hi.empty()) throw py::value_error("pairs: empty object name");
      }
      s.pairs.emplace_back(low, hi);
    }
  }
  return s;
}

// cli/cmd_bake.cpp's bake_layout: udim, split_by ("material" or None).
BakeLayout bake_layout(const py::dict& d) {
  BakeLayout layout;
  layout.udim = get<bool>(d, "udim", false);
  const std::string split_by = get<std::string>(d, "split_by", "none");
  check_choice(split_by, "split_by", {"none", "material"});
  layout.split_by = *find_split_by(split_by);
  return layout;
}

PyBakeResult bake(const py::object& low, const py::object& high, const py::object& cage, const py::object& maps,
                  const py::dict& d) {
  if (low.is_none()) throw py::value_error("low: the mesh to bake into is required");
  BakeSettings settings = geometry_settings(d, geometry_maps(maps), !high.is_none(), !cage.is_none());
  const BakeLayout layout = bake_layout(d);
  Progress progress(given(d, "progress") ? py::object(d["progress"]) : py::none());
  settings.progress = progress.function();
  ModelArg l = model_arg(low, "low"), h = model_arg(high, "high"), c = model_arg(cage, "cage");
  const int threads = settings.threads;
  auto b = run_released(progress, [&] {
    return in_arena(threads, [&] {
      // Paths are loaded in the order bake_geometry_files loads them.
      auto lm = l.get();
      auto hm = h.get();
      auto cm = c.get();
      auto g = std::make_shared<GeometryBake>(
          bake_geometry(std::move(lm), std::move(hm), std::move(cm), std::move(settings), layout));
      g->settings.progress = nullptr;  // the callable is not kept by the result
      return g;
    });
  });
  PyBakeResult r;
  r.threads = threads;
  r.warnings = b->warnings;
  r.geometry = std::move(b);
  return r;
}

py::dict maps_of(const py::object& self) {
  const PyBakeResult& r = self.cast<const PyBakeResult&>();
  py::dict out;
  for (const auto& [name, map] : r.maps()) {
    const Image& img = map->image;
    const py::ssize_t f = sizeof(float);
    out[py::str(name)] = view(img.pixels.data(), {img.height, img.width, img.channels},
                                {f * img.width * img.channels, f * img.channels, f}, self);
  }
  return out;
}

py::list write(PyBakeResult& r, const py::object& dir, const py::object& format, const py::object& report,
               const py::object& gltf, bool pack_orm, const py::object& html) {
  OutputOptions out;
  out.dir = to_path(dir, "dir");
  if (!format.is_none()) {
    std::string f = format.cast<std::string>();
    check_choice(f, "format", {"png", "exr", "tif"});
    out.format = f;
  }
  if (!report.is_none()) out.report = to_path(report, "report");
  if (!gltf.is_none()) out.gltf = to_path(gltf, "gltf");
  out.pack_orm = pack_orm;
  const std::filesystem::path html_path = html.is_none() ? std::filesystem::path() : to_path(html, "html");
  std::vector<std::string> added;
  std::vector<WrittenFile> files = run_released([&] {
    return in_arena(r.threads, [&] {
      check_output_dir(out.dir);
      std::vector<WrittenFile> w =
          r.geometry ? write_outputs(*r.geometry, out, &added) : write_outputs(*r.light, out, &added);
      if (!html_path.empty()) {  // --html: after the other files, which it links and embeds
        HtmlOptions ho;
        ho.path = html_path;
        ho.gltf = out.gltf;
        write_html_report(html_path, r.geometry ? html_report(*r.geometry, w, ho) : html_report(*r.light, w, ho));
        w.push_back({html_path, "the HTML report"});
      }
      return w;
    });
  });
  r.warnings.insert(r.warnings.end(), added.begin(), added.end());
  py::list paths;
  for (const WrittenFile& f : files) paths.append(f.path.string());
  return paths;
}

}  // namespace

void bind_bake(py::module_& m) {
  py::class_<PyBakeResult>(m, "BakeResult", "A finished bake: its maps in memory, its report, and write().")
      .def_property_readonly("maps", &maps_of,
                             "dict: map name -> float32 H×W×C array (row 0 at the top, linear values as "
                             "baked), a read-only view of the result's pixels (no copy); with udim or split_by "
                             "the key is the file's path without extension, as 'wood/normal.1002'")
      .def_property_readonly("report",
                             [](const PyBakeResult& r) {
                               return json_loads(r.geometry ? report_json(*r.geometry) : report_json(*r.light));
                             },
                             "dict: the --report JSON")
      .def_property_readonly("warnings", [](const PyBakeResult& r) { return r.warnings; })
      .def_property_readonly("kind", [](const PyBakeResult& r) { return r.geometry ? "geometry" : "light"; })
      .def_property_readonly("uv_set",
                             [](const PyBakeResult& r) { return r.geometry ? r.geometry->settings.uv_set : r.light->uvs.uv_set; },
                             "the UV set baked into")
      .def_property_readonly("message",
                             [](const PyBakeResult& r) { return r.light ? r.light->uvs.message : std::string(); },
                             "light bakes: which lightmap UV set was used and whether it was generated")
      .def("write", &write, py::arg("dir"), py::arg("format") = py::none(), py::arg("report") = py::none(),
           py::arg("gltf") = py::none(), py::arg("pack_orm") = false, py::arg("html") = py::none(),
           "Writes the files `kiln bake --out DIR` writes (maps in their default format or `format`, the "
           "report, the glTF: `--out-gltf`, with the light map as MOZ_lightmap for a light bake; "
           "pack_orm: `--pack-orm`; html: `--html`, the self-contained HTML report, last), atomically; "
           "returns their paths in the order written.")
      .def("__repr__", [](const PyBakeResult& r) {
        std::string names;
        for (const auto& [name, map] : r.maps()) names += (names.empty() ? "" : ", ") + name;
        return "<kiln.BakeResult " + std::string(r.geometry ? "geometry" : "light") + ": " + names + ">";
      });
  m.def("_bake", &bake, py::arg("low"), py::arg("high"), py::arg("cage"), py::arg("maps"), py::arg("options"));
  m.def("map_names", [] {
    std::vector<std::string> names;
    for (const MapTraits& t : map_table()) names.push_back(t.name);
    return names;
  }, "The names kiln.bake (geometry) and kiln.bake_scene (irradiance, lightmap) take.");
}

}  // namespace kiln::python
