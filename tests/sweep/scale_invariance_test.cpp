// Scale invariance of the sweep (issue 5, part 4): the circle-to-square extrusion with the source
// face, the target outline and the path mapped by S(p) = s·p + t (t in the section plane, the
// extrusion length times s) gives the unit hex mesh mapped by S, compared in the relative frame
// (S^-1 of the nodes against the unit nodes, in units of the section's size). docs/RELIABILITY.md
// explains the tolerances.
#include <gtest/gtest.h>

#include <limits>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/sweep/sweeper.hpp>

#include "sweep_test_util.hpp"

namespace rigidsweep {
namespace {

struct Similarity {
  double s = 1.0;
  Vec2 t = Vec2::Zero();
};

SweepSpec circle_to_square(const Similarity& S) {
  OGridOptions o;
  o.n_core = 6;
  o.n_radial = 4;
  PolyMesh2 disk = make_ogrid_disk(o);
  for (Vec2& p : disk.points) p = S.s * p + S.t;
  Loop2 square = test::square_loop(1.0);
  for (Vec2& p : square) p = S.s * p + S.t;
  SweepSpec spec;
  spec.source.mesh = std::move(disk);
  spec.target.loops = {square};
  spec.path.type = PathType::extrude;
  spec.path.length = 2.0 * S.s;
  spec.path.layers = 4;  // no twist: it turns about the origin, which S moves
  return spec;
}

/// max over nodes of |S^-1(node) - unit node| / 2 (the section's diameter).
double relative_difference(const HexMesh& unit, const HexMesh& mapped, const Similarity& S) {
  EXPECT_EQ(unit.n_nodes(), mapped.n_nodes());
  EXPECT_EQ(unit.n_hexes(), mapped.n_hexes());
  double worst = 0.0;
  for (std::size_t i = 0; i < unit.nodes.size() && i < mapped.nodes.size(); ++i) {
    const Vec3& q = mapped.nodes[i];
    const Vec3 back((q.x() - S.t.x()) / S.s, (q.y() - S.t.y()) / S.s, q.z() / S.s);
    worst = std::max(worst, (back - unit.nodes[i]).norm() / 2.0);
  }
  return worst;
}

double representation_error(const Similarity& S) {
  return std::numeric_limits<double>::epsilon() * (1.0 + S.t.norm() / (S.s * 2.0));
}

TEST(SweepScaleInvariance, TinyAndFarSectionsGiveTheMappedHexMesh) {
  // The projection's invariance, node for node: the shape stage is a local search whose path may
  // turn on the last bits of the coordinates, so it has a test of its own below.
  auto circle_to_square_raw = [](const Similarity& S) {
    SweepSpec spec = circle_to_square(S);
    spec.shape.optimize = false;
    return spec;
  };
  const SweepResult unit = sweep(circle_to_square_raw({}));
  ASSERT_EQ(unit.hexes.n_inverted, 0);
  for (const Similarity& S : {Similarity{1e-6, Vec2::Zero()}, Similarity{1.0, Vec2(1e6, 1e6)},
                              Similarity{1e-6, Vec2(1e6, 1e6)}, Similarity{1e6, Vec2(-3e6, 2e6)}}) {
    const SweepResult r = sweep(circle_to_square_raw(S));
    EXPECT_EQ(r.hexes.n_inverted, 0) << "s " << S.s << " t " << S.t.transpose();
    // Same correspondence: the corners took the same source nodes.
    ASSERT_EQ(r.correspondence.corners.size(), unit.correspondence.corners.size());
    for (std::size_t k = 0; k < r.correspondence.corners.size(); ++k)
      EXPECT_EQ(r.correspondence.corners[k].source_node, unit.correspondence.corners[k].source_node);
    // Quality is a scale-free figure: equal up to round-off.
    EXPECT_NEAR(r.hexes.min_scaled_jacobian, unit.hexes.min_scaled_jacobian,
                1e-6 + 1e4 * representation_error(S));
    // 1e4: the amplification of the input's round-off by the projection's solves (as for the
    // deformer, tests/deform/scale_invariance_test.cpp).
    EXPECT_LE(relative_difference(unit.mesh, r.mesh, S), 1e4 * representation_error(S))
        << "s " << S.s << " t " << S.t.transpose();
  }
}

TEST(SweepScaleInvariance, ShapeStageGivesTheSameQualityOnTinyAndFarSections) {
  const SweepResult unit = sweep(circle_to_square({}));
  ASSERT_TRUE(unit.projection.shape_ran);
  for (const Similarity& S : {Similarity{1e-6, Vec2::Zero()}, Similarity{1e6, Vec2(-3e6, 2e6)}}) {
    const SweepResult r = sweep(circle_to_square(S));
    EXPECT_EQ(r.hexes.n_inverted, 0);
    EXPECT_NEAR(r.projection.shape.min_sj_after, unit.projection.shape.min_sj_after, 1e-3)
        << "s " << S.s << " t " << S.t.transpose();
    EXPECT_NEAR(r.hexes.min_scaled_jacobian, unit.hexes.min_scaled_jacobian, 1e-3);
    EXPECT_LT(relative_difference(unit.mesh, r.mesh, S), 0.25)
        << "the same mesh, give or take a local search";
  }
}

}  // namespace
}  // namespace rigidsweep
