// The extension module kiln._kiln; the package kiln (python/kiln/__init__.py) wraps it.
#include "common.h"

#if __has_include(<kiln/version.h>)
#include <kiln/version.h>
#define KILN_PYTHON_HAVE_VERSION_H 1
#endif

namespace {

std::string library_version() {
#ifdef KILN_PYTHON_HAVE_VERSION_H
  return kiln::version();
#else
  return KILN_PROJECT_VERSION;
#endif
}

}  // namespace

PYBIND11_MODULE(_kiln, m) {
  m.doc() = "kiln: texture baking and UV atlases (the C++ library's pipeline layer)";
  // kiln::Error -> kiln.Error (a RuntimeError) with the library's one-line message;
  // kiln::Cancelled -> kiln.Cancelled (a kiln.Error). Translators run latest-registered first.
  static py::exception<kiln::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<kiln::Cancelled> cancelled(m, "Cancelled", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const kiln::Cancelled& e) {
      cancelled(e.what());
    } catch (const kiln::Error& e) {
      error(e.what());
    }
  });
  error.attr("__doc__") = "A kiln failure: the message names the file and the element at fault.";
  cancelled.attr("__doc__") = "A run stopped by its progress callback (it returned False); nothing was written.";
  m.attr("__version__") = library_version();

  kiln::python::bind_model(m);
  kiln::python::bind_image(m);
  kiln::python::bind_param(m);
  kiln::python::bind_bake(m);
  kiln::python::bind_light(m);
}
