// Tests of the max-min shape optimisation (docs/SHAPE.md). Meshes are built here; quality, validity,
// distances to the outline and edge lengths are recomputed here, independently of the library.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <rigidsweep/deform/shape_optimize.hpp>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <set>

#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

double corner_sin(const Face& f, int k, const std::vector<Vec2>& x) {
  const Vec2& p = x[sz(f[k])];
  const Vec2 a = x[sz(f.next(k))] - p, b = x[sz(f.prev(k))] - p;
  return (a.x() * b.y() - a.y() * b.x()) / (a.norm() * b.norm());
}

double min_sj(const PolyMesh2& m, const std::vector<Vec2>& x) {
  double q = 1.0;
  for (const Face& f : m.faces)
    for (int k = 0; k < f.size(); ++k) q = std::min(q, corner_sin(f, k, x));
  return q;
}

std::set<std::pair<Index, Index>> edges(const PolyMesh2& m) {
  std::set<std::pair<Index, Index>> e;
  for (const Face& f : m.faces)
    for (int k = 0; k < f.size(); ++k) e.insert(std::minmax(f[k], f.next(k)));
  return e;
}

/// Distance from q to the closed polyline c.
double distance_to(const std::vector<Vec2>& c, const Vec2& q) {
  double d = 1e300;
  for (std::size_t j = 0; j < c.size(); ++j) {
    const Vec2 a = c[j], b = c[(j + 1) % c.size()];
    const double u = std::clamp((q - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    d = std::min(d, (a + u * (b - a) - q).norm());
  }
  return d;
}

/// Grid (nx × ny quads on the unit square) and its boundary loop, counter-clockwise from (0, 0).
struct Grid {
  PolyMesh2 mesh;
  std::vector<Index> loop;
  std::vector<Index> corners;
};

Grid grid(Index nx, Index ny) {
  Grid g;
  g.mesh = make_grid(nx, ny);
  auto id = [&](Index i, Index j) {
    for (Index v = 0; v < g.mesh.n_vertices(); ++v)
      if (std::abs(g.mesh.points[sz(v)].x() - double(i) / nx) < 1e-12 &&
          std::abs(g.mesh.points[sz(v)].y() - double(j) / ny) < 1e-12)
        return v;
    return Index(-1);
  };
  for (Index i = 0; i < nx; ++i) g.loop.push_back(id(i, 0));
  for (Index j = 0; j < ny; ++j) g.loop.push_back(id(nx, j));
  for (Index i = nx; i > 0; --i) g.loop.push_back(id(i, ny));
  for (Index j = ny; j > 0; --j) g.loop.push_back(id(0, j));
  g.corners = {id(0, 0), id(nx, 0), id(nx, ny), id(0, ny)};
  return g;
}

const std::vector<Vec2> kSquare{{0, 0}, {1, 0}, {1, 1}, {0, 1}};

/// Optimise every element, not only those below the default `good` of 0.9.
ShapeOptions all_elements() {
  ShapeOptions o;
  o.good = 1.0;
  return o;
}

/// The grid sheared so that the bottom row's nodes bunch to the right: every quad a skewed
/// quadrilateral, the boundary nodes still on the unit square.
std::vector<Vec2> sheared(const PolyMesh2& m) {
  std::vector<Vec2> x = m.points;
  for (Vec2& p : x) p.x() += 0.9 * p.x() * (1.0 - p.x()) * std::pow(1.0 - p.y(), 3);
  return x;
}

TEST(ShapeOptimize, InteriorMovesRaiseTheMinimumAndFixedVerticesStayBitForBit) {
  Grid g = grid(10, 10);
  std::vector<Vec2> x = g.mesh.points;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.03, 0.03);
  std::set<Index> on_loop(g.loop.begin(), g.loop.end());
  for (Index v = 0; v < g.mesh.n_vertices(); ++v)
    if (!on_loop.count(v)) x[sz(v)] += Vec2(u(rng), u(rng));
  const std::vector<Vec2> x0 = x;
  const double before = min_sj(g.mesh, x);
  ASSERT_GT(before, 0.0);
  ASSERT_LT(before, 0.75);
  const ShapeResult r = optimize_shape(g.mesh, x, g.loop, {}, all_elements());
  EXPECT_NEAR(r.min_sj_before, before, 1e-12);
  EXPECT_NEAR(r.min_sj_after, min_sj(g.mesh, x), 1e-12);
  EXPECT_GT(min_sj(g.mesh, x), 0.97);  // the unit grid (1.0) is reachable
  for (Index v : g.loop) EXPECT_EQ(x[sz(v)], x0[sz(v)]);
  EXPECT_EQ(r.sliding_vertices, 0);
  EXPECT_GT(r.moves, 0);
}

/// Arc length of p along the closed polyline c from c[0] (p on c).
double arc_on(const std::vector<Vec2>& c, const Vec2& p) {
  double cum = 0.0, best = 1e300, arc = 0.0;
  for (std::size_t j = 0; j < c.size(); ++j) {
    const Vec2 a = c[j], b = c[(j + 1) % c.size()];
    const double u = std::clamp((p - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
    const double d = (a + u * (b - a) - p).norm();
    if (d < best) best = d, arc = cum + u * (b - a).norm();
    cum += (b - a).norm();
  }
  return arc;
}

TEST(ShapeOptimize, SlidingBoundaryNodesStayOnTheOutlineInOrderAndReachWhatFixedNodesCannot) {
  // A thin strip (12 x 3 quads, height 0.15) whose bottom nodes bunch to the right: with the
  // boundary fixed the columns must lean (about 45°); sliding lets the bottom row spread out.
  Grid g = grid(12, 3);
  const double H = 0.15;
  const std::vector<Vec2> strip{{0, 0}, {1, 0}, {1, H}, {0, H}};
  std::vector<Vec2> start = g.mesh.points;
  for (Vec2& p : start) {
    p.y() *= H;
    p.x() += 0.6 * p.x() * (1.0 - p.x()) * (1.0 - p.y() / H);
  }
  PolyMesh2 rest = g.mesh;  // the uniform strip
  for (Vec2& p : rest.points) p.y() *= H;
  std::vector<Vec2> fixed_x = start, slid_x = start;
  optimize_shape(rest, fixed_x, g.loop, {}, all_elements());
  const ShapeResult slid_r =
      optimize_shape(rest, slid_x, g.corners, std::vector<SlidingLoop>{{g.loop, strip}}, all_elements());
  EXPECT_GT(slid_r.sliding_vertices, 0);
  const double q_start = min_sj(rest, start), q_fixed = min_sj(rest, fixed_x), q_slid = min_sj(rest, slid_x);
  EXPECT_LT(q_start, 0.8);
  EXPECT_LT(q_fixed, 0.85) << "fixed boundary nodes force the columns to lean";
  EXPECT_GT(q_slid, q_fixed + 0.1) << "sliding must let the bunched bottom row spread out";
  // On the outline, corners exactly where they were, order along the loop kept.
  double arc_prev = -1.0;
  for (std::size_t i = 0; i < g.loop.size(); ++i) {
    const Vec2& p = slid_x[sz(g.loop[i])];
    EXPECT_LT(distance_to(strip, p), 1e-12) << "node " << g.loop[i];
    const double arc = arc_on(strip, p);
    EXPECT_GT(arc, arc_prev) << "order broken at loop position " << i;
    arc_prev = arc;
  }
  for (Index c : g.corners) EXPECT_EQ(slid_x[sz(c)], start[sz(c)]);
  // No edge collapsed below a quarter of its length at the start.
  for (auto [a, b] : edges(rest))
    EXPECT_GE((slid_x[sz(a)] - slid_x[sz(b)]).norm(),
              0.25 * (start[sz(a)] - start[sz(b)]).norm() * (1 - 1e-12));
  EXPECT_LT(slid_r.max_curve_distance, 1e-12);
  EXPECT_GE(slid_r.min_edge_ratio, 0.25);
}

TEST(ShapeOptimize, NoSlideOptionKeepsBoundaryNodes) {
  Grid g = grid(8, 8);
  std::vector<Vec2> x = sheared(g.mesh);
  const std::vector<Vec2> x0 = x;
  ShapeOptions o;
  o.slide_boundary = false;
  optimize_shape(g.mesh, x, g.corners, std::vector<SlidingLoop>{{g.loop, kSquare}}, o);
  for (Index v : g.loop) EXPECT_EQ(x[sz(v)], x0[sz(v)]);
}

TEST(ShapeOptimize, EdgesNeverShorterThanTheRatioAllows) {
  // A strong pull towards slivers: a grid squashed into a thin strip where a max-min of angles
  // alone would collapse rows. Whatever happens, the edge floor holds.
  Grid g = grid(10, 4);
  std::vector<Vec2> x = g.mesh.points;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.02, 0.02);
  std::set<Index> on_loop(g.loop.begin(), g.loop.end());
  for (Index v = 0; v < g.mesh.n_vertices(); ++v)
    if (!on_loop.count(v)) x[sz(v)] += Vec2(u(rng), u(rng));
  const std::vector<Vec2> x0 = x;
  for (double ratio : {0.25, 0.9}) {
    std::vector<Vec2> y = x0;
    ShapeOptions o;
    o.min_edge_ratio = ratio;
    const ShapeResult r =
        optimize_shape(g.mesh, y, g.corners, std::vector<SlidingLoop>{{g.loop, kSquare}}, o);
    for (auto [a, b] : edges(g.mesh))
      EXPECT_GE((y[sz(a)] - y[sz(b)]).norm(), ratio * (x0[sz(a)] - x0[sz(b)]).norm() * (1 - 1e-12));
    EXPECT_GE(r.min_sj_after, r.min_sj_before);
  }
}

TEST(ShapeOptimize, RegionLimitsWhatMoves) {
  Grid g = grid(10, 10);
  std::vector<Vec2> x = sheared(g.mesh);
  const std::vector<Vec2> x0 = x;
  std::vector<Index> region;
  for (Index v = 0; v < g.mesh.n_vertices(); ++v)
    if (x0[sz(v)].x() < 0.5) region.push_back(v);
  optimize_shape(g.mesh, x, g.loop, {}, {}, region);
  bool moved = false;
  for (Index v = 0; v < g.mesh.n_vertices(); ++v) {
    if (x0[sz(v)].x() >= 0.5) {
      EXPECT_EQ(x[sz(v)], x0[sz(v)]);
    }
    moved = moved || x[sz(v)] != x0[sz(v)];
  }
  EXPECT_TRUE(moved);
}

TEST(ShapeOptimize, RefusesAnInvalidStartAndBadArguments) {
  Grid g = grid(4, 4);
  std::vector<Vec2> x = g.mesh.points;
  // Vertex 6 is interior (row 1, column 1): push it across its neighbours.
  Index inner = -1;
  for (Index v = 0; v < g.mesh.n_vertices(); ++v)
    if (std::abs(x[sz(v)].x() - 0.25) < 1e-12 && std::abs(x[sz(v)].y() - 0.25) < 1e-12) inner = v;
  ASSERT_GE(inner, 0);
  std::vector<Vec2> bad = x;
  bad[sz(inner)] = Vec2(0.9, 0.9);
  EXPECT_THROW(optimize_shape(g.mesh, bad, g.loop), InvalidInputError);
  std::vector<Vec2> short_x(3);
  EXPECT_THROW(optimize_shape(g.mesh, short_x, g.loop), InvalidInputError);
  const std::vector<Index> out_of_range{999};
  EXPECT_THROW(optimize_shape(g.mesh, x, out_of_range), InvalidInputError);
  const std::vector<Vec2> far{{0, 0}, {1, 0}, {1, 0.5}, {0, 0.5}};  // half the square: top nodes off it
  EXPECT_THROW(optimize_shape(g.mesh, x, g.corners, std::vector<SlidingLoop>{{g.loop, far}}),
               InvalidInputError);
  ShapeOptions o;
  o.min_edge_ratio = 1.5;
  EXPECT_THROW(optimize_shape(g.mesh, x, g.loop, {}, o), InvalidInputError);
}

TEST(ShapeOptimize, UntangleEndsAtAGoodMeshNotABarelyValidOne) {
  Grid g = grid(10, 10);
  std::vector<Vec2> start = sheared(g.mesh);
  // Fold one interior vertex over its neighbour.
  Index v = -1;
  for (Index i = 0; i < g.mesh.n_vertices(); ++i)
    if ((g.mesh.points[sz(i)] - Vec2(0.5, 0.2)).norm() < 1e-12) v = i;
  ASSERT_GE(v, 0);
  start[sz(v)] += Vec2(0.18, 0.02);
  UntangleOptions plain;
  plain.shape_optimize = false;
  plain.polish = false;
  std::vector<Vec2> a = start, b = start;
  const UntangleResult ra = untangle(g.mesh, a, g.loop, plain);
  UntangleOptions with = plain;
  with.shape_optimize = true;
  with.shape = all_elements();
  const UntangleResult rb = untangle(g.mesh, b, g.loop, with);
  ASSERT_TRUE(ra.success);
  ASSERT_TRUE(rb.success);
  EXPECT_FALSE(ra.shape_ran);
  EXPECT_TRUE(rb.shape_ran);
  EXPECT_GT(min_sj(g.mesh, b), min_sj(g.mesh, a) + 0.05) << "the kernel centroid alone is only valid";
  EXPECT_GT(min_sj(g.mesh, b), 0.9);
  EXPECT_NEAR(rb.min_quality_after, min_sj(g.mesh, b), 1e-12);
  for (Index i : g.loop) EXPECT_EQ(b[sz(i)], start[sz(i)]);
}

}  // namespace
}  // namespace rigidsweep
