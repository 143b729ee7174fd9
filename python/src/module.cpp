// The `rigidsweep` Python module (docs/PYTHON.md): numpy arrays in and out, the library's
// exceptions as Python classes. The package python/rigidsweep/__init__.py re-exports it.
#include "common.hpp"

namespace rigidsweep::python {
void bind_io(py::module_& m);
void bind_deform(py::module_& m);
void bind_sweep(py::module_& m);
void bind_quality(py::module_& m);
}  // namespace rigidsweep::python

PYBIND11_MODULE(_rigidsweep, m) {
  namespace rp = rigidsweep::python;
  // Every docstring starts with its own signature line (pybind11's would read `object`).
  rp::py::options options;
  options.disable_function_signatures();
  m.doc() =
      "rigidsweep: as-rigid-as-possible deformation of planar tri/quad meshes and all-hex meshes by "
      "sweeping (C++ library, Python bindings). See docs/PYTHON.md.";
  m.attr("__version__") = rp::version();
  rp::bind_errors(m);
  rp::bind_io(m);
  rp::bind_deform(m);
  rp::bind_sweep(m);
  rp::bind_quality(m);
}
