#pragma once
// Partitioned output (docs/FORMATS.md, "Partitioned output"): one file per part plus, for VTU, the
// master .pvtu that ParaView opens. Each part keeps its global node and element ids, so the pieces
// can be read back as one mesh. The write is two-phase: every part is staged beside its target
// first, and only once all of them are staged are they renamed into place.
#include <cstdint>
#include <filesystem>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <span>
#include <utility>
#include <vector>

namespace rigidsweep {

/// One part (one MPI rank's share) of a partitioned hex mesh, in local numbering.
struct MeshPart {
  HexMesh mesh;                           ///< local nodes (only those its hexes use) and hexes
  std::vector<std::int64_t> global_node;  ///< per local node: 0-based global node id
  std::vector<std::int64_t> global_hex;   ///< per local hex: 0-based global hex id
  /// Nodes this part shares with other parts: (local node, other part). Empty when parts touch nowhere.
  std::vector<std::pair<Index, int>> shared_nodes;
  int part = 0;  ///< 0-based
  int n_parts = 1;
  std::int64_t n_global_nodes = 0, n_global_hexes = 0;
  /// Number of blocks of the whole mesh (block ids 0..n-1); 0 = unknown, then taken from
  /// mesh.block_names or the largest local block id. Keeps MSH entity and Exodus block ids the same
  /// in every part.
  int n_global_blocks = 0;
  /// The whole mesh's sizes for Nemesis' global tables (`whole_mesh_totals()`); empty vectors when
  /// unknown, and those tables then hold zeros.
  struct Totals {
    std::vector<std::int64_t> block_hexes;     ///< per block id 0..n_global_blocks-1
    std::vector<std::int64_t> surface_faces;   ///< per face group (mesh.surfaces' order)
    std::vector<std::int64_t> surface_nodes;   ///< per face group: its nodes (group_nodes, mid nodes too)
    std::vector<std::int64_t> node_set_nodes;  ///< per node set (mesh.node_sets' order), distinct nodes
  } totals;
};

/// The sizes a part's `totals` should hold, counted on the whole mesh (split_mesh() fills them; a
/// writer that never holds the whole mesh sums the parts' own counts where parts share no node).
MeshPart::Totals whole_mesh_totals(const HexMesh& mesh, int n_blocks);

/// Serial helper (tests, and a one-process partitioned write): splits a mesh by a per-hex part id.
/// A part's local nodes are those its hexes use, in increasing global order; its hexes keep the
/// global order. Every part carries every face group, node set and block name (restricted to its
/// hexes and nodes; a group may be empty), so all parts have the same arrays and groups.
/// \throw InvalidInputError if part_of_hex does not hold one id in 0..n_parts-1 per hex
std::vector<MeshPart> split_mesh(const HexMesh& mesh, std::span<const int> part_of_hex, int n_parts);

/// Files written for `out` by part `part` (e.g. out.pvtu -> out_0.vtu, or out.msh -> out_1.msh ...,
/// out.exo -> out.exo.4.0 ...), and by the master (the .pvtu itself; nothing for msh / exo).
/// `part` = -1 asks for the master's files.
/// \throw InvalidInputError for an extension other than .pvtu .msh .exo, or a part out of range
std::vector<std::filesystem::path> part_paths(const std::filesystem::path& out, int part, int n_parts);

/// Two-phase write: stage_*() writes temporaries beside the targets; commit() renames them into place;
/// destroyed without commit() the temporaries are removed (nothing half-written is ever visible).
class StagedFiles {
public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(StagedFiles&& other) noexcept;
  StagedFiles& operator=(StagedFiles&& other) noexcept;
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;

  /// Renames every staged file onto its target. \throw IoError (the files not yet renamed are removed)
  void commit();
  /// Moves the files of `other` into this set (one commit() for all of them).
  void append(StagedFiles&& other);
  /// The targets, in staging order.
  std::vector<std::filesystem::path> targets() const;
  /// The temporaries (for tests: they exist until commit() or destruction).
  std::vector<std::filesystem::path> temporaries() const;

  /// Reserves a temporary beside `target` (a hidden, uniquely named empty file) and returns its path;
  /// the caller writes the temporary. \throw IoError (missing folder, no permission)
  std::filesystem::path stage(const std::filesystem::path& target);

private:
  struct Entry {
    std::filesystem::path target, staged;
  };
  void discard() noexcept;
  std::vector<Entry> files_;
};

/// Stages part `part.part`'s file(s) for `out` (.pvtu, .msh or .exo; see part_paths).
/// \throw InvalidInputError (unknown extension, an inconsistent part, .exo without Exodus support),
/// IoError; nothing is left behind on a throw
StagedFiles stage_part(const std::filesystem::path& out, const MeshPart& part,
                       const MeshWriteOptions& options = {});
/// The master file part 0 writes beside its piece (.pvtu); for formats without one it stages nothing.
/// The master lists the arrays of part0's piece: every part must carry the same arrays (split_mesh's
/// parts do).
StagedFiles stage_master(const std::filesystem::path& out, const MeshPart& part0,
                         const MeshWriteOptions& options = {});

/// Writes every part and the master in one two-phase write (stage all, then commit all).
void write_partitioned(const std::filesystem::path& out, const std::vector<MeshPart>& parts,
                       const MeshWriteOptions& options = {});

/// Reads a .pvtu and its pieces as one mesh (what read_hex_mesh does for .pvtu): nodes merged by
/// the point array GlobalNodeId when every piece has it (in increasing id order), else the pieces'
/// nodes concatenated; hexes ordered by the cell array GlobalElementId when present, else
/// concatenated in piece order; face groups, blocks, layers and cell fields joined.
/// \throw ParseError naming the .pvtu (and line) or the piece, IoError for a missing piece
HexMesh read_pvtu_hex(const std::filesystem::path& path);

}  // namespace rigidsweep
