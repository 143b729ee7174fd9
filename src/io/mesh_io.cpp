// The dispatcher: the file's extension picks the format (docs/FORMATS.md).
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <rigidsweep/io/svg.hpp>

#include "cursor.hpp"
#include "formats.hpp"

namespace rigidsweep {

namespace {

const char* format_name(MeshFormat f) {
  switch (f) {
    case MeshFormat::obj:
      return "OBJ";
    case MeshFormat::off:
      return "OFF";
    case MeshFormat::msh:
      return "Gmsh MSH";
    case MeshFormat::vtk:
      return "legacy VTK";
    case MeshFormat::vtu:
      return "VTK XML (.vtu)";
    case MeshFormat::inp:
      return "Abaqus";
    case MeshFormat::exo:
      return "Exodus II";
    case MeshFormat::svg:
      return "SVG";
    case MeshFormat::pvtu:
      return "partitioned VTK XML (.pvtu)";
  }
  return "?";
}

}  // namespace

MeshFormat format_from_path(const std::filesystem::path& path) {
  const std::string ext = io_detail::lower(path.extension().string());
  if (ext == ".obj") return MeshFormat::obj;
  if (ext == ".off") return MeshFormat::off;
  if (ext == ".msh") return MeshFormat::msh;
  if (ext == ".vtk") return MeshFormat::vtk;
  if (ext == ".vtu") return MeshFormat::vtu;
  if (ext == ".inp") return MeshFormat::inp;
  if (ext == ".exo" || ext == ".e" || ext == ".ex2") return MeshFormat::exo;
  if (ext == ".svg") return MeshFormat::svg;
  if (ext == ".pvtu") return MeshFormat::pvtu;
  throw InvalidInputError(fmt::format(
      "'{}': unknown mesh file extension '{}' (known: .obj .off .msh .vtk .vtu .pvtu .inp .exo .svg)",
      path.string(), path.extension().string()));
}

PolyMesh2 read_poly_mesh(const std::filesystem::path& path) {
  const MeshFormat f = format_from_path(path);
  switch (f) {
    case MeshFormat::obj:
      return io_detail::read_obj(path);
    case MeshFormat::off:
      return io_detail::read_off(path);
    case MeshFormat::msh:
      return io_detail::read_msh_poly(path);
    case MeshFormat::vtk:
      return io_detail::read_vtk_poly(path);
    case MeshFormat::vtu:
      return io_detail::read_vtu_poly(path);
    default:
      throw InvalidInputError(
          fmt::format("'{}': {} files cannot be read as a planar mesh (read .obj .off .msh .vtk .vtu)",
                      path.string(), format_name(f)));
  }
}

namespace {

io_detail::Cursor memory_cursor(std::string data, const std::string& label) {
  io_detail::Cursor c(label, std::move(data));
  if (c.at_end()) throw ParseError(label, 0, "the file is empty");
  return c;
}

}  // namespace

PolyMesh2 read_poly_mesh_from_memory(std::string data, MeshFormat format, const std::string& label) {
  io_detail::Cursor c = memory_cursor(std::move(data), label);
  switch (format) {
    case MeshFormat::obj:
      return io_detail::read_obj(std::move(c));
    case MeshFormat::off:
      return io_detail::read_off(std::move(c));
    case MeshFormat::msh:
      return io_detail::read_msh_poly(std::move(c));
    case MeshFormat::vtk:
      return io_detail::read_vtk_poly(std::move(c));
    case MeshFormat::vtu:
      return io_detail::read_vtu_poly(std::move(c));
    default:
      throw InvalidInputError(
          fmt::format("'{}': {} data cannot be read as a planar mesh", label, format_name(format)));
  }
}

HexMesh read_hex_mesh_from_memory(std::string data, MeshFormat format, const std::string& label) {
  io_detail::Cursor c = memory_cursor(std::move(data), label);
  switch (format) {
    case MeshFormat::msh:
      return io_detail::read_msh_hex(std::move(c));
    case MeshFormat::vtk:
      return io_detail::read_vtk_hex(std::move(c));
    case MeshFormat::vtu:
      return io_detail::read_vtu_hex(std::move(c));
    default:
      throw InvalidInputError(
          fmt::format("'{}': {} data cannot be read as a hex mesh", label, format_name(format)));
  }
}

void write_poly_mesh(const std::filesystem::path& path, const PolyMesh2& mesh,
                     const MeshWriteOptions& options) {
  const MeshFormat f = format_from_path(path);
  io_detail::check_options(options);
  switch (f) {
    case MeshFormat::obj:
      return io_detail::write_obj(path, mesh, options);
    case MeshFormat::off:
      return io_detail::write_off(path, mesh, options);
    case MeshFormat::msh:
      return io_detail::write_msh_poly(path, mesh, options);
    case MeshFormat::vtk:
      return io_detail::write_vtk_poly(path, mesh, options);
    case MeshFormat::vtu:
      return io_detail::write_vtu_poly(path, mesh, options);
    case MeshFormat::svg:
      return write_svg(path, mesh, {}, {}, {});
    default:
      throw InvalidInputError(
          fmt::format("'{}': a planar mesh cannot be written as {} (write .obj .off .msh .vtk .vtu .svg)",
                      path.string(), format_name(f)));
  }
}

HexMesh read_hex_mesh(const std::filesystem::path& path) {
  const MeshFormat f = format_from_path(path);
  switch (f) {
    case MeshFormat::msh:
      return io_detail::read_msh_hex(path);
    case MeshFormat::vtk:
      return io_detail::read_vtk_hex(path);
    case MeshFormat::vtu:
      return io_detail::read_vtu_hex(path);
    case MeshFormat::pvtu:
      return read_pvtu_hex(path);
    default:
      throw InvalidInputError(
          fmt::format("'{}': {} files cannot be read as a hex mesh (read .msh .vtk .vtu .pvtu)",
                      path.string(), format_name(f)));
  }
}

void write_hex_mesh(const std::filesystem::path& path, const HexMesh& mesh, const MeshWriteOptions& options) {
  const MeshFormat f = format_from_path(path);
  io_detail::check_options(options);
  switch (f) {
    case MeshFormat::msh:
      return io_detail::write_msh_hex(path, mesh, options);
    case MeshFormat::vtu:
      return io_detail::write_vtu_hex(path, mesh, options);
    case MeshFormat::vtk:
      return io_detail::write_vtk_hex(path, mesh, options);
    case MeshFormat::inp:
      return io_detail::write_inp_hex(path, mesh, options);
    case MeshFormat::exo:
      return io_detail::write_exo_hex(path, mesh, options);
    case MeshFormat::pvtu: {
      // One piece: the mesh itself, with its global ids, beside the master.
      return write_partitioned(path, split_mesh(mesh, std::vector<int>(mesh.hexes.size(), 0), 1), options);
    }
    default:
      throw InvalidInputError(
          fmt::format("'{}': a hex mesh cannot be written as {} (write .msh .vtu .pvtu .vtk .inp .exo)",
                      path.string(), format_name(f)));
  }
}

bool has_exodus_support() noexcept {
  return io_detail::exodus_built();
}

}  // namespace rigidsweep
