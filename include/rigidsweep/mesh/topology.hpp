#pragma once
// Validation and topology of planar meshes: orientation, manifoldness, components, boundary loops,
// ordered one-rings and boundary corners.
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

struct ValidationOptions {
  /// Flip faces to one consistent counter-clockwise orientation instead of throwing.
  bool fix_orientation = true;
  /// A face with |area| <= tol * bbox_diagonal^2 is degenerate.
  double degenerate_area_tol = 1e-14;
  /// Reject vertices that no face uses.
  bool allow_isolated_vertices = false;
};

/// What validate_mesh() found and changed.
struct ValidationReport {
  Index flipped_faces = 0;         ///< faces flipped to make the orientation consistent and CCW
  Index n_components = 0;          ///< edge-connected components
  Index isolated_vertices = 0;     ///< vertices used by no face (only if allowed)
  Index coincident_pairs = 0;      ///< pairs of distinct vertices at exactly the same position (noted)
  std::vector<std::string> notes;  ///< human-readable notes ("12 faces were clockwise; flipped")
};

/// Checks the mesh and orients it consistently counter-clockwise.
/// \throw InvalidMeshError naming the element or vertex: index out of range or negative, repeated
///   vertex in a face, non-finite coordinate, degenerate (zero-area) face, an edge shared by more
///   than two faces, a non-manifold vertex, orientation that cannot be made consistent (Möbius-like)
///   or is inconsistent while fix_orientation is false, an empty mesh, a bounding-box diagonal
///   outside [1e-100, 1e100] (squared lengths would overflow or underflow).
ValidationReport validate_mesh(PolyMesh2& mesh, const ValidationOptions& options = {});

/// Topology of a validated mesh (\pre validate_mesh() passed).
struct MeshTopology {
  Index n_components = 0;
  std::vector<Index> component_of_vertex;  ///< -1 for isolated vertices
  std::vector<Index> component_of_face;

  /// Boundary loops as vertex sequences with the mesh on the left (outer loops CCW, holes CW).
  /// Per component: its outer loop (largest enclosed |area|) first, then its holes.
  std::vector<std::vector<Index>> boundary_loops;
  std::vector<Index> loop_component;  ///< component of each loop
  std::vector<bool> loop_is_outer;

  std::vector<bool> is_boundary_vertex;
  /// Faces around each vertex, counter-clockwise; for boundary vertices starting at the face
  /// after the boundary (the open fan runs from one boundary edge to the other).
  std::vector<std::vector<Index>> vertex_faces;
  /// Neighbour vertices counter-clockwise (edge neighbours only), same start convention.
  std::vector<std::vector<Index>> one_rings;
};

MeshTopology build_topology(const PolyMesh2& mesh);

/// Boundary vertices with a single incident face, or whose boundary turning angle exceeds
/// `angle_deg` degrees (interior angle < 180 - angle_deg or > 180 + angle_deg).
std::vector<Index> boundary_corners(const PolyMesh2& mesh, const MeshTopology& topo, double angle_deg = 30.0);

}  // namespace rigidsweep
