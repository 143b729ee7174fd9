#pragma once
// The two-step baseline of Igarashi, Moscovich & Hughes 2005, "As-rigid-as-possible shape
// manipulation" (docs/BASELINES.md). Step 1: every triangle vertex in the frame of its opposite
// edge, E1 = Σ |v − v_desired|², one prefactored real 2n×2n solve (the paper's matrix G).
// Step 2: each triangle's step-1 image fitted by a similar copy of its rest triangle and rescaled
// to the rest size (a rotation), then E2 = Σ_t Σ_edges |(v_i − v_j) − R_t (s_i − s_j)|², one
// prefactored n×n edge-Laplacian solve (the paper's H) shared by x and y. Quads enter as their
// four corner triangles. Internal to src/deform (the Deformer's Method::igarashi).
#include <array>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <vector>

#include "constrained_quadratic.hpp"

namespace rigidsweep::detail {

/// Both steps' results, kept apart so that step 1 can be checked against E_SIIV.
struct IgarashiOutput {
  std::vector<Complex> step1, step2;
  double energy1 = 0.0;          ///< E1 at step 1 (soft penalty included)
  double energy2_initial = 0.0;  ///< E2 at step 1 with the fitted rotations
  double energy2 = 0.0;          ///< E2 at step 2
  LinearSolveStats linear;
};

class IgarashiSolver {
public:
  /// Triangles of `rest`: its triangles as they are, each quad as its four corner triangles
  /// (corner, next, previous), which keeps the result independent of a diagonal choice.
  explicit IgarashiSolver(const PolyMesh2& rest);

  /// Factorises the steps whose matrix changed: step 1 depends on the handles, the constraint
  /// mode and `shape1` (the step-1 rest shape), step 2 only on the handles and the mode.
  /// \throw SolverError naming a vertex if a matrix is singular (too few handles)
  void prepare(std::span<const Index> handles, ConstraintMode mode, double soft_weight,
               std::span<const Complex> shape1);

  /// Both steps for these handle targets; `shape2` holds the rest triangles of step 2 (the rest
  /// mesh or its reference image), whose size step 2 restores.
  IgarashiOutput solve(std::span<const Complex> targets, std::span<const Complex> shape2);

  int factorizations() const noexcept { return factorizations_; }
  std::span<const std::array<Index, 3>> triangles() const noexcept { return tris_; }

private:
  Index n_ = 0;
  std::vector<std::array<Index, 3>> tris_;
  std::vector<Index> handles_;
  ConstraintMode mode_ = ConstraintMode::hard;
  double soft_weight_ = 0.0;
  std::vector<Complex> shape1_;
  bool step1_valid_ = false, step2_valid_ = false;
  ConstrainedQuadratic step1_, step2_;
  int factorizations_ = 0;
};

}  // namespace rigidsweep::detail
