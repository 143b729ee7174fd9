#pragma once
// E_SIIV, the scale-invariant intrinsic variables term (docs/METHOD.md §2), assembled per face
// corner: for corner v with next vertex a and previous b, r = (z_b − z_v) − c (z_a − z_v),
// c = (s_b − s_v)/(s_a − s_v). Internal to src/deform.
#include <Eigen/SparseCore>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <vector>

#include "assembly.hpp"
#include "huge_pages.hpp"

namespace rigidsweep::detail {

struct SiivCorner {
  Index v, a, b;
  Complex c;         ///< (s_b − s_v)/(s_a − s_v)
  double weight;     ///< w of the direct form
  Complex ea, eb;    ///< rest edges s_a − s_v, s_b − s_v (for the similarity fit)
  double lg_weight;  ///< w (|ea|² + |eb|²)/|ea|²: the local/global weight with the same minimiser
};

class SiivTerm {
public:
  /// Corners of every face at rest positions `s`; with `quad_diagonals` a quad corner also ties
  /// its diagonal vertex (as a second residual b := diagonal).
  void build(const PolyMesh2& mesh, std::span<const Complex> s, bool quad_diagonals);

  /// Direct form: the complex-Hermitian normal matrix, scaled.
  void add_direct(HermitianAccumulator& a, double scale) const;
  /// Local/global form: the real Laplacian of the corner edges (v, a), (v, b).
  void add_local_global(HermitianAccumulator& a, double scale) const;

  /// Direct energy Σ w |r|².
  double energy(std::span<const Complex> z) const;
  /// Local step of the local/global form: the best similarity per corner (returned in `S`) and
  /// the energy at z, which equals energy(z) by the identity of docs/METHOD.md §4.
  double fit_similarities(std::span<const Complex> z, HugeVector<Complex>& S) const;
  /// Adds the local/global right-hand side for similarities S.
  void add_local_global_rhs(std::span<const Complex> S, std::span<Complex> rhs, double scale) const;

  std::size_t size() const noexcept { return corners_.size(); }
  const SiivCorner& corner(std::size_t i) const noexcept { return corners_[i]; }

private:
  HugeVector<SiivCorner> corners_;
};

}  // namespace rigidsweep::detail
