// kiln.param: `kiln param` on a Model, the UVs written into it, the --report JSON returned.
#include "common.h"
#include "kiln/pipeline/param.h"

namespace kiln::python {

namespace {

// The options as cli/cmd_param.cpp builds them from the same flags.
ParamOptions param_options(const py::dict& d) {
  ParamOptions o;
  o.method = get<std::string>(d, "method", "lscm");
  check_choice(o.method, "method",
               {"lscm", "arap", "conformal", "authalic", "mvc", "box", "spherical", "cylindrical", "planar"});
  std::tie(o.atlas.width, o.atlas.height) = parse_size(given(d, "size") ? py::object(d["size"]) : py::int_(1024), "size");
  const bool lightmap = get<bool>(d, "lightmap", false);
  if (lightmap && is_projection_method(o.method))
    throw py::value_error("lightmap needs an atlas method (lscm, arap, ..., box)");
  if (given(d, "axis")) o.axis = parse_vec3(d["axis"], "axis");
  if (length(o.axis) == 0) throw py::value_error("axis: must not be the zero vector");
  if (given(d, "center")) o.center = parse_vec3(d["center"], "center");
  if (given(d, "texels_per_unit")) {
    o.atlas.texels_per_unit = get<double>(d, "texels_per_unit", 0);
    if (!(o.atlas.texels_per_unit > 0)) throw py::value_error("texels_per_unit: must be > 0");
  }
  o.atlas.padding = get<int>(d, "padding", 4);
  check_range(o.atlas.padding, 0, 256, "padding");
  o.atlas.max_stretch = get<double>(d, "max_stretch", 4.0);
  if (!(o.atlas.max_stretch >= 1.0 && o.atlas.max_stretch <= 1e9)) throw py::value_error("max_stretch: must be within 1..1e9");
  o.atlas.reparam = get<bool>(d, "reparam", false);
  std::string rotate = get<std::string>(d, "pack_rotate", "free");
  check_choice(rotate, "pack_rotate", {"free", "90", "none"});
  o.atlas.pack_rotate = rotate == "none" ? PackRotate::None : rotate == "90" ? PackRotate::Quarter : PackRotate::Free;
  o.atlas.pack_effort = get<int>(d, "pack_effort", AtlasOptions{}.pack_effort);
  check_range(o.atlas.pack_effort, 1, 64, "pack_effort");
  o.lightmap = lightmap;
  o.uv_set = get<int>(d, "uv_set", -1);
  if (o.uv_set != -1) check_range(o.uv_set, 0, 7, "uv_set");
  o.threads = get<int>(d, "threads", 0);
  check_range(o.threads, 0, 1024, "threads");
  return o;
}

py::object param(PyModel& model, const py::dict& d) {
  ParamOptions options = param_options(d);
  Progress progress(given(d, "progress") ? py::object(d["progress"]) : py::none());
  options.progress = progress.function();
  std::shared_ptr<const Model> before = model.model;
  std::vector<std::string> inputs;
  if (!before->source.empty()) inputs.push_back(before->source.string());
  auto [result, after, report] = run_released(progress, [&] {
    // On a copy: the model changes only when param succeeds, and snapshots others hold stay.
    auto m = std::make_shared<Model>(*before);
    ParamResult r = parametrize(*m, options);
    std::string json = param_report_json(r, options, *m, inputs);
    return std::make_tuple(std::move(r), std::shared_ptr<const Model>(std::move(m)), std::move(json));
  });
  options.progress = nullptr;
  model.model = std::move(after);
  return py::make_tuple(json_loads(report), result.warnings);
}

}  // namespace

void bind_param(py::module_& m) { m.def("_param", &param, py::arg("model"), py::arg("options")); }

}  // namespace kiln::python
