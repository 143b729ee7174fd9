// Interior layers keep the end layers' quality (issue 15, part 4): the per-layer figures of
// SweepResult::hexes against an independent computation (the test's own Verdict scaled Jacobian,
// each hex's layer from its index, not from HexMesh::layer), and the rule
// min SJ(interior layers) >= min(SJ(layer 0), SJ(layer L-1)) - 0.02 on Gmsh-made and O-grid cases.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <string>

#include "sweep_test_util.hpp"
#include "util/index.hpp"

#ifdef RIGIDSWEEP_HAVE_GMSH
#include <rigidsweep/sweep/outline_mesher.hpp>
#endif

namespace rigidsweep {
namespace {

using test::circle_loop;
using test::square_loop;
using util::sz;

constexpr double tolerance = 0.02;

struct Figures {
  std::vector<double> min, mean;
};

/// Per hex layer, from the mesh alone: hex h is in layer h / (source quads).
Figures independent_figures(const SweepResult& r) {
  const std::size_t m = sz(r.source.n_faces());
  const std::size_t L = r.mesh.hexes.size() / m;
  Figures f;
  f.min.assign(L, 2.0);
  f.mean.assign(L, 0.0);
  for (std::size_t h = 0; h < r.mesh.hexes.size(); ++h) {
    std::array<Vec3, 8> p;
    for (std::size_t k = 0; k < 8; ++k) p[k] = r.mesh.nodes[sz(r.mesh.hexes[h][k])];
    const double s = test::hex_sj(p);
    f.min[h / m] = std::min(f.min[h / m], s);
    f.mean[h / m] += s / static_cast<double>(m);
  }
  return f;
}

/// Minimum planar scaled Jacobian of a face at positions x, from the corner cross products.
double planar_min(const PolyMesh2& mesh, const std::vector<Vec2>& x) {
  double q = 2.0;
  for (const Face& f : mesh.faces)
    for (std::size_t i = 0; i < 4; ++i) {
      const Vec2 o = x[sz(f[i])];
      const Vec2 a = x[sz(f[(i + 1) % 4])] - o, b = x[sz(f[(i + 3) % 4])] - o;
      q = std::min(q, (a.x() * b.y() - a.y() * b.x()) / (a.norm() * b.norm()));
    }
  return q;
}

/// Runs the sweep and checks the report's per-layer figures and the rule's verdict against the
/// independent ones. \returns the independent figures.
Figures check_figures(const SweepSpec& spec, const SweepOptions& options = {}) {
  Sweeper sw(spec, options);
  const SweepResult r = sw.run();
  const Figures f = independent_figures(r);
  const HexCheck& c = r.hexes;
  EXPECT_EQ(c.per_layer_min_sj.size(), f.min.size());
  EXPECT_EQ(c.per_layer_mean_sj.size(), f.mean.size());
  for (std::size_t k = 0; k < std::min(f.min.size(), c.per_layer_min_sj.size()); ++k) {
    EXPECT_NEAR(c.per_layer_min_sj[k], f.min[k], 1e-12) << "layer " << k;
    EXPECT_NEAR(c.per_layer_mean_sj[k], f.mean[k], 1e-9) << "layer " << k;
  }
  // The overall minimum is the minimum of the layers' minima.
  EXPECT_NEAR(c.min_scaled_jacobian, *std::min_element(f.min.begin(), f.min.end()), 1e-12);
  // The end faces' planar quality.
  EXPECT_NEAR(c.source_face_min_planar_sj, planar_min(r.source, r.source.points), 1e-12);
  EXPECT_NEAR(c.end_face_min_planar_sj, planar_min(r.source, sw.layers().positions.back()), 1e-12);
  // The rule, and the verdict the report gives on it.
  const std::size_t L = f.min.size();
  double interior = 2.0;
  Index worst = -1;
  for (std::size_t k = 1; k + 1 < L; ++k)
    if (f.min[k] < interior) {
      interior = f.min[k];
      worst = static_cast<Index>(k);
    }
  const bool ok = L < 3 || interior >= std::min(f.min.front(), f.min.back()) - tolerance;
  EXPECT_EQ(c.interior_layers_ok, ok);
  EXPECT_EQ(c.worst_interior_layer, worst);
  const std::string note = "interior hex layer " + std::to_string(worst) + " of 0..";
  const bool noted = std::any_of(r.notes.begin(), r.notes.end(),
                                 [&](const std::string& n) { return n.find(note) != std::string::npos; });
  EXPECT_EQ(noted, !ok) << "a note names the layer exactly when the rule does not hold";
  return f;
}

void expect_rule(const Figures& f) {
  const double ends = std::min(f.min.front(), f.min.back());
  for (std::size_t k = 1; k + 1 < f.min.size(); ++k)
    EXPECT_GE(f.min[k], ends - tolerance)
        << "interior layer " << k << " of " << f.min.size() << " is worse than the end layers ("
        << f.min.front() << ", " << f.min.back() << ")";
}

PolyMesh2 ogrid_disk() {
  OGridOptions o;
  o.n_core = 8;
  o.n_radial = 6;
  return make_ogrid_disk(o);
}

SweepSpec extrude(double length, Index layers, double twist = 0.0) {
  SweepSpec s;
  s.path.type = PathType::extrude;
  s.path.length = length;
  s.path.layers = layers;
  s.path.twist_deg = twist;
  return s;
}

TEST(LayerQuality, TwistedCircleToSquareKeepsTheEndLayersQuality) {
  SweepSpec s = extrude(3.0, 12, 180.0);
  s.source.mesh = ogrid_disk();
  s.target.loops = {square_loop(1.0)};
  expect_rule(check_figures(s));
}

TEST(LayerQuality, RevolveWithBiasedLayersKeepsTheEndLayersQuality) {
  SweepSpec s;
  s.source.mesh = ogrid_disk();
  s.target.loops = {square_loop(0.8)};
  s.path.type = PathType::revolve;
  s.path.axis_point = Vec3(-2, 0, 0);
  s.path.axis_direction = Vec3(0, 1, 0);
  s.path.angle_deg = 270.0;
  s.path.layer_weights = {1, 1, 1, 1, 2, 2, 2, 2, 3, 3, 3, 3};
  s.path.layers = 12;
  expect_rule(check_figures(s));
}

TEST(LayerQuality, BentGuideKeepsTheEndLayersQuality) {
  SweepSpec s;
  s.source.mesh = ogrid_disk();
  s.target.loops = {square_loop(0.8)};
  s.path.type = PathType::guide;
  s.path.guide = {{0, 0, 0}, {0, 0, 2}, {1, 0.5, 4}, {3, 1, 5}, {5, 1, 5}};
  s.path.layers = 24;
  expect_rule(check_figures(s));
}

#ifdef RIGIDSWEEP_HAVE_GMSH

SweepOptions gmsh_options() {
  SweepOptions o;
  o.outline_mesher = mesh_outline_quads;
  return o;
}

/// The cases of issue 15: a Gmsh-made unit disk (64-point circle, size 0.05, about 6k quads).
SweepSpec gmsh_disk_to(std::vector<Loop2> target, std::vector<Loop2> holes = {}, double twist = 0.0) {
  SweepSpec s = extrude(1.0, 10, twist);
  s.source.loops = {circle_loop(64, 1.0)};
  for (Loop2& h : holes) s.source.loops.push_back(std::move(h));
  s.source.size = 0.05;
  s.target.loops = std::move(target);
  return s;
}

const Loop2 offset_hole{{-0.5, -0.3}, {-0.5, 0.3}, {0.1, 0.3}, {0.1, -0.3}};

TEST(LayerQuality, GmshDiskToSquareKeepsTheEndLayersQuality) {
  const Figures f = check_figures(gmsh_disk_to({square_loop(1.0)}), gmsh_options());
  expect_rule(f);
  EXPECT_GT(f.min.size(), 2u);
}

TEST(LayerQuality, GmshRingToSquareWithOffsetHoleKeepsTheEndLayersQuality) {
  expect_rule(
      check_figures(gmsh_disk_to({square_loop(1.0), offset_hole}, {circle_loop(32, 0.4)}), gmsh_options()));
}

TEST(LayerQuality, GmshTwistedDiskToSquareKeepsTheEndLayersQuality) {
  expect_rule(check_figures(gmsh_disk_to({square_loop(1.0)}, {}, 90.0), gmsh_options()));
}

// The hexes reach the end face's own planar quality: a hex corner of planar SJ q on an edge tilted
// by d over h has SJ about q·h/sqrt(h² + d²), so the last layer cannot beat the end face (checked),
// and equal steps of t cost it the tilt (on main: 0.392 against the end face's 0.409 on the disk,
// 0.209 against 0.228 on the star); the skewed blend moves the steps to the source's side.
TEST(LayerQuality, GmshSweepsReachTheEndFacesPlanarQuality) {
  const std::vector<Loop2> star = {{{6.123233995736766e-17, 1.0},
                                    {-0.2938926261462365, 0.4045084971874737},
                                    {-0.9510565162951535, 0.3090169943749475},
                                    {-0.4755282581475768, -0.15450849718747364},
                                    {-0.5877852522924732, -0.8090169943749473},
                                    {-9.184850993605148e-17, -0.5},
                                    {0.5877852522924729, -0.8090169943749476},
                                    {0.47552825814757677, -0.1545084971874738},
                                    {0.9510565162951536, 0.3090169943749472},
                                    {0.2938926261462367, 0.4045084971874736}}};
  for (const auto& target : {std::vector<Loop2>{square_loop(1.0)}, star}) {
    // The blend's skew against the end face the projection alone leaves (0.41 on the square): the
    // shape stage raises it to the corners' ceiling (0.707), where the lean of the layers costs
    // more than 0.005 whatever the steps (docs/SHAPE.md), so it is off here.
    SweepSpec spec = gmsh_disk_to(target);
    spec.shape.optimize = false;
    spec.shape.source = false;
    spec.untangle.shape_optimize = false;
    const SweepResult r = sweep(spec, gmsh_options());
    const HexCheck& c = r.hexes;
    ASSERT_FALSE(c.per_layer_min_sj.empty());
    EXPECT_LE(c.per_layer_min_sj.back(), c.end_face_min_planar_sj + 1e-12);
    EXPECT_LE(c.per_layer_min_sj.front(), c.source_face_min_planar_sj + 1e-12);
    EXPECT_GE(c.min_scaled_jacobian, c.end_face_min_planar_sj - 0.005)
        << "the blend's shear costs the last layer " << c.end_face_min_planar_sj - c.min_scaled_jacobian;
    EXPECT_TRUE(c.interior_layers_ok);
  }
}

// A twisted ring: the layers blend in the section's turning frame, so each node's lateral step is
// the same from layer to layer and no interior layer is worse than both ends (on main the
// two-sided affine blend put the worst hex in layer 8, 0.108, below both ends, 0.555 and 0.121).
TEST(LayerQuality, GmshTwistedRingToSquareHasNoInteriorLayerWorseThanBothEnds) {
  const SweepSpec s = gmsh_disk_to({square_loop(1.0), offset_hole}, {circle_loop(32, 0.4)}, 45.0);
  const Figures f = check_figures(s, gmsh_options());
  expect_rule(f);
  const double ends = std::min(f.min.front(), f.min.back());
  for (std::size_t k = 1; k + 1 < f.min.size(); ++k) EXPECT_GE(f.min[k], ends) << "layer " << k;
  // and the chosen stack is no worse than the affine blend's
  SweepSpec aff = s;
  aff.layers_method = LayersMethod::affine_blend;
  const Figures fa = check_figures(aff, gmsh_options());
  EXPECT_GE(*std::min_element(f.min.begin(), f.min.end()), *std::min_element(fa.min.begin(), fa.min.end()));
}

// The rule can fail, and the report then says so: deform layers on the ring, each a deformation of
// its own, end barely valid in the middle (on main: min SJ 0.072 in layer 7 against 0.186 at the end).
TEST(LayerQuality, AViolationIsReportedNamingTheLayer) {
  SweepSpec s = gmsh_disk_to({square_loop(1.0), offset_hole}, {circle_loop(32, 0.4)});
  s.layers_method = LayersMethod::deform;
  const Figures f = check_figures(s, gmsh_options());  // the verdict and the note agree with f
  const double ends = std::min(f.min.front(), f.min.back());
  EXPECT_LT(*std::min_element(f.min.begin() + 1, f.min.end() - 1), ends - tolerance)
      << "this case no longer violates the rule: the check of the note needs another case";
}

#endif

TEST(LayerQuality, TheRuleOnGivenFigures) {
  // Layers 0..4 of two volumes (blocks 0 and 1); block 1's layer 2 is worse than its ends.
  const std::vector<double> sj{0.9, 0.8, 0.7, 0.75, 0.6, 0.9, 0.9, 0.5, 0.8, 0.7};
  const std::vector<Index> layer{0, 1, 2, 3, 4, 0, 1, 2, 3, 4};
  const std::vector<Index> block{0, 0, 0, 0, 0, 1, 1, 1, 1, 1};
  const LayerHexQuality a = layer_hex_quality(sj, layer, block, 0);
  EXPECT_TRUE(a.interior_ok);  // 0.7 >= min(0.9, 0.6) - 0.02
  EXPECT_EQ(a.worst_interior_layer, 2);
  EXPECT_EQ(a.min_sj, (std::vector<double>{0.9, 0.8, 0.7, 0.75, 0.6}));
  const LayerHexQuality b = layer_hex_quality(sj, layer, block, 1);
  EXPECT_FALSE(b.interior_ok);  // 0.5 < min(0.9, 0.7) - 0.02
  EXPECT_EQ(b.worst_interior_layer, 2);
  EXPECT_NE(layer_quality_note(b).find("layer 2"), std::string::npos);
  EXPECT_TRUE(layer_quality_note(a).empty());
  // Within the tolerance it holds.
  const LayerHexQuality c =
      layer_hex_quality(std::vector<double>{0.5, 0.485, 0.6}, std::vector<Index>{0, 1, 2});
  EXPECT_TRUE(c.interior_ok);
  const LayerHexQuality d =
      layer_hex_quality(std::vector<double>{0.5, 0.475, 0.6}, std::vector<Index>{0, 1, 2});
  EXPECT_FALSE(d.interior_ok);
  // Two layers: nothing interior.
  EXPECT_TRUE(layer_hex_quality(std::vector<double>{0.9, 0.1}, std::vector<Index>{0, 1}).interior_ok);
}

}  // namespace
}  // namespace rigidsweep
