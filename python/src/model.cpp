// kiln.Model, kiln.load, Model.from_arrays, Model.objects (numpy views of the snapshot).
#include <cmath>
#include <cstring>

#include "common.h"
#include "kiln/mesh/io.h"
#include "kiln/mesh/normals.h"

namespace kiln::python {

namespace {

static_assert(sizeof(Vec2) == 2 * sizeof(double) && sizeof(Vec3) == 3 * sizeof(double));
static_assert(sizeof(std::array<uint32_t, 3>) == 3 * sizeof(uint32_t));

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// np.asarray(v); ValueError unless it is rows x cols of a numeric kind in `kinds`.
py::array checked_array(const py::handle& v, const char* name, const char* expected, const char* kinds) {
  py::array a = py::module_::import("numpy").attr("asarray")(v);
  const char kind = a.dtype().kind();
  if (a.ndim() != 2 || a.shape(1) != expected[std::strlen(expected) - 1] - '0')
    throw py::value_error(std::string(name) + " must be " + expected + ", got shape " + shape_text(a));
  if (!std::strchr(kinds, kind))
    throw py::value_error(std::string(name) + " must be " + expected + " of " +
                          (std::strchr(kinds, 'f') ? "numbers" : "integers") + ", got dtype " +
                          std::string(py::str(a.dtype())));
  return a;
}

using Doubles = py::array_t<double, py::array::c_style | py::array::forcecast>;

// Per-vertex (rows == vertices) or per-corner (rows == 3 * triangles) values.
template <class V>
CornerAttribute<V> corner_attribute(const py::handle& v, const char* name, const char* expected, size_t vertices,
                                    const std::vector<std::array<uint32_t, 3>>& triangles) {
  constexpr int n = sizeof(V) / sizeof(double);
  Doubles a = Doubles::ensure(checked_array(v, name, expected, "fiu"));
  const size_t rows = size_t(a.shape(0));
  const size_t corners = 3 * triangles.size();
  if (rows != vertices && rows != corners)
    throw py::value_error(std::string(name) + " must be " + expected + " with N = " + std::to_string(vertices) +
                          " (per vertex) or 3M = " + std::to_string(corners) + " (per corner) rows, got " +
                          std::to_string(rows));
  CornerAttribute<V> attr;
  attr.values.resize(rows);
  const double* d = a.data();
  for (size_t i = 0; i < rows; ++i)
    for (int c = 0; c < n; ++c) {
      double x = d[i * n + c];
      if (!std::isfinite(x))
        throw py::value_error(std::string(name) + ": row " + std::to_string(i) + " is not finite");
      reinterpret_cast<double*>(&attr.values[i])[c] = x;
    }
  attr.index.resize(corners);
  for (size_t t = 0; t < triangles.size(); ++t)
    for (int c = 0; c < 3; ++c) attr.index[3 * t + c] = rows == vertices ? triangles[t][c] : uint32_t(3 * t + c);
  return attr;
}

PyModel from_arrays(const py::handle& positions, const py::handle& triangles, const py::handle& uvs,
                    const py::handle& normals, const std::string& name) {
  Object o;
  o.name = name;
  {
    Doubles p = Doubles::ensure(checked_array(positions, "positions", "N×3", "fiu"));
    const size_t n = size_t(p.shape(0));
    if (n == 0) throw py::value_error("positions must be N×3 with N ≥ 1, got shape (0, 3)");
    if (n > UINT32_MAX) throw py::value_error("positions: more than 2^32 - 1 vertices");
    o.positions.resize(n);
    const double* d = p.data();
    for (size_t i = 0; i < n; ++i) {
      if (!std::isfinite(d[3 * i]) || !std::isfinite(d[3 * i + 1]) || !std::isfinite(d[3 * i + 2]))
        throw py::value_error("positions: vertex " + std::to_string(i) + " is not finite (NaN or Inf coordinate)");
      o.positions[i] = {d[3 * i], d[3 * i + 1], d[3 * i + 2]};
    }
  }
  {
    using Ints = py::array_t<long long, py::array::c_style | py::array::forcecast>;
    Ints t = Ints::ensure(checked_array(triangles, "triangles", "M×3", "iu"));
    const size_t m = size_t(t.shape(0));
    if (m == 0) throw py::value_error("triangles must be M×3 with M ≥ 1, got shape (0, 3)");
    o.triangles.resize(m);
    const long long* d = t.data();
    const long long n = (long long)o.positions.size();
    for (size_t i = 0; i < m; ++i)
      for (int c = 0; c < 3; ++c) {
        long long v = d[3 * i + c];
        if (v < 0 || v >= n)
          throw py::value_error("triangles: index " + std::to_string(v) + " of triangle " + std::to_string(i) +
                                " is out of range (" + std::to_string(n) + " positions)");
        o.triangles[i][c] = uint32_t(v);
      }
  }
  if (!uvs.is_none()) o.uvs.push_back(corner_attribute<Vec2>(uvs, "uvs", "N×2", o.positions.size(), o.triangles));
  Model model;
  if (!normals.is_none()) {
    o.normals = corner_attribute<Vec3>(normals, "normals", "N×3", o.positions.size(), o.triangles);
    for (size_t i = 0; i < o.normals.values.size(); ++i) {
      Vec3& v = o.normals.values[i];
      double l = std::sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
      if (!(l > 0)) throw py::value_error("normals: row " + std::to_string(i) + " is the zero vector");
      v = {v.x / l, v.y / l, v.z / l};
    }
  } else {
    compute_vertex_normals(o);  // as load_mesh does for files without normals
    model.objects_with_computed_normals = 1;
  }
  o.source_faces = o.triangles.size();
  model.objects.push_back(std::move(o));
  return PyModel{std::make_shared<const Model>(std::move(model))};
}

// A capsule keeping one snapshot alive: the base object of the views into it.
py::capsule snapshot_owner(const std::shared_ptr<const Model>& m) {
  auto* keep = new std::shared_ptr<const Model>(m);
  return py::capsule(keep, [](void* p) { delete static_cast<std::shared_ptr<const Model>*>(p); });
}

// Per-corner values expanded to (3M, n) float64 (a copy: corners index into the values).
template <class V>
py::object corner_array(const CornerAttribute<V>& a, size_t triangles) {
  if (a.empty()) return py::none();
  constexpr py::ssize_t n = sizeof(V) / sizeof(double);
  py::array_t<double> out({py::ssize_t(3 * triangles), n});
  double* d = out.mutable_data();
  for (size_t i = 0; i < 3 * triangles; ++i) {
    const double* v = reinterpret_cast<const double*>(&a.values[a.index[i]]);
    for (py::ssize_t c = 0; c < n; ++c) d[i * n + c] = v[c];
  }
  return out;
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<PyObjectView>(m, "Object", "One object of a Model: read-only numpy views and copies of its data.")
      .def_property_readonly("name", [](const PyObjectView& o) { return o.object().name; })
      .def_property_readonly(
          "positions",
          [](const PyObjectView& o) {
            const auto& p = o.object().positions;
            return view(reinterpret_cast<const double*>(p.data()), {py::ssize_t(p.size()), 3},
                        {py::ssize_t(sizeof(Vec3)), py::ssize_t(sizeof(double))}, snapshot_owner(o.model));
          },
          "N×3 float64, a read-only view (no copy)")
      .def_property_readonly(
          "triangles",
          [](const PyObjectView& o) {
            const auto& t = o.object().triangles;
            return view(reinterpret_cast<const uint32_t*>(t.data()), {py::ssize_t(t.size()), 3},
                        {py::ssize_t(3 * sizeof(uint32_t)), py::ssize_t(sizeof(uint32_t))}, snapshot_owner(o.model));
          },
          "M×3 uint32 indices into positions, a read-only view (no copy)")
      .def(
          "uvs",
          [](const PyObjectView& o, int set) -> py::object {
            if (!o.object().has_uvs(set)) return py::none();
            return corner_array(o.object().uvs[size_t(set)], o.object().triangle_count());
          },
          py::arg("set") = 0,
          "UV set `set` per triangle corner, 3M×2 float64 (row 3t+c: corner c of triangle t; v up), or None")
      .def("has_uvs", [](const PyObjectView& o, int set) { return o.object().has_uvs(set); }, py::arg("set") = 0)
      .def_property_readonly("uv_sets", [](const PyObjectView& o) { return o.object().uvs.size(); })
      .def_property_readonly(
          "normals",
          [](const PyObjectView& o) { return corner_array(o.object().normals, o.object().triangle_count()); },
          "unit normals per triangle corner, 3M×3 float64, or None")
      .def_property_readonly("triangle_count", [](const PyObjectView& o) { return o.object().triangle_count(); })
      .def("__repr__", [](const PyObjectView& o) {
        return "<kiln.Object '" + o.object().name + "': " + std::to_string(o.object().positions.size()) +
               " vertices, " + std::to_string(o.object().triangle_count()) + " triangles>";
      });

  py::class_<PyModel>(m, "Model", "A mesh: objects of triangles with per-corner UVs and normals.")
      .def_static("from_arrays", &from_arrays, py::arg("positions"), py::arg("triangles"),
                  py::arg("uvs") = py::none(), py::arg("normals") = py::none(), py::arg("name") = "mesh",
                  "A one-object model: positions N×3, triangles M×3 (integers, counter-clockwise), uvs N×2 per "
                  "vertex or 3M×2 per corner (v up), normals N×3 or 3M×3 (default: angle-weighted vertex "
                  "normals, as for files without normals). Raises ValueError for wrong shapes, out-of-range "
                  "indices and non-finite values.")
      .def(
          "save",
          [](const PyModel& self, const py::object& path) {
            std::filesystem::path p = to_path(path, "path");
            run_released([&] { save_mesh(*self.model, p); });
          },
          py::arg("path"), "Writes .obj, .gltf or .glb (by extension), atomically.")
      .def_property_readonly("objects",
                             [](const PyModel& self) {
                               std::vector<PyObjectView> out;
                               for (size_t i = 0; i < self.model->objects.size(); ++i) out.push_back({self.model, i});
                               return out;
                             })
      .def_property_readonly("triangle_count", [](const PyModel& self) { return self.model->triangle_count(); })
      .def_property_readonly("vertex_count", [](const PyModel& self) { return self.model->vertex_count(); })
      .def_property_readonly("source", [](const PyModel& self) { return self.model->source.string(); })
      .def_property_readonly("warnings", [](const PyModel& self) { return self.model->warnings; })
      .def("copy", [](const PyModel& self) { return PyModel{std::make_shared<const Model>(*self.model)}; })
      .def("__repr__", [](const PyModel& self) {
        const Model& md = *self.model;
        return "<kiln.Model" + (md.source.empty() ? std::string() : " '" + md.source.string() + "'") + ": " +
               std::to_string(md.objects.size()) + " objects, " + std::to_string(md.triangle_count()) +
               " triangles>";
      });

  m.def(
      "load",
      [](const py::object& path) {
        std::filesystem::path p = to_path(path, "path");
        return PyModel{run_released([&] { return std::make_shared<const Model>(load_mesh(p)); })};
      },
      py::arg("path"), "Loads a mesh (.obj .ply .off .stl .gltf .glb); raises kiln.Error naming the file.");
}

}  // namespace kiln::python
