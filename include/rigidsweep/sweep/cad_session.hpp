#pragma once
// A CAD sweep run group by group (docs/MPI.md): the model is imported and classified once, then
// any subset of its independent groups of volumes (sweep/cad_groups.hpp) is swept, each group in a
// fresh pass, so a group's mesh is the same whichever other groups run in the same process. Part
// of the optional Gmsh module (RIGIDSWEEP_HAVE_GMSH), like sweep/cad_sweep.hpp.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// What the volume stage of one volume reads (docs/MPI.md "Split groups"): its surface meshes
/// alone (caps and rings, made by the group's surface stage), in a numbering of its own, with the
/// ids those nodes have in the group's mesh. Plain data: it can be sent to another process.
struct CadVolumeSurface {
  std::size_t volume = 0;  ///< index into the classification
  Index layers = 0;
  std::vector<Index> band_start;       ///< first layer of each band of linking faces, then `layers`
  std::vector<Vec3> x;                 ///< its surface nodes (both caps, the rings)
  std::vector<Index> id;               ///< per node of x: its id in the group's mesh
  Index interior_first = 0;            ///< the group id of its first interior node (they follow in a row)
  Index hex_first = 0;                 ///< the group index of its first hex
  std::vector<Quad> quads;             ///< the source quads over cap positions, oriented upward
  std::vector<Index> source, target;   ///< per cap position: its node (index into x) on each cap
  std::vector<Index> boundary, inner;  ///< cap positions on the rim (ascending) and inside (ascending)
  std::vector<Index> rings;  ///< per rim position b: layers + 1 nodes (into x), at b * (layers + 1) + j
  std::vector<Vec2> flat;    ///< the source cap in its best-fit plane, per cap position
  /// Per band, per quad, per edge (band-major, 4 per quad): the CAD face the side quads of the edge
  /// lie on, 0 for a rim edge on none, -1 for an edge inside the cap.
  std::vector<std::int32_t> side_face;
  CadVolumeReport report;  ///< what the surface stage knows: layers, notes, source mesh, projection, caps' SJ
};

/// The surface stage of one group: every surface node, and per volume what its volume stage reads.
struct CadGroupSurface {
  std::vector<Vec3> x;                    ///< the surface nodes
  std::vector<Index> id;                  ///< per surface node: its id in the group's mesh
  Index n_nodes = 0, n_hexes = 0;         ///< of the group's whole mesh (surface + every volume's interior)
  std::vector<CadVolumeSurface> volumes;  ///< in the order they are stacked (the serial sweep's order)
  std::vector<std::string> notes;
  CadSweepTimes times;  ///< surface_meshing, linking, projection, in_gmsh
};

/// The volume stage's result (numbered in the group's mesh): interior nodes, hexes, face groups,
/// the hexes' scaled Jacobians and the volume's report.
struct CadVolumeInterior {
  std::size_t volume = 0;
  Index interior_first = 0, hex_first = 0;
  std::vector<Vec3> x;  ///< interior nodes, ids interior_first, interior_first + 1, ...
  std::vector<Hex> hexes;
  std::vector<Index> layer;
  /// Face groups: one per CAD face its hexes touch (face_tags, ascending), then the volume's
  /// <name>_source, _target, _side groups; hex indices are the group's.
  std::vector<int> face_tags;
  std::vector<FaceGroup> faces;
  std::vector<double> scaled_jacobian;  ///< per hex
  CadVolumeReport report;
  CadSweepTimes times;  ///< layers, assembly, check
};

/// The volume stage of one volume: the interior layers (blend and Laplace correction, or a
/// projection per layer), hexes and face groups, the hexes checked. Needs no CAD model.
/// \throw NoValidResultError for a layer that cannot be made or an inverted hex (named within
///   the volume, as sweep_cad() says it)
CadVolumeInterior sweep_volume_interior(const CadSweepSpec& spec, const CadClassification& cls,
                                        const CadVolumeSurface& surface);

/// A group's result from its surface stage and every volume's interior (in any order): the mesh
/// sweep_cad() makes for the group (hex8; blocks are the classification's volume indices).
/// \throw Error (internal) if a volume is missing or the parts do not fit together
CadSweepResult assemble_cad_group(CadGroupSurface&& surface, std::vector<CadVolumeInterior>&& volumes,
                                  const CadClassification& cls);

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
  /// Only the surface stage of a group (its volumes in stack order): what sweep_group() does before
  /// any interior layer. sweep_group(g) is assemble_cad_group(sweep_group_surfaces(g), the
  /// sweep_volume_interior() of each volume) for hex8.
  /// \throw as sweep_group()
  CadGroupSurface sweep_group_surfaces(std::size_t group);
  const CadSweepSpec& spec() const;
  /// sweep_group() of each, concatenated in the given order.
  CadSweepResult sweep_groups(std::span<const std::size_t> groups);

private:
  struct Impl;
  template <class F>
  auto guarded(F&& f) const;
  /// The group's volumes. \throw InvalidInputError for a group the model does not have
  const std::vector<std::size_t>& group_volumes(std::size_t group) const;
  std::unique_ptr<Impl> impl_;
};

/// The groups' results joined in the given order (sweep_cad() gives them in group order): nodes
/// (for hex20 / hex27 every part's corner nodes first, then the mid nodes), hexes, layers,
/// blocks (named by the classification), groups, node sets, cell fields, per-volume reports (in
/// the classification's order, worst hexes renumbered), times (summed) and notes (the
/// classification's first, then the parts').
/// \throw InvalidInputError if the parts mix kinds of hexahedra or cell fields
CadSweepResult concatenate_cad_results(std::vector<CadSweepResult>&& parts, const CadClassification& cls);

}  // namespace rigidsweep
