// What the binding's translation units share: the wrapped types, argument conversion, and the
// way a long kiln call runs (GIL released, progress callback, cancellation).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <tbb/task_arena.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "kiln/mesh/error.h"
#include "kiln/mesh/math.h"
#include "kiln/mesh/model.h"
#include "kiln/mesh/progress.h"

namespace py = pybind11;

namespace kiln::python {

// A Model as Python sees it: an immutable snapshot behind a shared pointer. Calls that change
// the model (param) work on a copy and swap it in when they succeed, so a bake or a numpy view
// holding the old snapshot never sees it change under it, and a failed call changes nothing.
struct PyModel {
  std::shared_ptr<const Model> model;
};

// One object of a model snapshot (Model.objects[i]).
struct PyObjectView {
  std::shared_ptr<const Model> model;
  size_t index = 0;
  const Object& object() const { return model->objects[index]; }
};

// ---- arguments -----------------------------------------------------------------------------

// The value of `key` in the options dict, or `fallback` when absent or None.
template <class T>
T get(const py::dict& d, const char* key, T fallback) {
  if (!d.contains(key)) return fallback;
  py::object v = d[key];
  if (v.is_none()) return fallback;
  try {
    return v.cast<T>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(key) + ": expected " + py::type_id<T>() + ", got " +
                         std::string(py::str(py::type::of(v).attr("__name__"))));
  }
}
// True when `key` is present and not None.
bool given(const py::dict& d, const char* key);
// A path argument (str or os.PathLike).
std::filesystem::path to_path(const py::handle& h, const char* what);
// `value` must be one of `choices`, else ValueError naming `what` and the choices.
void check_choice(const std::string& value, const char* what, std::initializer_list<const char*> choices);
// Integer in [lo, hi], else ValueError naming `what`.
void check_range(long long value, long long lo, long long hi, const char* what);
void check_non_negative(double value, const char* what);
// N (square), "WxH", "N", or a (W, H) pair; each in 1..16384.
std::pair<int, int> parse_size(const py::handle& size, const char* what);
// (x, y, z) sequence or "x,y,z".
Vec3 parse_vec3(const py::handle& v, const char* what);
// A list of names, or one comma-separated string (empty items dropped).
std::vector<std::string> name_list(const py::handle& v, const char* what);

// A Model argument: a kiln.Model, or a path to load (None: neither).
struct ModelArg {
  std::shared_ptr<const Model> model;
  std::filesystem::path path;
  // The model, loaded when given as a path (call with the GIL released).
  std::shared_ptr<const Model> get() const;
};
ModelArg model_arg(const py::handle& h, const char* what);

// ---- running -------------------------------------------------------------------------------

// The progress callback of one run. The ProgressFn it makes (cancellable()) calls the Python
// callable with the GIL acquired; returning False cancels; a Python exception raised by it (or a
// pending KeyboardInterrupt, checked at each call even without a callable) is kept and cancels
// the run, and rethrow() raises it again once kiln has unwound.
class Progress {
 public:
  explicit Progress(py::object callable);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  ProgressFn function() const;
  // With the GIL held: raises the Python error kept from the callback, if any.
  void rethrow_kept_error();

 private:
  struct State;
  std::shared_ptr<State> state_;
};

// Runs f() with the GIL released. kiln::Cancelled caused by a Python error in the callback
// becomes that error again; other exceptions pass (translated by the module's translators).
template <class F>
auto run_released(Progress& progress, F&& f) -> decltype(f()) {
  try {
    py::gil_scoped_release release;
    return f();
  } catch (const Cancelled&) {
    progress.rethrow_kept_error();
    throw;
  }
}
template <class F>
auto run_released(F&& f) -> decltype(f()) {
  py::gil_scoped_release release;
  return f();
}

// f() in a TBB arena of `threads` workers (0: the default, all cores): what the libraries do
// not run in an arena of their own (loading, writing) keeps to the `threads` asked for too, as
// it does under the CLI's --threads.
template <class F>
auto in_arena(int threads, F&& f) -> decltype(f()) {
  if (threads <= 0) return f();
  tbb::task_arena arena(threads);
  return arena.execute(std::forward<F>(f));
}

// json.loads(text)
py::object json_loads(const std::string& text);

// A read-only numpy view of `data` (shape, strides in bytes), kept alive by `owner`.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, std::vector<py::ssize_t> strides, py::handle owner,
               bool writeable = false) {
  py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data, owner);
  if (!writeable) a.attr("setflags")(py::arg("write") = false);
  return a;
}
// A numpy array owning a heap object (`holder`) whose storage `data` points into.
template <class Holder, class T>
py::array owning_array(std::unique_ptr<Holder> holder, const T* data, std::vector<py::ssize_t> shape,
                       bool writeable) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t s = sizeof(T);
  for (size_t i = shape.size(); i-- > 0;) {
    strides[i] = s;
    s *= shape[i];
  }
  Holder* raw = holder.release();
  py::capsule owner(raw, [](void* p) { delete static_cast<Holder*>(p); });
  return view(data, std::move(shape), std::move(strides), owner, writeable);
}

// ---- bindings, one function per translation unit -------------------------------------------
void bind_model(py::module_& m);
void bind_image(py::module_& m);
void bind_param(py::module_& m);
void bind_bake(py::module_& m);
void bind_light(py::module_& m);

}  // namespace kiln::python
