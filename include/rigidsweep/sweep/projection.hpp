#pragma once
// Projection of the source face onto the target outline (docs/METHOD.md §6.2) and the validity
// stage that follows every deformation in the sweep (docs/METHOD.md §5): check, untangle, or fail
// naming the element.
#include <rigidsweep/deform/shape_optimize.hpp>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <span>
#include <string>
#include <vector>

namespace rigidsweep {

/// Figures of one deformation stage (the projection or one layer).
struct StageReport {
  std::string method;   ///< what placed the nodes ("paper", "affine", "linear", ...)
  int iterations = 0;   ///< deformer iterations (0 for one-shot methods)
  double energy = 0.0;  ///< deformer energy (0 when not applicable)
  bool converged = true;
  Index inverted_before = 0;  ///< invalid elements after the method, before untangling
  std::vector<Index> inverted_elements_before;
  Index inverted_after = 0;     ///< after untangling (0 unless the sweep failed)
  bool untangled = false;       ///< the untangler ran (and succeeded)
  int untangle_iterations = 0;  ///< outer iterations of its global pass
  int untangle_local_moves = 0;
  double min_quality = 0.0;         ///< min planar scaled Jacobian of the result
  double max_boundary_error = 0.0;  ///< max distance of a boundary node from its target
  double seconds = 0.0;             ///< method + untangling + shape optimisation
  double untangle_seconds = 0.0;
  bool shape_ran = false;  ///< the shape-optimisation stage ran (ShapeStage given and enabled)
  bool shape_slide = false;
  ShapeResult shape;  ///< its figures (min/mean planar SJ before and after, passes, time)
};

/// The shape-optimisation stage after a projection (docs/SHAPE.md): which boundary nodes slide
/// along which outline, which stay (target corners), and the optimiser's options.
struct ShapeStage {
  bool enabled = true;
  ShapeOptions options;
  std::vector<SlidingLoop> sliding;  ///< boundary nodes in loop order on their target loop
  std::vector<Index> fixed;          ///< nodes that never move (matched target corners)
};

struct ProjectionResult {
  std::vector<Vec2> positions;  ///< the end face (untwisted), boundary nodes exactly on their targets
  std::vector<Vec2> boundary_positions;  ///< positions[boundary[i]]: the targets after sliding
  StageReport report;
};

/// Fails early if the fixed boundary nodes alone forbid a valid face (a corner of three
/// boundary nodes that is not strictly convex, ...).
/// \throw NoValidResultError naming the element, the reason and a fix
void check_boundary_feasible(const PolyMesh2& mesh, std::span<const Index> boundary,
                             std::span<const Vec2> targets, std::string_view stage);

/// Checks x; if an element is invalid, untangles with the boundary fixed; fills the validity
/// fields of `report`. \throw NoValidResultError naming the stage and the element if that fails
void make_valid(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> boundary,
                const UntangleOptions& options, std::string_view stage, StageReport& report);

/// Deforms the source face so that boundary[i] lands exactly on targets[i]:
/// paper / arap / siiv / igarashi with Reference::affine, laplace, or the plain least-squares affine map of
/// the boundary nodes (interior nodes mapped, boundary nodes set on their targets). With `untangle` the
/// result is made valid (make_valid()); without, it is returned as the method left it. With a
/// `shape` stage (and `untangle`), the valid result is then shape-optimised: interior nodes move,
/// the sliding loops' nodes slide along their outline, every other boundary node stays.
/// \pre source validated; boundary = all boundary nodes
/// \throw NoValidResultError (see check_boundary_feasible, make_valid); as Deformer
ProjectionResult project_face(const PolyMesh2& source, std::span<const Index> boundary,
                              std::span<const Vec2> targets, ProjectionMethod method,
                              const DeformOptions& deform = {}, const UntangleOptions& untangle_options = {},
                              bool untangle = true, const ShapeStage* shape = nullptr);

}  // namespace rigidsweep
