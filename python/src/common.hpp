#pragma once
// Shared pieces of the Python module: numpy <-> mesh conversions (zero-copy on the way out where
// the C++ layout allows it), the exception classes, GIL-free runs that still honour Ctrl-C, and
// JSON text -> Python objects.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <chrono>
#include <filesystem>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace rigidsweep::python {

namespace py = pybind11;

// ---- exceptions ----------------------------------------------------------------------------------

/// Creates rigidsweep.Error and its subclasses in `m` and registers the C++ -> Python translator.
void bind_errors(py::module_& m);

/// Raises rigidsweep.InvalidInputError (a ValueError) with `message`.
[[noreturn]] void throw_invalid(const std::string& message);

// ---- arrays in -------------------------------------------------------------------------------------

/// (n, 2) float64 points. \throw InvalidInputError naming `what` for another shape or a non-number
std::vector<Vec2> to_points2(py::handle obj, const char* what = "V");
/// (n, 3) float64 points.
std::vector<Vec3> to_points3(py::handle obj, const char* what = "nodes");

/// Faces from an (m, 3) or (m, 4) integer array (-1 in the 4th column: a triangle) or a list of
/// 3- and 4-vertex lists. Indices are checked against n_vertices (InvalidMeshError naming the face).
std::vector<Face> to_faces(py::handle obj, Index n_vertices, const char* what = "F");

/// (m, 8) hexes, indices checked against n_nodes.
std::vector<Hex> to_hexes(py::handle obj, Index n_nodes, const char* what = "hexes");
/// (m, 4) quads, indices checked against n_nodes.
std::vector<Quad> to_quads(py::handle obj, Index n_nodes, const char* what = "quads");
/// (k,) integer vector (None -> empty).
std::vector<Index> to_index_vector(py::handle obj, const char* what);
/// (k,) float64 vector.
std::vector<double> to_double_vector(py::handle obj, const char* what);

/// V and F as a PolyMesh2 (not validated).
PolyMesh2 to_poly_mesh(py::handle V, py::handle F);

// ---- arrays out ------------------------------------------------------------------------------------

/// The vector's storage handed to numpy without a copy: (n, 2) float64.
py::array points_array(std::vector<Vec2>&& points);
/// (n, 3) float64, no copy.
py::array points_array(std::vector<Vec3>&& points);
/// (m, 3) int32 for all triangles, (m, 4) int32 otherwise (-1 in the last column for a triangle);
/// the quad / mixed layout is the C++ one, so it is not copied.
py::array faces_array(std::vector<Face>&& faces);
/// 1-D arrays without a copy.
py::array vector_array(std::vector<Index>&& v);
py::array vector_array(std::vector<double>&& v);
py::array vector_array(std::vector<std::int64_t>&& v);

/// A view of `data` (rows x cols of T, contiguous) that keeps `owner` alive.
template <class T>
py::array view_array(const T* data, py::ssize_t rows, py::ssize_t cols, py::handle owner) {
  std::vector<py::ssize_t> shape{rows}, strides{static_cast<py::ssize_t>(sizeof(T)) * (cols > 0 ? cols : 1)};
  if (cols > 0) {
    shape.push_back(cols);
    strides.push_back(sizeof(T));
  }
  return py::array(py::dtype::of<T>(), shape, strides, data, owner);
}

/// A rigidsweep.HexMesh object owning `mesh` (its array attributes are views of it).
py::object hex_mesh_object(HexMesh&& mesh);

// ---- running without the GIL ---------------------------------------------------------------------

/// Ctrl-C while the GIL is released: call poll() from the library's progress callbacks (it takes the
/// GIL at most every 20 ms to run Python's signal handlers). Once a handler raised, poll() returns
/// false (the library stops) and rethrow_if_raised() re-raises that exception (KeyboardInterrupt).
class InterruptPoll {
public:
  InterruptPoll() = default;
  InterruptPoll(const InterruptPoll&) = delete;
  InterruptPoll& operator=(const InterruptPoll&) = delete;
  ~InterruptPoll();

  bool poll();
  bool raised() const noexcept { return type_ != nullptr; }
  /// \pre the GIL is held
  void rethrow_if_raised();

private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
  PyObject* type_ = nullptr;
  PyObject* value_ = nullptr;
  PyObject* traceback_ = nullptr;
};

// ---- misc ------------------------------------------------------------------------------------------

/// A str or os.PathLike as a path. \throw InvalidInputError naming `what` otherwise
std::filesystem::path to_path(py::handle obj, const char* what = "path");

/// The name of an object's type, for messages ("float", "ndarray").
std::string type_name(py::handle obj);

/// Scalar keyword arguments. \throw InvalidInputError naming `what` for another type
std::string str_arg(py::handle obj, const char* what);
long long int_arg(py::handle obj, const char* what);
double float_arg(py::handle obj, const char* what);

/// MeshWriteOptions from keyword values (checked by the writers).
MeshWriteOptions write_options(int msh_version, bool binary, int precision);

/// json.loads(text).
py::object json_loads(const std::string& text);

/// The module's version string ("0.1.0").
const char* version();

}  // namespace rigidsweep::python
