#pragma once
// One rank's share of the gathered mesh in local numbering with its global ids (docs/MPI.md).
// The fields are those of MeshPart in io/partitioned.hpp (issue 18's partitioned writers), which
// this branch does not have yet: build_part() is the one place that makes a rank's part, so the
// partitioned output (stage_part / stage_master) plugs in here.
#include <cstdint>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <span>
#include <utility>
#include <vector>

namespace rigidsweep::mpi {

/// What a rank's groups add to the global mesh, known to every rank (gathered from all).
struct GroupSize {
  std::int64_t corner_nodes = 0;  ///< nodes of the linear hexes (all nodes for hex8)
  std::int64_t nodes = 0;         ///< all nodes, mid nodes included
  std::int64_t hexes = 0;
};

/// Where each group's nodes and hexes start in the global mesh (concatenate_cad_results()'s
/// numbering: every group's corner nodes in group order, then every group's mid nodes).
struct GlobalLayout {
  std::vector<std::int64_t> corner_at, mid_at, hex_at;
  std::int64_t n_nodes = 0, n_hexes = 0;
};
GlobalLayout global_layout(std::span<const GroupSize> groups);

struct RankPart {
  HexMesh mesh;                           ///< local nodes and hexes (this rank's groups, in order)
  std::vector<std::int64_t> global_node;  ///< per local node: 0-based global node id
  std::vector<std::int64_t> global_hex;   ///< per local hex: 0-based global hex id
  /// Groups share no CAD entity, so parts share no node: always empty here.
  std::vector<std::pair<Index, int>> shared_nodes;
  int part = 0;
  int n_parts = 1;
  std::int64_t n_global_nodes = 0, n_global_hexes = 0;
};

/// The part of rank `part`: its groups' results (`groups[k]` is group `group_ids[k]`, in increasing
/// group order), concatenated, with the global ids of `layout`.
RankPart build_part(std::vector<CadSweepResult>&& groups, std::span<const std::size_t> group_ids,
                    const GlobalLayout& layout, const CadClassification& cls, int part, int n_parts);

}  // namespace rigidsweep::mpi
