#pragma once
// Independent groups of a CAD model's volumes (docs/MPI.md): volumes that share a face, a curve or
// a vertex are in one group, and groups share no CAD entity, so each can be swept on its own (one
// MPI rank's share) and the meshes concatenate. Pure topology (MIT); the sweep is sweep/cad_sweep.hpp.
#include <cstddef>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// One group of volumes that touch (through shared faces, curves or vertices).
struct CadSweepGroup {
  /// Indices into CadClassification::volumes, ascending.
  std::vector<std::size_t> volumes;
  /// Estimated work: per volume the source face's area / size² (quads) × its layers, summed.
  double cost = 0.0;
  /// Per volume (as `volumes`): its share of `cost`.
  std::vector<double> volume_costs;
};

/// The groups of a classified model, ordered by their smallest volume tag. `size` is the element
/// size of the estimate (0: cls.size).
std::vector<CadSweepGroup> cad_sweep_groups(const CadClassification& cls, double size = 0.0);

/// Greedy longest-processing-time assignment: groups by decreasing cost (ties: lower index first),
/// each to the rank with the least load so far (ties: lower rank). \returns the rank of each group.
/// \throw InvalidInputError for n_ranks < 1
std::vector<int> assign_groups_to_ranks(std::span<const CadSweepGroup> groups, int n_ranks);

/// When a group is split across ranks (docs/MPI.md "Split groups").
struct CadSplitOptions {
  bool enabled = true;
  /// A group of two or more volumes is split when its cost exceeds this × (total cost / ranks).
  double above_share = 1.0;
  /// The part of a group's cost that is its surface stage (one rank's), the rest its volumes'
  /// interiors (measured: docs/BENCHMARKS.md "MPI assembly").
  double surface_share = 0.9;
};

/// Where each piece of work goes: whole groups, and for a split group its surface stage (its
/// owner) and each volume's interior.
struct CadRankPlan {
  std::vector<int> group_rank;   ///< per group: the rank that sweeps it, or (split) runs its surface stage
  std::vector<char> split;       ///< per group: 1 if split
  std::vector<int> volume_rank;  ///< per volume of the classification: the rank that fills its interior
};

/// One greedy longest-processing-time assignment over every whole group, every split group's
/// surface stage and every split group's volume interiors (items by decreasing cost, ties: group,
/// then surface before volumes, then volume order; each to the least loaded rank, ties: lower
/// rank). Without split groups it is assign_groups_to_ranks(). `n_volumes`: the classification's.
/// \throw InvalidInputError for n_ranks < 1
CadRankPlan plan_cad_ranks(std::span<const CadSweepGroup> groups, std::size_t n_volumes, int n_ranks,
                           const CadSplitOptions& options = {});

}  // namespace rigidsweep
