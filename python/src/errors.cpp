// The library's typed exceptions as Python classes (one per C++ class, same names), raised with the
// library's message and its context (file, line, element, vertex) as attributes.
#include <rigidsweep/error.hpp>

#include "common.hpp"

namespace rigidsweep::python {
namespace {

// Leaked on purpose: the classes live as long as the interpreter, and destroying Python objects
// from a static destructor after Py_Finalize would crash.
PyObject* error_cls = nullptr;
PyObject* invalid_input_cls = nullptr;
PyObject* parse_cls = nullptr;
PyObject* invalid_mesh_cls = nullptr;
PyObject* handle_cls = nullptr;
PyObject* no_valid_result_cls = nullptr;
PyObject* solver_cls = nullptr;
PyObject* io_cls = nullptr;

PyObject* make_class(py::module_& m, const char* name, std::initializer_list<PyObject*> bases,
                     const char* doc) {
  py::tuple b(bases.size());
  std::size_t i = 0;
  for (PyObject* base : bases) b[i++] = py::reinterpret_borrow<py::object>(base);
  py::dict ns;
  ns["__module__"] = "rigidsweep";
  ns["__doc__"] = doc;
  py::object cls = py::reinterpret_borrow<py::object>(reinterpret_cast<PyObject*>(&PyType_Type))(name, b, ns);
  m.attr(name) = cls;
  return cls.release().ptr();
}

const char* kind_name(ErrorKind k) {
  switch (k) {
    case ErrorKind::invalid_input:
      return "invalid_input";
    case ErrorKind::no_valid_result:
      return "no_valid_result";
    case ErrorKind::io:
      return "io";
    case ErrorKind::internal:
      return "internal";
  }
  return "internal";
}

void raise(PyObject* cls, const Error& e, std::initializer_list<std::pair<const char*, py::object>> attrs) {
  py::object instance = py::reinterpret_borrow<py::object>(cls)(e.what());
  instance.attr("kind") = kind_name(e.kind());
  for (const auto& [name, value] : attrs) instance.attr(name) = value;
  PyErr_SetObject(cls, instance.ptr());
}

py::object id_or_none(std::int64_t id) {
  return id >= 0 ? py::object(py::int_(id)) : py::object(py::none());
}

}  // namespace

void bind_errors(py::module_& m) {
  error_cls = make_class(m, "Error", {PyExc_Exception},
                         "Base of every error the rigidsweep library raises; str(e) is the library's message "
                         "and e.kind its category ('invalid_input', 'no_valid_result', 'io', 'internal').");
  invalid_input_cls =
      make_class(m, "InvalidInputError", {error_cls, PyExc_ValueError},
                 "Bad arguments, option values or input files (the CLI's exit code 1). A ValueError.");
  parse_cls = make_class(m, "ParseError", {invalid_input_cls},
                         "A file that cannot be parsed; str(e) reads 'FILE:LINE: what is wrong'. "
                         "Attributes: file, line (0 when unknown).");
  invalid_mesh_cls =
      make_class(m, "InvalidMeshError", {invalid_input_cls},
                 "A mesh that breaks an invariant (index out of range, zero-area or non-manifold "
                 "element...). Attributes: element, vertex (0-based, or None).");
  handle_cls = make_class(m, "HandleError", {invalid_input_cls},
                          "Handles that cannot be honoured (out of range, repeated, a component without "
                          "enough handles).");
  no_valid_result_cls =
      make_class(m, "NoValidResultError", {error_cls, PyExc_RuntimeError},
                 "The computation ran but no valid result exists or was found (the CLI's exit "
                 "code 2). A RuntimeError. Attribute: element (0-based, or None).");
  solver_cls =
      make_class(m, "SolverError", {no_valid_result_cls},
                 "A sparse factorisation or solve failed; the message names the cause and the vertices.");
  io_cls =
      make_class(m, "IoError", {error_cls, PyExc_OSError},
                 "A file could not be opened, read, written or renamed into place (the CLI's exit code 3). "
                 "An OSError.");
  // Also under the spelling of the issue and of Python 2's builtin; not in __all__ (it would shadow it).
  m.attr("IOError") = py::handle(io_cls);

  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParseError& e) {
      raise(parse_cls, e, {{"file", py::str(e.file())}, {"line", py::int_(e.line())}});
    } catch (const InvalidMeshError& e) {
      raise(invalid_mesh_cls, e, {{"element", id_or_none(e.element())}, {"vertex", id_or_none(e.vertex())}});
    } catch (const HandleError& e) {
      raise(handle_cls, e, {});
    } catch (const InvalidInputError& e) {
      raise(invalid_input_cls, e, {});
    } catch (const SolverError& e) {
      raise(solver_cls, e, {{"element", id_or_none(e.element())}});
    } catch (const NoValidResultError& e) {
      raise(no_valid_result_cls, e, {{"element", id_or_none(e.element())}});
    } catch (const IoError& e) {
      raise(io_cls, e, {});
    } catch (const Error& e) {
      raise(error_cls, e, {});
    }
  });
}

}  // namespace rigidsweep::python
