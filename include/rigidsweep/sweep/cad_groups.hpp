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
};

/// The groups of a classified model, ordered by their smallest volume tag. `size` is the element
/// size of the estimate (0: cls.size).
std::vector<CadSweepGroup> cad_sweep_groups(const CadClassification& cls, double size = 0.0);

/// Greedy longest-processing-time assignment: groups by decreasing cost (ties: lower index first),
/// each to the rank with the least load so far (ties: lower rank). \returns the rank of each group.
/// \throw InvalidInputError for n_ranks < 1
std::vector<int> assign_groups_to_ranks(std::span<const CadSweepGroup> groups, int n_ranks);

}  // namespace rigidsweep
