#pragma once
// A CAD sweep run group by group (docs/MPI.md): the model is imported and classified once, then
// any subset of its independent groups of volumes (sweep/cad_groups.hpp) is swept, each group in a
// fresh pass, so a group's mesh is the same whichever other groups run in the same process. Part
// of the optional Gmsh module (RIGIDSWEEP_HAVE_GMSH), like sweep/cad_sweep.hpp.
#include <cstddef>
#include <memory>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// Holds Gmsh (one model per process: Gmsh keeps global state) from construction to destruction;
/// other CAD calls in the same process wait for it.
class CadSweepSession {
public:
  /// Reads and classifies spec.file (as classify_cad()) and finds the groups.
  /// \throw as classify_cad()
  explicit CadSweepSession(const CadSweepSpec& spec);
  ~CadSweepSession();
  CadSweepSession(const CadSweepSession&) = delete;
  CadSweepSession& operator=(const CadSweepSession&) = delete;

  const CadClassification& classification() const;
  /// In order of their smallest volume tag.
  const std::vector<CadSweepGroup>& groups() const;
  /// \throw InvalidInputError naming the first volume (in the classification's order) that cannot
  ///   be swept, with the reason (what sweep_cad() says before meshing anything)
  void check_sweepable() const;
  /// One group, swept from a cleared Gmsh mesh and a fresh node store, its hexes checked (and given
  /// their mid nodes for hex20 / hex27). Blocks are the classification's volume indices; the mesh's
  /// block names are not set (concatenate_cad_results() sets them).
  /// \throw as sweep_cad() for the group's volumes (an inverted hex is named within its volume)
  CadSweepResult sweep_group(std::size_t group);
  /// sweep_group() of each, concatenated in the given order.
  CadSweepResult sweep_groups(std::span<const std::size_t> groups);

private:
  struct Impl;
  template <class F>
  auto guarded(F&& f) const;
  std::unique_ptr<Impl> impl_;
};

/// The groups' results joined in the given order (sweep_cad() gives them in group order): nodes
/// (for hex20 / hex27 every part's corner nodes first, then the mid nodes), hexes, layers,
/// blocks (named by the classification), groups, node sets, cell fields, per-volume reports (in
/// the classification's order, worst hexes renumbered), times (summed) and notes.
/// \throw InvalidInputError if the parts mix kinds of hexahedra or cell fields
CadSweepResult concatenate_cad_results(std::vector<CadSweepResult>&& parts, const CadClassification& cls);

}  // namespace rigidsweep
