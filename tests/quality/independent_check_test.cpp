// An independent computation of the hex metrics: the Jacobian of the trilinear map
// x(u, v, w) = sum_i N_i(u, v, w) P_i on [0,1]^3, by central differences of x itself (exact up to
// rounding, since x is linear in each variable separately), evaluated at the 8 corners and the
// centre, with Eigen's determinant, inverse and norms. No edge table, no principal-axis formula.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <rigidsweep/quality/hex_quality.hpp>

#include "fixtures.hpp"

namespace rigidsweep {
namespace {

Vec3 trilinear(const std::array<Vec3, 8>& p, const Vec3& r) {
  Vec3 x = Vec3::Zero();
  for (std::size_t i = 0; i < 8; ++i) {
    const Vec3& c = test::unit_cube()[i];
    const double n =
        (c.x() > 0 ? r.x() : 1 - r.x()) * (c.y() > 0 ? r.y() : 1 - r.y()) * (c.z() > 0 ? r.z() : 1 - r.z());
    x += n * p[i];
  }
  return x;
}

Eigen::Matrix3d jacobian_at(const std::array<Vec3, 8>& p, const Vec3& r) {
  const double h = 0.25;
  Eigen::Matrix3d j;
  for (int k = 0; k < 3; ++k) {
    const Vec3 d = h * Vec3::Unit(k);
    j.col(k) = (trilinear(p, r + d) - trilinear(p, r - d)) / (2 * h);
  }
  return j;
}

std::vector<Eigen::Matrix3d> sample_jacobians(const std::array<Vec3, 8>& p) {
  std::vector<Eigen::Matrix3d> out;
  for (const Vec3& c : test::unit_cube()) out.push_back(jacobian_at(p, c));
  out.push_back(jacobian_at(p, Vec3(0.5, 0.5, 0.5)));
  return out;
}

ElementMetrics reference_metrics(const std::array<Vec3, 8>& p) {
  ElementMetrics m;
  const auto js = sample_jacobians(p);
  m.scaled_jacobian = 1e300;
  m.shape = 1e300;
  m.condition = 0;
  m.jacobian = 1e300;
  bool nonpositive = false;
  for (std::size_t k = 0; k < js.size(); ++k) {
    const Eigen::Matrix3d& j = js[k];
    const Eigen::Matrix3d unit = j * j.colwise().norm().cwiseInverse().asDiagonal();
    m.scaled_jacobian = std::min(m.scaled_jacobian, unit.determinant());
    const double det = j.determinant();
    nonpositive = nonpositive || det <= 0;
    m.jacobian = std::min(m.jacobian, det);  // on [0,1]^3 the centre's Jacobian is X/4: det = alpha_8/64
    if (det > 0) {
      m.shape = std::min(m.shape, 3.0 * std::pow(det, 2.0 / 3.0) / j.squaredNorm());
      m.condition = std::max(m.condition, j.norm() * j.inverse().norm() / 3.0);
    }
  }
  if (nonpositive) {
    m.shape = 0;
    m.condition = metric_max;
  }
  const Eigen::Matrix3d& c = js[8];
  const Eigen::Matrix3d g = c * c.colwise().norm().cwiseInverse().asDiagonal();
  const Eigen::Matrix3d cosines = (g.transpose() * g).cwiseAbs();
  m.skew = std::max({cosines(0, 1), cosines(0, 2), cosines(1, 2)});
  // Edges: node pairs whose reference coordinates differ in exactly one axis.
  double lmin = 1e300, lmax = 0;
  for (std::size_t a = 0; a < 8; ++a)
    for (std::size_t b = a + 1; b < 8; ++b)
      if ((test::unit_cube()[a] - test::unit_cube()[b]).squaredNorm() == 1.0) {
        const double l = (p[a] - p[b]).norm();
        lmin = std::min(lmin, l);
        lmax = std::max(lmax, l);
      }
  m.edge_ratio = lmax / lmin;
  return m;
}

TEST(HexIndependentCheck, TrilinearJacobianAgreesOnRandomHexes) {
  std::mt19937 rng(2024);
  int inverted = 0;
  for (int t = 0; t < 500; ++t) {
    // Perturbations up to 0.45 of the edge: some hexes come out inverted at a corner.
    const auto p = test::random_hex(rng, t < 250 ? 0.2 : 0.45);
    const ElementMetrics ref = reference_metrics(p);
    const ElementMetrics m = hex_metrics(p);
    if (ref.scaled_jacobian <= 0) ++inverted;
    EXPECT_NEAR(m.scaled_jacobian, ref.scaled_jacobian, 1e-12) << "hex " << t;
    EXPECT_NEAR(m.jacobian, ref.jacobian, 1e-12) << "hex " << t;
    EXPECT_NEAR(m.skew, ref.skew, 1e-12) << "hex " << t;
    EXPECT_NEAR(m.edge_ratio, ref.edge_ratio, 1e-12) << "hex " << t;
    EXPECT_NEAR(m.shape, ref.shape, 1e-12) << "hex " << t;
    if (ref.condition < metric_max) {
      EXPECT_NEAR(m.condition, ref.condition, 1e-11 * ref.condition) << "hex " << t;
    } else {
      EXPECT_EQ(m.condition, metric_max);
    }
  }
  EXPECT_GT(inverted, 0);  // the sample must exercise the negative branch too
}

TEST(HexIndependentCheck, MeshScaledJacobiansMatchPerHexCalls) {
  HexMesh mesh = test::hex_grid(4, 3, 2, 0.5);
  test::perturb(mesh, 0.1, 9);
  const auto sj = hex_scaled_jacobians(mesh);
  ASSERT_EQ(sj.size(), mesh.hexes.size());
  for (Index h = 0; h < mesh.n_hexes(); ++h) {
    std::array<Vec3, 8> p;
    for (std::size_t i = 0; i < 8; ++i)
      p[i] = mesh.nodes[static_cast<std::size_t>(mesh.hexes[static_cast<std::size_t>(h)][i])];
    EXPECT_NEAR(sj[static_cast<std::size_t>(h)], reference_metrics(p).scaled_jacobian, 1e-12);
  }
}

}  // namespace
}  // namespace rigidsweep
