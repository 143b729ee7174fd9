#pragma once
// Options and results of the planar deformation (docs/DEFORM.md).
#include <functional>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace rigidsweep {

/// The energy that is minimised.
enum class Method {
  paper,     ///< E_SIIV + ω·E_EL, iterated (the seed method; default)
  siiv,      ///< E_SIIV only: one linear solve (= Igarashi's step 1 on triangles)
  arap,      ///< E_EL only: classic local/global ARAP (Liu et al. 2008)
  igarashi,  ///< Igarashi et al. 2005 two-step
  affine,    ///< least-squares affine map of the handles (Roca–Sarrate)
  laplace,   ///< uniform-weight (Tutte) Laplacian with the handles fixed
};

enum class ConstraintMode {
  hard,  ///< handles eliminated: met to round-off (default)
  soft,  ///< κ·|z_k − p_k|² penalties, κ = soft_weight × mean diagonal
};

/// Rest shape of both energies (docs/METHOD.md §4, "Reference shape").
enum class Reference {
  none,        ///< the input mesh
  similarity,  ///< the least-squares similarity image of the rest mesh fitted to the handles
  affine,      ///< the least-squares affine image (refactorises whenever the targets change)
};

/// How the quadric is solved.
enum class Formulation {
  automatic,     ///< direct below `local_global_min_vertices`, local/global above
  direct,        ///< the SIIV quadric as one complex-Hermitian n×n system; only rotations iterate
  local_global,  ///< one similarity per corner + one rotation per element; real Laplacian, x and y
};

/// How an iterative energy (paper, arap) is minimised (docs/DEFORM.md, "The solve").
enum class Solver {
  automatic,     ///< newton for paper with the area model where the direct form is used, unless
                 ///< continuing the previous result; else local_global (docs/DEFORM.md, "Solvers")
  local_global,  ///< alternate the local fits and the global solve, Anderson-accelerated
  lbfgs,         ///< L-BFGS with the prefactored quadric as its initial Hessian (Liu et al. 2017)
  newton,        ///< Newton with a PSD-projected Hessian, refactorised numerically per iteration
                 ///< (paper with the area model; L-BFGS for the others)
};

enum class ElasticWeights {
  cotangent,  ///< triangles: ½cot of the opposite angle (gives A‖J−R‖²); quads: 6 pairs, ¼ each
  uniform,    ///< every pair weight 1
};

/// What the elastic term's local step fits to each element (docs/METHOD.md §3; docs/DEFORM.md).
enum class ElasticModel {
  area,   ///< the closest area-preserving map (det = 1): with E_SIIV's similarity term, only
          ///< rigid motions cost nothing, and bent bars keep their element areas (default)
  rigid,  ///< the closest rotation: classic ARAP
};

enum class InitialGuess {
  automatic,  ///< arap: guided; else the reference shape if one is used, else the SIIV solution
              ///< when every component has ≥ 2 handles, else the rest shape moved with its handles
  siiv,       ///< the solution of E_SIIV + constraints
  harmonic,   ///< the handles' harmonic extension: Σ w_ij |z_i − z_j|² (cotangent weights) minimised
              ///< under the constraints
  rest,       ///< the rest shape (translated per component by its first handle)
  guided,     ///< the global step with each element's map taken from the harmonic interpolation of
              ///< the similarities fitted to each connected group of handles (docs/DEFORM.md)
  previous,   ///< the Deformer's previous result (the rest shape on the first solve)
};

enum class StopReason {
  small_move,      ///< max vertex move < move_tolerance × bbox diagonal
  small_decrease,  ///< relative energy decrease < energy_tolerance
  max_iterations,
  single_solve,  ///< a one-solve method (siiv, affine, laplace)
  interrupted,   ///< the iteration callback asked to stop
};

std::string_view to_string(Method m);
std::string_view to_string(ConstraintMode m);
std::string_view to_string(Reference r);
std::string_view to_string(Formulation f);
std::string_view to_string(Solver s);
std::string_view to_string(ElasticWeights w);
std::string_view to_string(ElasticModel m);
std::string_view to_string(InitialGuess g);
std::string_view to_string(StopReason r);
/// \throw InvalidInputError listing the accepted names
Method parse_method(std::string_view s);
ConstraintMode parse_constraint_mode(std::string_view s);
Reference parse_reference(std::string_view s);
Formulation parse_formulation(std::string_view s);
Solver parse_solver(std::string_view s);
ElasticWeights parse_elastic_weights(std::string_view s);
ElasticModel parse_elastic_model(std::string_view s);
InitialGuess parse_initial_guess(std::string_view s);

/// Passed to DeformOptions::on_iteration after every iteration.
struct IterationInfo {
  int iteration = 0;
  double energy = 0.0;
  double max_move = 0.0;  ///< largest vertex displacement in this iteration, absolute
};

struct DeformOptions {
  Method method = Method::paper;
  /// Weight of E_EL against E_SIIV (paper method), > 0. The default makes the area term dominate
  /// so bent bars keep every element's area within 5% (measured in docs/DEFORM.md).
  double omega = 500.0;
  ConstraintMode constraints = ConstraintMode::hard;
  double soft_weight = 1e5;  ///< κ relative to the mean diagonal of the system
  Reference reference = Reference::none;
  Formulation formulation = Formulation::automatic;
  Index local_global_min_vertices = 200000;  ///< automatic switches to local/global from here
  ElasticWeights elastic_weights = ElasticWeights::cotangent;
  ElasticModel elastic_model = ElasticModel::area;  ///< paper method; arap always fits rotations
  bool quad_diagonals = false;  ///< SIIV on quads also ties each corner to its diagonal vertex
  InitialGuess initial = InitialGuess::automatic;
  int max_iterations = 1000;
  double move_tolerance = 1e-7;     ///< relative to the rest bbox diagonal
  double energy_tolerance = 1e-10;  ///< relative energy decrease per iteration
  bool anderson = true;             ///< Anderson acceleration (local/global only), monotone safeguard
  int anderson_depth = 5;
  Solver solver = Solver::automatic;
  int lbfgs_history = 8;  ///< L-BFGS pairs kept, 1..50 (lbfgs; newton between refactorisations)
  /// newton: refactorise the projected Hessian every this many iterations (≥ 1); in between, its
  /// factor is the initial Hessian of L-BFGS updates. 3 measured fastest on the bend (DEFORM.md).
  int hessian_every = 3;
  /// newton: bound each step so that no valid element inverts along it (Smith and Schaefer
  /// 2015). Off by default: the energy is finite through inversions, and the bound can stop the
  /// solve in another, higher local minimum than the local/global iteration's (docs/DEFORM.md).
  bool newton_step_bound = false;
  /// Called after every iteration; return false to stop (StopReason::interrupted).
  std::function<bool(const IterationInfo&)> on_iteration;
};

/// A controlling point: vertex index (0-based, input order) and its target position.
struct Handle {
  Index vertex = -1;
  Vec2 position = Vec2::Zero();
};

struct DeformResult {
  std::vector<Vec2> positions;
  int iterations = 0;
  std::vector<double> energy_history;  ///< energy after the initial guess, then after each iteration
  double energy = 0.0;
  bool converged = false;
  StopReason stop_reason = StopReason::max_iterations;
  Index inverted_count = 0;
  std::vector<Index> inverted_elements;
  double max_handle_error = 0.0;  ///< absolute, max over handles of |z_k − p_k|
  double area_ratio_min = 1.0;
  double area_ratio_max = 1.0;
  double setup_seconds = 0.0;            ///< assembly + factorisation (0 when the factor was reused)
  double solve_seconds = 0.0;            ///< iterations
  int factorizations = 0;                ///< numeric factorisations this solve needed
  int linear_solves = 0;                 ///< triangular solve pairs (initial guess included)
  double linear_solve_seconds = 0.0;     ///< time inside them: the floor of an iteration's cost
  bool direct_formulation = true;        ///< which form ran (complex-Hermitian or local/global)
  Solver solver = Solver::local_global;  ///< which solver ran (never automatic)
};

/// \throw InvalidInputError for out-of-range options (ω ≤ 0, negative tolerances, ...)
void check_options(const DeformOptions& options);

}  // namespace rigidsweep
