#pragma once
// Reading and writing meshes, the format chosen by the file's extension (docs/FORMATS.md).
// Vertex order and tags are preserved. Every writer is atomic (io/atomic_file.hpp).
#include <filesystem>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// `pvtu`: a partitioned VTU (a .pvtu master over .vtu pieces; io/partitioned.hpp).
enum class MeshFormat { obj, off, msh, vtk, vtu, inp, exo, svg, pvtu };

/// \throw InvalidInputError for an unknown extension (the message lists the known ones)
MeshFormat format_from_path(const std::filesystem::path& path);

/// How .vtu data arrays are written: ASCII text, inline base64 binary, or raw binary appended after
/// the XML (what ParaView reads fastest).
enum class VtuEncoding { ascii, binary, appended };

struct MeshWriteOptions {
  int msh_version = 41;  ///< 41 (default) or 22
  bool binary = false;   ///< binary MSH (ASCII by default)
  int precision = 17;    ///< significant digits for ASCII coordinates (17 round-trips a double)
  VtuEncoding vtu_encoding = VtuEncoding::ascii;  ///< .vtu data arrays
  bool compress = false;  ///< zlib-compress binary/appended .vtu arrays (vtkZLibDataCompressor)
};

/// Reads a planar tri/quad mesh (.obj .off .msh .vtk .vtu). z must be constant (it is dropped); other
/// element types in the file (lines, points) are skipped, volume elements are an error.
/// The mesh is not validated: call validate_mesh().
/// \throw ParseError naming the file and line, IoError if it cannot be opened
PolyMesh2 read_poly_mesh(const std::filesystem::path& path);

/// Writes a planar mesh (.obj .off .msh .vtk .vtu) at z = 0.
/// \throw IoError, InvalidInputError for a format that cannot hold it
void write_poly_mesh(const std::filesystem::path& path, const PolyMesh2& mesh,
                     const MeshWriteOptions& options = {});

/// Reads a hexahedral mesh (.msh .vtk .vtu, and .pvtu: its pieces joined, io/partitioned.hpp) with
/// its groups where the format has them.
HexMesh read_hex_mesh(const std::filesystem::path& path);

/// The readers over bytes already in memory (fuzzing, embedded data): `format` replaces the
/// extension, `label` stands for the file name in messages. Same errors as the path readers
/// (an empty `data` is a ParseError), never IoError.
PolyMesh2 read_poly_mesh_from_memory(std::string data, MeshFormat format,
                                     const std::string& label = "<memory>");
HexMesh read_hex_mesh_from_memory(std::string data, MeshFormat format, const std::string& label = "<memory>");

/// Writes a hex mesh with its groups and cell fields (.msh .vtu .vtk .inp .exo; .pvtu writes one
/// piece and its master, io/partitioned.hpp writes several).
void write_hex_mesh(const std::filesystem::path& path, const HexMesh& mesh,
                    const MeshWriteOptions& options = {});

/// Whether this build can write Exodus II (.exo); without it write_hex_mesh(".exo") throws
/// InvalidInputError.
bool has_exodus_support() noexcept;

}  // namespace rigidsweep
