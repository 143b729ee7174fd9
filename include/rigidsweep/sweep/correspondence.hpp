#pragma once
// Boundary correspondence (docs/METHOD.md §6.1): which point of the target outline each boundary
// node of the source face goes to. Loops are matched (outer to outer, holes by centroid or
// order), orientation is kept, corners are matched first and the other nodes are placed by
// normalised cumulative chord length between matched pairs.
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// How a corner found its partner.
enum class CornerMatch {
  source_corner,       ///< a source corner and a target corner matched with each other
  nearest_suitable,    ///< a target corner took the nearest suitable source node
  nearest_unsuitable,  ///< no suitable node was free: the nearest node was taken anyway
  unmatched,           ///< a source corner (>= 2 elements) left on a smooth part of the target
  target_mesh,         ///< given by the target mesh's boundary nodes
};

std::string_view to_string(CornerMatch m);

/// One line of the corner-match report.
struct CornerReport {
  Index loop = 0;            ///< loop pair (0 = outer)
  Index target_vertex = -1;  ///< index of the corner in its target loop (-1 for `unmatched`)
  Vec2 target_position = Vec2::Zero();
  double target_angle_deg = 180.0;  ///< interior angle of the target outline there
  Index source_node = -1;           ///< source mesh vertex
  Index source_elements = 0;        ///< elements incident to it
  double source_angle_deg = 180.0;  ///< interior angle of the source outline at the node
  bool source_is_corner = false;
  CornerMatch how = CornerMatch::source_corner;
  std::string note;  ///< a sentence for the user
};

/// One matched loop pair.
struct LoopCorrespondence {
  Index source_loop = 0;      ///< index into MeshTopology::boundary_loops
  Index target_loop = 0;      ///< index into the target's loops as given
  std::vector<Index> nodes;   ///< source boundary nodes in loop order (mesh on the left)
  std::vector<Vec2> targets;  ///< their positions on the target outline
  Loop2 target_outline;       ///< the target loop, oriented like the source loop
};

struct Correspondence {
  std::vector<LoopCorrespondence> loops;  ///< the outer pair first
  std::vector<Index> boundary_nodes;      ///< every loop's nodes, concatenated
  std::vector<Vec2> boundary_targets;     ///< and their targets
  std::vector<CornerReport> corners;
  std::vector<std::string> notes;
};

/// Matches the source's boundary loops to target outline loops (outer first; holes either way
/// round) and places every source boundary node on the target outline.
/// \pre source validated (CCW), one component; topo = build_topology(source)
/// \throw InvalidInputError when the loop counts differ (naming both) or the outline is invalid
/// \throw NoValidResultError when a source node with a single element has no convex target corner
///   to land on, or a stretch of the target has more corners than the source has nodes there
Correspondence match_boundaries(const PolyMesh2& source, const MeshTopology& topo,
                                const std::vector<Loop2>& target_loops,
                                HoleMatching holes = HoleMatching::centroid,
                                const CorrespondenceOptions& options = {});

/// The same with a target face mesh: its boundary nodes, in loop order from the best-aligned
/// start, are the targets.
/// \pre target validated
/// \throw InvalidInputError when loop counts or the node counts of matched loops differ
Correspondence match_boundaries_to_mesh(const PolyMesh2& source, const MeshTopology& topo,
                                        const PolyMesh2& target, HoleMatching holes = HoleMatching::centroid,
                                        const CorrespondenceOptions& options = {});

}  // namespace rigidsweep
