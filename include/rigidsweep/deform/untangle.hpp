#pragma once
// Untangling of planar tri/quad meshes with fixed vertices (docs/METHOD.md §5, docs/UNTANGLE.md):
// a cheap local pass (move a vertex into the kernel of its star) and a global pass that minimises
// the regularised foldover-free energy of Garanzha et al. 2021 with a damped Newton method.
#include <functional>
#include <optional>
#include <rigidsweep/deform/shape_optimize.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace rigidsweep {

/// Shape each element is pulled towards by the global energy.
enum class UntangleReference {
  rest_scaled,  ///< the rest element (mesh.points) scaled uniformly so that the reference area of
                ///< the optimised region equals its area at x (fixed by the fixed vertices) (default)
  rest,         ///< the rest element as it is
  ideal,        ///< equilateral triangles / squares of the rest elements' mean edge length, scaled
                ///< like rest_scaled
};

/// Sparse Cholesky used by the Newton steps (both are the library's SparseFactor, CHOLMOD).
enum class UntangleLinearSolver {
  automatic,  ///< simplicial below cholmod_min_vertices optimised vertices, supernodal from there
  eigen,      ///< simplicial LLᵀ, no BLAS calls (the name is kept from when this was Eigen's LDLᵀ)
  cholmod,    ///< supernodal LLᵀ (BLAS)
};

enum class UntangleStatus {
  already_valid,         ///< nothing was inverted; x untouched
  untangled,             ///< every element is valid now
  boundary_obstruction,  ///< the fixed vertices alone forbid a valid mesh (see obstructions)
  not_converged,         ///< max_outer reached or no more progress with elements still inverted
  interrupted,           ///< should_continue returned false
  time_limit,            ///< max_seconds exceeded
};

/// Passed to UntangleOptions::should_continue after every outer iteration of the global pass.
struct UntangleProgress {
  int outer = 0;              ///< outer iterations so far (all regions)
  int newton = 0;             ///< Newton iterations so far
  Index inverted = 0;         ///< invalid elements in the whole mesh now
  double energy = 0.0;        ///< energy of the current region, normalised by its reference area
  double epsilon = 0.0;       ///< regularisation used in the iteration just finished
  double min_det = 0.0;       ///< smallest det J over the region's (corner) triangles
  Index region_vertices = 0;  ///< free vertices being optimised
};

struct UntangleOptions {
  /// Local pass first: move free vertices of invalid elements into the kernel of their star.
  bool local_first = true;
  int local_passes = 10;  ///< sweeps over the vertices of invalid elements
  /// Global pass (the Garanzha et al. energy) for what the local pass left, or to polish it.
  bool global = true;
  /// After the local pass made everything valid, optimise the energy around the moved vertices
  /// (free vertices within max(region_rings, 3) rings; the iterates never leave the valid set)
  /// so that the kernel centroids become well-shaped elements.
  bool polish = true;
  /// Free vertices within this many vertex rings of invalid elements (and of locally moved
  /// vertices) are optimised, the others stay where they are; if that region cannot be untangled
  /// it is doubled until it is the whole mesh. <= 0: the whole mesh at once (default: a deep
  /// concave target needs global motion; regions are for isolated folds in large meshes).
  int region_rings = 0;
  /// f(J) = (tr JᵀJ + λ (det²J + 1)) / χ(det J, ε): weight of the area term against the shape
  /// term (the paper's θ = λ / (1 + λ); its 2-D default θ = 1/128 is λ = 1/127).
  double lambda = 1.0;
  UntangleReference reference = UntangleReference::rest_scaled;
  int max_outer = 100;            ///< outer (ε) iterations per region
  int max_inner = 30;             ///< Newton iterations per outer iteration (converge them: the
                                  ///< ε rule assumes it)
  double outer_tolerance = 1e-5;  ///< stop once valid and |ΔE|/E < this (the paper's rule)
  double inner_tolerance = 1e-9;  ///< Newton stops when the decrement < this × E
  double epsilon_floor = 1e-9;    ///< smallest ε (det J is relative to the reference, so ~1)
  bool check_boundary = true;     ///< run find_boundary_obstructions() first; fail at once if any
  UntangleLinearSolver linear_solver = UntangleLinearSolver::automatic;
  Index cholmod_min_vertices = 8000;  ///< automatic: supernodal from this many optimised vertices
  double max_seconds = 0.0;           ///< wall-clock limit (steady clock), <= 0: none
  /// Once everything is valid, shape-optimise (optimize_shape(), to convergence) the free vertices
  /// within `shape_rings` rings of what the untangler moved and of the faces that were invalid,
  /// so that it ends at a good mesh rather than a barely valid one (docs/SHAPE.md).
  bool shape_optimize = true;
  int shape_rings = 3;
  ShapeOptions shape;
  /// Called after every outer iteration; return false to stop (UntangleStatus::interrupted).
  std::function<bool(const UntangleProgress&)> should_continue;
};

/// Why the fixed vertices alone make a valid (or injective) mesh impossible.
enum class ObstructionKind {
  fixed_element_invalid,  ///< an element corner whose three vertices are all fixed is not
                          ///< strictly convex (a triangle: the triangle is inverted/degenerate)
  empty_kernel,           ///< a free vertex whose neighbours are all fixed has no valid position
  boundary_crossing,      ///< two fixed boundary edges intersect
  nonpositive_area,       ///< a component with every boundary vertex fixed encloses area <= 0
};

struct BoundaryObstruction {
  ObstructionKind kind = ObstructionKind::fixed_element_invalid;
  Index element = -1;   ///< 0-based face id (-1 if none applies)
  Index vertex = -1;    ///< 0-based vertex id (-1 if none applies)
  std::string message;  ///< a full sentence: element, reason, suggested fix
};

struct UntangleResult {
  bool success = false;  ///< no invalid element in x (and no obstruction was found)
  UntangleStatus status = UntangleStatus::not_converged;
  int iterations = 0;         ///< outer iterations of the global pass, all regions
  int newton_iterations = 0;  ///< Newton steps of the global pass
  int local_moves = 0;        ///< vertex moves by the local pass
  int regions = 0;            ///< global-pass attempts (region growths + 1)
  Index inverted_before = 0;
  Index inverted_after = 0;
  std::vector<Index> still_inverted;  ///< ids of the invalid faces left in x
  double min_quality_before = 0.0;    ///< min planar scaled Jacobian (< 0 when inverted)
  double min_quality_after = 0.0;
  double energy = 0.0;     ///< final normalised energy of the last region (0 if no global pass)
  bool shape_ran = false;  ///< the shape optimisation ran after untangling
  ShapeResult shape;       ///< its figures
  double seconds = 0.0;
  std::vector<BoundaryObstruction> obstructions;  ///< filled when check_boundary found some
  std::string message;                            ///< one line for a user: what happened, what to do
};

/// Moves the free vertices of x so that every face becomes valid: a triangle's signed area > 0, a
/// quad's four corner cross products > 0 (docs/METHOD.md §5). Fixed vertices keep their coordinates
/// bit for bit. Faces that are valid and whose vertices are not optimised are not touched; when
/// nothing is invalid, x is returned unchanged. On failure x holds the iterate with the fewest
/// invalid faces.
/// \pre mesh has counter-clockwise faces (validate_mesh()); mesh.points are the rest positions.
/// \param fixed vertex ids that must not move (all boundary vertices for the sweep); duplicates ok.
/// \throw InvalidInputError x.size() != mesh.n_vertices(), a fixed id out of range, a non-finite
///   coordinate or option value (lambda < 0, max_outer < 0 ...).
/// \throw InvalidMeshError naming the face: a vertex index out of range.
UntangleResult untangle(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> fixed,
                        const UntangleOptions& options = {});

/// Every reason found why no valid mesh can exist with the fixed vertices at x: a corner of three
/// fixed vertices that is not strictly convex (e.g. a boundary quad whose two boundary edges make a
/// reflex angle inside it), a free vertex whose fixed neighbours leave no valid position, two
/// fixed boundary edges that cross, a fully fixed component with non-positive area. Necessary
/// conditions only: an empty list does not prove that a valid mesh exists.
/// \throw like untangle()
std::vector<BoundaryObstruction> find_boundary_obstructions(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                            std::span<const Index> fixed);

/// The first obstruction's message (with a count of the others), or nothing.
std::optional<std::string> boundary_forces_inversion(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                     std::span<const Index> fixed);

std::string_view to_string(UntangleStatus s);
std::string_view to_string(UntangleReference r);
std::string_view to_string(ObstructionKind k);
std::string_view to_string(UntangleLinearSolver s);
/// \throw InvalidInputError listing the accepted names
UntangleReference parse_untangle_reference(std::string_view s);
UntangleLinearSolver parse_untangle_linear_solver(std::string_view s);

/// \throw InvalidInputError for out-of-range options
void check_options(const UntangleOptions& options);

}  // namespace rigidsweep
