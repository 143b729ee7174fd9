#pragma once
// Internal: the per-format readers and writers behind the dispatcher (mesh_io.cpp), and the helpers
// they share (buffered output, mesh checks before writing, planar conversion, face matching).
#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <memory>
#include <ostream>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/hex_stream.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace rigidsweep {
struct MeshPart;  // io/partitioned.hpp
}  // namespace rigidsweep

namespace rigidsweep::io_detail {

using std::filesystem::path;

class Cursor;

// ---- per-format entry points (a reader takes a path or a Cursor over bytes in memory) -----------
PolyMesh2 read_obj(const path& p);
PolyMesh2 read_off(const path& p);
PolyMesh2 read_obj(Cursor c);
PolyMesh2 read_off(Cursor c);
void write_obj(const path& p, const PolyMesh2& m, const MeshWriteOptions& o);
void write_off(const path& p, const PolyMesh2& m, const MeshWriteOptions& o);

PolyMesh2 read_msh_poly(const path& p);
HexMesh read_msh_hex(const path& p);
PolyMesh2 read_msh_poly(Cursor c);
HexMesh read_msh_hex(Cursor c);
void write_msh_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o);
/// With `part`, a piece of a partitioned mesh (docs/FORMATS.md "Partitioned output"): global tags,
/// $PartitionedEntities.
void write_msh_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o,
                   const MeshPart* part = nullptr);

PolyMesh2 read_vtk_poly(const path& p);
HexMesh read_vtk_hex(const path& p);
PolyMesh2 read_vtu_poly(const path& p);
HexMesh read_vtu_hex(const path& p);
PolyMesh2 read_vtk_poly(Cursor c);
HexMesh read_vtk_hex(Cursor c);
PolyMesh2 read_vtu_poly(Cursor c);
HexMesh read_vtu_hex(Cursor c);
void write_vtk_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o);
void write_vtk_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o);
void write_vtu_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o);
/// With `part`, a piece of a .pvtu: point data GlobalNodeId, cell data GlobalElementId (Int64).
void write_vtu_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o,
                   const MeshPart* part = nullptr);
/// A .vtu read as a hex mesh, with its point arrays and the names of every cell array (what a
/// .pvtu's pieces are checked against).
struct VtuPiece {
  HexMesh mesh;
  std::vector<std::pair<std::string, std::vector<double>>> point_arrays;
  std::vector<std::string> cell_array_names;
};
VtuPiece read_vtu_hex_piece(const path& p);

void write_inp_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o);
/// With `part`, one file of an Exodus Nemesis set: global id maps and the Nemesis metadata.
void write_exo_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o,
                   const MeshPart* part = nullptr);
bool exodus_built() noexcept;

// ---- output ------------------------------------------------------------------------------------
/// Buffered formatted output onto a stream (one large write every few hundred kB).
class Out {
public:
  Out(std::ostream& os, int precision) : os_(os), precision_(precision) {}
  ~Out() = default;
  Out(const Out&) = delete;
  Out& operator=(const Out&) = delete;

  template <class... A>
  void print(fmt::format_string<A...> f, A&&... a) {
    fmt::format_to(std::back_inserter(buf_), f, std::forward<A>(a)...);
    if (buf_.size() > kFlushAt) flush();
  }
  void text(std::string_view s) {
    buf_.append(s.data(), s.data() + s.size());
    if (buf_.size() > kFlushAt) flush();
  }
  /// A double with the configured precision (17 or more: shortest exact form).
  void real(double v);
  /// Raw bytes of a trivially copyable value in host byte order.
  template <class T>
  void binary(const T& v) {
    const char* p = reinterpret_cast<const char*>(&v);
    buf_.append(p, p + sizeof(T));
    if (buf_.size() > kFlushAt) flush();
  }
  void flush();

private:
  static constexpr std::size_t kFlushAt = std::size_t{1} << 18;
  std::ostream& os_;
  int precision_;
  fmt::memory_buffer buf_;
};

/// \throw InvalidInputError for a precision outside 1..17 or an unknown msh_version
void check_options(const MeshWriteOptions& o);

// ---- checks before writing (a writer never produces a file its own reader rejects) -----------
/// Indices in range, finite coordinates, ids sized 0 or n and positive and unique.
/// \throw InvalidMeshError naming the element / vertex
void check_poly_mesh(const PolyMesh2& m);
/// Indices in range, finite coordinates, per-hex arrays sized 0 or n_hexes, face groups consistent.
void check_hex_mesh(const HexMesh& m);

/// Tags to write: the mesh's ids or 1..n.
std::int64_t point_tag(const PolyMesh2& m, Index i);
std::int64_t face_tag(const PolyMesh2& m, Index f);

// ---- reading helpers ---------------------------------------------------------------------------
/// Drops ids equal to 1..n (that is what empty means), so a mesh without ids reads back equal.
void normalize_ids(std::vector<std::int64_t>& ids);

/// Planar points from 3-D ones. \throw ParseError naming the vertex (and `lines[i]` if given)
/// when z is not constant within 1e-9 of the bounding-box diagonal.
std::vector<Vec2> planar_points(const std::vector<Vec3>& x, const std::vector<std::int64_t>& lines,
                                const std::vector<std::int64_t>& tags, const std::string& file);

/// For quads given by node indices, the (hex, local face) whose face has the same node set, or
/// (-1, -1). Only faces of the listed quads are hashed, so this is cheap for big meshes.
std::vector<std::pair<Index, int>> match_hex_faces(const std::vector<Hex>& hexes,
                                                   const std::vector<Quad>& quads);

/// The hex each quad of the face groups bounds, group after group (FaceGroup::hex, or matched when
/// a group has none). \throw InvalidMeshError naming the group of a quad that bounds no hex
std::vector<Index> face_group_owners(const HexMesh& m);

/// The nodes' bounding box (zero for no nodes): lo, hi.
std::pair<Vec3, Vec3> node_box(const std::vector<Vec3>& nodes);

/// Unique, sorted node indices of a face group.
std::vector<Index> group_nodes(const FaceGroup& g);
/// The same with, on a second-order mesh, the mid-edge (and, hex27, mid-face) nodes of its faces.
std::vector<Index> group_nodes(const HexMesh& m, const FaceGroup& g);

/// A name safe as a single whitespace-free token (VTK legacy arrays, Abaqus labels).
std::string token_name(std::string_view name, std::string_view fallback);

/// Escapes & < > " for XML text and attribute values (SVG, VTU).
std::string xml_escape(std::string_view s);

/// Names of the per-hex arrays in output order: layer, block (when present), then cell_fields.
/// \throw InvalidInputError on duplicate names
struct CellArray {
  std::string name;
  const std::vector<double>* real = nullptr;
  const std::vector<Index>* integer = nullptr;
};
std::vector<CellArray> cell_arrays(const HexMesh& m);

/// A block of a hex mesh (HexMesh::block, block_names): its id, its name and its hexes in mesh order.
struct HexBlock {
  Index id = 0;
  std::string name;
  std::vector<Index> hexes;
};
/// The blocks that hold hexes, by increasing id (an empty `block` is one block 0 holding every
/// hex). A block is named block_names[id], else `block_<id>`; the one block of a mesh with neither
/// several blocks nor names is named `volume_name` (`volume` if empty), as before blocks had names.
std::vector<HexBlock> hex_blocks(const HexMesh& m);
/// True when the mesh is one unnamed block: the writers then write the one volume of old.
bool single_unnamed_block(const HexMesh& m);

/// Partitioned output: the number of blocks of the whole mesh (MeshPart::n_global_blocks, else
/// from block_names and the local block ids; at least 1), and the name of block `id` by the rule
/// of hex_blocks for a mesh of that many blocks.
int part_block_count(const HexMesh& m, const MeshPart& part);
std::string part_block_name(const HexMesh& m, int n_blocks, int id);
// ---- the streamed writer's fixed parts (hex_stream_writer.cpp), made by the in-memory writers' code
/// write_msh_hex()'s binary 4.1 $MeshFormat, $PhysicalNames and $Entities for one unnamed block
/// with these face groups (its length does not depend on the box).
std::string msh41_binary_prelude(const std::vector<std::string>& surfaces, const std::string& volume_name,
                                 const Vec3& lo, const Vec3& hi);
/// A name as write_msh_hex() quotes it.
std::string msh_quoted_name(std::string_view s);
/// write_vtu_hex()'s XML (appended raw, uncompressed) up to the '_' that starts the appended data:
/// the cell arrays (name, VTU type) then face_group, Points, connectivity (`connectivity` Int64
/// entries), offsets, types; each array in the data is a UInt64 byte count then its bytes, in
/// that order.
std::string vtu_appended_head(std::uint64_t np, std::uint64_t nc, const std::vector<std::string>& group_names,
                              const std::vector<std::pair<std::string, std::string>>& cell_arrays,
                              std::uint64_t connectivity);
std::string vtu_appended_tail();
/// A sink writing Exodus II to `tmp` by partial writes (end() closes it; the caller renames).
/// \throw InvalidInputError without Exodus support
std::unique_ptr<HexLayerSink> open_exo_stream(const path& tmp, const path& target);

}  // namespace rigidsweep::io_detail
