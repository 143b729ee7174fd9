#pragma once
// Shape optimisation of a valid planar tri/quad mesh (docs/SHAPE.md): raise the worst elements'
// scaled Jacobian by moving interior vertices and sliding boundary vertices along the curve they
// lie on, never making an element worse than the current minimum, never collapsing an edge.
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// Boundary vertices that may slide along a closed polyline (the target outline of a sweep).
struct SlidingLoop {
  std::vector<Index> nodes;  ///< vertices in order along `curve` (the same direction), each on it
  std::vector<Vec2> curve;   ///< closed polyline (last point joins the first)
};

struct ShapeOptions {
  /// Sliding loops' vertices move along their curve; false: they stay where they are.
  bool slide_boundary = true;
  /// Passes over the vertices of the worst elements (each pass: every such vertex once).
  int max_passes = 60;
  /// Vertices of elements whose scaled Jacobian is below min + band (and below `good`) are
  /// optimised in a pass.
  double band = 0.1;
  double good = 0.9;
  /// Leave an element alone once it is as good as at rest (mesh.points): a projection that made
  /// it no worse than the source needs no help there, and moving it anyway would make the end
  /// face differ from the source where they were alike (a twisted copy would lose its layers'
  /// quality).
  bool rest_level = true;
  /// Stop when three passes in a row raised the minimum by less than this (after at least
  /// `min_passes`).
  double tolerance = 1e-4;
  int min_passes = 4;
  /// No edge at a moved vertex becomes shorter than this fraction of its length at the start
  /// (a max-min optimiser otherwise reaches a good minimum by collapsing elements to slivers).
  double min_edge_ratio = 0.25;
  double max_seconds = 0.0;  ///< wall-clock limit (steady clock), <= 0: none
};

struct ShapeResult {
  double min_sj_before = 0.0;  ///< min planar scaled Jacobian over the mesh at the start
  double mean_sj_before = 0.0;
  double min_sj_after = 0.0;
  double mean_sj_after = 0.0;
  Index worst_element = -1;  ///< after
  int passes = 0;
  long moves = 0;                   ///< accepted vertex moves
  Index optimised_vertices = 0;     ///< vertices that may move
  Index sliding_vertices = 0;       ///< of which slide along a curve
  double min_edge_ratio = 1.0;      ///< min over edges at moved vertices: length now / at the start
  double max_curve_distance = 0.0;  ///< max distance of a sliding vertex from its curve
  double seconds = 0.0;
  bool time_limit = false;
};

/// Maximises, vertex by vertex, the smallest scaled Jacobian of the element corners that depend on
/// the vertex (pattern search; sliding vertices along their curve's arc length, strictly between
/// their neighbours on it). Every accepted move keeps every element valid and does not lower the
/// minimum of the corners it changes, so the mesh's minimum never decreases.
/// \pre every element of x is valid (is_valid_element); sliding nodes lie on their curve
/// \param fixed vertices that must not move (target corners, handles); duplicates allowed
/// \param region if not empty, only these vertices may move (the others are treated as fixed)
/// \throw InvalidInputError sizes, ids out of range, an invalid element at the start, a sliding
///   node far from its curve, bad options
ShapeResult optimize_shape(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> fixed,
                           std::span<const SlidingLoop> sliding = {}, const ShapeOptions& options = {},
                           std::span<const Index> region = {});

/// \throw InvalidInputError for out-of-range options
void check_options(const ShapeOptions& options);

}  // namespace rigidsweep
