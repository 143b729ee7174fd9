// End-to-end sweeps: the cases of issue 3 with properties that can fail.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <rigidsweep/sweep/sweeper.hpp>

#include "sweep_test_util.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using test::circle_loop;
using test::hex_figures;
using test::square_loop;
using test::star_loop;

using util::sz;

SweepSpec extrude_spec(PolyMesh2 source, std::vector<Loop2> target, double length, Index layers,
                       double twist = 0.0) {
  SweepSpec s;
  s.source.mesh = std::move(source);
  s.target.loops = std::move(target);
  s.path.type = PathType::extrude;
  s.path.length = length;
  s.path.layers = layers;
  s.path.twist_deg = twist;
  return s;
}

/// The properties every sweep must have (issue 3, "What must hold").
void check_common(const SweepSpec& spec, const SweepResult& r) {
  const PolyMesh2& src = r.source;
  const Index n = src.n_vertices();
  const Index L = static_cast<Index>(r.mesh.n_hexes() / std::max<Index>(1, src.n_faces()));
  EXPECT_EQ(L, spec.path.layers);
  EXPECT_EQ(r.mesh.n_hexes(), src.n_faces() * spec.path.layers);
  EXPECT_EQ(r.mesh.n_nodes(), n * (spec.path.layers + 1));
  // The start face is the source, bit for bit.
  for (Index j = 0; j < n; ++j) {
    const Vec3& p = r.mesh.nodes[sz(j)];
    ASSERT_EQ(p.x(), src.points[sz(j)].x()) << "node " << j;
    ASSERT_EQ(p.y(), src.points[sz(j)].y()) << "node " << j;
    ASSERT_EQ(p.z(), 0.0) << "node " << j;
  }
  // The end face's boundary lies on the target outline (un-twisted, extrusion along z).
  double size = 0.0;
  for (const Loop2& l : spec.target.loops) size = std::max(size, bbox_diagonal(l));
  const double a = -spec.path.twist_deg * std::numbers::pi / 180.0;
  double worst = 0.0;
  for (Index b : r.correspondence.boundary_nodes) {
    const Vec3& p = r.mesh.nodes[sz(L * n + b)];
    EXPECT_NEAR(p.z(), spec.path.length, 1e-12);
    const Vec2 q(std::cos(a) * p.x() - std::sin(a) * p.y(), std::sin(a) * p.x() + std::cos(a) * p.y());
    double d = std::numeric_limits<double>::infinity();
    for (const Loop2& l : spec.target.loops) d = std::min(d, test::distance_to_loop(q, l));
    worst = std::max(worst, d);
  }
  EXPECT_LE(worst, 1e-9 * size);
  // No inverted hex, by an independent computation; and the library's check agrees.
  const auto f = hex_figures(r.mesh);
  EXPECT_EQ(f.inverted, 0);
  EXPECT_GT(f.min_sj, 0.0);
  EXPECT_TRUE(r.hexes.done);
  EXPECT_EQ(r.hexes.n_inverted, 0);
  EXPECT_NEAR(r.hexes.min_scaled_jacobian, f.min_sj, 1e-12);
  // Groups.
  ASSERT_EQ(r.mesh.surfaces.size(), 3u);
  EXPECT_EQ(r.mesh.surfaces[0].name, "source");
  EXPECT_EQ(r.mesh.surfaces[0].quads.size(), sz(src.n_faces()));
  EXPECT_EQ(r.mesh.surfaces[1].name, "target");
  EXPECT_EQ(r.mesh.surfaces[1].quads.size(), sz(src.n_faces()));
  EXPECT_EQ(r.mesh.surfaces[2].name, "side");
  EXPECT_EQ(r.mesh.surfaces[2].quads.size(), r.correspondence.boundary_nodes.size() * sz(L));
  ASSERT_EQ(r.mesh.layer.size(), sz(r.mesh.n_hexes()));
  for (std::size_t h = 0; h < r.mesh.layer.size(); ++h)
    ASSERT_EQ(r.mesh.layer[h], static_cast<Index>(h) / src.n_faces());
}

PolyMesh2 disk(Index n_core = 8, Index n_radial = 6, double r = 1.0) {
  OGridOptions o;
  o.n_core = n_core;
  o.n_radial = n_radial;
  o.radius = r;
  return make_ogrid_disk(o);
}

TEST(SweepCases, UnitCubeFromGridHasMinScaledJacobianOne) {
  SweepSpec s = extrude_spec(make_grid(10, 10), {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}}, 1.0, 10);
  const SweepResult r = sweep(s);
  check_common(s, r);
  EXPECT_EQ(r.mesh.n_hexes(), 1000);
  const auto f = hex_figures(r.mesh);
  EXPECT_NEAR(f.min_sj, 1.0, 1e-12);
  // Every node sits on the 11×11×11 lattice.
  for (const Vec3& p : r.mesh.nodes)
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(p[c] * 10.0, std::round(p[c] * 10.0), 1e-9);
  EXPECT_EQ(r.layers_method, LayersMethod::linear);
}

TEST(SweepCases, SquareFrustumHasTheAnalyticMinScaledJacobian) {
  // A frustum from side 1 to side 0.5: the steepest edge runs from the corner (0.5, 0.5, 0) to
  // (0.25, 0.25, h); its scaled Jacobian is h / sqrt(h² + 1/8), which is 2√2/3 at h = 1.
  SweepSpec s =
      extrude_spec(make_grid(10, 10, Vec2(-0.5, -0.5), Vec2(0.5, 0.5)), {square_loop(0.25)}, 1.0, 8);
  const SweepResult r = sweep(s);
  check_common(s, r);
  const auto f = hex_figures(r.mesh);
  EXPECT_NEAR(f.min_sj, 2.0 * std::numbers::sqrt2 / 3.0, 1e-9);
  EXPECT_NEAR(hex_quality_report(r.mesh).scaled_jacobian.min, 2.0 * std::numbers::sqrt2 / 3.0, 1e-9);
  // A taller frustum is better, a flatter one worse: the figure depends on the height.
  SweepSpec s2 = s;
  s2.path.length = 0.5;
  EXPECT_NEAR(hex_figures(sweep(s2).mesh).min_sj, 0.5 / std::sqrt(0.25 + 0.125), 1e-9);
}

TEST(SweepCases, ExactAffineTargetIsReproduced) {
  Eigen::Matrix2d A;
  A << 1.3, 0.4, -0.2, 0.8;
  const Vec2 b(0.7, -0.3);
  const PolyMesh2 grid = make_grid(6, 9, Vec2(-1, -1), Vec2(1, 2));
  Loop2 target;
  for (const Vec2& p : Loop2{{-1, -1}, {1, -1}, {1, 2}, {-1, 2}}) target.push_back(A * p + b);
  for (ProjectionMethod m : {ProjectionMethod::paper, ProjectionMethod::arap, ProjectionMethod::affine}) {
    SweepSpec s = extrude_spec(grid, {target}, 2.0, 4);
    s.projection = m;
    Sweeper sw(s);
    const ProjectionResult& p = sw.projection();
    double err = 0.0;
    for (Index v = 0; v < grid.n_vertices(); ++v)
      err = std::max(err, (p.positions[sz(v)] - (A * grid.points[sz(v)] + b)).norm());
    EXPECT_LE(err, 1e-10) << to_string(m);
    EXPECT_EQ(p.report.inverted_before, 0);
    const SweepResult r = sw.run();
    check_common(s, r);
  }
  // A target *mesh* that is the affine image of an O-grid disk gives the boundary directly.
  const PolyMesh2 d = disk();
  PolyMesh2 image = d;
  for (Vec2& p : image.points) p = A * p + b;
  // The projection reproduces it; the shape stage (on by default) then raises the O-grid's worst
  // elements, so it is switched off for the exactness and checked for "never worse" after.
  SweepSpec s;
  s.source.mesh = d;
  s.target.mesh = image;
  s.path.length = 1.0;
  s.path.layers = 3;
  s.shape.optimize = false;
  Sweeper sw(s);
  double err = 0.0;
  for (Index v = 0; v < d.n_vertices(); ++v)
    err = std::max(err, (sw.projection().positions[sz(v)] - image.points[sz(v)]).norm());
  EXPECT_LE(err, 1e-10);
  s.shape.optimize = true;
  Sweeper optimised(s);
  const ProjectionResult& po = optimised.projection();
  ASSERT_TRUE(po.report.shape_ran);
  EXPECT_GE(po.report.shape.min_sj_after, sw.projection().report.min_quality);
  for (std::size_t i = 0; i < po.boundary_positions.size(); ++i)
    EXPECT_EQ(po.boundary_positions[i], sw.projection().boundary_positions[i])
        << "a target mesh's nodes stay";
}

TEST(SweepCases, CircleToSquare) {
  SweepSpec s = extrude_spec(disk(), {square_loop(1.0)}, 2.0, 8);
  const SweepResult r = sweep(s);
  check_common(s, r);
  // Each square corner took a disk node on the diagonal.
  int corners = 0;
  for (const CornerReport& c : r.correspondence.corners) {
    if (c.how != CornerMatch::nearest_suitable) continue;
    ++corners;
    const Vec2& p = r.source.points[sz(c.source_node)];
    EXPECT_NEAR(std::abs(p.x()), std::abs(p.y()), 1e-9);
  }
  EXPECT_EQ(corners, 4);
  EXPECT_GT(r.hexes.min_scaled_jacobian, 0.5);
}

TEST(SweepCases, PlainAffineProjectionInvertsOnCircleToSquare) {
  // The comparison stays honest: the Roca–Sarrate affine map alone folds this face.
  SweepSpec s = extrude_spec(disk(), {square_loop(1.0)}, 2.0, 4);
  Sweeper sw(s);
  const Correspondence& c = sw.correspondence();
  const ProjectionResult raw = project_face(sw.source(), c.boundary_nodes, c.boundary_targets,
                                            ProjectionMethod::affine, {}, {}, false);
  EXPECT_GT(raw.report.inverted_before, 0);
  EXPECT_EQ(static_cast<Index>(inverted_elements(sw.source(), raw.positions).size()),
            raw.report.inverted_before);
  // The sweep with it still delivers a valid mesh, through untangling.
  s.projection = ProjectionMethod::affine;
  const SweepResult r = sweep(s);
  EXPECT_GT(r.projection.inverted_before, 0);
  EXPECT_TRUE(r.projection.untangled);
  EXPECT_EQ(r.projection.inverted_after, 0);
  check_common(s, r);
  // The paper's method needs no untangling here.
  SweepSpec p = s;
  p.projection = ProjectionMethod::paper;
  EXPECT_EQ(sweep(p).projection.inverted_before, 0);
}

TEST(SweepCases, RingToSquareWithOffsetShrunkHole) {
  const PolyMesh2 ring = make_annulus(48, 6, 0.4, 1.0);
  // Hole shrunk to 60 % and moved off-centre; given clockwise here (either way is accepted).
  Loop2 hole = circle_loop(40, 0.24, Vec2(0.3, 0.2));
  std::reverse(hole.begin(), hole.end());
  SweepSpec s = extrude_spec(ring, {square_loop(1.0), hole}, 2.0, 6);
  const SweepResult r = sweep(s);
  check_common(s, r);
  ASSERT_EQ(r.correspondence.loops.size(), 2u);
  for (std::size_t i = 0; i < r.correspondence.loops[1].nodes.size(); ++i) {
    const Vec2& t = r.correspondence.loops[1].targets[i];
    EXPECT_NEAR((t - Vec2(0.3, 0.2)).norm(), 0.24, 1e-3);  // on the polygonal hole
  }
}

TEST(SweepCases, DeepStarFromDisk) {
  SweepSpec s = extrude_spec(disk(10, 6), {star_loop(1.0, 0.5)}, 2.0, 6);
  const SweepResult r = sweep(s);
  check_common(s, r);
  // Ten target corners, each on its own source node; the reflex ones on nodes with >= 2 elements.
  int matched = 0;
  for (const CornerReport& c : r.correspondence.corners) {
    if (c.target_vertex < 0) continue;
    ++matched;
    if (c.target_angle_deg > 180.0) {
      EXPECT_GE(c.source_elements, 2);
    }
  }
  EXPECT_EQ(matched, 10);
}

TEST(SweepCases, TwistedCircleToSquare180) {
  SweepSpec s = extrude_spec(disk(), {square_loop(1.0)}, 3.0, 12, 180.0);
  const SweepResult r = sweep(s);
  check_common(s, r);
  // The linear blend runs in the section's turning frame (as the linking sides do), so the twist
  // folds no layer; the two-sided affine blend does not either, and auto keeps the better hexes.
  SweepSpec lin = s;
  lin.layers_method = LayersMethod::linear;
  Sweeper sw(lin);
  const LayerStack& ls = sw.layers();
  Index folded = 0;
  for (const LayerReport& l : ls.reports) folded += l.stage.inverted_before;
  EXPECT_EQ(folded, 0);
  SweepSpec aff = s;
  aff.layers_method = LayersMethod::affine_blend;
  const SweepResult ra = sweep(aff), rl = sw.run();
  check_common(lin, rl);
  EXPECT_GE(r.hexes.min_scaled_jacobian,
            std::min(ra.hexes.min_scaled_jacobian, rl.hexes.min_scaled_jacobian));
  EXPECT_NEAR(r.hexes.min_scaled_jacobian,
              std::max(ra.hexes.min_scaled_jacobian, rl.hexes.min_scaled_jacobian), 1e-9);
}

TEST(SweepCases, LayerMethodsAllGiveValidTwistedSweeps) {
  for (LayersMethod m : {LayersMethod::affine_blend, LayersMethod::deform}) {
    SweepSpec s = extrude_spec(disk(6, 4), {square_loop(1.0)}, 3.0, 8, 90.0);
    s.layers_method = m;
    const SweepResult r = sweep(s);
    check_common(s, r);
    EXPECT_EQ(r.layers_method, m);
  }
}

TEST(SweepCases, LayerWeightsSetTheLayerHeights) {
  SweepSpec s = extrude_spec(make_grid(3, 3), {{{0, 0}, {1, 0}, {1, 1}, {0, 1}}}, 4.0, 3);
  s.path.layer_weights = {1.0, 1.0, 2.0};
  const SweepResult r = sweep(s);
  const Index n = r.source.n_vertices();
  EXPECT_DOUBLE_EQ(r.mesh.nodes[sz(1 * n)].z(), 1.0);
  EXPECT_DOUBLE_EQ(r.mesh.nodes[sz(2 * n)].z(), 2.0);
  EXPECT_DOUBLE_EQ(r.mesh.nodes[sz(3 * n)].z(), 4.0);
}

TEST(SweepCases, RevolveTurnsTheSectionRightHanded) {
  // A square section at x in [1, 2] turned 90° about the y axis: (x, y, 0) -> (0, y, -x).
  SweepSpec s;
  s.source.mesh = make_grid(4, 4, Vec2(1.0, -0.5), Vec2(2.0, 0.5));
  s.target.loops = {{{1, -0.5}, {2, -0.5}, {2, 0.5}, {1, 0.5}}};
  s.path.type = PathType::revolve;
  s.path.axis_point = Vec3::Zero();
  s.path.axis_direction = Vec3::UnitY();
  s.path.angle_deg = 90.0;
  s.path.layers = 9;
  const SweepResult r = sweep(s);
  const Index n = r.source.n_vertices();
  for (Index j = 0; j < n; ++j) {
    const Vec2& p = r.source.points[sz(j)];
    const Vec3& q = r.mesh.nodes[sz(9 * n + j)];
    EXPECT_NEAR(q.x(), 0.0, 1e-12);
    EXPECT_NEAR(q.y(), p.y(), 1e-12);
    EXPECT_NEAR(q.z(), -p.x(), 1e-12);
  }
  const auto f = hex_figures(r.mesh);
  EXPECT_EQ(f.inverted, 0);
  EXPECT_GT(f.min_sj, 0.9);
  // A negative angle turns the other way; orientation is fixed so nothing inverts either.
  s.path.angle_deg = -90.0;
  const SweepResult r2 = sweep(s);
  EXPECT_EQ(hex_figures(r2.mesh).inverted, 0);
  EXPECT_NEAR(r2.mesh.nodes[sz(9 * n)].z(), r.source.points[0].x(), 1e-12);
}

TEST(SweepCases, RevolveAxisThroughTheSectionIsRejected) {
  SweepSpec s;
  s.source.mesh = make_grid(4, 4, Vec2(-0.5, -0.5), Vec2(0.5, 0.5));
  s.target.loops = {square_loop(0.5)};
  s.path.type = PathType::revolve;
  s.path.axis_direction = Vec3::UnitY();
  s.path.angle_deg = 90.0;
  Sweeper sw(s);
  try {
    sw.source();
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("passes through the section"), std::string::npos) << e.what();
  }
}

TEST(SweepCases, GuideSweepKeepsRotationMinimisingFrames) {
  // A planar guide (x-z plane): an RMF never turns about the tangent, so v stays +y.
  SweepSpec s;
  s.source.mesh = make_grid(4, 4, Vec2(-0.2, -0.2), Vec2(0.2, 0.2));
  s.target.loops = {square_loop(0.2)};
  s.path.type = PathType::guide;
  for (int i = 0; i <= 12; ++i) {
    const double a = 0.5 * std::numbers::pi * i / 12;
    s.path.guide.push_back(Vec3(2.0 - 2.0 * std::cos(a), 0.0, 2.0 * std::sin(a)));
  }
  s.path.layers = 24;
  const auto t = layer_parameters(s.path);
  const auto frames = path_frames(s.path, t);
  for (const SectionFrame& f : frames) {
    EXPECT_NEAR(f.v.dot(Vec3::UnitY()), 1.0, 1e-9);
    EXPECT_NEAR(f.u.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.u.dot(f.v), 0.0, 1e-12);
  }
  const SweepResult r = sweep(s);
  const auto fig = hex_figures(r.mesh);
  EXPECT_EQ(fig.inverted, 0);
  // The end face sits at the guide's end, normal to its last segment.
  const Index n = r.source.n_vertices();
  Vec3 c = Vec3::Zero();
  for (Index j = 0; j < n; ++j) c += r.mesh.nodes[sz(24 * n + j)] / n;
  EXPECT_NEAR((c - s.path.guide.back()).norm(), 0.0, 1e-9);
  // A twisting 3-D guide: frames stay orthonormal and the start frame is the identity.
  PathSpec helix;
  helix.type = PathType::guide;
  for (int i = 0; i <= 40; ++i) {
    const double a = 0.1 * i;
    helix.guide.push_back(Vec3(std::cos(a) - 1.0, std::sin(a), 0.5 * a));
  }
  helix.layers = 10;
  const auto hf = path_frames(helix, layer_parameters(helix));
  for (const SectionFrame& f : hf) {
    EXPECT_NEAR(f.u.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.v.norm(), 1.0, 1e-12);
    EXPECT_NEAR(f.u.dot(f.v), 0.0, 1e-12);
  }
}

TEST(SweepCases, InvalidHexesAreRefusedNotWritten) {
  // A guide that turns 90° at a point, with a section wider than the bend: every layer is valid
  // in its plane, but on the inner side of the bend consecutive layers cross. The sweep must
  // refuse, naming a hex.
  SweepSpec s;
  s.source.mesh = make_grid(4, 4, Vec2(-1.5, -1.5), Vec2(1.5, 1.5));
  s.target.loops = {square_loop(1.5)};
  s.path.type = PathType::guide;
  s.path.guide = {Vec3(0, 0, 0), Vec3(0, 0, 1), Vec3(1, 0, 1)};
  s.path.layers = 8;
  try {
    (void)sweep(s);
    FAIL() << "expected NoValidResultError";
  } catch (const NoValidResultError& e) {
    EXPECT_GE(e.element(), 0) << e.what();
    EXPECT_NE(std::string(e.what()).find("inverted"), std::string::npos) << e.what();
  }
  // The same guide with a small section is fine.
  s.source.mesh = make_grid(4, 4, Vec2(-0.1, -0.1), Vec2(0.1, 0.1));
  s.target.loops = {square_loop(0.1)};
  EXPECT_EQ(hex_figures(sweep(s).mesh).inverted, 0);
}

}  // namespace
}  // namespace rigidsweep
