// numpy <-> mesh conversions, Ctrl-C polling and small helpers (common.hpp).
#include <fmt/format.h>

#include <cstring>
#include <limits>
#include <rigidsweep/error.hpp>

#include "common.hpp"

#ifndef RIGIDSWEEP_VERSION
#define RIGIDSWEEP_VERSION "0.1.0"
#endif

namespace rigidsweep::python {

// The zero-copy views below rely on Eigen's fixed-size vectors being plain packed doubles.
static_assert(sizeof(Vec2) == 2 * sizeof(double));
static_assert(sizeof(Vec3) == 3 * sizeof(double));
static_assert(sizeof(Face) == 4 * sizeof(Index));
static_assert(sizeof(Hex) == 8 * sizeof(Index));

namespace {

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;
using Int64Array = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

std::string shape_text(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// A float64 array of shape (n, cols) (or (n,) when cols == 0) from any array-like of numbers.
DoubleArray double_array(py::handle obj, const char* what, py::ssize_t cols) {
  if (obj.is_none() || py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw_invalid(fmt::format("{} must be an array of numbers, got {}", what, type_name(obj)));
  if (py::isinstance<py::array>(obj)) {
    const char kind = py::reinterpret_borrow<py::array>(obj).dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u')
      throw_invalid(fmt::format("{} must be an array of numbers, got dtype {}", what,
                                std::string(py::str(py::reinterpret_borrow<py::array>(obj).dtype()))));
  }
  DoubleArray a = DoubleArray::ensure(obj);
  if (!a) {
    PyErr_Clear();
    throw_invalid(fmt::format("{} must be an array of numbers, got {}", what, type_name(obj)));
  }
  const bool ok = cols == 0 ? a.ndim() == 1 : (a.ndim() == 2 && a.shape(1) == cols);
  if (!ok) {
    if (cols == 0 && a.ndim() == 0) return a.reshape({py::ssize_t{1}});
    throw_invalid(cols == 0 ? fmt::format("{} must have shape (k,), got {}", what, shape_text(a))
                            : fmt::format("{} must have shape (n, {}), got {}", what, cols, shape_text(a)));
  }
  return a;
}

// An int64 array of shape (m, cols) (cols == 0: (m,)) from an integer array or a list of lists.
Int64Array int_array(py::handle obj, const char* what, py::ssize_t cols) {
  if (obj.is_none() || py::isinstance<py::str>(obj) || py::isinstance<py::bytes>(obj))
    throw_invalid(fmt::format("{} must be an array of integers, got {}", what, type_name(obj)));
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    try {
      a = py::module_::import("numpy").attr("asarray")(obj);
    } catch (const py::error_already_set&) {
      throw_invalid(fmt::format("{} must be an array of integers, got {}", what, type_name(obj)));
    }
  }
  const char kind = a.dtype().kind();
  if (kind != 'i' && kind != 'u') {
    // An empty list comes back from numpy as float64.
    if (a.size() == 0)
      return Int64Array(cols == 0 ? std::vector<py::ssize_t>{0} : std::vector<py::ssize_t>{0, cols});
    throw_invalid(
        fmt::format("{} must be an array of integers, got dtype {}", what, std::string(py::str(a.dtype()))));
  }
  const bool ok = cols == 0 ? a.ndim() == 1 : (a.ndim() == 2 && a.shape(1) == cols);
  if (!ok) {
    if (cols == 0 && a.ndim() == 0)
      a = a.reshape({py::ssize_t{1}});
    else
      throw_invalid(cols == 0 ? fmt::format("{} must have shape (k,), got {}", what, shape_text(a))
                              : fmt::format("{} must have shape (m, {}), got {}", what, cols, shape_text(a)));
  }
  return Int64Array::ensure(a);
}

[[noreturn]] void out_of_range(const char* what, std::size_t element, std::int64_t v, Index n) {
  throw InvalidMeshError(
      fmt::format("{}: element {} refers to vertex {}, which is out of range (the mesh has {} "
                  "vertices)",
                  what, element, v, n),
      static_cast<std::int64_t>(element), v);
}

template <std::size_t N>
std::vector<std::array<Index, N>> fixed_cells(py::handle obj, Index n, const char* what) {
  const Int64Array a = int_array(obj, what, static_cast<py::ssize_t>(N));
  const auto r = a.unchecked<2>();
  std::vector<std::array<Index, N>> cells(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i)
    for (std::size_t k = 0; k < N; ++k) {
      const std::int64_t v = r(i, static_cast<py::ssize_t>(k));
      if (v < 0 || v >= n) out_of_range(what, static_cast<std::size_t>(i), v, n);
      cells[static_cast<std::size_t>(i)][k] = static_cast<Index>(v);
    }
  return cells;
}

template <class T>
py::capsule owner_of(std::vector<T>* v) {
  return py::capsule(v, [](void* p) { delete static_cast<std::vector<T>*>(p); });
}

template <class T, class Scalar>
py::array owned_array(std::vector<T>&& values, py::ssize_t cols) {
  auto* v = new std::vector<T>(std::move(values));
  py::capsule owner = owner_of(v);
  const Scalar* data = v->empty() ? nullptr : reinterpret_cast<const Scalar*>(v->data());
  if (data == nullptr) {
    // numpy wants a buffer even for zero rows.
    return cols > 0 ? py::array(py::dtype::of<Scalar>(), std::vector<py::ssize_t>{0, cols})
                    : py::array(py::dtype::of<Scalar>(), std::vector<py::ssize_t>{0});
  }
  return view_array(data, static_cast<py::ssize_t>(v->size()), cols, owner);
}

}  // namespace

void throw_invalid(const std::string& message) {
  throw InvalidInputError(message);
}

std::vector<Vec2> to_points2(py::handle obj, const char* what) {
  const DoubleArray a = double_array(obj, what, 2);
  std::vector<Vec2> points(static_cast<std::size_t>(a.shape(0)));
  if (!points.empty()) std::memcpy(static_cast<void*>(points.data()), a.data(), points.size() * sizeof(Vec2));
  return points;
}

std::vector<Vec3> to_points3(py::handle obj, const char* what) {
  const DoubleArray a = double_array(obj, what, 3);
  std::vector<Vec3> points(static_cast<std::size_t>(a.shape(0)));
  if (!points.empty()) std::memcpy(static_cast<void*>(points.data()), a.data(), points.size() * sizeof(Vec3));
  return points;
}

std::vector<double> to_double_vector(py::handle obj, const char* what) {
  const DoubleArray a = double_array(obj, what, 0);
  return std::vector<double>(a.data(), a.data() + a.size());
}

std::vector<Index> to_index_vector(py::handle obj, const char* what) {
  if (obj.is_none()) return {};
  const Int64Array a = int_array(obj, what, 0);
  std::vector<Index> out(static_cast<std::size_t>(a.size()));
  for (py::ssize_t i = 0; i < a.size(); ++i) {
    const std::int64_t v = a.data()[i];
    if (v < std::numeric_limits<Index>::min() || v > std::numeric_limits<Index>::max())
      throw_invalid(fmt::format("{}[{}] = {} does not fit a 32-bit index", what, i, v));
    out[static_cast<std::size_t>(i)] = static_cast<Index>(v);
  }
  return out;
}

std::vector<Face> to_faces(py::handle obj, Index n, const char* what) {
  std::vector<Face> faces;
  const bool is_list = py::isinstance<py::list>(obj) || py::isinstance<py::tuple>(obj);
  if (is_list) {
    // A list of lists may mix triangles and quads; a rectangular one is read as an array below.
    const py::sequence seq = py::reinterpret_borrow<py::sequence>(obj);
    bool mixed = false;
    std::size_t first = 0;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const py::object item = seq[i];
      if (!py::isinstance<py::sequence>(item) || py::isinstance<py::str>(item))
        throw_invalid(
            fmt::format("{}[{}] must be a list of 3 or 4 vertex indices, got {}", what, i, type_name(item)));
      const std::size_t len = py::len(item);
      if (i == 0) first = len;
      mixed = mixed || len != first;
    }
    if (mixed) {
      faces.resize(seq.size());
      for (std::size_t i = 0; i < seq.size(); ++i) {
        const py::sequence f = seq[i];
        if (f.size() != 3 && f.size() != 4)
          throw_invalid(fmt::format("{}[{}] has {} vertices; a face is a triangle (3) or a quad (4)", what, i,
                                    f.size()));
        for (std::size_t k = 0; k < f.size(); ++k) {
          PyObject* idx = PyNumber_Index(f[k].ptr());
          if (idx == nullptr) {
            PyErr_Clear();
            throw_invalid(fmt::format("{}[{}][{}] must be an integer, got {}", what, i, k, type_name(f[k])));
          }
          const std::int64_t v = PyLong_AsLongLong(idx);
          Py_DECREF(idx);
          if (v < 0 || v >= n) out_of_range(what, i, v, n);
          faces[i][static_cast<int>(k)] = static_cast<Index>(v);
        }
      }
      return faces;
    }
  }
  const bool is_array = py::isinstance<py::array>(obj);
  py::ssize_t cols = 3;
  if (is_array) {
    const auto a = py::reinterpret_borrow<py::array>(obj);
    cols = a.ndim() == 2 ? a.shape(1) : 0;
    if (cols != 3 && cols != 4)
      throw_invalid(fmt::format("{} must have shape (m, 3) or (m, 4), got {}", what, shape_text(a)));
  } else if (is_list && py::len(obj) > 0) {
    cols = static_cast<py::ssize_t>(py::len(py::reinterpret_borrow<py::sequence>(obj)[0]));
  }
  if (cols != 3 && cols != 4) {
    throw_invalid(
        fmt::format("{} must be an (m, 3) or (m, 4) array or a list of 3- and 4-vertex faces", what));
  }
  const Int64Array a = int_array(obj, what, cols);
  const auto r = a.unchecked<2>();
  faces.resize(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    Face& f = faces[static_cast<std::size_t>(i)];
    const int size = cols == 4 && r(i, 3) == -1 ? 3 : static_cast<int>(cols);
    for (int k = 0; k < size; ++k) {
      const std::int64_t v = r(i, k);
      if (v < 0 || v >= n) out_of_range(what, static_cast<std::size_t>(i), v, n);
      f[k] = static_cast<Index>(v);
    }
  }
  return faces;
}

std::vector<Hex> to_hexes(py::handle obj, Index n, const char* what) {
  return fixed_cells<8>(obj, n, what);
}
std::vector<Quad> to_quads(py::handle obj, Index n, const char* what) {
  return fixed_cells<4>(obj, n, what);
}

PolyMesh2 to_poly_mesh(py::handle V, py::handle F) {
  PolyMesh2 mesh;
  mesh.points = to_points2(V, "V");
  mesh.faces = to_faces(F, mesh.n_vertices(), "F");
  return mesh;
}

py::array points_array(std::vector<Vec2>&& points) {
  return owned_array<Vec2, double>(std::move(points), 2);
}
py::array points_array(std::vector<Vec3>&& points) {
  return owned_array<Vec3, double>(std::move(points), 3);
}
py::array vector_array(std::vector<Index>&& v) {
  return owned_array<Index, Index>(std::move(v), 0);
}
py::array vector_array(std::vector<double>&& v) {
  return owned_array<double, double>(std::move(v), 0);
}
py::array vector_array(std::vector<std::int64_t>&& v) {
  return owned_array<std::int64_t, std::int64_t>(std::move(v), 0);
}

py::array faces_array(std::vector<Face>&& faces) {
  bool all_tri = !faces.empty();
  for (const Face& f : faces) all_tri = all_tri && f.size() == 3;
  if (!all_tri) return owned_array<Face, Index>(std::move(faces), 4);
  // Triangles: a compact (m, 3) copy rather than a strided view, which some libraries refuse.
  py::array_t<Index> out(std::vector<py::ssize_t>{static_cast<py::ssize_t>(faces.size()), 3});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < faces.size(); ++i)
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = faces[i][k];
  return out;
}

// ---- Ctrl-C ------------------------------------------------------------------------------------------

InterruptPoll::~InterruptPoll() {
  if (raised() && Py_IsInitialized()) {
    py::gil_scoped_acquire gil;
    Py_XDECREF(type_);
    Py_XDECREF(value_);
    Py_XDECREF(traceback_);
  }
}

bool InterruptPoll::poll() {
  if (raised()) return false;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(20)) return true;
  last_ = now;
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() == 0) return true;
  PyErr_Fetch(&type_, &value_, &traceback_);
  return false;
}

void InterruptPoll::rethrow_if_raised() {
  if (!raised()) return;
  PyErr_Restore(type_, value_, traceback_);
  type_ = value_ = traceback_ = nullptr;
  throw py::error_already_set();
}

std::filesystem::path to_path(py::handle obj, const char* what) {
  if (!py::isinstance<py::str>(obj) && !py::hasattr(obj, "__fspath__"))
    throw_invalid(fmt::format("{} must be a str or os.PathLike, got {}", what, type_name(obj)));
  const py::object s = py::module_::import("os").attr("fsdecode")(obj);
  return std::filesystem::path(s.cast<std::string>());
}

std::string type_name(py::handle obj) {
  return py::str(py::type::of(obj).attr("__name__"));
}

std::string str_arg(py::handle obj, const char* what) {
  if (!py::isinstance<py::str>(obj))
    throw_invalid(fmt::format("{} must be a str, got {}", what, type_name(obj)));
  return obj.cast<std::string>();
}

long long int_arg(py::handle obj, const char* what) {
  PyObject* idx = PyBool_Check(obj.ptr()) ? nullptr : PyNumber_Index(obj.ptr());
  if (idx == nullptr) {
    PyErr_Clear();
    throw_invalid(fmt::format("{} must be an integer, got {}", what, type_name(obj)));
  }
  const long long v = PyLong_AsLongLong(idx);
  Py_DECREF(idx);
  if (v == -1 && PyErr_Occurred()) {
    PyErr_Clear();
    throw_invalid(fmt::format("{} is too large", what));
  }
  return v;
}

double float_arg(py::handle obj, const char* what) {
  if (PyBool_Check(obj.ptr()) || py::isinstance<py::str>(obj) || !PyNumber_Check(obj.ptr()))
    throw_invalid(fmt::format("{} must be a number, got {}", what, type_name(obj)));
  const double v = PyFloat_AsDouble(obj.ptr());
  if (v == -1.0 && PyErr_Occurred()) {
    PyErr_Clear();
    throw_invalid(fmt::format("{} must be a number, got {}", what, type_name(obj)));
  }
  return v;
}

MeshWriteOptions write_options(int msh_version, bool binary, int precision) {
  // The writers check the values themselves (io/common.cpp), with the library's message.
  MeshWriteOptions o;
  o.msh_version = msh_version;
  o.binary = binary;
  o.precision = precision;
  return o;
}

py::object json_loads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

const char* version() {
  return RIGIDSWEEP_VERSION;
}

}  // namespace rigidsweep::python
