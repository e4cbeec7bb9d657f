// Argument conversion and the run machinery (progress, cancellation) shared by the bindings.
#include <cmath>
#include <string_view>

#include "common.h"
#include "kiln/mesh/io.h"

namespace kiln::python {

bool given(const py::dict& d, const char* key) { return d.contains(key) && !py::object(d[key]).is_none(); }

std::filesystem::path to_path(const py::handle& h, const char* what) {
  py::object os = py::module_::import("os");
  if (!py::isinstance<py::str>(h) && !py::hasattr(h, "__fspath__"))
    throw py::type_error(std::string(what) + ": expected a path (str or os.PathLike), got " +
                         std::string(py::str(py::type::of(h).attr("__name__"))));
  return std::filesystem::path(os.attr("fsdecode")(h).cast<std::string>());
}

void check_choice(const std::string& value, const char* what, std::initializer_list<const char*> choices) {
  std::string list;
  for (const char* c : choices) {
    if (value == c) return;
    list += (list.empty() ? "" : ", ") + std::string(c);
  }
  throw py::value_error(std::string(what) + ": unknown value '" + value + "' (one of: " + list + ")");
}

void check_range(long long value, long long lo, long long hi, const char* what) {
  if (value < lo || value > hi)
    throw py::value_error(std::string(what) + ": must be within " + std::to_string(lo) + ".." + std::to_string(hi) +
                          ", got " + std::to_string(value));
}

void check_non_negative(double value, const char* what) {
  if (!(value >= 0) || !std::isfinite(value))
    throw py::value_error(std::string(what) + ": must be a finite number >= 0, got " + std::to_string(value));
}

std::pair<int, int> parse_size(const py::handle& size, const char* what) {
  long long w = 0, h = 0;
  auto bad = [&] {
    return py::value_error(std::string(what) + ": expected N, \"WxH\" or (W, H), got " +
                           std::string(py::repr(size)));
  };
  if (py::isinstance<py::bool_>(size)) throw bad();
  if (py::isinstance<py::int_>(size)) {
    w = h = size.cast<long long>();
  } else if (py::isinstance<py::str>(size)) {
    std::string text = size.cast<std::string>();
    size_t x = text.find('x');
    try {
      size_t used = 0;
      w = std::stoll(text.substr(0, x), &used);
      if (used != (x == std::string::npos ? text.size() : x)) throw bad();
      h = w;
      if (x != std::string::npos) {
        h = std::stoll(text.substr(x + 1), &used);
        if (used != text.size() - x - 1) throw bad();
      }
    } catch (const std::logic_error&) {
      throw bad();
    }
  } else if (py::isinstance<py::sequence>(size) && py::len(size) == 2) {
    py::sequence s = py::reinterpret_borrow<py::sequence>(size);
    if (!py::isinstance<py::int_>(s[0]) || !py::isinstance<py::int_>(s[1])) throw bad();
    w = s[0].cast<long long>();
    h = s[1].cast<long long>();
  } else {
    throw bad();
  }
  if (w < 1 || h < 1 || w > 16384 || h > 16384)
    throw py::value_error(std::string(what) + ": must be within 1..16384, got " + std::string(py::repr(size)));
  return {int(w), int(h)};
}

Vec3 parse_vec3(const py::handle& v, const char* what) {
  std::vector<double> c;
  if (py::isinstance<py::str>(v)) {
    for (const std::string& item : name_list(v, what)) {
      try {
        size_t used = 0;
        c.push_back(std::stod(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } catch (const std::logic_error&) {
        throw py::value_error(std::string(what) + ": expected x,y,z, got '" + v.cast<std::string>() + "'");
      }
    }
  } else {
    try {
      c = v.cast<std::vector<double>>();
    } catch (const py::cast_error&) {
      throw py::value_error(std::string(what) + ": expected three numbers, got " + std::string(py::repr(v)));
    }
  }
  if (c.size() != 3 || !std::isfinite(c[0]) || !std::isfinite(c[1]) || !std::isfinite(c[2]))
    throw py::value_error(std::string(what) + ": expected three finite numbers, got " + std::string(py::repr(v)));
  return {c[0], c[1], c[2]};
}

std::vector<std::string> name_list(const py::handle& v, const char* what) {
  std::vector<std::string> out;
  if (py::isinstance<py::str>(v)) {
    std::string text = v.cast<std::string>();
    size_t start = 0;
    while (start <= text.size()) {
      size_t comma = text.find(',', start);
      if (comma == std::string::npos) comma = text.size();
      if (comma > start) out.push_back(text.substr(start, comma - start));
      start = comma + 1;
    }
    return out;
  }
  try {
    return v.cast<std::vector<std::string>>();
  } catch (const py::cast_error&) {
    throw py::type_error(std::string(what) + ": expected a list of names or a comma-separated string, got " +
                         std::string(py::repr(v)));
  }
}

ModelArg model_arg(const py::handle& h, const char* what) {
  if (h.is_none()) return {};
  if (py::isinstance<PyModel>(h)) return {h.cast<const PyModel&>().model, {}};
  return {nullptr, to_path(h, what)};
}

std::shared_ptr<const Model> ModelArg::get() const {
  if (model || path.empty()) return model;
  return std::make_shared<const Model>(load_mesh(path));
}

py::object json_loads(const std::string& text) { return py::module_::import("json").attr("loads")(text); }

// ---- progress --------------------------------------------------------------------------------

struct Progress::State {
  py::object callable;                       // None: only KeyboardInterrupt is checked
  std::optional<py::error_already_set> error;  // raised by the callable (or a signal handler)
  ~State() {
    py::gil_scoped_acquire gil;
    error.reset();
    callable = py::object();
  }
};

Progress::Progress(py::object callable) : state_(std::make_shared<State>()) {
  if (!callable.is_none() && !PyCallable_Check(callable.ptr()))
    throw py::type_error("progress: expected a callable (stage, fraction) -> bool, or None");
  state_->callable = std::move(callable);
}

Progress::~Progress() = default;

ProgressFn Progress::function() const {
  std::shared_ptr<State> st = state_;
  return cancellable([st](std::string_view stage, double fraction) -> bool {
    py::gil_scoped_acquire gil;
    if (st->error) return false;
    if (PyErr_CheckSignals() != 0) {
      st->error.emplace();  // fetches the pending exception (KeyboardInterrupt)
      return false;
    }
    if (st->callable.is_none()) return true;
    try {
      py::object r = st->callable(py::str(stage.data(), stage.size()), fraction);
      return r.ptr() != Py_False;
    } catch (py::error_already_set& e) {
      st->error.emplace(std::move(e));
      return false;
    }
  });
}

void Progress::rethrow_kept_error() {
  if (!state_->error) return;
  py::error_already_set e = std::move(*state_->error);
  state_->error.reset();
  throw e;
}

}  // namespace kiln::python
