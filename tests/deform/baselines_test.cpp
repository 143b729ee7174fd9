// The baselines of docs/METHOD.md §7 as Deformer methods (docs/BASELINES.md): each one reproduces a
// property from its paper.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/quality/planar.hpp>

#include "../../src/deform/igarashi.hpp"
#include "bar_cases.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using test::Elements;
using test::make_bar;
using test::rigid;

using util::sz;

using test::total_area;

double max_distance(std::span<const Vec2> a, std::span<const Vec2> b) {
  double d = 0;
  for (std::size_t i = 0; i < a.size(); ++i) d = std::max(d, (a[i] - b[i]).norm());
  return d;
}

std::vector<Vec2> to_vec2(std::span<const Complex> z) {
  std::vector<Vec2> out;
  for (Complex c : z) out.emplace_back(c.real(), c.imag());
  return out;
}

DeformOptions with(Method m) {
  DeformOptions o;
  o.method = m;
  return o;
}

/// Igarashi's step 1 written out from the paper, independently of the library: every triangle
/// vertex v2 expressed in the frame of its opposite edge (v0, v1) by x01, y01 (real dot products),
/// E1 = Σ |v2 − (v0 + x01 (v1 − v0) + y01 R90 (v1 − v0))|². Its residual is linear in the 2n
/// coordinates, so the Jacobian is probed column by column and the least-squares problem with the
/// handles fixed is solved densely.
std::vector<Vec2> igarashi_step1_dense(const PolyMesh2& mesh, std::span<const Handle> handles) {
  const auto n = static_cast<Eigen::Index>(mesh.n_vertices());
  const auto R90 = [](const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); };
  auto residual = [&](const Eigen::VectorXd& q) {
    std::vector<double> r;
    for (const Face& f : mesh.faces) {
      EXPECT_EQ(f.size(), 3);
      for (int k = 0; k < 3; ++k) {
        const Index i0 = f[k], i1 = f.next(k), i2 = f.next(k, 2);
        const Eigen::Vector2d s0 = mesh.points[sz(i0)], s1 = mesh.points[sz(i1)], s2 = mesh.points[sz(i2)];
        const Eigen::Vector2d e = s1 - s0, d = s2 - s0;
        const double x01 = d.dot(e) / e.squaredNorm(), y01 = d.dot(R90(e)) / e.squaredNorm();
        const Eigen::Vector2d v0 = q.segment<2>(2 * i0), v1 = q.segment<2>(2 * i1), v2 = q.segment<2>(2 * i2);
        const Eigen::Vector2d res = v2 - (v0 + x01 * (v1 - v0) + y01 * R90(v1 - v0));
        r.push_back(res.x());
        r.push_back(res.y());
      }
    }
    return Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())).eval();
  };
  const Eigen::VectorXd r0 = residual(Eigen::VectorXd::Zero(2 * n));
  Eigen::MatrixXd J(r0.size(), 2 * n);
  for (Eigen::Index c = 0; c < 2 * n; ++c) J.col(c) = residual(Eigen::VectorXd::Unit(2 * n, c)) - r0;
  std::vector<char> fixed(sz(n), 0);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(2 * n);
  for (const Handle& h : handles) {
    fixed[sz(h.vertex)] = 1;
    q.segment<2>(2 * h.vertex) = h.position;
  }
  std::vector<Eigen::Index> free_cols;
  for (Eigen::Index v = 0; v < n; ++v)
    if (!fixed[sz(v)]) free_cols.insert(free_cols.end(), {2 * v, 2 * v + 1});
  Eigen::MatrixXd Jf(J.rows(), static_cast<Eigen::Index>(free_cols.size()));
  for (std::size_t c = 0; c < free_cols.size(); ++c)
    Jf.col(static_cast<Eigen::Index>(c)) = J.col(free_cols[c]);
  const Eigen::VectorXd rhs = -(r0 + J * q);  // q holds only the handles so far
  const Eigen::VectorXd y = Jf.colPivHouseholderQr().solve(rhs);
  for (std::size_t c = 0; c < free_cols.size(); ++c) q(free_cols[c]) = y(static_cast<Eigen::Index>(c));
  std::vector<Vec2> out(sz(n));
  for (Eigen::Index v = 0; v < n; ++v) out[sz(v)] = q.segment<2>(2 * v);
  return out;
}

/// Runs the library's two steps directly (the Deformer returns only step 2).
detail::IgarashiOutput igarashi_steps(const PolyMesh2& mesh, std::span<const Handle> handles) {
  detail::IgarashiSolver s(mesh);
  std::vector<Index> v;
  std::vector<Complex> p, rest;
  for (const Handle& h : handles) {
    v.push_back(h.vertex);
    p.emplace_back(h.position.x(), h.position.y());
  }
  for (const Vec2& x : mesh.points) rest.emplace_back(x.x(), x.y());
  s.prepare(v, ConstraintMode::hard, 0.0, rest);
  return s.solve(p, rest);
}

/// |log(area ratio)| over the elements, rest-area-weighted mean and worst: 0 when every element
/// keeps its area.
struct AreaDeviation {
  double mean = 0, worst = 0;
};
AreaDeviation area_deviation(const PolyMesh2& m, std::span<const Vec2> x) {
  AreaDeviation d;
  double total = 0;
  for (const Face& f : m.faces) {
    const double a0 = signed_area(f, m.points), l = std::abs(std::log(signed_area(f, x) / a0));
    d.worst = std::max(d.worst, l);
    d.mean += a0 * l;
    total += a0;
  }
  d.mean /= total;
  return d;
}

TEST(Baselines, SiivOnTrianglesEqualsIgarashiStep1) {
  const PolyMesh2 bar = make_bar(Elements::triangles, 16, 4);
  const double tol = 1e-9 * bbox_diagonal(bar.points);
  for (double deg : {90.0, 180.0}) {
    const auto h = test::bend_handles(bar, deg);
    const std::vector<Vec2> dense = igarashi_step1_dense(bar, h);
    const DeformResult siiv = deform(bar, h, with(Method::siiv));
    const detail::IgarashiOutput steps = igarashi_steps(bar, h);
    const std::vector<Vec2> step1 = to_vec2(steps.step1);
    EXPECT_LT(max_distance(siiv.positions, dense), tol) << deg;
    EXPECT_LT(max_distance(step1, dense), tol) << deg;
    // Not trivially so: the result is far from the rest shape.
    EXPECT_GT(max_distance(dense, bar.points), 0.5);
  }
}

TEST(Baselines, IgarashiStep1ReproducesASimilarity) {
  // E1 is similarity-invariant: handles moved by a rotation and scale give that map everywhere.
  for (Elements kind : {Elements::triangles, Elements::quads, Elements::mixed}) {
    const PolyMesh2 bar = make_bar(kind, 20, 5);
    auto sim = [](const Vec2& p) -> Vec2 {
      return Vec2(1.0, -2.0) + 1.7 * rigid(p, 40.0, Vec2(0, 0), Vec2(0, 0));
    };
    std::vector<Handle> h{{0, sim(bar.points[0])}, {bar.n_vertices() - 1, sim(bar.points.back())}};
    const detail::IgarashiOutput steps = igarashi_steps(bar, h);
    double err = 0;
    for (Index v = 0; v < bar.n_vertices(); ++v)
      err = std::max(err, (to_vec2(steps.step1)[sz(v)] - sim(bar.points[sz(v)])).norm());
    EXPECT_LT(err, 1e-9 * bbox_diagonal(bar.points)) << int(kind);
  }
}

TEST(Baselines, IgarashiStep2RestoresTheAreaStep1Lost) {
  for (Elements kind : {Elements::triangles, Elements::quads}) {
    const PolyMesh2 bar = make_bar(kind);
    const double a0 = total_area(bar, bar.points);
    for (double deg : {90.0, 180.0}) {
      const auto h = test::bend_handles(bar, deg);
      const detail::IgarashiOutput steps = igarashi_steps(bar, h);
      const std::vector<Vec2> s1 = to_vec2(steps.step1), s2 = to_vec2(steps.step2);
      const double loss1 = std::abs(1 - total_area(bar, s1) / a0),
                   loss2 = std::abs(1 - total_area(bar, s2) / a0);
      const AreaDeviation d1 = area_deviation(bar, s1), d2 = area_deviation(bar, s2);
      std::printf(
          "igarashi %s %.0f°: |log area ratio| mean %.4f -> %.4f, worst %.4f -> %.4f; total area loss "
          "%.4f -> %.4f\n",
          kind == Elements::triangles ? "triangles" : "quads", deg, d1.mean, d2.mean, d1.worst, d2.worst,
          loss1, loss2);
      // Measured (see above): step 2 halves the mean and the worst deviation of the element areas.
      EXPECT_LT(d2.mean, 0.6 * d1.mean) << deg;
      EXPECT_LT(d2.worst, 0.6 * d1.worst) << deg;
      // Step 2 minimises E2 for the fitted rotations, so it cannot raise E2 above step 1's value.
      EXPECT_LE(steps.energy2, steps.energy2_initial);
      // And the Deformer returns step 2.
      const DeformResult r = deform(bar, h, with(Method::igarashi));
      EXPECT_LT(max_distance(r.positions, s2), 1e-12 * bbox_diagonal(bar.points));
      EXPECT_EQ(r.inverted_count, 0);
      EXPECT_LT(r.max_handle_error, 1e-12);
      ASSERT_EQ(r.energy_history.size(), 2u);
      EXPECT_LE(r.energy_history[1], r.energy_history[0]);
    }
  }
}

TEST(Baselines, IgarashiRigidMotionOfAllHandlesGivesThatMotion) {
  for (Elements kind : {Elements::triangles, Elements::quads, Elements::mixed}) {
    const PolyMesh2 bar = make_bar(kind);
    auto motion = [](const Vec2& p) -> Vec2 { return rigid(p, 73.0, Vec2(1, 2), Vec2(-3, 5)); };
    std::vector<Handle> h;
    for (Index v : {Index(0), Index(40), Index(bar.n_vertices() - 1), Index(200)})
      h.push_back({v, motion(bar.points[sz(v)])});
    for (ConstraintMode mode : {ConstraintMode::hard, ConstraintMode::soft}) {
      DeformOptions o = with(Method::igarashi);
      o.constraints = mode;
      const DeformResult r = deform(bar, h, o);
      double err = 0;
      for (Index v = 0; v < bar.n_vertices(); ++v)
        err = std::max(err, (r.positions[sz(v)] - motion(bar.points[sz(v)])).norm());
      EXPECT_LT(err, 1e-9 * bbox_diagonal(bar.points)) << int(kind) << " " << to_string(mode);
    }
  }
}

TEST(Baselines, IgarashiMovingHandlesReusesBothFactorisations) {
  const PolyMesh2 bar = make_bar(Elements::mixed);
  const auto h = test::bend_handles(bar, 90.0);
  auto [v, p] = test::split(h);
  Deformer d(bar, with(Method::igarashi));
  d.set_handles(v);
  const DeformResult first = d.solve(p);
  EXPECT_EQ(first.factorizations, 2);  // step 1 and step 2
  EXPECT_EQ(d.factorizations(), 2);
  for (int step = 0; step < 3; ++step) {
    for (std::size_t k = 0; k < p.size(); ++k)
      if (bar.points[sz(v[k])].x() > 2) p[k] += Vec2(0.05, 0.1);
    const DeformResult r = d.solve(p);
    EXPECT_EQ(r.factorizations, 0);
    EXPECT_EQ(r.linear_solves, 2);
    EXPECT_EQ(r.inverted_count, 0);
    EXPECT_LT(r.max_handle_error, 1e-9);
    // The reused factors give what a fresh solve gives.
    std::vector<Handle> now;
    for (std::size_t k = 0; k < p.size(); ++k) now.push_back({v[k], p[k]});
    EXPECT_LT(max_distance(r.positions, deform(bar, now, with(Method::igarashi)).positions), 1e-10);
  }
  EXPECT_EQ(d.factorizations(), 2);
  // A new handle set refactorises.
  v.pop_back();
  p.pop_back();
  d.set_handles(v);
  EXPECT_EQ(d.solve(p).factorizations, 2);
}

TEST(Baselines, IgarashiSoftHandlesApproachTheirTargets) {
  const PolyMesh2 bar = make_bar(Elements::triangles);
  DeformOptions o = with(Method::igarashi);
  o.constraints = ConstraintMode::soft;
  const auto h = test::bend_handles(bar, 90.0);
  const DeformResult r = deform(bar, h, o);
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_GT(r.max_handle_error, 0.0);
  EXPECT_LT(r.max_handle_error, 1e-3);
  EXPECT_LT(max_distance(r.positions, deform(bar, h, with(Method::igarashi)).positions), 1e-2);
}

TEST(Baselines, IgarashiNeedsTwoHandlesPerComponent) {
  const PolyMesh2 bar = make_bar(Elements::triangles, 8, 2);
  Deformer d(bar, with(Method::igarashi));
  const std::vector<Index> one{0};
  EXPECT_THROW(d.set_handles(one), HandleError);
  const std::vector<Index> two{0, 8};
  EXPECT_NO_THROW(d.set_handles(two));
}

TEST(Baselines, IgarashiAffineReferenceReproducesAnAffineTarget) {
  // With Reference::affine both steps use the affine image, so an affine target is exact; with
  // Reference::none step 2 pulls the triangles back to their rest size.
  // (On a regular grid the plain method is exact too, by symmetry: hence the O-grid disk.)
  OGridOptions g;
  g.n_core = 6;
  g.n_radial = 4;
  const PolyMesh2 bar = make_ogrid_disk(g);
  Eigen::Matrix2d A;
  A << 1.3, 0.4, -0.2, 0.7;
  const Vec2 t(0.5, -2);
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v)
    if (bar.points[sz(v)].norm() > 1 - 1e-9) h.push_back({v, A * bar.points[sz(v)] + t});
  DeformOptions o = with(Method::igarashi);
  o.reference = Reference::affine;
  const DeformResult r = deform(bar, h, o);
  double err = 0;
  for (Index v = 0; v < bar.n_vertices(); ++v)
    err = std::max(err, (r.positions[sz(v)] - (A * bar.points[sz(v)] + t)).norm());
  EXPECT_LT(err, 1e-10);
  const DeformResult plain = deform(bar, h, with(Method::igarashi));
  double err_plain = 0;
  for (Index v = 0; v < bar.n_vertices(); ++v)
    err_plain = std::max(err_plain, (plain.positions[sz(v)] - (A * bar.points[sz(v)] + t)).norm());
  EXPECT_GT(err_plain, 1e-3);
}

TEST(Baselines, AffineReproducesAnAffineTargetExactly) {
  // Roca–Sarrate: A = (Σ ỹ x̃ᵀ)(Σ x̃ x̃ᵀ)⁻¹, b = ȳ − A x̄ is exact when the targets are affine.
  OGridOptions g;
  g.n_core = 6;
  g.n_radial = 4;
  const PolyMesh2 disk = make_ogrid_disk(g);
  Eigen::Matrix2d A;
  A << 0.8, -0.9, 0.3, 1.4;
  const Vec2 t(-1, 3);
  std::vector<Handle> h;
  for (Index v = 0; v < disk.n_vertices(); ++v)
    if (disk.points[sz(v)].norm() > 1 - 1e-9) h.push_back({v, A * disk.points[sz(v)] + t});
  ASSERT_EQ(h.size(), 24u);
  const DeformResult r = deform(disk, h, with(Method::affine));
  for (Index v = 0; v < disk.n_vertices(); ++v)
    EXPECT_LT((r.positions[sz(v)] - (A * disk.points[sz(v)] + t)).norm(), 1e-12);
  // A non-affine target: the map is the least-squares one, so no small change of A or b lowers
  // the boundary residual.
  for (std::size_t k = 0; k < h.size(); ++k)
    h[k].position += 0.1 * Vec2(std::sin(3.0 * double(k)), std::cos(5.0 * double(k)));
  const DeformResult ls = deform(disk, h, with(Method::affine));
  auto residual = [&](const Eigen::Matrix2d& B, const Vec2& c) {
    double e = 0;
    for (const Handle& x : h) {
      const Vec2 p = disk.points[sz(x.vertex)];
      e += (B * p + c - x.position).squaredNorm();
    }
    return e;
  };
  // The fitted map, recovered from all vertices (the method maps every vertex by it).
  Eigen::MatrixXd X(disk.n_vertices(), 3), Y(disk.n_vertices(), 2);
  for (Index v = 0; v < disk.n_vertices(); ++v) {
    X.row(v) << disk.points[sz(v)].x(), disk.points[sz(v)].y(), 1.0;
    Y.row(v) = ls.positions[sz(v)].transpose();
  }
  const Eigen::MatrixXd M = X.colPivHouseholderQr().solve(Y);  // 3×2: [Bᵀ; cᵀ]
  EXPECT_LT((X * M - Y).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::Matrix2d B = M.topRows(2).transpose();
  const Vec2 c = M.row(2).transpose();
  const double e0 = residual(B, c);
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix2d dB = Eigen::Matrix2d::Zero();
    Vec2 dc = Vec2::Zero();
    if (i < 4)
      dB(i / 2, i % 2) = 1e-3;
    else
      dc(i - 4) = 1e-3;
    EXPECT_GT(residual(B + dB, c + dc), e0);
    EXPECT_GT(residual(B - dB, c - dc), e0);
  }
}

/// Disk boundary nodes projected radially onto the square [-1, 1]² (a convex target).
std::vector<Handle> disk_to_square(const PolyMesh2& disk, double squeeze = 0.0) {
  std::vector<Handle> h;
  for (Index v = 0; v < disk.n_vertices(); ++v) {
    Vec2 p = disk.points[sz(v)];
    if (p.norm() < 1 - 1e-9) continue;
    // `squeeze` crowds the nodes towards angle 0 (an uneven but order-preserving distribution).
    double a = std::atan2(p.y(), p.x());
    a = a + squeeze * std::sin(a);
    p = Vec2(std::cos(a), std::sin(a));
    h.push_back({v, p / p.cwiseAbs().maxCoeff()});
  }
  return h;
}

TEST(Baselines, LaplaceHasNoInvertedElementOnAConvexTarget) {
  // Tutte / Floater: with the boundary on a convex polygon in order, the uniform-weight
  // (convex-combination) map of a triangulation is a bijection.
  OGridOptions g;
  g.n_core = 10;
  g.n_radial = 8;
  const PolyMesh2 disk = split_quads(make_ogrid_disk(g), DiagonalRule::alternate);
  for (double squeeze : {0.0, 0.6}) {
    const auto h = disk_to_square(disk, squeeze);
    const DeformResult r = deform(disk, h, with(Method::laplace));
    EXPECT_EQ(r.inverted_count, 0) << squeeze;
    EXPECT_GT(r.area_ratio_min, 0.0);
    // Every free vertex is the mean of its neighbours.
    std::vector<std::vector<Index>> nb(sz(disk.n_vertices()));
    for (const Face& f : disk.faces)
      for (int k = 0; k < f.size(); ++k) {
        nb[sz(f[k])].push_back(f.next(k));
        nb[sz(f.next(k))].push_back(f[k]);
      }
    std::vector<char> fixed(sz(disk.n_vertices()), 0);
    for (const Handle& x : h) fixed[sz(x.vertex)] = 1;
    double worst = 0;
    for (Index v = 0; v < disk.n_vertices(); ++v) {
      if (fixed[sz(v)]) continue;
      auto& n = nb[sz(v)];
      std::sort(n.begin(), n.end());
      n.erase(std::unique(n.begin(), n.end()), n.end());
      Vec2 mean = Vec2::Zero();
      for (Index u : n) mean += r.positions[sz(u)];
      worst = std::max(worst, (r.positions[sz(v)] - mean / double(n.size())).norm());
    }
    EXPECT_LT(worst, 1e-12);
    // Valid elements inside a simple boundary cover the enclosed area once.
    std::vector<Handle> loop = h;
    std::sort(loop.begin(), loop.end(), [&](const Handle& a, const Handle& b) {
      return std::atan2(disk.points[sz(a.vertex)].y(), disk.points[sz(a.vertex)].x()) <
             std::atan2(disk.points[sz(b.vertex)].y(), disk.points[sz(b.vertex)].x());
    });
    double enclosed = 0;
    for (std::size_t k = 0; k < loop.size(); ++k) {
      const Vec2 &a = loop[k].position, &b = loop[(k + 1) % loop.size()].position;
      enclosed += 0.5 * (a.x() * b.y() - a.y() * b.x());
    }
    EXPECT_NEAR(total_area(disk, r.positions), enclosed, 1e-9);
    EXPECT_GT(enclosed, 3.5);
  }
}

TEST(Baselines, ArapEnergyIsTheCotangentFormOfLiuEtAl) {
  // Liu et al. 2008: with ½cot weights, Σ_edges w |(z_i − z_j) − R (s_i − s_j)|² = A ‖J − R‖²_F per
  // triangle; the Deformer's arap energy is that sum at the best rotations, and local/global
  // never raises it.
  const PolyMesh2 bar = make_bar(Elements::triangles);
  const DeformResult r = deform(bar, test::bend_handles(bar, 90.0), with(Method::arap));
  double e = 0;
  for (const Face& f : bar.faces) {
    Eigen::Matrix2d S, Z;
    S << bar.points[sz(f[1])] - bar.points[sz(f[0])], bar.points[sz(f[2])] - bar.points[sz(f[0])];
    Z << r.positions[sz(f[1])] - r.positions[sz(f[0])], r.positions[sz(f[2])] - r.positions[sz(f[0])];
    const Eigen::Matrix2d J = Z * S.inverse();
    const double th = std::atan2(J(1, 0) - J(0, 1), J(0, 0) + J(1, 1));  // closest rotation
    Eigen::Matrix2d R;
    R << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
    e += 0.5 * std::abs(S.determinant()) * (J - R).squaredNorm();
  }
  EXPECT_NEAR(r.energy, e, 1e-9 * e);
  EXPECT_GT(e, 0.0);
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    EXPECT_LE(r.energy_history[k], r.energy_history[k - 1] * (1 + 1e-12)) << "iteration " << k;
  EXPECT_EQ(r.inverted_count, 0);
}

}  // namespace
}  // namespace rigidsweep
