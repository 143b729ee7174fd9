// Mesh reading and writing (io/mesh_io.hpp) and the HexMesh class.
#include <fmt/format.h>

#include <memory>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>

#include "common.hpp"

namespace rigidsweep::python {
namespace {

using HexMeshPtr = std::shared_ptr<HexMesh>;

const HexMesh& hex_of(const py::object& self) {
  return *self.cast<HexMeshPtr>();
}

template <class T>
py::array vector_view(const std::vector<T>& v, py::ssize_t cols, const py::object& owner) {
  if (v.empty()) {
    return cols > 0 ? py::array(py::dtype::of<T>(), std::vector<py::ssize_t>{0, cols})
                    : py::array(py::dtype::of<T>(), std::vector<py::ssize_t>{0});
  }
  return view_array(v.data(), static_cast<py::ssize_t>(v.size()), cols, owner);
}

template <class Cell>
py::array cells_view(const std::vector<Cell>& v, const py::object& owner) {
  constexpr py::ssize_t n = std::tuple_size_v<Cell>;
  if (v.empty()) return py::array(py::dtype::of<Index>(), std::vector<py::ssize_t>{0, n});
  return view_array(v.front().data(), static_cast<py::ssize_t>(v.size()), n, owner);
}

py::array points_view(const std::vector<Vec3>& v, const py::object& owner) {
  if (v.empty()) return py::array(py::dtype::of<double>(), std::vector<py::ssize_t>{0, 3});
  return view_array(v.front().data(), static_cast<py::ssize_t>(v.size()), 3, owner);
}

HexMesh hex_mesh_from(py::handle nodes, py::handle hexes, py::handle layer, py::handle block) {
  HexMesh m;
  m.nodes = to_points3(nodes, "nodes");
  m.hexes = to_hexes(hexes, m.n_nodes(), "hexes");
  m.layer = to_index_vector(layer, "layer");
  m.block = to_index_vector(block, "block");
  if (!m.layer.empty() && m.layer.size() != m.hexes.size())
    throw_invalid(fmt::format("layer has {} values for {} hexes", m.layer.size(), m.hexes.size()));
  if (!m.block.empty() && m.block.size() != m.hexes.size())
    throw_invalid(fmt::format("block has {} values for {} hexes", m.block.size(), m.hexes.size()));
  return m;
}

void write_hex(const std::filesystem::path& path, const HexMesh& mesh, const MeshWriteOptions& options) {
  py::gil_scoped_release release;
  write_hex_mesh(path, mesh, options);
}

constexpr const char* write_options_doc =
    "msh_version: 41 (default) or 22, for .msh files. binary: binary .msh (default ASCII).\n"
    "precision: significant digits of ASCII coordinates (default 17, which round-trips a float64).\n";

}  // namespace

py::object hex_mesh_object(HexMesh&& mesh) {
  return py::cast(std::make_shared<HexMesh>(std::move(mesh)));
}

void bind_io(py::module_& m) {
  py::class_<HexMesh, HexMeshPtr> cls(m, "HexMesh", R"doc(
An all-hexahedral mesh with its groups, as sweep() builds it and read_hex_mesh() reads it.

HexMesh(nodes, hexes, layer=None, block=None)

nodes: (n, 3) float64; hexes: (m, 8) int, node order as VTK and Gmsh (bottom quad 0-1-2-3, top
quad 4-5-6-7 above it); layer, block: optional (m,) ints (sweep layer and block of each hex).

The array attributes are views of the mesh (no copy): editing them in place edits the mesh, e.g.
mesh.nodes[:, 2] *= 2 before mesh.write(...). They cannot be replaced.
)doc");
  cls.def(py::init([](py::handle nodes, py::handle hexes, py::handle layer, py::handle block) {
            return std::make_shared<HexMesh>(hex_mesh_from(nodes, hexes, layer, block));
          }),
          py::arg("nodes"), py::arg("hexes"), py::arg("layer") = py::none(), py::arg("block") = py::none());
  cls.def_property_readonly(
      "nodes", [](const py::object& self) { return points_view(hex_of(self).nodes, self); },
      "(n, 3) float64 node positions (a view).");
  cls.def_property_readonly(
      "hexes", [](const py::object& self) { return cells_view(hex_of(self).hexes, self); },
      "(m, 8) int32 node indices of each hex (a view).");
  cls.def_property_readonly(
      "nodes_per_hex", [](const HexMesh& h) { return h.nodes_per_hex; },
      "8 for linear hexes, 20 or 27 for second-order ones (sweep's \"order\": 2).");
  cls.def_property_readonly(
      "second_order_hexes",
      [](const py::object& self) -> py::object {
        const HexMesh& h = hex_of(self);
        if (h.nodes_per_hex == 8) return py::array(py::dtype::of<Index>(), std::vector<py::ssize_t>{0, 0});
        const py::object all = cells_view(h.hexes2, self);  // (m, 27)
        return all.attr("__getitem__")(
            py::make_tuple(py::slice(py::none(), py::none(), py::none()), py::slice(0, h.nodes_per_hex, 1)));
      },
      "(m, 20) or (m, 27) int32 node indices of each second-order hex in Gmsh's node order (corners\n"
      "first, as in hexes; a view); (0, 0) for a linear mesh.");
  cls.def_property_readonly(
      "layer", [](const py::object& self) { return vector_view(hex_of(self).layer, 0, self); },
      "(m,) int32 sweep layer of each hex (0-based); empty if unknown.");
  cls.def_property_readonly(
      "block", [](const py::object& self) { return vector_view(hex_of(self).block, 0, self); },
      "(m,) int32 block of each hex; empty means one block.");
  cls.def_property_readonly(
      "surfaces",
      [](const py::object& self) {
        py::dict d;
        for (const FaceGroup& g : hex_of(self).surfaces) {
          py::dict s;
          s["quads"] = cells_view(g.quads, self);
          s["hex"] = vector_view(g.hex, 0, self);
          s["local_face"] = vector_view(g.local_face, 0, self);
          d[py::str(g.name)] = s;
        }
        return d;
      },
      "Boundary groups: {name: {'quads': (k, 4) node indices, outward-facing, 'hex': (k,) hex of each quad,\n"
      "'local_face': (k,) local face 0..5 (Exodus side numbering minus one)}}.");
  cls.def_property_readonly(
      "node_sets",
      [](const py::object& self) {
        py::dict d;
        for (const NodeGroup& g : hex_of(self).node_sets) d[py::str(g.name)] = vector_view(g.nodes, 0, self);
        return d;
      },
      "Node groups: {name: (k,) node indices}.");
  cls.def_property_readonly(
      "cell_fields",
      [](const py::object& self) {
        py::dict d;
        for (const CellField& f : hex_of(self).cell_fields)
          d[py::str(f.name)] = vector_view(f.values, 0, self);
        return d;
      },
      "Per-hex values written as cell data (VTU) or element data (MSH): {name: (m,) float64}.");
  cls.def_property_readonly(
      "volume_name", [](const HexMesh& h) { return h.volume_name; }, "Name of the volume group.");
  cls.def_property_readonly("n_nodes", &HexMesh::n_nodes, "Number of nodes.");
  cls.def_property_readonly("n_hexes", &HexMesh::n_hexes, "Number of hexes.");
  cls.def(
      "write",
      [](const HexMesh& h, py::handle path, int msh_version, bool binary, int precision) {
        write_hex(to_path(path), h, write_options(msh_version, binary, precision));
      },
      py::arg("path"), py::kw_only(), py::arg("msh_version") = 41, py::arg("binary") = false,
      py::arg("precision") = 17,
      (std::string(
           "write(path, *, msh_version=41, binary=False, precision=17)\n\n"
           "Writes the mesh with its groups and cell fields (.msh .vtu .vtk .inp .exo, by extension),\n"
           "atomically (a temporary file renamed into place).\n") +
       write_options_doc + "Raises IoError, InvalidInputError (an extension that cannot hold hexes).")
          .c_str());
  cls.def("__repr__", [](const HexMesh& h) {
    return fmt::format("<rigidsweep.HexMesh: {} nodes, {} hexes, {} surfaces>", h.n_nodes(), h.n_hexes(),
                       h.surfaces.size());
  });

  m.def(
      "read_mesh",
      [](py::handle path, bool ids) -> py::object {
        const std::filesystem::path p = to_path(path);
        PolyMesh2 mesh;
        {
          py::gil_scoped_release release;
          mesh = read_poly_mesh(p);
        }
        py::array V = points_array(std::move(mesh.points));
        py::array F = faces_array(std::move(mesh.faces));
        if (!ids) return py::make_tuple(V, F);
        return py::make_tuple(V, F, vector_array(std::move(mesh.point_ids)),
                              vector_array(std::move(mesh.face_ids)));
      },
      py::arg("path"), py::kw_only(), py::arg("ids") = false,
      R"doc(read_mesh(path, *, ids=False) -> (V, F) or (V, F, point_ids, face_ids)

Reads a planar triangle, quad or mixed mesh (.obj .off .msh .vtk .vtu, by extension), in file order.

V: (n, 2) float64 (z must be constant in the file; it is dropped).
F: (m, 3) int32 when every face is a triangle, else (m, 4) int32 with -1 in the last column of each
   triangle (the library's own layout, handed over without a copy).
With ids=True also the file's node and element tags ((n,) and (m,) int64; empty when the format has
none, meaning 1..n), which write_mesh() writes back.

The mesh is not validated (deform() and Deformer do that). Lines and points in the file are
skipped; volume elements are an error.
Raises ParseError ('FILE:LINE: ...'), IoError.)doc");

  m.def(
      "write_mesh",
      [](py::handle path, py::handle V, py::handle F, py::handle point_ids, py::handle face_ids,
         int msh_version, bool binary, int precision) {
        const std::filesystem::path p = to_path(path);
        PolyMesh2 mesh = to_poly_mesh(V, F);
        if (!point_ids.is_none()) {
          const std::vector<Index> ids = to_index_vector(point_ids, "point_ids");
          mesh.point_ids.assign(ids.begin(), ids.end());
        }
        if (!face_ids.is_none()) {
          const std::vector<Index> ids = to_index_vector(face_ids, "face_ids");
          mesh.face_ids.assign(ids.begin(), ids.end());
        }
        const MeshWriteOptions o = write_options(msh_version, binary, precision);
        py::gil_scoped_release release;
        write_poly_mesh(p, mesh, o);
      },
      py::arg("path"), py::arg("V"), py::arg("F"), py::kw_only(), py::arg("point_ids") = py::none(),
      py::arg("face_ids") = py::none(), py::arg("msh_version") = 41, py::arg("binary") = false,
      py::arg("precision") = 17,
      (std::string(
           "write_mesh(path, V, F, *, point_ids=None, face_ids=None, msh_version=41, binary=False,\n"
           "           precision=17)\n\n"
           "Writes a planar mesh at z = 0 (.obj .off .msh .vtk .vtu, by extension), atomically.\n\n"
           "V: (n, 2) float64. F: (m, 3) or (m, 4) ints (-1 in the 4th column: a triangle), or a list of\n"
           "3- and 4-vertex lists. point_ids, face_ids: tags to write (.msh), default 1..n.\n") +
       write_options_doc + "Raises IoError, InvalidInputError, InvalidMeshError (an index out of range).")
          .c_str());

  m.def(
      "read_hex_mesh",
      [](py::handle path) {
        const std::filesystem::path p = to_path(path);
        HexMesh mesh;
        {
          py::gil_scoped_release release;
          mesh = read_hex_mesh(p);
        }
        return hex_mesh_object(std::move(mesh));
      },
      py::arg("path"),
      R"doc(read_hex_mesh(path) -> HexMesh

Reads a hexahedral mesh (.msh .vtk .vtu .pvtu, by extension) with its groups where the format has them.
Raises ParseError, IoError.)doc");

  m.def(
      "write_hex_mesh",
      [](py::handle path, py::handle mesh, py::handle hexes, py::handle layer, int msh_version, bool binary,
         int precision) {
        const std::filesystem::path p = to_path(path);
        const MeshWriteOptions o = write_options(msh_version, binary, precision);
        if (py::isinstance<HexMesh>(mesh)) {
          if (!hexes.is_none() || !layer.is_none())
            throw_invalid("write_hex_mesh(path, mesh) takes a HexMesh alone, or nodes and hexes arrays");
          write_hex(p, *mesh.cast<HexMeshPtr>(), o);
          return;
        }
        if (hexes.is_none()) throw_invalid("write_hex_mesh(path, nodes, hexes): hexes is missing");
        write_hex(p, hex_mesh_from(mesh, hexes, layer, py::none()), o);
      },
      py::arg("path"), py::arg("mesh"), py::arg("hexes") = py::none(), py::kw_only(),
      py::arg("layer") = py::none(), py::arg("msh_version") = 41, py::arg("binary") = false,
      py::arg("precision") = 17,
      (std::string(
           "write_hex_mesh(path, mesh, hexes=None, *, layer=None, msh_version=41, binary=False,\n"
           "               precision=17)\n\n"
           "Writes a hex mesh (.msh .vtu .pvtu .vtk .inp .exo, by extension), atomically: either a HexMesh\n"
           "(with its groups and cell fields) or nodes ((n, 3) float64) and hexes ((m, 8) ints) arrays,\n"
           "with an optional per-hex layer.\n") +
       write_options_doc + "Raises IoError, InvalidInputError.")
          .c_str());

  m.def("has_exodus_support", &has_exodus_support,
        "has_exodus_support() -> bool\n\nWhether this build writes Exodus II (.exo) files.");
}

}  // namespace rigidsweep::python
