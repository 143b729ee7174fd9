// Scale invariance (issue 5, part 4): the bar bend on a mesh moved far from the origin (offset
// 1e6), shrunk to 1e-6 of its size, or both, gives the unit-scale result mapped by the same
// similarity. Compared in the relative frame: (z' - t) / s against z, in units of the bar's
// bounding-box diagonal. docs/RELIABILITY.md explains the tolerances.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/quality/planar.hpp>

#include "bar_cases.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using test::Elements;

using util::sz;

struct Similarity {
  double s = 1.0;
  Vec2 t = Vec2::Zero();
  Vec2 operator()(const Vec2& p) const { return s * p + t; }
  Vec2 inverse(const Vec2& q) const { return (q - t) / s; }
};

struct Outcome {
  DeformResult unit, mapped;
  double rel_error = 0.0;  // max |S^-1(z') - z| / diag
};

Outcome bend(Elements kind, const Similarity& S, DeformOptions o) {
  const PolyMesh2 bar = test::make_bar(kind, 20, 5);
  const std::vector<Handle> h = test::bend_handles(bar, 90.0);
  PolyMesh2 moved = bar;
  for (Vec2& p : moved.points) p = S(p);
  std::vector<Handle> hm = h;
  for (Handle& x : hm) x.position = S(x.position);
  Outcome out;
  out.unit = deform(bar, h, o);
  out.mapped = deform(moved, hm, o);
  const double diag = bbox_diagonal(bar.points);
  for (Index v = 0; v < bar.n_vertices(); ++v)
    out.rel_error = std::max(
        out.rel_error, (S.inverse(out.mapped.positions[sz(v)]) - out.unit.positions[sz(v)]).norm() / diag);
  return out;
}

/// Round-off of the input alone, relative to the diagonal: coordinates near |t| carry an absolute
/// error of eps * |t|, i.e. eps * |t| / (s * diag) of the mesh's size.
double representation_error(const Similarity& S, double diag) {
  const double eps = std::numeric_limits<double>::epsilon();
  return eps * (1.0 + S.t.norm() / (S.s * diag));
}

DeformOptions fixed_iterations(bool anderson = false) {
  // Same number of iterations on both sides: the comparison then measures the arithmetic, not
  // the stopping rule (which is checked separately below).
  // Local/global's arithmetic: Newton (the default's solver on these bars) would run 30 iterations
  // past its quadratic convergence into round-off; it is covered by StoppingRuleIsRelative.
  DeformOptions o;
  o.solver = Solver::local_global;
  o.max_iterations = 30;
  o.move_tolerance = 0.0;
  o.energy_tolerance = 0.0;
  o.anderson = anderson;
  return o;
}

// Round-off through the solves without Anderson acceleration: measured <= 400 eps for s = 1e-6
// (the exact power-of-two scale 2^-20 gives bit-identical results: no absolute constant
// anywhere), so 1e4 leaves a margin. Far from the origin the Deformer computes relative to the
// mesh's centre: the difference is then the rounding of the input itself (measured 0.6x).
constexpr double kAmplification = 1e4;
// Anderson acceleration's small least-squares mixing amplifies differences at the round-off
// level (measured 6e-11 of the size after 30 iterations, 1e-9 after 100, from eps inputs).
constexpr double kAndersonTolerance = 1e-8;
const double kDiag = std::sqrt(17.0);  // the bar [0, 4] x [0, 1]

TEST(ScaleInvariance, TinyOrHugeBarGivesTheScaledResult) {
  for (double s : {1e-6, 1e6}) {
    for (Elements kind : {Elements::triangles, Elements::quads}) {
      const Similarity S{s, Vec2::Zero()};
      const Outcome r = bend(kind, S, fixed_iterations());
      EXPECT_EQ(r.unit.inverted_count, 0);
      EXPECT_EQ(r.mapped.inverted_count, 0);
      EXPECT_LE(r.rel_error, kAmplification * representation_error(S, kDiag)) << "s " << s;
      EXPECT_LE(r.mapped.max_handle_error, 1e-9 * S.s);
      EXPECT_LE(bend(kind, S, fixed_iterations(true)).rel_error, kAndersonTolerance) << "s " << s;
    }
  }
}

TEST(ScaleInvariance, BarFarFromTheOriginGivesTheMovedResult) {
  for (const Vec2& t : {Vec2(1e6, 1e6), Vec2(-3e7, 5e5)}) {
    for (Elements kind : {Elements::triangles, Elements::quads}) {
      const Similarity S{1.0, t};
      const Outcome r = bend(kind, S, fixed_iterations());
      EXPECT_EQ(r.mapped.inverted_count, 0);
      // The input is known to eps * |t| / diag = 8e-11 of the bar (for 1e6); before the Deformer
      // moved the mesh to its centre this was 2.8e-5 (the solves lost |t| / diag of their digits).
      EXPECT_LE(r.rel_error, 10 * representation_error(S, kDiag)) << "t " << t.transpose();
      EXPECT_LE(bend(kind, S, fixed_iterations(true)).rel_error, kAndersonTolerance);
    }
  }
}

TEST(ScaleInvariance, TinyBarFarFromTheOrigin) {
  // 1e-6 size at 1e6 offset: the input itself is known to only eps * 1.4e6 / 4.1e-6 = 8e-5 of
  // its size, so agreement to that order is all that can be asked; nothing may invert or fail.
  const Similarity S{1e-6, Vec2(1e6, 1e6)};
  for (bool anderson : {false, true}) {
    const Outcome r = bend(Elements::triangles, S, fixed_iterations(anderson));
    EXPECT_EQ(r.mapped.inverted_count, 0);
    EXPECT_LE(r.rel_error, 2 * representation_error(S, kDiag));
    for (const Vec2& p : r.mapped.positions) ASSERT_TRUE(p.allFinite());
  }
  const Outcome d = bend(Elements::triangles, S, DeformOptions{});
  EXPECT_EQ(d.mapped.inverted_count, 0);
  EXPECT_LE(d.rel_error, 2 * representation_error(S, kDiag));
}

TEST(ScaleInvariance, StoppingRuleIsRelative) {
  // With the default tolerances both runs converge after about the same number of iterations
  // (the move tolerance is relative to the bounding-box diagonal, the energy tolerance relative
  // to the energy). Round-off can tip a borderline stopping decision by a few iterations, and a
  // converged result is only defined to about the tolerances: so 10% on the iteration count and
  // 100 x move_tolerance on the positions, not round-off.
  for (const Similarity& S :
       {Similarity{1e-6, Vec2::Zero()}, Similarity{1e6, Vec2::Zero()}, Similarity{1.0, Vec2(1e6, -1e6)}}) {
    const Outcome r = bend(Elements::triangles, S, DeformOptions{});
    EXPECT_TRUE(r.unit.converged && r.mapped.converged) << "scale " << S.s;
    EXPECT_NEAR(r.unit.iterations, r.mapped.iterations, 0.1 * r.unit.iterations) << "scale " << S.s;
    EXPECT_LE(r.rel_error, 100 * DeformOptions{}.move_tolerance) << "scale " << S.s;
    // SIIV is scale-invariant and the elastic term scales with s^2: relative to the initial
    // energy the final one is the same.
    ASSERT_GT(r.unit.energy_history.front(), 0.0);
    EXPECT_NEAR(r.mapped.energy / r.mapped.energy_history.front(),
                r.unit.energy / r.unit.energy_history.front(), 1e-6);
  }
}

TEST(ScaleInvariance, EveryMethodOnATinyBarAwayFromTheOrigin) {
  for (Method m : {Method::siiv, Method::arap, Method::igarashi, Method::affine, Method::laplace}) {
    DeformOptions o = fixed_iterations();
    o.method = m;
    const Similarity S{1e-6, Vec2(3e-6, -2e-6)};
    const Outcome r = bend(Elements::triangles, S, o);
    EXPECT_LE(r.rel_error, kAmplification * representation_error(S, kDiag)) << to_string(m);
  }
}

TEST(ScaleInvariance, RestIsTheCallersMesh) {
  // Moving the mesh to its centre inside must not show: rest() is the mesh as given.
  PolyMesh2 bar = test::make_bar(Elements::quads, 8, 2);
  for (Vec2& p : bar.points) p += Vec2(1e6, 1e6);
  Deformer d(bar);
  EXPECT_EQ(d.rest().points, bar.points);
}

}  // namespace
}  // namespace rigidsweep
