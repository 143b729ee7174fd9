// Single-hex Verdict metrics: ideal values, closed forms for affine images and the square frustum,
// inversion, degeneracy and invariance under the 24 rotations of the node labels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <rigidsweep/quality/hex_quality.hpp>
#include <set>

#include "fixtures.hpp"

namespace rigidsweep {
namespace {

using test::unit_cube;

TEST(HexMetrics, UnitCubeIsIdealEverywhere) {
  const auto s = hex_scaled_jacobian_samples(unit_cube());
  for (double v : s) EXPECT_DOUBLE_EQ(v, 1.0);
  const ElementMetrics m = hex_metrics(unit_cube());
  EXPECT_DOUBLE_EQ(m.scaled_jacobian, 1.0);
  EXPECT_DOUBLE_EQ(m.shape, 1.0);
  EXPECT_DOUBLE_EQ(m.skew, 0.0);
  EXPECT_DOUBLE_EQ(m.condition, 1.0);
  EXPECT_DOUBLE_EQ(m.edge_ratio, 1.0);
  EXPECT_DOUBLE_EQ(m.jacobian, 1.0);
}

TEST(HexMetrics, CornerTableGivesPositiveFramesOnTheCube) {
  // Every corner's (e1, e2, e3) must be a right-handed orthonormal frame on the unit cube.
  for (std::size_t c = 0; c < 8; ++c) {
    Eigen::Matrix3d a;
    for (int j = 0; j < 3; ++j)
      a.col(j) =
          unit_cube()[static_cast<std::size_t>(hex_corner_neighbours[c][static_cast<std::size_t>(j)])] -
          unit_cube()[c];
    EXPECT_NEAR(a.determinant(), 1.0, 1e-15) << "corner " << c;
    EXPECT_NEAR((a.transpose() * a - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
  }
}

TEST(HexMetrics, BoxClosedForms) {
  const double a = 3.0, b = 0.5, c = 1.25;
  Eigen::Matrix3d s = Eigen::Vector3d(a, b, c).asDiagonal();
  const ElementMetrics m = hex_metrics(test::affine_hex(s, Vec3(1, 2, 3)));
  EXPECT_DOUBLE_EQ(m.scaled_jacobian, 1.0);
  EXPECT_NEAR(m.skew, 0.0, 1e-15);
  EXPECT_NEAR(m.shape, 3.0 * std::pow(a * b * c, 2.0 / 3.0) / (a * a + b * b + c * c), 1e-14);
  EXPECT_NEAR(m.condition,
              std::sqrt(a * a + b * b + c * c) * std::sqrt(1 / (a * a) + 1 / (b * b) + 1 / (c * c)) / 3.0,
              1e-14);
  EXPECT_NEAR(m.edge_ratio, a / b, 1e-14);
  EXPECT_NEAR(m.jacobian, a * b * c, 1e-14);
}

// For x = A r + b every Jacobian sample is A itself (up to a column permutation at the corners and
// the factor 4 at the centre), so each metric has a closed form in A, computed here with Eigen's
// determinant, inverse and norms rather than the library's triple products.
TEST(HexMetrics, AffineImagesMatchClosedForms) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int tested = 0;
  while (tested < 50) {
    Eigen::Matrix3d a;
    for (int i = 0; i < 9; ++i) a(i / 3, i % 3) = u(rng);
    a += 1.5 * Eigen::Matrix3d::Identity();
    if (a.determinant() < 0.05) continue;
    ++tested;
    const ElementMetrics m = hex_metrics(test::affine_hex(a, Vec3(u(rng), u(rng), u(rng))));
    const Eigen::Vector3d len = a.colwise().norm();
    const double det = a.determinant();
    const double sj = det / len.prod();
    EXPECT_NEAR(m.scaled_jacobian, sj, 1e-12);
    EXPECT_NEAR(m.shape, 3.0 * std::pow(det, 2.0 / 3.0) / a.squaredNorm(), 1e-12);
    EXPECT_NEAR(m.condition, a.norm() * a.inverse().norm() / 3.0, 1e-11 * m.condition);
    const Eigen::Matrix3d g = (a.array().rowwise() / len.transpose().array()).matrix();
    const Eigen::Matrix3d cosines = (g.transpose() * g).cwiseAbs();
    EXPECT_NEAR(m.skew, std::max({cosines(0, 1), cosines(0, 2), cosines(1, 2)}), 1e-12);
    EXPECT_NEAR(m.jacobian, det, 1e-12);
    // Edges of an affine cube are the three columns, four times each.
    EXPECT_NEAR(m.edge_ratio, len.maxCoeff() / len.minCoeff(), 1e-12);
    for (double s : hex_scaled_jacobian_samples(test::affine_hex(a, Vec3::Zero()))) EXPECT_NEAR(s, sj, 1e-12);
  }
}

// Square frustum, bottom side 1, top side 1/2, height h. At bottom corner 0 the edges are
// e1 = (1, 0, 0), e2 = (0, 1, 0), e3 = (1/4, 1/4, h): det = h, |e3| = sqrt(h^2 + 1/8). The top
// corners have e1, e2 of length 1/2, again orthogonal, and e3 reversed: same ratio. The centre's
// axes are orthogonal by symmetry, so min SJ = h / sqrt(h^2 + 1/8), which is 2*sqrt(2)/3 for h = 1.
TEST(HexMetrics, SquareFrustumMatchesHandComputation) {
  for (double h : {0.25, 0.5, 1.0, 2.0}) {
    const auto p = test::square_frustum(1.0, 0.5, h);
    const auto s = hex_scaled_jacobian_samples(p);
    const double expected = h / std::sqrt(h * h + 0.125);
    for (int c = 0; c < 8; ++c)
      EXPECT_NEAR(s[static_cast<std::size_t>(c)], expected, 1e-14) << "h " << h << " corner " << c;
    EXPECT_NEAR(s[8], 1.0, 1e-14);
    EXPECT_NEAR(hex_scaled_jacobian(p), expected, 1e-14);
  }
  EXPECT_NEAR(hex_scaled_jacobian(test::square_frustum(1.0, 0.5, 1.0)), 2.0 * std::sqrt(2.0) / 3.0, 1e-12);
}

TEST(HexMetrics, FrustumOtherMetricsByHand) {
  // Bottom corner: A = [e1 e2 e3] as above with h = 1: |A|^2 = 2 + 1.125, alpha = 1.
  // Top corner: edges 1/2, 1/2 and |e3|^2 = 1.125: |A|^2 = 0.5 + 1.125, alpha = 1/4.
  const ElementMetrics m = hex_metrics(test::square_frustum(1.0, 0.5, 1.0));
  // Centre: X1 = X2 = (3, 0, 0)/(0, 3, 0) (sum of 2 sides of 1 and 2 of 1/2), X3 = (0, 0, 4).
  const double shape_bottom = 3.0 * 1.0 / 3.125;
  const double shape_top = 3.0 * std::pow(0.25, 2.0 / 3.0) / 1.625;
  const double shape_centre = 3.0 * std::pow(36.0, 2.0 / 3.0) / 34.0;
  EXPECT_NEAR(m.shape, std::min({shape_bottom, shape_top, shape_centre}), 1e-14);
  EXPECT_NEAR(m.skew, 0.0, 1e-15);
  EXPECT_NEAR(m.edge_ratio, std::sqrt(1.125) / 0.5, 1e-14);
  EXPECT_NEAR(m.jacobian, std::min(0.25, 36.0 / 64.0), 1e-15);
}

TEST(HexMetrics, InvertedHexIsNegative) {
  std::mt19937 rng(11);
  for (int t = 0; t < 20; ++t) {
    const auto p = test::random_hex(rng, 0.2);
    const auto s = hex_scaled_jacobian_samples(p);
    // Reading the top face as the bottom mirrors the element.
    const std::array<Vec3, 8> q{p[4], p[5], p[6], p[7], p[0], p[1], p[2], p[3]};
    const ElementMetrics m = hex_metrics(q);
    EXPECT_LT(m.scaled_jacobian, 0.0);
    EXPECT_NEAR(m.scaled_jacobian, -*std::max_element(s.begin(), s.end()), 1e-14);
    EXPECT_LT(m.jacobian, 0.0);
    EXPECT_EQ(m.shape, 0.0);
    EXPECT_EQ(m.condition, metric_max);
  }
}

TEST(HexMetrics, CollapsedEdgeIsDegenerateNotPerfect) {
  auto p = unit_cube();
  p[5] = p[4];  // edge 4-5 collapsed: a wedge
  const ElementMetrics m = hex_metrics(p);
  EXPECT_LE(m.scaled_jacobian, 0.0);
  EXPECT_EQ(m.shape, 0.0);
  EXPECT_EQ(m.condition, metric_max);
  EXPECT_EQ(m.edge_ratio, metric_max);
  EXPECT_LE(m.jacobian, 0.0);
}

TEST(HexMetrics, FlattenedHexHasZeroScaledJacobian) {
  auto p = unit_cube();
  for (std::size_t i = 4; i < 8; ++i) p[i].z() = 0.0;  // top face onto the bottom: zero-length edges
  EXPECT_EQ(hex_scaled_jacobian(p), 0.0);
  auto q = unit_cube();
  for (std::size_t i = 4; i < 8; ++i) q[i] = unit_cube()[i] + Vec3(0.5, 0, -1);  // flat, edges non-zero
  EXPECT_NEAR(hex_scaled_jacobian(q), 0.0, 1e-15);
  EXPECT_EQ(hex_metrics(q).shape, 0.0);
}

/// Relabellings of the reference cube's nodes by its 48 symmetries, split into the 24 rotations
/// (det +1) and the 24 reflections. perm[i] = the old node that becomes node i.
std::pair<std::vector<std::array<int, 8>>, std::vector<std::array<int, 8>>> cube_symmetries() {
  std::vector<std::array<int, 8>> rotations, reflections;
  std::array<int, 3> axes{0, 1, 2};
  do {
    for (int signs = 0; signs < 8; ++signs) {
      Eigen::Matrix3d r = Eigen::Matrix3d::Zero();
      for (int i = 0; i < 3; ++i) r(i, axes[static_cast<std::size_t>(i)]) = (signs >> i & 1) ? -1.0 : 1.0;
      std::array<int, 8> perm{};
      const Vec3 c(0.5, 0.5, 0.5);
      for (std::size_t i = 0; i < 8; ++i) {
        const Vec3 img = r * (unit_cube()[i] - c) + c;
        for (std::size_t j = 0; j < 8; ++j)
          if ((unit_cube()[j] - img).norm() < 1e-12) perm[i] = static_cast<int>(j);
      }
      (r.determinant() > 0 ? rotations : reflections).push_back(perm);
    }
  } while (std::next_permutation(axes.begin(), axes.end()));
  return {rotations, reflections};
}

TEST(HexMetrics, InvariantUnderTheTwentyFourRotationsOfTheLabels) {
  const auto [rotations, reflections] = cube_symmetries();
  const std::set<std::array<int, 8>> distinct_rotations(rotations.begin(), rotations.end());
  const std::set<std::array<int, 8>> distinct_reflections(reflections.begin(), reflections.end());
  ASSERT_EQ(distinct_rotations.size(), 24u);
  ASSERT_EQ(distinct_reflections.size(), 24u);
  std::mt19937 rng(3);
  for (int t = 0; t < 10; ++t) {
    const auto p = test::random_hex(rng, 0.25);
    const ElementMetrics m = hex_metrics(p);
    const auto s = hex_scaled_jacobian_samples(p);
    const double smax = *std::max_element(s.begin(), s.end());
    for (const auto& perm : rotations) {
      std::array<Vec3, 8> q;
      for (std::size_t i = 0; i < 8; ++i) q[i] = p[static_cast<std::size_t>(perm[i])];
      const ElementMetrics n = hex_metrics(q);
      for (Metric k : all_metrics)
        EXPECT_NEAR(n.get(k), m.get(k), 1e-12 * std::max(1.0, std::abs(m.get(k)))) << metric_name(k);
    }
    for (const auto& perm : reflections) {
      std::array<Vec3, 8> q;
      for (std::size_t i = 0; i < 8; ++i) q[i] = p[static_cast<std::size_t>(perm[i])];
      const ElementMetrics n = hex_metrics(q);
      // A mirrored labelling negates every sample.
      EXPECT_NEAR(n.scaled_jacobian, -smax, 1e-12);
      EXPECT_NEAR(n.skew, m.skew, 1e-12);
      EXPECT_NEAR(n.edge_ratio, m.edge_ratio, 1e-12);
    }
  }
}

TEST(HexMetrics, ScaleAndRigidMotionInvariance) {
  std::mt19937 rng(5);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (int t = 0; t < 10; ++t) {
    const auto p = test::random_hex(rng, 0.3);
    std::array<Vec3, 8> q;
    for (std::size_t i = 0; i < 8; ++i) q[i] = 4.0 * (rot * p[i]) + Vec3(10, -3, 2);
    const ElementMetrics a = hex_metrics(p), b = hex_metrics(q);
    EXPECT_NEAR(a.scaled_jacobian, b.scaled_jacobian, 1e-13);
    EXPECT_NEAR(a.shape, b.shape, 1e-13);
    EXPECT_NEAR(a.skew, b.skew, 1e-13);
    EXPECT_NEAR(a.condition, b.condition, 1e-12 * a.condition);
    EXPECT_NEAR(a.edge_ratio, b.edge_ratio, 1e-13);
    EXPECT_NEAR(b.jacobian, 64.0 * a.jacobian, 1e-12);  // volume scales with 4^3
  }
}

}  // namespace
}  // namespace rigidsweep
