// Solver failures (issue 5, part 4): a factorisation that fails says why and where (the failing
// unknown of the original matrix, hence the vertex), and the checks that keep the Deformer's own
// systems positive definite (a handle in every component, valid elements) answer first with the
// component they are about. docs/RELIABILITY.md says which failures public input can reach.
#include <gtest/gtest.h>

#include <Eigen/SparseCore>
#include <functional>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <string>
#include <vector>

#include "bar_cases.hpp"

namespace rigidsweep {
namespace {

Eigen::SparseMatrix<double> lower_of(const Eigen::MatrixXd& dense) {
  Eigen::SparseMatrix<double> A = dense.sparseView();
  Eigen::SparseMatrix<double> L = A.triangularView<Eigen::Lower>();
  L.makeCompressed();
  return L;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const SolverError& e) {
    return e.what();
  }
  return {};
}

TEST(SolverFailure, IndefiniteMatrixNamesTheFailingUnknownInTheOriginalOrder) {
  // Unknown 3 has a negative pivot whatever the fill-reducing ordering: the factor must report 3,
  // not its position in the permuted matrix.
  for (Ordering ord : {Ordering::automatic, Ordering::amd, Ordering::natural}) {
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(5, 5);
    M.diagonal() << 4, 5, 6, -1, 7;
    M(1, 0) = M(0, 1) = 1;
    M(4, 2) = M(2, 4) = 1;
    SparseFactor f(FactorOptions{ord, FactorKind::automatic});
    const std::string what = message_of([&] { f.factorize(lower_of(M)); });
    EXPECT_NE(what.find("not positive definite"), std::string::npos) << what;
    EXPECT_EQ(f.failed_column(), 3);
    EXPECT_NE(what.find("unknown 3"), std::string::npos) << what;
  }
}

TEST(SolverFailure, SingularLaplacianFailsAndCanBeReusedAfterwards) {
  // The Laplacian of a path without any fixed vertex: singular (a free translation).
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(4, 4);
  for (int i = 0; i + 1 < 4; ++i) {
    M(i, i) += 1;
    M(i + 1, i + 1) += 1;
    M(i, i + 1) = M(i + 1, i) = -1;
  }
  SparseFactor f(FactorOptions{Ordering::natural, FactorKind::simplicial});
  EXPECT_FALSE(message_of([&] { f.factorize(lower_of(M)); }).empty());
  EXPECT_GE(f.failed_column(), 0);
  EXPECT_LT(f.failed_column(), 4);
  // Fixing vertex 0 (adding to its diagonal) makes it definite; the same object factorises it.
  M(0, 0) += 1;
  EXPECT_NO_THROW(f.factorize(lower_of(M)));
  EXPECT_EQ(f.failed_column(), -1);
  std::vector<Complex> b(4, Complex(1.0, -2.0)), x(4);
  f.solve(b, x);
  for (const Complex& z : x) EXPECT_TRUE(std::isfinite(z.real()) && std::isfinite(z.imag()));
}

TEST(SolverFailure, ComplexHermitianIndefinite) {
  Eigen::SparseMatrix<Complex> A(3, 3);
  std::vector<Eigen::Triplet<Complex>> t{{0, 0, 2.0}, {1, 0, Complex(0, 1)}, {1, 1, 2.0}, {2, 2, -3.0}};
  A.setFromTriplets(t.begin(), t.end());
  A.makeCompressed();
  SparseFactor f;
  const std::string what = message_of([&] { f.factorize(A); });
  EXPECT_NE(what.find("not positive definite"), std::string::npos) << what;
  EXPECT_EQ(f.failed_column(), 2);
}

TEST(SolverFailure, ComponentWithoutHandleIsRefusedBeforeAnyFactorisation) {
  // Two separate squares, handles on the first only: the second is free to move, its system
  // singular. The Deformer refuses it naming the component, its size and one of its vertices.
  PolyMesh2 a = make_grid(2, 2);
  PolyMesh2 m = a;
  for (const Vec2& p : a.points) m.points.push_back(p + Vec2(5.0, 0.0));
  for (Face f : a.faces) {
    for (int k = 0; k < f.size(); ++k) f.v[static_cast<std::size_t>(k)] += a.n_vertices();
    m.faces.push_back(f);
  }
  const std::vector<Handle> h{{0, m.points[0]}, {8, m.points[8]}};
  for (Method method : {Method::paper, Method::arap, Method::siiv, Method::laplace, Method::igarashi}) {
    DeformOptions o;
    o.method = method;
    for (ConstraintMode mode : {ConstraintMode::hard, ConstraintMode::soft}) {
      o.constraints = mode;
      try {
        (void)deform(m, h, o);
        ADD_FAILURE() << "no error for " << to_string(method);
      } catch (const HandleError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("component 1"), std::string::npos) << what;
        EXPECT_NE(what.find("9 vertices"), std::string::npos) << what;
        EXPECT_NE(what.find("vertex 9"), std::string::npos) << what;
      }
    }
  }
}

TEST(SolverFailure, TinySoftWeightFailsNamingTheVertexAndTheCause) {
  // Soft constraints with a tiny weight: the penalty is far below the round-off of the Laplacian,
  // so the system is numerically singular. Either CHOLMOD meets a non-positive pivot (a
  // SolverError naming the vertex, its component and the weight) or it completes; a completed
  // solve must be finite (the Deformer checks it) — never a silent NaN.
  const PolyMesh2 bar = test::make_bar(test::Elements::triangles, 20, 5);
  const std::vector<Handle> h = test::bend_handles(bar, 90.0);
  int failures = 0;
  for (double w : {1e-300, 1e-200, 1e-30}) {
    DeformOptions o;
    o.constraints = ConstraintMode::soft;
    o.soft_weight = w;
    o.method = Method::arap;
    o.max_iterations = 5;
    try {
      const DeformResult r = deform(bar, h, o);
      for (const Vec2& p : r.positions) ASSERT_TRUE(p.allFinite()) << "weight " << w;
    } catch (const SolverError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("not positive definite"), std::string::npos) << what;
      EXPECT_NE(what.find("near vertex"), std::string::npos) << what;
      EXPECT_EQ(what.find("near vertex -1"), std::string::npos) << what;
      EXPECT_NE(what.find("component 0"), std::string::npos) << what;
      EXPECT_NE(what.find("soft constraints of weight"), std::string::npos) << what;
      ++failures;
    } catch (const NoValidResultError& e) {
      EXPECT_NE(std::string(e.what()).find("vertex"), std::string::npos) << e.what();
    }
  }
  // At 1e-300 the penalty (1e-300 x mean diagonal) is below the Laplacian's round-off: CHOLMOD
  // does fail there, so the failure path is reached from public input.
  EXPECT_GE(failures, 1);
}

}  // namespace
}  // namespace rigidsweep
