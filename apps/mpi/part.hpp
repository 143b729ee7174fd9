#pragma once
// One rank's piece of the mesh, built from the groups that rank swept, with the global ids of the
// gathered mesh (docs/MPI.md "Write"): the MeshPart that stage_part() writes, the same as
// split_mesh() of the gathered mesh would give, without the gathered mesh.
#include <cstdint>
#include <rigidsweep/io/partitioned.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <span>
#include <string>
#include <vector>

namespace rigidsweep::mpi {

/// What a group adds to the global mesh, known to every rank (reduced over all).
struct GroupSize {
  std::int64_t corner_nodes = 0;  ///< nodes of the linear hexes (all nodes for hex8)
  std::int64_t nodes = 0;         ///< all nodes, mid nodes included
  std::int64_t hexes = 0;
  std::int64_t blocks = 0;  ///< largest block id + 1 (0 without block ids)
  std::int64_t nodes_per_hex = 8;
};

/// The size of one group's mesh.
GroupSize group_size(const HexMesh& mesh);

/// The names of a group's face groups, node sets and cell fields, in its mesh's order: the gathered
/// mesh lists every group's face groups and node sets, group after group, and the first group's
/// cell fields (all groups have the same); so does every piece (split_mesh's parts carry them all,
/// empty where the part has none of their elements).
struct GroupNames {
  std::vector<std::string> surfaces, node_sets, cell_fields;
};

/// Where each group's nodes and hexes start in the global mesh (concatenate_cad_results()'s
/// numbering: every group's corner nodes in group order, then every group's mid nodes).
struct GlobalLayout {
  std::vector<std::int64_t> corner_at, mid_at, hex_at;
  std::int64_t n_nodes = 0, n_hexes = 0;
  int n_blocks = 1;  ///< split_mesh()'s count: block names, largest block id + 1, at least 1
  int nodes_per_hex = 8;
};
GlobalLayout global_layout(std::span<const GroupSize> groups, const CadClassification& cls);

/// The part of rank `part`: its groups' results (`groups[k]` is group `group_ids[k]`, in increasing
/// group order), concatenated, with the global ids of `layout`, and every group's face groups and
/// node sets (`names`, per group; empty ones for the groups of other ranks), so that it is
/// split_mesh()'s part `part` of the gathered mesh.
MeshPart build_part(std::vector<CadSweepResult>&& groups, std::span<const std::size_t> group_ids,
                    const GlobalLayout& layout, std::span<const GroupNames> names,
                    const CadClassification& cls, int part, int n_parts);

}  // namespace rigidsweep::mpi
