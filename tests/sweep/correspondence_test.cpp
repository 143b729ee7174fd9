// Boundary correspondence (docs/METHOD.md §6.1): corners first, nearest suitable nodes, chord-length
// placement, loop matching, and the cases where no valid face can exist.
#include <gtest/gtest.h>

#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/sweep/correspondence.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <rigidsweep/sweep/projection.hpp>
#include <set>

#include "sweep_test_util.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

Correspondence match(PolyMesh2& m, const std::vector<Loop2>& target,
                     HoleMatching h = HoleMatching::centroid) {
  validate_mesh(m);
  return match_boundaries(m, build_topology(m), target, h);
}

TEST(Correspondence, GridCornersLandOnRectangleCornersAndSidesAreEvenlySpaced) {
  PolyMesh2 g = make_grid(4, 4);
  const Correspondence c = match(g, {{{0, 0}, {2, 0}, {2, 1}, {0, 1}}});
  ASSERT_EQ(c.loops.size(), 1u);
  int corners = 0;
  for (const CornerReport& r : c.corners) {
    EXPECT_EQ(r.how, CornerMatch::source_corner);
    EXPECT_EQ(r.source_elements, 1);
    // The grid corner (i, j) goes to the rectangle corner (2i, j).
    const Vec2& p = g.points[sz(r.source_node)];
    EXPECT_NEAR((r.target_position - Vec2(2 * p.x(), p.y())).norm(), 0.0, 1e-12);
    ++corners;
  }
  EXPECT_EQ(corners, 4);
  // Chord-length placement: every boundary node goes to (2x, y).
  for (std::size_t i = 0; i < c.boundary_nodes.size(); ++i) {
    const Vec2& p = g.points[sz(c.boundary_nodes[i])];
    EXPECT_NEAR((c.boundary_targets[i] - Vec2(2 * p.x(), p.y())).norm(), 0.0, 1e-12);
  }
}

TEST(Correspondence, ReflexTargetCornerGetsANodeWithTwoElements) {
  // Grid square -> L shape: 4 source corners on 4 of the 5 convex corners; the reflex corner and
  // the last convex corner take the nearest suitable nodes.
  PolyMesh2 g = make_grid(6, 6);
  const Loop2 L{{0, 0}, {1, 0}, {1, 0.5}, {0.5, 0.5}, {0.5, 1}, {0, 1}};
  const Correspondence c = match(g, {L});
  int reflex = 0, source_corners = 0;
  std::set<Index> used;
  for (const CornerReport& r : c.corners) {
    EXPECT_TRUE(used.insert(r.source_node).second) << "node used twice";
    if (r.how == CornerMatch::source_corner) ++source_corners;
    if (r.target_angle_deg > 180.0) {
      ++reflex;
      EXPECT_GE(r.source_elements, 2);
      EXPECT_EQ(r.how, CornerMatch::nearest_suitable);
      EXPECT_NEAR(r.target_angle_deg, 270.0, 1e-9);
    }
  }
  EXPECT_EQ(reflex, 1);
  EXPECT_EQ(source_corners, 4);
  EXPECT_EQ(c.corners.size(), 6u);
  // Every target corner is a node position; all targets lie on the outline, in order.
  for (const Vec2& corner : L) {
    bool hit = false;
    for (const Vec2& t : c.boundary_targets) hit = hit || (t - corner).norm() < 1e-12;
    EXPECT_TRUE(hit);
  }
  for (const Vec2& t : c.boundary_targets) EXPECT_LE(test::distance_to_loop(t, L), 1e-12);
  EXPECT_GT(loop_signed_area(c.boundary_targets), 0.0);
  // And the face can be projected without inversion.
  const ProjectionResult p = project_face(g, c.boundary_nodes, c.boundary_targets, ProjectionMethod::paper);
  EXPECT_EQ(p.report.inverted_after, 0);
}

TEST(Correspondence, DiskToSquareUsesTheDiagonalNodesAndKeepsOrientation) {
  PolyMesh2 d = make_ogrid_disk();
  const Correspondence c = match(d, {test::square_loop(1.0)});
  ASSERT_EQ(c.corners.size(), 4u);
  for (const CornerReport& r : c.corners) {
    EXPECT_EQ(r.how, CornerMatch::nearest_suitable);
    EXPECT_EQ(r.source_elements, 2);
    const Vec2& p = d.points[sz(r.source_node)];
    // The node nearest to the corner's direction.
    EXPECT_NEAR(p.normalized().dot(r.target_position.normalized()), 1.0, 1e-9);
  }
  EXPECT_GT(loop_signed_area(c.boundary_targets), 0.0);
  // The targets advance monotonically around the square (no fold-back).
  const std::size_t n = c.boundary_targets.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double a0 = std::atan2(c.boundary_targets[i].y(), c.boundary_targets[i].x());
    const double a1 = std::atan2(c.boundary_targets[(i + 1) % n].y(), c.boundary_targets[(i + 1) % n].x());
    double step = a1 - a0;
    if (step < -3.14159265358979) step += 2 * 3.14159265358979;
    EXPECT_GT(step, 0.0);
  }
}

TEST(Correspondence, ASingleElementCornerWithoutATargetCornerIsAnError) {
  // A grid's corner nodes have one element: on a circle they would get a 180° angle.
  PolyMesh2 g = make_grid(4, 4, Vec2(-1, -1), Vec2(1, 1));
  try {
    (void)match(g, {test::circle_loop(64, 1.4)});
    FAIL();
  } catch (const NoValidResultError& e) {
    EXPECT_GE(e.element(), 0);
    EXPECT_NE(std::string(e.what()).find("single element"), std::string::npos) << e.what();
  }
  // A triangle has one corner too few.
  PolyMesh2 g2 = make_grid(4, 4);
  EXPECT_THROW((void)match(g2, {{{0, 0}, {1, 0}, {0.5, 1}}}), NoValidResultError);
}

TEST(Correspondence, TooManyTargetCornersForTheNodesIsAnError) {
  PolyMesh2 g = make_grid(1, 1, Vec2(-0.5, -0.5), Vec2(0.5, 0.5));  // 4 boundary nodes
  try {
    (void)match(g, {test::star_loop(1.0, 0.5)});
    FAIL();
  } catch (const NoValidResultError& e) {
    EXPECT_NE(std::string(e.what()).find("refine the source"), std::string::npos) << e.what();
  }
}

/// A 9×3 grid with two cells removed: two square holes.
PolyMesh2 two_holes() {
  PolyMesh2 g = make_grid(9, 3, Vec2(0, 0), Vec2(9, 3));
  PolyMesh2 out = g;
  out.faces.clear();
  for (Index f = 0; f < g.n_faces(); ++f)
    if (f != 1 * 9 + 2 && f != 1 * 9 + 6) out.faces.push_back(g.faces[sz(f)]);
  return out;
}

TEST(Correspondence, HolesMatchByCentroidOrByOrder) {
  const Loop2 outer{{0, 0}, {9, 0}, {9, 3}, {0, 3}};
  const Loop2 right{{6.2, 1.2}, {6.8, 1.2}, {6.8, 1.8}, {6.2, 1.8}};  // near the hole at x in [6, 7]
  const Loop2 left{{2.2, 1.2}, {2.8, 1.2}, {2.8, 1.8}, {2.2, 1.8}};   // near the hole at x in [2, 3]
  PolyMesh2 m = two_holes();
  validate_mesh(m);
  const MeshTopology topo = build_topology(m);
  ASSERT_EQ(topo.boundary_loops.size(), 3u);
  auto mean_offset = [&](const Correspondence& c) {
    double worst = 0.0;
    for (const auto& l : c.loops) {
      if (l.source_loop == 0) continue;
      for (std::size_t i = 0; i < l.nodes.size(); ++i)
        worst = std::max(worst, (l.targets[i] - m.points[sz(l.nodes[i])]).norm());
    }
    return worst;
  };
  // Listed right first: by centroid each hole still finds its neighbour (moves < 1) ...
  const Correspondence byc = match_boundaries(m, topo, {outer, right, left}, HoleMatching::centroid);
  EXPECT_LT(mean_offset(byc), 1.0);
  // ... by order the first source hole (whichever build_topology lists first) is paired with
  // the first listed target hole; listing them both ways, one of the two crosses over (> 3).
  const Correspondence o1 = match_boundaries(m, topo, {outer, right, left}, HoleMatching::order);
  const Correspondence o2 = match_boundaries(m, topo, {outer, left, right}, HoleMatching::order);
  EXPECT_GT(std::max(mean_offset(o1), mean_offset(o2)), 3.0);
  EXPECT_LT(std::min(mean_offset(o1), mean_offset(o2)), 1.0);
  // Loop counts must agree.
  EXPECT_THROW((void)match_boundaries(m, topo, {outer, left}, HoleMatching::centroid), InvalidInputError);
}

TEST(Correspondence, TargetMeshWithDifferentNodeCountsIsRejected) {
  PolyMesh2 a = make_grid(4, 4);
  PolyMesh2 b = make_grid(5, 4);
  validate_mesh(a);
  validate_mesh(b);
  EXPECT_THROW((void)match_boundaries_to_mesh(a, build_topology(a), b), InvalidInputError);
  // A target mesh with other elements but the same boundary count is aligned by its shape.
  PolyMesh2 c = make_grid(2, 8);  // 20 boundary nodes, like the 4×4 grid... 2·(2+8) = 20 vs 16
  validate_mesh(c);
  EXPECT_THROW((void)match_boundaries_to_mesh(a, build_topology(a), c), InvalidInputError);
  PolyMesh2 d = make_grid(2, 6, Vec2(0, 0), Vec2(1, 3));  // 2·(2+6) = 16 boundary nodes
  validate_mesh(d);
  const Correspondence k = match_boundaries_to_mesh(a, build_topology(a), d);
  ASSERT_EQ(k.boundary_targets.size(), 16u);
  for (const Vec2& t : k.boundary_targets)
    EXPECT_LE(test::distance_to_loop(t, {{0, 0}, {1, 0}, {1, 3}, {0, 3}}), 1e-12);
  EXPECT_GT(loop_signed_area(k.boundary_targets), 0.0);
}

TEST(Projection, BoundaryThatForcesAnInvertedElementIsNamed) {
  // One quad, all four nodes on the boundary; the target makes corner 2 reflex.
  PolyMesh2 q = make_grid(1, 1);
  validate_mesh(q);
  const std::vector<Index> b{0, 1, 3, 2};
  const std::vector<Vec2> t{{0, 0}, {1, 0}, {0, 1}, {0.2, 0.2}};
  try {
    (void)project_face(q, b, t, ProjectionMethod::paper);
    FAIL();
  } catch (const NoValidResultError& e) {
    EXPECT_EQ(e.element(), 0);
    EXPECT_NE(std::string(e.what()).find("quad 0"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("projection"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rigidsweep
