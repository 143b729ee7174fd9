// The sparse factor's kinds (simplicial, supernodal, and the automatic switch between them)
// solve the same systems: the choice is one of speed only (docs/DEFORM.md, "Simplicial factors").
#include <gtest/gtest.h>

#include <Eigen/SparseCore>
#include <Eigen/SparseLU>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <vector>

namespace rigidsweep {
namespace {

/// The lower triangle of Σ_edges w (z_i − z_j)² + a small diagonal on a triangulated grid, with a
/// Hermitian imaginary part on the edges when `complex` (still positive definite: diagonally dominant).
template <class Scalar>
Scalar conj_of(Scalar x) {
  if constexpr (std::is_same_v<Scalar, double>)
    return x;
  else
    return std::conj(x);
}

template <class Scalar>
Eigen::SparseMatrix<Scalar> grid_system(Index nx, Index ny) {
  const PolyMesh2 m = split_quads(make_grid(nx, ny, Vec2(0, 0), Vec2(4, 1)), DiagonalRule::alternate);
  std::vector<Eigen::Triplet<Scalar>> t;
  const Index n = m.n_vertices();
  std::vector<double> diag(static_cast<std::size_t>(n), 1e-3);
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      const Index a = f[k], b = f.next(k);
      const double w = 1.0 + 0.01 * static_cast<double>((a * 7 + b * 3) % 11);
      Scalar off = -w;
      if constexpr (!std::is_same_v<Scalar, double>) off = Scalar(-w, 0.3 * w);
      // each interior edge is seen twice: half each time
      t.emplace_back(std::max(a, b), std::min(a, b), 0.5 * (a > b ? off : conj_of(off)));
      diag[static_cast<std::size_t>(a)] += 0.5 * 1.5 * w;
      diag[static_cast<std::size_t>(b)] += 0.5 * 1.5 * w;
    }
  for (Index v = 0; v < n; ++v) t.emplace_back(v, v, diag[static_cast<std::size_t>(v)]);
  Eigen::SparseMatrix<Scalar> L(n, n);
  L.setFromTriplets(t.begin(), t.end());
  L.makeCompressed();
  return L;
}

struct Outcome {
  double residual;
  bool supernodal;
};

template <class Scalar>
Outcome solve_with(FactorKind kind, double supernodal_switch, Index nx, Index ny) {
  const Eigen::SparseMatrix<Scalar> L = grid_system<Scalar>(nx, ny);
  FactorOptions o;
  o.kind = kind;
  if (supernodal_switch >= 0)
    o.supernodal_switch = o.supernodal_switch_real = supernodal_switch;  // else defaults
  SparseFactor f(o);
  f.factorize(L);
  const auto n = static_cast<std::size_t>(L.rows());
  std::vector<Complex> b(n), x(n);
  for (std::size_t i = 0; i < n; ++i) b[i] = Complex(std::sin(0.1 * i), std::cos(0.07 * i));
  f.solve(b, x);
  // r = A x − b with the full Hermitian A = L + L^H − diag
  const Eigen::SparseMatrix<Scalar> A = Eigen::SparseMatrix<Scalar>(L.adjoint()) + L;
  Eigen::VectorX<Complex> xv(static_cast<Eigen::Index>(n)), bv(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i) {
    xv[static_cast<Eigen::Index>(i)] = x[i];
    bv[static_cast<Eigen::Index>(i)] = b[i];
  }
  Eigen::VectorX<Complex> Ax = A.template cast<Complex>() * xv;
  for (Eigen::Index i = 0; i < Ax.size(); ++i) Ax[i] -= L.coeff(i, i) * xv[i];
  return {(Ax - bv).norm() / bv.norm(), f.is_supernodal()};
}

TEST(SparseFactor, EveryKindSolvesTheSameRealAndComplexSystems) {
  for (FactorKind kind : {FactorKind::simplicial, FactorKind::supernodal, FactorKind::automatic}) {
    const Outcome r = solve_with<double>(kind, -1.0, 120, 30);
    const Outcome c = solve_with<Complex>(kind, -1.0, 120, 30);
    EXPECT_LT(r.residual, 1e-12) << static_cast<int>(kind);
    EXPECT_LT(c.residual, 1e-12) << static_cast<int>(kind);
    if (kind != FactorKind::automatic) {
      EXPECT_EQ(r.supernodal, kind == FactorKind::supernodal);
      EXPECT_EQ(c.supernodal, kind == FactorKind::supernodal);
    }
  }
}

TEST(SparseFactor, AutomaticKindFollowsTheFlopsPerEntrySwitch) {
  // 3.7k unknowns: a few tens of flops per entry of L, so supernodal only below that switch.
  const Outcome low = solve_with<double>(FactorKind::automatic, 0.0, 120, 30);
  const Outcome high = solve_with<double>(FactorKind::automatic, 1e30, 120, 30);
  const Outcome dflt = solve_with<double>(FactorKind::automatic, -1.0, 120, 30);
  const Outcome dflt_c = solve_with<Complex>(FactorKind::automatic, -1.0, 120, 30);
  EXPECT_TRUE(low.supernodal);
  EXPECT_FALSE(high.supernodal);
  EXPECT_FALSE(dflt.supernodal);  // the defaults keep a mesh of this size simplicial
  EXPECT_FALSE(dflt_c.supernodal);
  const Outcome low_c = solve_with<Complex>(FactorKind::automatic, 0.0, 120, 30);
  EXPECT_TRUE(low_c.supernodal);
  EXPECT_LT(low.residual, 1e-12);
  EXPECT_LT(high.residual, 1e-12);
}

}  // namespace
}  // namespace rigidsweep
