// Tests of the untangling stage (docs/UNTANGLE.md). Meshes are built here, procedurally; validity
// and quality are recomputed here from corner cross products, independently of the library.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <random>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/error.hpp>
#include <set>

#include "../../src/deform/untangle_stages.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using Clock = std::chrono::steady_clock;

using util::sz;

// ---- independent checks -------------------------------------------------------------------------

double corner_cross(const Face& f, int k, const std::vector<Vec2>& x) {
  const Vec2& p = x[sz(f[k])];
  const Vec2 a = x[sz(f.next(k))] - p, b = x[sz(f.prev(k))] - p;
  return a.x() * b.y() - a.y() * b.x();
}

Index count_invalid(const PolyMesh2& m, const std::vector<Vec2>& x) {
  Index bad = 0;
  for (const Face& f : m.faces) {
    bool ok = true;
    for (int k = 0; k < f.size(); ++k) ok = ok && corner_cross(f, k, x) > 0.0;
    bad += ok ? 0 : 1;
  }
  return bad;
}

double min_scaled_jacobian(const PolyMesh2& m, const std::vector<Vec2>& x) {
  double q = 1.0;
  for (const Face& f : m.faces)
    for (int k = 0; k < f.size(); ++k) {
      const Vec2& p = x[sz(f[k])];
      const double len = (x[sz(f.next(k))] - p).norm() * (x[sz(f.prev(k))] - p).norm();
      const double s = f.size() == 3 ? 2.0 / std::sqrt(3.0) : 1.0;
      q = std::min(q, std::clamp(s * corner_cross(f, k, x) / len, -1.0, 1.0));
    }
  return q;
}

/// Vertices on an edge used by one face.
std::vector<Index> boundary_vertices(const PolyMesh2& m) {
  std::map<std::pair<Index, Index>, int> count;
  for (const Face& f : m.faces)
    for (int k = 0; k < f.size(); ++k) ++count[{std::min(f[k], f.next(k)), std::max(f[k], f.next(k))}];
  std::set<Index> b;
  for (const auto& [e, c] : count)
    if (c == 1) {
      b.insert(e.first);
      b.insert(e.second);
    }
  return {b.begin(), b.end()};
}

// ---- procedural meshes --------------------------------------------------------------------------

PolyMesh2 quad_grid(int nx, int ny) {
  PolyMesh2 m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.points.emplace_back(double(i) / nx, double(j) / ny);
  auto id = [&](int i, int j) { return static_cast<Index>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      m.faces.push_back(Face::quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)));
  return m;
}

/// Splits every quad (a b c d) into (a b c) and (a c d), alternating the diagonal.
PolyMesh2 triangulate(const PolyMesh2& q) {
  PolyMesh2 m;
  m.points = q.points;
  for (std::size_t i = 0; i < q.faces.size(); ++i) {
    const Face& f = q.faces[i];
    if (f.size() == 3) {
      m.faces.push_back(f);
    } else if (i % 2 == 0) {
      m.faces.push_back(Face::tri(f[0], f[1], f[2]));
      m.faces.push_back(Face::tri(f[0], f[2], f[3]));
    } else {
      m.faces.push_back(Face::tri(f[0], f[1], f[3]));
      m.faces.push_back(Face::tri(f[1], f[2], f[3]));
    }
  }
  return m;
}

/// O-grid of the unit disk: a k×k core square of half-width 0.45 and `rings` rings of quads
/// blending its perimeter into the circle. `outer` receives the circle's nodes, counter-clockwise,
/// node j at angle -135° + j·360°/(4k).
PolyMesh2 ogrid_disk(int k, int rings, std::vector<Index>* outer, bool triangulate_core = false) {
  PolyMesh2 m;
  const double a = 0.45;
  for (int j = 0; j <= k; ++j)
    for (int i = 0; i <= k; ++i) m.points.emplace_back(-a + 2 * a * i / k, -a + 2 * a * j / k);
  auto core = [&](int i, int j) { return static_cast<Index>(j * (k + 1) + i); };
  for (int j = 0; j < k; ++j)
    for (int i = 0; i < k; ++i) {
      if (triangulate_core) {
        m.faces.push_back(Face::tri(core(i, j), core(i + 1, j), core(i + 1, j + 1)));
        m.faces.push_back(Face::tri(core(i, j), core(i + 1, j + 1), core(i, j + 1)));
      } else {
        m.faces.push_back(Face::quad(core(i, j), core(i + 1, j), core(i + 1, j + 1), core(i, j + 1)));
      }
    }
  // core perimeter, counter-clockwise from (-a, -a)
  std::vector<Index> ring;
  for (int i = 0; i < k; ++i) ring.push_back(core(i, 0));
  for (int j = 0; j < k; ++j) ring.push_back(core(k, j));
  for (int i = k; i > 0; --i) ring.push_back(core(i, k));
  for (int j = k; j > 0; --j) ring.push_back(core(0, j));
  const int p = 4 * k;
  std::vector<Vec2> perim;
  for (Index v : ring) perim.push_back(m.points[sz(v)]);
  for (int r = 1; r <= rings; ++r) {
    const double t = double(r) / rings;
    std::vector<Index> next;
    for (int j = 0; j < p; ++j) {
      const double th = -0.75 * std::numbers::pi + 2 * std::numbers::pi * j / p;
      next.push_back(static_cast<Index>(m.points.size()));
      m.points.push_back((1 - t) * perim[sz(j)] + t * Vec2(std::cos(th), std::sin(th)));
    }
    for (int j = 0; j < p; ++j) {
      const int j1 = (j + 1) % p;
      m.faces.push_back(Face::quad(next[sz(j)], next[sz(j1)], ring[sz(j1)], ring[sz(j)]));
    }
    ring = next;
  }
  if (outer) *outer = ring;
  return m;
}

/// Five-point star, outer radius 1, inner radius 0.5, a tip at 90°: node `first_tip + s·n/10` of the
/// n-node loop sits on star vertex s, the others are spread by arc length (all edges are equal).
std::vector<Vec2> star_positions(int n_nodes, int first_tip) {
  std::vector<Vec2> corners;
  for (int s = 0; s < 10; ++s) {
    const double th = std::numbers::pi / 2 + s * std::numbers::pi / 5, r = s % 2 == 0 ? 1.0 : 0.5;
    corners.emplace_back(r * std::cos(th), r * std::sin(th));
  }
  const int per = n_nodes / 10;
  std::vector<Vec2> pos(sz(n_nodes));
  for (int s = 0; s < 10; ++s)
    for (int i = 0; i < per; ++i) {
      const double t = double(i) / per;
      pos[sz((first_tip + per * s + i) % n_nodes)] = (1 - t) * corners[sz(s)] + t * corners[sz((s + 1) % 10)];
    }
  return pos;
}

/// Least-squares affine map of the source nodes onto the targets (Roca–Sarrate), applied to all.
std::vector<Vec2> affine_image(const std::vector<Vec2>& pts, const std::vector<Vec2>& src,
                               const std::vector<Vec2>& dst) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(src.size()), 3), B(static_cast<Eigen::Index>(src.size()), 2);
  for (std::size_t i = 0; i < src.size(); ++i) {
    A.row(static_cast<Eigen::Index>(i)) << src[i].x(), src[i].y(), 1.0;
    B.row(static_cast<Eigen::Index>(i)) << dst[i].x(), dst[i].y();
  }
  const Eigen::MatrixXd T = A.colPivHouseholderQr().solve(B);
  std::vector<Vec2> out;
  for (const Vec2& p : pts)
    out.emplace_back(T(0, 0) * p.x() + T(1, 0) * p.y() + T(2, 0),
                     T(0, 1) * p.x() + T(1, 1) * p.y() + T(2, 1));
  return out;
}

struct StarCase {
  PolyMesh2 mesh;
  std::vector<Vec2> x;
  std::vector<Index> fixed;
};

/// The O-grid disk (k² + 4k² quads: 2000 for k = 20) with its boundary moved onto the star and the
/// interior by the least-squares affine map of the boundary (or left at rest). k: a multiple of 10.
StarCase star_case(bool affine_interior, bool triangles, bool mixed = false, int k = 20) {
  StarCase c;
  std::vector<Index> outer;
  c.mesh = ogrid_disk(k, k, &outer, mixed);
  if (triangles) c.mesh = triangulate(c.mesh);
  const std::vector<Vec2> star = star_positions(4 * k, 5 * k / 2);  // node 5k/2 is at 90°
  std::vector<Vec2> src;
  for (Index v : outer) src.push_back(c.mesh.points[sz(v)]);
  c.x = affine_interior ? affine_image(c.mesh.points, src, star) : c.mesh.points;
  for (std::size_t j = 0; j < outer.size(); ++j) c.x[sz(outer[j])] = star[j];
  c.fixed = outer;
  return c;
}

void expect_fixed_unchanged(const std::vector<Vec2>& before, const std::vector<Vec2>& after,
                            const std::vector<Index>& fixed) {
  for (Index v : fixed) {
    EXPECT_EQ(before[sz(v)].x(), after[sz(v)].x()) << "fixed vertex " << v;
    EXPECT_EQ(before[sz(v)].y(), after[sz(v)].y()) << "fixed vertex " << v;
  }
}

void report(const char* name, const UntangleResult& r) {
  std::printf(
      "[untangle] %-28s inverted %d -> %d, min SJ %.3f -> %.3f, %.3f s, %d outer / %d Newton, %d local "
      "moves, %d region(s)\n",
      name, r.inverted_before, r.inverted_after, r.min_quality_before, r.min_quality_after, r.seconds,
      r.iterations, r.newton_iterations, r.local_moves, r.regions);
}

// ---- the energy ---------------------------------------------------------------------------------

TEST(UntangleEnergy, GradientAndHessianMatchFiniteDifferences) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 40; ++trial) {
    Eigen::Matrix2d J;
    J << u(rng), u(rng), u(rng), u(rng);
    const double eps = trial % 2 == 0 ? 0.3 : 1e-2;
    const double lambda = trial % 3 == 0 ? 0.0 : 0.7;
    Eigen::Vector4d g;
    Eigen::Matrix4d H;
    detail::untangle_energy(J, eps, lambda, &g, &H);
    const double h = 1e-6;
    for (int i = 0; i < 4; ++i) {
      Eigen::Matrix2d Jp = J, Jm = J;
      Jp(i / 2, i % 2) += h;
      Jm(i / 2, i % 2) -= h;
      Eigen::Vector4d gp, gm;
      const double fp = detail::untangle_energy(Jp, eps, lambda, &gp, nullptr);
      const double fm = detail::untangle_energy(Jm, eps, lambda, &gm, nullptr);
      EXPECT_NEAR(g(i), (fp - fm) / (2 * h), 1e-5 * (1 + std::abs(g(i)))) << "trial " << trial << " i " << i;
      for (int j = 0; j < 4; ++j)
        EXPECT_NEAR(H(j, i), (gp(j) - gm(j)) / (2 * h), 1e-4 * (1 + std::abs(H(j, i)))) << "trial " << trial;
    }
  }
}

TEST(UntangleEnergy, MinimumAtIdentityAndBarrierWhenEpsilonVanishes) {
  const double lambda = 1.0;
  const double f_id = detail::untangle_energy(Eigen::Matrix2d::Identity(), 1e-12, lambda, nullptr, nullptr);
  EXPECT_NEAR(f_id, 2.0 + 2.0 * lambda, 1e-9);
  Eigen::Vector4d g;
  detail::untangle_energy(Eigen::Matrix2d::Identity(), 1e-12, lambda, &g, nullptr);
  EXPECT_LT(g.norm(), 1e-9);
  // rotations cost nothing extra; an inverted J costs ~ 1/ε²
  const Eigen::Matrix2d R = Eigen::Rotation2Dd(0.7).toRotationMatrix();
  EXPECT_NEAR(detail::untangle_energy(R, 1e-12, lambda, nullptr, nullptr), f_id, 1e-9);
  Eigen::Matrix2d flip = Eigen::Matrix2d::Identity();
  flip(0, 0) = -1;
  EXPECT_GT(detail::untangle_energy(flip, 1e-3, lambda, nullptr, nullptr), 1e5);
  EXPECT_LT(detail::untangle_energy(flip, 1.0, lambda, nullptr, nullptr), 20.0);  // finite when regularised
  EXPECT_GT(detail::untangle_chi(-5.0, 1e-4), 0.0);
  EXPECT_NEAR(detail::untangle_chi(3.0, 0.0), 3.0, 1e-15);
}

// ---- (a) a folded structured grid --------------------------------------------------------------

TEST(Untangle, FoldedQuadGridBecomesValidWithFixedBoundaryBitExact) {
  const PolyMesh2 m = quad_grid(12, 12);
  const std::vector<Index> fixed = boundary_vertices(m);
  std::vector<Vec2> x = m.points;
  const double h = 1.0 / 12;
  // Push a few interior vertices over their neighbours, and a cluster of three across each other.
  x[sz(3 * 13 + 3)] += Vec2(1.6 * h, 0.3 * h);
  x[sz(8 * 13 + 4)] += Vec2(-0.2 * h, -1.7 * h);
  x[sz(6 * 13 + 6)] += Vec2(1.5 * h, 1.5 * h);
  x[sz(6 * 13 + 7)] += Vec2(-1.5 * h, -0.5 * h);
  x[sz(7 * 13 + 6)] += Vec2(0.4 * h, -1.8 * h);
  const std::vector<Vec2> before = x;
  ASSERT_GT(count_invalid(m, x), 0);

  for (bool local_first : {true, false}) {
    std::vector<Vec2> y = before;
    UntangleOptions opt;
    opt.local_first = local_first;
    const UntangleResult r = untangle(m, y, fixed, opt);
    report(local_first ? "grid (local first)" : "grid (global only)", r);
    EXPECT_TRUE(r.success) << r.message;
    EXPECT_EQ(r.status, UntangleStatus::untangled);
    EXPECT_EQ(r.inverted_before, count_invalid(m, before));
    EXPECT_EQ(r.inverted_after, 0);
    EXPECT_TRUE(r.still_inverted.empty());
    EXPECT_EQ(count_invalid(m, y), 0);
    expect_fixed_unchanged(before, y, fixed);
    // pulled back towards the unit squares of the rest grid
    EXPECT_NEAR(r.min_quality_after, min_scaled_jacobian(m, y), 1e-12);
    EXPECT_GT(min_scaled_jacobian(m, y), 0.5);
    if (!local_first) {
      EXPECT_EQ(r.local_moves, 0);
    }
  }
}

TEST(Untangle, IsolatedFlipIsFixedByTheLocalPassAlone) {
  const PolyMesh2 m = quad_grid(8, 8);
  const std::vector<Index> fixed = boundary_vertices(m);
  std::vector<Vec2> x = m.points;
  const Index v = 4 * 9 + 4;
  x[sz(v)] += Vec2(1.3 / 8, 0.2 / 8);
  const std::vector<Vec2> before = x;
  ASSERT_GT(count_invalid(m, x), 0);
  UntangleOptions opt;
  opt.global = false;
  opt.shape_optimize = false;  // the local pass alone (the shape stage has its tests)
  const UntangleResult r = untangle(m, x, fixed, opt);
  report("isolated flip (local only)", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_GE(r.local_moves, 1);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_EQ(count_invalid(m, x), 0);
  int changed = 0;
  for (std::size_t i = 0; i < x.size(); ++i) changed += (x[i] != before[i]) ? 1 : 0;
  EXPECT_LE(changed, r.local_moves);
  EXPECT_GE(changed, 1);
}

TEST(Untangle, ValidInputIsLeftUntouched) {
  const PolyMesh2 m = quad_grid(5, 4);
  std::vector<Vec2> x = m.points;
  x[sz(2 * 6 + 2)] += Vec2(0.03, -0.02);
  const std::vector<Vec2> before = x;
  const UntangleResult r = untangle(m, x, boundary_vertices(m));
  EXPECT_TRUE(r.success);
  EXPECT_EQ(r.status, UntangleStatus::already_valid);
  EXPECT_EQ(x, before);
}

// ---- (b) the deep star from a quad O-grid disk -------------------------------------------------

TEST(Untangle, DiskOntoDeepStarQuads) {
  for (bool affine : {true, false}) {
    StarCase c = star_case(affine, false);
    ASSERT_EQ(c.mesh.n_faces(), 2000);
    ASSERT_EQ(count_invalid(c.mesh, c.mesh.points), 0);  // the O-grid itself is valid
    const Index inv = count_invalid(c.mesh, c.x);
    ASSERT_GT(inv, 0);
    const std::vector<Vec2> before = c.x;
    EXPECT_FALSE(boundary_forces_inversion(c.mesh, c.x, c.fixed).has_value());
    const UntangleResult r = untangle(c.mesh, c.x, c.fixed);
    report(affine ? "star quads (affine init)" : "star quads (rest init)", r);
    EXPECT_TRUE(r.success) << r.message;
    EXPECT_EQ(r.inverted_before, inv);
    EXPECT_EQ(r.inverted_after, 0);
    EXPECT_EQ(count_invalid(c.mesh, c.x), 0);
    EXPECT_GT(min_scaled_jacobian(c.mesh, c.x), 0.0);
    expect_fixed_unchanged(before, c.x, c.fixed);
    EXPECT_LE(r.iterations, 10);  // measured: 3 outer / under 30 Newton iterations
    EXPECT_LE(r.newton_iterations, 120);
#ifdef NDEBUG
    EXPECT_LT(r.seconds, 10.0);  // a loose bound: the machine may be shared and loaded
#endif
  }
}

TEST(Untangle, DiskOntoDeepStarWithGrowingRegions) {
  StarCase c = star_case(true, false);
  const std::vector<Vec2> before = c.x;
  UntangleOptions opt;
  opt.region_rings = 2;
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed, opt);
  report("star quads (regions from 2)", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(c.mesh, c.x), 0);
  expect_fixed_unchanged(before, c.x, c.fixed);
  // vertices far from every inverted element were not optimised in the first region: some stayed
  if (r.regions == 1) {
    int same = 0;
    for (std::size_t i = 0; i < c.x.size(); ++i) same += c.x[i] == before[i] ? 1 : 0;
    EXPECT_GT(same, static_cast<int>(c.fixed.size()));
  }
}

TEST(Untangle, RandomInteriorStartIsUntangled) {
  // Interior vertices thrown uniformly into [-0.6, 0.6]²: most elements inverted, det J ~ ±100.
  for (bool tris : {false, true}) {
    StarCase c = star_case(true, tris, false, 10);
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(-0.6, 0.6);
    std::vector<char> is_fixed(c.x.size(), 0);
    for (Index v : c.fixed) is_fixed[sz(v)] = 1;
    for (std::size_t v = 0; v < c.x.size(); ++v)
      if (!is_fixed[v]) c.x[v] = Vec2(u(rng), u(rng));
    ASSERT_GT(count_invalid(c.mesh, c.x), c.mesh.n_faces() / 5);
    const std::vector<Vec2> before = c.x;
    const UntangleResult r = untangle(c.mesh, c.x, c.fixed);
    report(tris ? "random start, triangles" : "random start, quads", r);
    EXPECT_TRUE(r.success) << r.message;
    EXPECT_EQ(count_invalid(c.mesh, c.x), 0);
    expect_fixed_unchanged(before, c.x, c.fixed);
  }
}

TEST(Untangle, AnnulusWhoseHoleMovesOffCentreAndShrinks) {
  // 64 × 10 quads between radii 0.3 and 1; the hole is moved to centre (0.45, 0.1), radius 0.15,
  // the interior left at rest: the rings next to the hole's new position fold.
  const int na = 64, nr = 10;
  PolyMesh2 m;
  for (int r = 0; r <= nr; ++r)
    for (int a = 0; a < na; ++a) {
      const double rad = 0.3 + 0.7 * r / nr, th = 2 * std::numbers::pi * a / na;
      m.points.emplace_back(rad * std::cos(th), rad * std::sin(th));
    }
  auto id = [&](int r, int a) { return static_cast<Index>(r * na + (a % na)); };
  for (int r = 0; r < nr; ++r)
    for (int a = 0; a < na; ++a)
      m.faces.push_back(Face::quad(id(r + 1, a), id(r + 1, a + 1), id(r, a + 1), id(r, a)));
  ASSERT_EQ(count_invalid(m, m.points), 0);
  std::vector<Vec2> x = m.points;
  std::vector<Index> fixed;
  for (int a = 0; a < na; ++a) {
    const double th = 2 * std::numbers::pi * a / na;
    x[sz(id(0, a))] = Vec2(0.45, 0.1) + 0.15 * Vec2(std::cos(th), std::sin(th));
    fixed.push_back(id(0, a));
    fixed.push_back(id(nr, a));
  }
  ASSERT_GT(count_invalid(m, x), 0);
  EXPECT_FALSE(boundary_forces_inversion(m, x, fixed).has_value());
  const std::vector<Vec2> before = x;
  const UntangleResult r = untangle(m, x, fixed);
  report("annulus, hole moved", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(m, x), 0);
  EXPECT_GT(min_scaled_jacobian(m, x), 0.2);
  expect_fixed_unchanged(before, x, fixed);
}

TEST(Untangle, InteriorHandleStaysWhereItIsPut) {
  const PolyMesh2 m = quad_grid(12, 12);
  std::vector<Index> fixed = boundary_vertices(m);
  const Index handle = 6 * 13 + 6;
  fixed.push_back(handle);
  std::vector<Vec2> x = m.points;
  x[sz(handle)] += Vec2(0.3, 0.2);  // dragged across three columns of cells, alone
  ASSERT_GT(count_invalid(m, x), 0);
  const std::vector<Vec2> before = x;
  const UntangleResult r = untangle(m, x, fixed);
  report("dragged interior handle", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(m, x), 0);
  expect_fixed_unchanged(before, x, fixed);
}

// ---- (c) triangles and mixed meshes ------------------------------------------------------------

TEST(Untangle, DiskOntoDeepStarTriangles) {
  StarCase c = star_case(true, true);
  ASSERT_EQ(c.mesh.n_faces(), 4000);
  const Index inv = count_invalid(c.mesh, c.x);
  ASSERT_GT(inv, 0);
  const std::vector<Vec2> before = c.x;
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed);
  report("star triangles", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(c.mesh, c.x), 0);
  expect_fixed_unchanged(before, c.x, c.fixed);
}

TEST(Untangle, DiskOntoDeepStarMixedTrianglesAndQuads) {
  StarCase c = star_case(true, false, /*mixed=*/true);
  ASSERT_GT(count_invalid(c.mesh, c.x), 0);
  const std::vector<Vec2> before = c.x;
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed);
  report("star mixed", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(c.mesh, c.x), 0);
  expect_fixed_unchanged(before, c.x, c.fixed);
}

TEST(Untangle, FoldedTriangleGrid) {
  const PolyMesh2 m = triangulate(quad_grid(10, 10));
  const std::vector<Index> fixed = boundary_vertices(m);
  std::vector<Vec2> x = m.points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!std::binary_search(fixed.begin(), fixed.end(), static_cast<Index>(i))) x[i] += Vec2(u(rng), u(rng));
  ASSERT_GT(count_invalid(m, x), 5);
  const std::vector<Vec2> before = x;
  const UntangleResult r = untangle(m, x, fixed);
  report("random triangle grid", r);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_EQ(count_invalid(m, x), 0);
  EXPECT_GT(min_scaled_jacobian(m, x), 0.3);
  expect_fixed_unchanged(before, x, fixed);
}

// ---- (d) impossible boundaries --------------------------------------------------------------------

/// A 4×4 grid whose corner node 0 (a node of quad 0 only) is pulled inside: quad 0's corner at
/// vertex 0, between its fixed neighbours 1 and 5, becomes reflex.
StarCase reflex_corner_case() {
  StarCase c;
  c.mesh = quad_grid(4, 4);
  c.x = c.mesh.points;
  c.x[0] = Vec2(0.2, 0.2);
  c.fixed = boundary_vertices(c.mesh);
  return c;
}

// Both factor kinds of the Newton steps (simplicial, supernodal) untangle the same start to the
// same mesh up to round-off.
TEST(Untangle, SimplicialAndSupernodalFactorsAgree) {
  const PolyMesh2 m = triangulate(quad_grid(10, 10));
  const std::vector<Index> fixed = boundary_vertices(m);
  std::vector<Vec2> start = m.points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.15, 0.15);
  for (std::size_t i = 0; i < start.size(); ++i)
    if (!std::binary_search(fixed.begin(), fixed.end(), static_cast<Index>(i)))
      start[i] += Vec2(u(rng), u(rng));
  UntangleOptions opt;
  opt.local_first = false;  // the global pass only, so that every move goes through the factor
  std::vector<Vec2> xs = start, xc = start;
  opt.linear_solver = UntangleLinearSolver::eigen;
  const UntangleResult rs = untangle(m, xs, fixed, opt);
  opt.linear_solver = UntangleLinearSolver::cholmod;
  const UntangleResult rc = untangle(m, xc, fixed, opt);
  ASSERT_TRUE(rs.success) << rs.message;
  ASSERT_TRUE(rc.success) << rc.message;
  EXPECT_EQ(rs.iterations, rc.iterations);
  double diff = 0.0;
  for (std::size_t i = 0; i < xs.size(); ++i) diff = std::max(diff, (xs[i] - xc[i]).norm());
  EXPECT_LT(diff, 1e-6);
  expect_fixed_unchanged(start, xc, fixed);
}

TEST(Untangle, ReflexBoundaryQuadIsNamedAndReportedAsFailure) {
  StarCase c = reflex_corner_case();
  ASSERT_GT(count_invalid(c.mesh, c.x), 0);
  const auto msg = boundary_forces_inversion(c.mesh, c.x, c.fixed);
  ASSERT_TRUE(msg.has_value());
  EXPECT_NE(msg->find("quad 0"), std::string::npos) << *msg;
  EXPECT_NE(msg->find("vertex 0"), std::string::npos) << *msg;
  EXPECT_NE(msg->find("at least 2"), std::string::npos) << *msg;
  const auto obs = find_boundary_obstructions(c.mesh, c.x, c.fixed);
  ASSERT_FALSE(obs.empty());
  EXPECT_EQ(obs[0].kind, ObstructionKind::fixed_element_invalid);
  EXPECT_EQ(obs[0].element, 0);
  EXPECT_EQ(obs[0].vertex, 0);

  const std::vector<Vec2> before = c.x;
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, UntangleStatus::boundary_obstruction);
  EXPECT_NE(r.message.find("quad 0"), std::string::npos);
  EXPECT_FALSE(r.obstructions.empty());
  EXPECT_EQ(c.x, before);  // nothing moved
  EXPECT_FALSE(r.still_inverted.empty());
}

TEST(Untangle, ImpossibleCaseWithoutTheCheckStopsWithinBudget) {
  StarCase c = reflex_corner_case();
  const std::vector<Vec2> before = c.x;
  UntangleOptions opt;
  opt.check_boundary = false;
  opt.max_outer = 30;
  const auto t0 = Clock::now();
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed, opt);
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  report("impossible, no check", r);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, UntangleStatus::not_converged);
  EXPECT_LE(r.iterations, opt.max_outer * r.regions);
  EXPECT_LE(r.newton_iterations, opt.max_outer * opt.max_inner * r.regions);
  EXPECT_LT(secs, 5.0);
  ASSERT_FALSE(r.still_inverted.empty());
  EXPECT_EQ(r.still_inverted[0], 0);  // only the reflex quad is left
  EXPECT_EQ(count_invalid(c.mesh, c.x), 1);
  expect_fixed_unchanged(before, c.x, c.fixed);
  EXPECT_NE(r.message.find("face 0"), std::string::npos) << r.message;
}

TEST(Untangle, FreeVertexWithEmptyKernelIsDetected) {
  // A fan of 8 triangles around vertex 8 inside a U-shaped octagon: the U has no kernel.
  PolyMesh2 m;
  m.points = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}, {1.5, 0.5}};
  for (Index i = 0; i < 8; ++i) m.faces.push_back(Face::tri(8, i, (i + 1) % 8));
  const std::vector<Index> fixed{0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<Vec2> x = m.points;
  ASSERT_GT(count_invalid(m, x), 0);
  const auto obs = find_boundary_obstructions(m, x, fixed);
  ASSERT_EQ(obs.size(), 1u);
  EXPECT_EQ(obs[0].kind, ObstructionKind::empty_kernel);
  EXPECT_EQ(obs[0].vertex, 8);
  EXPECT_NE(obs[0].message.find("vertex 8"), std::string::npos);
  const UntangleResult r = untangle(m, x, fixed);
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.status, UntangleStatus::boundary_obstruction);
  // The same fan inside a convex octagon is fine.
  PolyMesh2 ok = m;
  for (Index i = 0; i < 8; ++i)
    ok.points[sz(i)] = Vec2(std::cos(i * std::numbers::pi / 4), std::sin(i * std::numbers::pi / 4));
  ok.points[8] = Vec2(0.9, 0.9);
  std::vector<Vec2> y = ok.points;
  EXPECT_TRUE(find_boundary_obstructions(ok, y, fixed).empty());
  const UntangleResult r2 = untangle(ok, y, fixed);
  EXPECT_TRUE(r2.success) << r2.message;
  EXPECT_EQ(count_invalid(ok, y), 0);
}

TEST(Untangle, CrossingBoundaryAndClockwiseBoundaryAreDetected) {
  PolyMesh2 m = quad_grid(4, 4);
  const std::vector<Index> fixed = boundary_vertices(m);
  std::vector<Vec2> x = m.points;
  x[2] = Vec2(0.5, 1.2);  // bottom middle node pulled above the top edge
  auto obs = find_boundary_obstructions(m, x, fixed);
  EXPECT_TRUE(std::any_of(obs.begin(), obs.end(),
                          [](const auto& o) { return o.kind == ObstructionKind::boundary_crossing; }));
  // mirrored: every element inverted, the boundary clockwise
  std::vector<Vec2> y = m.points;
  for (Vec2& p : y) p.x() = -p.x();
  obs = find_boundary_obstructions(m, y, fixed);
  EXPECT_TRUE(std::any_of(obs.begin(), obs.end(),
                          [](const auto& o) { return o.kind == ObstructionKind::nonpositive_area; }));
  EXPECT_TRUE(find_boundary_obstructions(m, m.points, fixed).empty());
}

TEST(Untangle, StraightSidesTurnedByAnyAngleDoNotCross) {
  // Two edges on one straight side, apart, are nearly collinear after a rotation: their
  // orientations are round-off of any sign, which once read as a crossing (the CAD sweep of a
  // 2 x 2 pins block stopped on its straight outer side). Turned through many angles and moved far
  // from the origin, the grid's fixed boundary has no obstruction.
  PolyMesh2 m = quad_grid(12, 12);
  const std::vector<Index> fixed = boundary_vertices(m);
  int crossings = 0;
  for (int k = 0; k < 360; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 360.0 + 1e-3;
    std::vector<Vec2> x = m.points;
    for (Vec2& p : x)
      p = Vec2(2.4 * (std::cos(a) * p.x() - std::sin(a) * p.y()) + 0.3,
               2.4 * (std::sin(a) * p.x() + std::cos(a) * p.y()) - 1.7);
    for (const auto& o : find_boundary_obstructions(m, x, fixed))
      if (o.kind == ObstructionKind::boundary_crossing) {
        if (crossings++ < 3) ADD_FAILURE() << "angle " << a << ": " << o.message;
      }
  }
  EXPECT_EQ(crossings, 0);
}

// ---- (e) budgets, callbacks, input checks ----------------------------------------------------------

TEST(Untangle, CallbackCanStopAndTimeIsBounded) {
  StarCase c = star_case(true, false);
  UntangleOptions opt;
  int calls = 0;
  opt.should_continue = [&](const UntangleProgress& p) {
    ++calls;
    EXPECT_GT(p.region_vertices, 0);
    EXPECT_GE(p.epsilon, opt.epsilon_floor);
    return false;
  };
  const UntangleResult r = untangle(c.mesh, c.x, c.fixed, opt);
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(r.iterations, 1);
  if (r.inverted_after > 0) {
    EXPECT_FALSE(r.success);
    EXPECT_EQ(r.status, UntangleStatus::interrupted);
  }
  // a tiny wall-clock budget ends the run quickly whatever happens
  StarCase d = star_case(true, false);
  UntangleOptions t;
  t.max_seconds = 1e-3;
  t.local_first = false;
  const auto t0 = Clock::now();
  const UntangleResult r2 = untangle(d.mesh, d.x, d.fixed, t);
  EXPECT_LT(std::chrono::duration<double>(Clock::now() - t0).count(), 2.0);
  if (!r2.success) {
    EXPECT_EQ(r2.status, UntangleStatus::time_limit);
  }
}

TEST(Untangle, RejectsBadInput) {
  const PolyMesh2 m = quad_grid(2, 2);
  std::vector<Vec2> x = m.points;
  std::vector<Vec2> shorter(x.begin(), x.end() - 1);
  EXPECT_THROW(untangle(m, shorter, std::vector<Index>{0}), InvalidInputError);
  EXPECT_THROW(untangle(m, x, std::vector<Index>{99}), InvalidInputError);
  UntangleOptions o;
  o.lambda = -1;
  EXPECT_THROW(untangle(m, x, std::vector<Index>{0}, o), InvalidInputError);
  std::vector<Vec2> nan = x;
  nan[1].x() = std::nan("");
  EXPECT_THROW(untangle(m, nan, std::vector<Index>{0}), InvalidInputError);
  PolyMesh2 broken = m;
  broken.faces[0][2] = 42;
  try {
    untangle(broken, x, std::vector<Index>{0});
    FAIL() << "no throw";
  } catch (const InvalidMeshError& e) {
    EXPECT_EQ(e.element(), 0);
  }
  EXPECT_EQ(parse_untangle_reference("ideal"), UntangleReference::ideal);
  EXPECT_THROW(parse_untangle_reference("nope"), InvalidInputError);
}

}  // namespace
}  // namespace rigidsweep
