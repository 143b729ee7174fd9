#include <fmt/format.h>
#include <gtest/gtest.h>

#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/planar.hpp>

#include "bar_cases.hpp"

namespace rigidsweep {
namespace {

using test::Elements;
using test::make_bar;
using test::rigid;

using test::total_area;

class BarTest : public ::testing::TestWithParam<Elements> {};

TEST_P(BarTest, RigidMotionOfAllHandlesGivesThatRigidMotion) {
  const PolyMesh2 bar = make_bar(GetParam());
  std::vector<Handle> h;
  for (Index v : {Index(0), Index(40), Index(bar.n_vertices() - 1), Index(200)})
    h.push_back({v, rigid(bar.points[static_cast<std::size_t>(v)], 73.0, Vec2(1, 2), Vec2(-3, 5))});
  for (Method m : {Method::paper, Method::siiv, Method::arap}) {
    DeformOptions o;
    o.method = m;
    const DeformResult r = deform(bar, h, o);
    double err = 0;
    for (Index v = 0; v < bar.n_vertices(); ++v)
      err = std::max(err, (r.positions[static_cast<std::size_t>(v)] -
                           rigid(bar.points[static_cast<std::size_t>(v)], 73.0, Vec2(1, 2), Vec2(-3, 5)))
                              .norm());
    EXPECT_LT(err, 1e-9 * bbox_diagonal(bar.points)) << to_string(m);
    EXPECT_EQ(r.inverted_count, 0);
  }
}

TEST_P(BarTest, UnmovedHandlesGiveTheRestMesh) {
  const PolyMesh2 bar = make_bar(GetParam());
  std::vector<Handle> h;
  for (Index v : {Index(0), Index(17), Index(bar.n_vertices() - 1)})
    h.push_back({v, bar.points[static_cast<std::size_t>(v)]});
  const DeformResult r = deform(bar, h);
  for (Index v = 0; v < bar.n_vertices(); ++v)
    EXPECT_LT((r.positions[static_cast<std::size_t>(v)] - bar.points[static_cast<std::size_t>(v)]).norm(),
              1e-10);
}

TEST_P(BarTest, Bend90HasNoInversionAndKeepsArea) {
  const PolyMesh2 bar = make_bar(GetParam());
  const auto h = test::bend_handles(bar, 90.0);
  const DeformResult r = deform(bar, h);
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_TRUE(r.converged);
  EXPECT_LT(r.max_handle_error, 1e-9 * bbox_diagonal(bar.points));
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    EXPECT_LE(r.energy_history[k], r.energy_history[k - 1] * (1 + 1e-12)) << "iteration " << k;
  EXPECT_GE(r.area_ratio_min, 0.95);
  EXPECT_LE(r.area_ratio_max, 1.05);
  RecordProperty("area_ratio_min", std::to_string(r.area_ratio_min));
  std::printf("bend90 %d: iterations %d, area ratio [%.4f, %.4f], total area %.5f\n", int(GetParam()),
              r.iterations, r.area_ratio_min, r.area_ratio_max,
              total_area(bar, r.positions) / total_area(bar, bar.points));

  // SIIV alone shrinks elements visibly more than the combined energy (it is similarity-invariant,
  // so the inner side of the bend shrinks in both directions).
  DeformOptions siiv;
  siiv.method = Method::siiv;
  const DeformResult rs = deform(bar, h, siiv);
  const double a0 = total_area(bar, bar.points);
  const double loss_siiv = 1.0 - total_area(bar, rs.positions) / a0;
  const double loss_paper = 1.0 - total_area(bar, r.positions) / a0;
  std::printf("  area loss: siiv %.4f, paper %.4f; siiv min ratio %.4f\n", loss_siiv, loss_paper,
              rs.area_ratio_min);
  EXPECT_GT(std::abs(loss_siiv), 2.0 * std::abs(loss_paper));
  EXPECT_LT(rs.area_ratio_min, r.area_ratio_min - 0.1);
  EXPECT_GT(rs.area_ratio_max, r.area_ratio_max + 0.1);
}

TEST_P(BarTest, Bend180HasNoInversion) {
  const PolyMesh2 bar = make_bar(GetParam());
  const DeformResult r = deform(bar, test::bend_handles(bar, 180.0));
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_LT(r.max_handle_error, 1e-9 * bbox_diagonal(bar.points));
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    EXPECT_LE(r.energy_history[k], r.energy_history[k - 1] * (1 + 1e-12)) << "iteration " << k;
  std::printf("bend180 %d: iterations %d, area ratio [%.4f, %.4f]\n", int(GetParam()), r.iterations,
              r.area_ratio_min, r.area_ratio_max);
}

TEST_P(BarTest, DirectAndLocalGlobalReachTheSameMinimiser) {
  const PolyMesh2 bar = make_bar(GetParam(), 20, 5);
  const auto h = test::bend_handles(bar, 90.0);
  DeformOptions o;
  o.max_iterations = 2000;
  o.move_tolerance = 1e-12;
  o.energy_tolerance = 0;
  o.formulation = Formulation::direct;
  const DeformResult a = deform(bar, h, o);
  o.formulation = Formulation::local_global;
  const DeformResult b = deform(bar, h, o);
  double d = 0;
  for (std::size_t v = 0; v < a.positions.size(); ++v)
    d = std::max(d, (a.positions[v] - b.positions[v]).norm());
  EXPECT_LT(d, 1e-6);
  EXPECT_NEAR(a.energy, b.energy, 1e-9 * a.energy);
}

INSTANTIATE_TEST_SUITE_P(Elements, BarTest,
                         ::testing::Values(Elements::triangles, Elements::quads, Elements::mixed));

TEST(Deformer, MovingHandlesReusesTheFactorisation) {
  const PolyMesh2 bar = make_bar(Elements::triangles);
  const auto h = test::bend_handles(bar, 90.0);
  auto [v, p] = test::split(h);
  Deformer d(bar);
  d.set_handles(v);
  d.solve(p);
  const int after_first = d.factorizations();
  for (int step = 0; step < 3; ++step) {
    for (std::size_t k = 0; k < p.size(); ++k)
      if (bar.points[static_cast<std::size_t>(v[k])].x() > 2) p[k] += Vec2(0.05, 0.1);
    DeformOptions o = d.options();
    o.initial = InitialGuess::previous;
    d.set_options(o);
    const DeformResult r = d.solve(p);
    EXPECT_EQ(r.inverted_count, 0);
    EXPECT_EQ(r.factorizations, 0);
    EXPECT_LT(r.max_handle_error, 1e-9);
  }
  EXPECT_EQ(d.factorizations(), after_first);
}

/// arap run to tight tolerances from the rest-shape start: the minimum other starts must reach.
DeformOptions tight_arap_from_rest() {
  DeformOptions o;
  o.method = Method::arap;
  o.energy_tolerance = 1e-12;
  o.move_tolerance = 1e-12;
  o.initial = InitialGuess::rest;
  return o;
}

TEST(Deformer, HarmonicStartIsCloserThanTheRestShapeAndEndsAtTheSameMinimum) {
  for (Elements kind : {Elements::triangles, Elements::quads}) {
    const PolyMesh2 bar = make_bar(kind);
    for (double deg : {30.0, 90.0}) {
      const auto h = test::bend_handles(bar, deg);
      DeformOptions o = tight_arap_from_rest();
      const DeformResult from_rest = deform(bar, h, o);
      o.initial = InitialGuess::harmonic;
      const DeformResult from_harmonic = deform(bar, h, o);
      // energy_history[0] is the energy of the initial guess. At 30° the harmonic start is valid
      // and far closer; at 90° both starts fold elements and the one folding fewer is used
      // (docs/DEFORM.md, "Initial guess"); either way the run ends at the same minimum.
      if (deg == 30.0) {
        EXPECT_LT(from_harmonic.energy_history.front(), 0.5 * from_rest.energy_history.front());
      }
      EXPECT_NEAR(from_harmonic.energy, from_rest.energy, 1e-8 * from_rest.energy);
      EXPECT_EQ(from_harmonic.inverted_count, 0);
      EXPECT_LT(from_harmonic.max_handle_error, 1e-9 * bbox_diagonal(bar.points));
    }
  }
}

/// The start alone: no iteration runs, so the positions are the initial guess.
DeformResult start_of(const PolyMesh2& mesh, const std::vector<Handle>& h, DeformOptions o, InitialGuess g) {
  o.initial = g;
  o.max_iterations = 0;
  return deform(mesh, h, o);
}

TEST(Deformer, GuidedStartBendsWithEachHandleGroupWithoutFolding) {
  // The bar's two ends are two groups of handles, the right one turned by the bend angle: the
  // guided start interpolates the turn along the bar, where the harmonic and similarity starts
  // give every element one rotation.
  for (Elements kind : {Elements::triangles, Elements::quads}) {
    const PolyMesh2 bar = make_bar(kind);
    for (double deg : {90.0, 180.0}) {
      const auto h = test::bend_handles(bar, deg);
      for (Method m : {Method::arap, Method::paper}) {
        DeformOptions o;
        o.method = m;
        const std::string what =
            fmt::format("{} {}° {}", kind == Elements::triangles ? "tri" : "quad", deg, to_string(m));
        const DeformResult guided = start_of(bar, h, o, InitialGuess::guided);
        const DeformResult harmonic = start_of(bar, h, o, InitialGuess::harmonic);
        const DeformResult rest = start_of(bar, h, o, InitialGuess::rest);
        EXPECT_EQ(guided.iterations, 0) << what;
        EXPECT_EQ(guided.inverted_count, 0) << what;
        EXPECT_LT(guided.max_handle_error, 1e-9 * bbox_diagonal(bar.points)) << what;
        // Measured by the energy above the minimum the run reaches from there.
        const double minimum = deform(bar, h, o).energy;
        const double excess = guided.energy - minimum,
                     other = std::min(harmonic.energy, rest.energy) - minimum;
        EXPECT_GT(excess, -1e-9 * minimum) << what;
        // arap's start is the closer (1e-4 of the others' excess measured): its elements want
        // exactly the rotations the start interpolates; paper's area term also wants the
        // bend's stretch, which no rotation gives (0.07–0.14 measured).
        EXPECT_LT(excess, (m == Method::arap ? 1e-2 : 0.25) * other) << what;
        RecordProperty(what, fmt::format("{:.3g}", excess / other));
      }
    }
  }
}

TEST(Deformer, GuidedStartEndsAtTheSameMinimumInFewerIterations) {
  for (Elements kind : {Elements::triangles, Elements::quads, Elements::mixed}) {
    const PolyMesh2 bar = make_bar(kind);
    const auto h = test::bend_handles(bar, 90.0);
    DeformOptions o = tight_arap_from_rest();
    const DeformResult from_rest = deform(bar, h, o);
    o.initial = InitialGuess::automatic;  // arap's default is the guided start
    const DeformResult from_guided = deform(bar, h, o);
    EXPECT_NEAR(from_guided.energy, from_rest.energy, 1e-8 * from_rest.energy) << int(kind);
    EXPECT_LT(from_guided.iterations, from_rest.iterations) << int(kind);
    EXPECT_EQ(from_guided.inverted_count, 0) << int(kind);
    o.initial = InitialGuess::guided;
    EXPECT_EQ(deform(bar, h, o).energy_history.front(), from_guided.energy_history.front()) << int(kind);
  }
}

TEST(Deformer, GuidedStartIsExactForARigidMotionOfHandleGroups) {
  // Both ends moved by one rigid motion: every group's similarity is the component's, so the
  // start is that motion itself, before any iteration.
  const PolyMesh2 bar = make_bar(Elements::mixed);
  auto motion = [](const Vec2& p) { return rigid(p, 73.0, Vec2(1, 2), Vec2(-3, 5)); };
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12 || p.x() > 4.0 - 1e-12) h.push_back({v, motion(p)});
  }
  for (Method m : {Method::arap, Method::paper})
    for (ConstraintMode mode : {ConstraintMode::hard, ConstraintMode::soft})
      for (Formulation f : {Formulation::direct, Formulation::local_global}) {
        DeformOptions o;
        o.method = m;
        o.constraints = mode;
        o.formulation = f;
        const DeformResult r = start_of(bar, h, o, InitialGuess::guided);
        double err = 0;
        for (Index v = 0; v < bar.n_vertices(); ++v)
          err = std::max(err, (r.positions[static_cast<std::size_t>(v)] -
                               motion(bar.points[static_cast<std::size_t>(v)]))
                                  .norm());
        EXPECT_LT(err, 1e-9 * bbox_diagonal(bar.points))
            << to_string(m) << " " << to_string(mode) << " " << to_string(f);
      }
}

TEST(Deformer, GuidedStartWithOneGroupOfHandlesIsTheHarmonicStart) {
  // Left end, bottom edge and right end form one connected group: its similarity is the
  // component's, nothing is interpolated, and the guided start is the harmonic one.
  const PolyMesh2 bar = make_bar(Elements::triangles);
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12 || p.x() > 4.0 - 1e-12 || p.y() < 1e-12)
      h.push_back({v, Vec2(p.x() + 0.1 * p.x() * p.x(), p.y() + 0.05 * p.x())});
  }
  DeformOptions o;
  o.method = Method::arap;
  const DeformResult guided = start_of(bar, h, o, InitialGuess::guided);
  const DeformResult harmonic = start_of(bar, h, o, InitialGuess::harmonic);
  double d = 0;
  for (std::size_t v = 0; v < guided.positions.size(); ++v)
    d = std::max(d, (guided.positions[v] - harmonic.positions[v]).norm());
  EXPECT_LT(d, 1e-12 * bbox_diagonal(bar.points));
}

TEST(Deformer, PaperFromTheGuidedStartReachesTheSameMinimiserInBothForms) {
  const PolyMesh2 bar = make_bar(Elements::triangles);
  const auto h = test::bend_handles(bar, 90.0);
  DeformOptions o;
  o.initial = InitialGuess::guided;
  o.energy_tolerance = 1e-14;
  o.move_tolerance = 1e-11;
  o.max_iterations = 3000;
  o.solver = Solver::local_global;  // the forms' own iterations (auto runs Newton on the direct one)
  o.formulation = Formulation::direct;
  const DeformResult a = deform(bar, h, o);
  EXPECT_EQ(a.factorizations, 1);  // the guided start uses the method's own factor
  o.formulation = Formulation::local_global;
  const DeformResult b = deform(bar, h, o);
  EXPECT_EQ(b.factorizations, 1);
  double d = 0;
  for (std::size_t v = 0; v < a.positions.size(); ++v)
    d = std::max(d, (a.positions[v] - b.positions[v]).norm());
  EXPECT_LT(d, 1e-6);
  EXPECT_NEAR(a.energy, b.energy, 1e-9 * a.energy);
  EXPECT_EQ(a.inverted_count, 0);
}

/// First iteration k ≥ 1 at which the relative energy decrease is ≤ tol (energy_history[0] is
/// the start), or 0.
int first_plateau(const DeformResult& r, double tol) {
  for (std::size_t k = 1; k < r.energy_history.size(); ++k)
    if (r.energy_history[k - 1] - r.energy_history[k] <= tol * r.energy_history[k - 1])
      return static_cast<int>(k);
  return 0;
}

TEST(Deformer, EnergyRuleWaitsWhileElementsAreInvertedButAtMostTwice) {
  const PolyMesh2 bar = make_bar(Elements::triangles);
  DeformOptions o;
  o.method = Method::arap;
  o.energy_tolerance = 1e-6;
  o.move_tolerance = 0.0;
  o.max_iterations = 1000;
  // A mirrored right end: no fold-free map reaches it, so elements stay inverted.
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12) h.push_back({v, p});
    if (p.x() > 4.0 - 1e-12) h.push_back({v, Vec2(p.x(), 1.0 - p.y())});
  }
  const DeformResult forced = deform(bar, h, o);
  ASSERT_GT(forced.inverted_count, 0);
  EXPECT_EQ(forced.stop_reason, StopReason::small_decrease);
  const int k = first_plateau(forced, o.energy_tolerance);
  ASSERT_GT(k, 0);
  EXPECT_GE(forced.iterations, 2 * k);  // it went on past the first plateau...
  // ...and stopped at the first plateau from 2k on
  for (int j = 2 * k; j < forced.iterations; ++j)
    EXPECT_GT(forced.energy_history[static_cast<std::size_t>(j) - 1] -
                  forced.energy_history[static_cast<std::size_t>(j)],
              o.energy_tolerance * forced.energy_history[static_cast<std::size_t>(j) - 1])
        << j;
  // Without inverted elements the first plateau ends the run.
  const DeformResult bent = deform(bar, test::bend_handles(bar, 90.0), o);
  ASSERT_EQ(bent.inverted_count, 0);
  EXPECT_EQ(bent.iterations, first_plateau(bent, o.energy_tolerance));
}

TEST(Deformer, InitialGuessesOfDifferentSystemsShareOneDeformer) {
  // paper's SIIV start and its harmonic start each need their own extra factor: switching between
  // them on one Deformer rebuilds that factor and gives what a fresh Deformer gives.
  const PolyMesh2 bar = make_bar(Elements::triangles);
  const auto h = test::bend_handles(bar, 90.0);
  auto [v, p] = test::split(h);
  Deformer d(bar);
  d.set_handles(v);
  for (InitialGuess g : {InitialGuess::siiv, InitialGuess::harmonic, InitialGuess::siiv}) {
    DeformOptions o = d.options();
    o.initial = g;
    d.set_options(o);
    const DeformResult shared = d.solve(p);
    Deformer fresh(bar, o);
    fresh.set_handles(v);
    const DeformResult alone = fresh.solve(p);
    // The starts agree to round-off (the area model's Newton starts from the Deformer's last
    // stretches, so later iterates may part within the stopping tolerances).
    EXPECT_NEAR(shared.energy_history.front(), alone.energy_history.front(),
                1e-12 * alone.energy_history.front())
        << to_string(g);
    EXPECT_NEAR(shared.energy, alone.energy, 1e-4 * alone.energy) << to_string(g);  // 4e-6 seen (harmonic)
    EXPECT_EQ(shared.inverted_count, 0);
  }
}

TEST(Deformer, SoftHandlesApproachTheirTargets) {
  const PolyMesh2 bar = make_bar(Elements::triangles);
  DeformOptions o;
  o.constraints = ConstraintMode::soft;
  const DeformResult r = deform(bar, test::bend_handles(bar, 90.0), o);
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_LT(r.max_handle_error, 1e-3);
  EXPECT_GT(r.max_handle_error, 0.0);
}

TEST(Deformer, AffineReferenceReproducesAnAffineTarget) {
  const PolyMesh2 bar = make_bar(Elements::quads, 12, 4);
  Eigen::Matrix2d A;
  A << 1.3, 0.4, -0.2, 0.7;
  const Vec2 t(0.5, -2);
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12 || p.x() > 4 - 1e-12 || p.y() < 1e-12 || p.y() > 1 - 1e-12) h.push_back({v, A * p + t});
  }
  DeformOptions o;
  o.reference = Reference::affine;
  for (Formulation f : {Formulation::direct, Formulation::local_global}) {
    o.formulation = f;
    const DeformResult r = deform(bar, h, o);
    for (Index v = 0; v < bar.n_vertices(); ++v)
      EXPECT_LT((r.positions[static_cast<std::size_t>(v)] - (A * bar.points[static_cast<std::size_t>(v)] + t))
                    .norm(),
                1e-10);
  }
}

TEST(Deformer, RejectsBadHandles) {
  const PolyMesh2 bar = make_bar(Elements::triangles, 8, 2);
  Deformer d(bar);
  const std::vector<Index> out_of_range{0, 1000};
  EXPECT_THROW(d.set_handles(out_of_range), HandleError);
  const std::vector<Index> twice{0, 3, 0};
  EXPECT_THROW(d.set_handles(twice), HandleError);
  const std::vector<Index> none;
  EXPECT_THROW(d.set_handles(none), HandleError);
  const std::vector<Index> ok{0, 8};
  d.set_handles(ok);
  const std::vector<Vec2> wrong_count{Vec2(0, 0)};
  EXPECT_THROW(d.solve(wrong_count), HandleError);
  const std::vector<Vec2> nan{Vec2(0, 0), Vec2(std::nan(""), 0)};
  EXPECT_THROW(d.solve(nan), HandleError);
}

TEST(Deformer, ComponentWithoutHandleIsAnError) {
  PolyMesh2 two = make_bar(Elements::quads, 4, 1);
  const Index n = two.n_vertices();
  const std::size_t nf = two.faces.size();
  for (Index v = 0; v < n; ++v) two.points.push_back(two.points[static_cast<std::size_t>(v)] + Vec2(0, 3));
  for (std::size_t f = 0; f < nf; ++f) {
    Face g = two.faces[f];
    for (int k = 0; k < 4; ++k) g[k] += n;
    two.faces.push_back(g);
  }
  validate_mesh(two);
  Deformer d(two);
  const std::vector<Index> only_first{0, 4};
  try {
    d.set_handles(only_first);
    FAIL() << "expected HandleError";
  } catch (const HandleError& e) {
    EXPECT_NE(std::string(e.what()).find("component 1"), std::string::npos) << e.what();
  }
}

TEST(Deformer, RejectsBadOptions) {
  const PolyMesh2 bar = make_bar(Elements::triangles, 4, 1);
  DeformOptions o;
  o.omega = -1;
  EXPECT_THROW(Deformer(bar, o), InvalidInputError);
  EXPECT_THROW(parse_method("nope"), InvalidInputError);
  EXPECT_EQ(parse_method("arap"), Method::arap);
}

}  // namespace
}  // namespace rigidsweep
