// The constrained quadratic system every Deformer system and both Igarashi steps are built on
// (src/deform/constrained_quadratic.hpp), and Anderson acceleration (src/deform/anderson.hpp),
// each on its own.
#include "../../src/deform/constrained_quadratic.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <cmath>
#include <rigidsweep/error.hpp>
#include <vector>

#include "../../src/deform/anderson.hpp"

namespace rigidsweep::detail {
namespace {

/// A small Hermitian positive-definite matrix: a path Laplacian with a diagonal shift and, when
/// `complex`, imaginary parts on the off-diagonal (still diagonally dominant).
Eigen::MatrixXcd small_matrix(int n, bool complex) {
  Eigen::MatrixXcd A = Eigen::MatrixXcd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) {
    const Complex w(-1.0 - 0.1 * i, complex ? 0.3 + 0.05 * i : 0.0);
    A(i + 1, i) = w;
    A(i, i + 1) = std::conj(w);
    A(i, i) += 2.5;
    A(i + 1, i + 1) += 2.5;
  }
  for (int i = 0; i + 2 < n; i += 2) {  // a few longer couplings
    A(i + 2, i) = A(i, i + 2) = -0.25;
    A(i, i) += 0.5;
    A(i + 2, i + 2) += 0.5;
  }
  A.diagonal().array() += 0.01;
  return A;
}

/// The lower triangle of A in the layout LowerTriangle reads (every column's diagonal first).
struct Lower {
  std::vector<int> outer, inner;
  std::vector<Complex> values;
  explicit Lower(const Eigen::MatrixXcd& A) {
    outer.push_back(0);
    for (int c = 0; c < A.cols(); ++c) {
      for (int r = c; r < A.rows(); ++r)
        if (r == c || A(r, c) != Complex(0.0)) {
          inner.push_back(r);
          values.push_back(A(r, c));
        }
      outer.push_back(static_cast<int>(inner.size()));
    }
  }
  LowerTriangle view() const { return {outer, inner, values}; }
};

/// The dense minimiser: A_ff z_f = b_f − A_fc p.
Eigen::VectorXcd dense_solution(const Eigen::MatrixXcd& A, const Eigen::VectorXcd& b,
                                const std::vector<Index>& fixed, const std::vector<Complex>& p) {
  const int n = static_cast<int>(A.rows());
  std::vector<int> is_fixed(n, -1), free;
  for (std::size_t i = 0; i < fixed.size(); ++i) is_fixed[fixed[i]] = static_cast<int>(i);
  for (int v = 0; v < n; ++v)
    if (is_fixed[v] < 0) free.push_back(v);
  const int nf = static_cast<int>(free.size());
  Eigen::MatrixXcd Aff(nf, nf);
  Eigen::VectorXcd rhs(nf);
  for (int i = 0; i < nf; ++i) {
    rhs[i] = b[free[i]];
    for (std::size_t k = 0; k < fixed.size(); ++k) rhs[i] -= A(free[i], fixed[k]) * p[k];
    for (int j = 0; j < nf; ++j) Aff(i, j) = A(free[i], free[j]);
  }
  const Eigen::VectorXcd zf = Aff.ldlt().solve(rhs);
  Eigen::VectorXcd z(n);
  for (int i = 0; i < nf; ++i) z[free[i]] = zf[i];
  for (std::size_t k = 0; k < fixed.size(); ++k) z[fixed[k]] = p[k];
  return z;
}

std::vector<Complex> solve(ConstrainedQuadratic& q, const Eigen::VectorXcd& b,
                           const std::vector<Complex>& p) {
  std::vector<Complex> rhs(b.data(), b.data() + b.size()), z(static_cast<std::size_t>(b.size()));
  q.solve(rhs, p, z);
  return z;
}

double max_diff(const std::vector<Complex>& a, const Eigen::VectorXcd& b) {
  double m = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    m = std::max(m, std::abs(a[i] - b[static_cast<Eigen::Index>(i)]));
  return m;
}

TEST(ConstrainedQuadratic, HardConstraintsGiveTheExactMinimiser) {
  for (bool complex : {false, true}) {
    const int n = 9;
    const Eigen::MatrixXcd A = small_matrix(n, complex);
    const Lower lower(A);
    Eigen::VectorXcd b(n);
    for (int i = 0; i < n; ++i) b[i] = Complex(0.1 * i, complex ? -0.2 * i : 0.0);
    const std::vector<Index> fixed = {6, 0, 3};  // any order: p[i] belongs to fixed[i]
    const std::vector<Complex> p = {Complex(2.0, -1.0), Complex(0.5, 0.25), Complex(-1.0, 3.0)};
    ConstrainedQuadratic q;
    EXPECT_TRUE(q.precompute(lower.view(), !complex, fixed, ConstraintMode::hard, 0.0));
    EXPECT_EQ(q.kappa(), 0.0);
    const std::vector<Complex> z = solve(q, b, p);
    // A real matrix solves x and y apart, as two real columns of the same system.
    EXPECT_LT(max_diff(z, dense_solution(A, b, fixed, p)), 1e-12) << (complex ? "complex" : "real");
    EXPECT_EQ(z[6], p[0]);
    EXPECT_EQ(z[0], p[1]);
    EXPECT_EQ(z[3], p[2]);
  }
}

TEST(ConstrainedQuadratic, RealAndComplexFactorsAgreeOnARealMatrix) {
  const int n = 12;
  const Lower lower(small_matrix(n, false));
  Eigen::VectorXcd b = Eigen::VectorXcd::Zero(n);
  b[5] = Complex(1.0, -2.0);
  const std::vector<Index> fixed = {0, 11};
  const std::vector<Complex> p = {Complex(0.0, 0.0), Complex(3.0, 1.0)};
  for (ConstraintMode mode : {ConstraintMode::hard, ConstraintMode::soft}) {
    ConstrainedQuadratic real, complex;
    real.precompute(lower.view(), true, fixed, mode, 1e3);
    complex.precompute(lower.view(), false, fixed, mode, 1e3);
    EXPECT_TRUE(real.is_real());
    EXPECT_FALSE(complex.is_real());
    const std::vector<Complex> a = solve(real, b, p), c = solve(complex, b, p);
    for (int i = 0; i < n; ++i) EXPECT_NEAR(std::abs(a[i] - c[i]), 0.0, 1e-12);
  }
}

TEST(ConstrainedQuadratic, SoftConstraintsApproachHardOnesAsKappaGrows) {
  for (bool complex : {false, true}) {
    const int n = 10;
    const Eigen::MatrixXcd A = small_matrix(n, complex);
    const Lower lower(A);
    const Eigen::VectorXcd b = Eigen::VectorXcd::Constant(n, Complex(0.3, 0.1));
    const std::vector<Index> fixed = {1, 8};
    const std::vector<Complex> p = {Complex(1.0, 1.0), Complex(-2.0, 0.5)};
    const Eigen::VectorXcd hard = dense_solution(A, b, fixed, p);
    double mean_diag = 0.0;
    for (int i = 0; i < n; ++i) mean_diag += std::abs(A(i, i));
    mean_diag /= n;
    double previous = HUGE_VAL;
    for (double w : {1e1, 1e3, 1e5, 1e7}) {
      ConstrainedQuadratic q;
      q.precompute(lower.view(), !complex, fixed, ConstraintMode::soft, w);
      EXPECT_DOUBLE_EQ(q.kappa(), w * mean_diag);
      const double err = max_diff(solve(q, b, p), hard);
      // The penalised minimiser is the hard one up to O(1/κ).
      EXPECT_LT(err, 0.02 * previous + 1e-12) << "weight " << w;
      EXPECT_LT(err, 10.0 / w);
      previous = err;
    }
    // The soft system is the whole matrix plus κ on the handles' diagonal: check it exactly.
    ConstrainedQuadratic q;
    q.precompute(lower.view(), !complex, fixed, ConstraintMode::soft, 1e2);
    Eigen::MatrixXcd As = A;
    Eigen::VectorXcd bs = b;
    for (std::size_t k = 0; k < fixed.size(); ++k) {
      As(fixed[k], fixed[k]) += q.kappa();
      bs[fixed[k]] += q.kappa() * p[k];
    }
    EXPECT_LT(max_diff(solve(q, b, p), As.ldlt().solve(bs)), 1e-12);
  }
}

TEST(ConstrainedQuadratic, EverythingFixedNeedsNoFactor) {
  const int n = 4;
  const Lower lower(small_matrix(n, true));
  const std::vector<Index> fixed = {3, 2, 1, 0};
  const std::vector<Complex> p = {Complex(3.0, 0.0), Complex(2.0, 1.0), Complex(1.0, 2.0), Complex(0.0, 3.0)};
  ConstrainedQuadratic q;
  EXPECT_FALSE(q.precompute(lower.view(), false, fixed, ConstraintMode::hard, 0.0));
  LinearSolveStats stats;
  std::vector<Complex> rhs(n, Complex(7.0)), z(n);
  q.solve(rhs, p, z, &stats);
  EXPECT_EQ(stats.solves, 0);
  for (int k = 0; k < n; ++k) EXPECT_EQ(z[static_cast<std::size_t>(fixed[k])], p[k]);
}

TEST(ConstrainedQuadratic, NothingFixedIsThePlainSolve) {
  const int n = 6;
  const Eigen::MatrixXcd A = small_matrix(n, true);
  const Lower lower(A);
  const Eigen::VectorXcd b = Eigen::VectorXcd::LinSpaced(n, Complex(1.0, 0.0), Complex(-1.0, 2.0));
  for (ConstraintMode mode : {ConstraintMode::hard, ConstraintMode::soft}) {
    ConstrainedQuadratic q;
    EXPECT_TRUE(q.precompute(lower.view(), false, {}, mode, 1e5));
    LinearSolveStats stats;
    std::vector<Complex> rhs(b.data(), b.data() + n), z(n);
    q.solve(rhs, {}, z, &stats);
    EXPECT_EQ(stats.solves, 1);
    EXPECT_LT(max_diff(z, A.ldlt().solve(b)), 1e-12);
  }
}

TEST(ConstrainedQuadratic, ASingularFreeBlockNamesItsUnknown) {
  // Two decoupled blocks; only the first holds a fixed unknown, the second is a pure Laplacian.
  Eigen::MatrixXcd A = Eigen::MatrixXcd::Zero(4, 4);
  A << 1, -1, 0, 0, -1, 1, 0, 0, 0, 0, 1, -1, 0, 0, -1, 1;
  const Lower lower(A);
  ConstrainedQuadratic q;
  const std::vector<Index> fixed = {0};
  EXPECT_THROW(q.precompute(lower.view(), true, fixed, ConstraintMode::hard, 0.0), SolverError);
  EXPECT_GE(q.failed_unknown(), 2);
  EXPECT_LE(q.failed_unknown(), 3);
}

TEST(Anderson, AcceleratesALinearFixedPoint) {
  // u ↦ M u + c with M symmetric, spectral radius 0.95: plain iteration gains ~0.02 digits per
  // step; Anderson(5) is a Krylov-like method on it and converges far faster.
  const int n = 40;
  Eigen::MatrixXd Q = Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i + 1 < n; ++i) Q(i, i + 1) = Q(i + 1, i) = 0.3;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Q);
  const Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(n, -0.5, 0.95);
  const Eigen::MatrixXd M = eig.eigenvectors() * lambda.asDiagonal() * eig.eigenvectors().transpose();
  const Eigen::VectorXd c = Eigen::VectorXd::LinSpaced(n, 1.0, -1.0);
  const Eigen::VectorXd fixed_point = (Eigen::MatrixXd::Identity(n, n) - M).lu().solve(c);

  auto run = [&](int depth, int iterations) {
    Anderson a(static_cast<std::size_t>(n), depth);
    Eigen::VectorXd u = Eigen::VectorXd::Zero(n), mixed(n);
    for (int it = 0; it < iterations; ++it) {
      const Eigen::VectorXd g = M * u + c;
      u = a.mix(u.data(), g.data(), mixed.data()) ? mixed : g;
    }
    return (u - fixed_point).norm() / fixed_point.norm();
  };
  const double plain = run(0, 30), accelerated = run(5, 30);
  EXPECT_GT(plain, 1e-2);
  EXPECT_LT(accelerated, 1e-3 * plain);
}

TEST(Anderson, MixesOnlyWithAHistory) {
  Anderson off(3, 0);
  EXPECT_FALSE(off.enabled());
  const double u[3] = {0.0, 0.0, 0.0}, g[3] = {1.0, 2.0, 3.0}, g2[3] = {1.5, 2.5, 3.5};
  double mixed[3] = {-7.0, -7.0, -7.0};
  EXPECT_FALSE(off.mix(u, g, mixed));
  Anderson a(3, 2);
  EXPECT_TRUE(a.enabled());
  EXPECT_FALSE(a.mix(u, g, mixed));  // the first residual: no difference yet
  EXPECT_EQ(mixed[0], -7.0);
  EXPECT_TRUE(a.mix(g, g2, mixed));
  // After a restart the last residual is kept: the next call mixes with one column again.
  a.restart();
  EXPECT_TRUE(a.mix(g2, g2, mixed));
  for (int i = 0; i < 3; ++i) EXPECT_EQ(mixed[i], g2[i]);
}

}  // namespace
}  // namespace rigidsweep::detail
