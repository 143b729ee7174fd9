// The session behind `rigidsweep serve` (apps/serve_session.hpp): drags keep the factorisation,
// handles meet their targets, bad requests leave the session as it was, and the handle file it
// saves is the one the CLI reads.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <sstream>

#include "serve_session.hpp"

namespace rigidsweep {
namespace {

PolyMesh2 bar() {
  return split_quads(make_grid(16, 4, Vec2(0, 0), Vec2(4, 1)), DiagonalRule::alternate);
}

Index vertex_at(const PolyMesh2& m, Vec2 p) {
  for (Index v = 0; v < m.n_vertices(); ++v)
    if ((m.points[static_cast<std::size_t>(v)] - p).norm() < 1e-12) return v;
  return -1;
}

TEST(ServeSession, DragsReuseTheFactorisation) {
  serve::DeformSession s(bar(), "bar");
  const Index a = vertex_at(s.rest(), {0, 0}), b = vertex_at(s.rest(), {4, 1});
  ASSERT_GE(a, 0);
  ASSERT_GE(b, 0);
  s.set_handles({a, b});
  const int f0 = s.factorizations();
  EXPECT_EQ(f0, 1);
  for (int k = 1; k <= 10; ++k) {
    const Vec2 t = Vec2(4, 1) + Vec2(-0.1, 0.15) * k;
    const DeformResult r = s.drag({Vec2(0, 0), t});
    EXPECT_LE(r.iterations, s.drag_settings().max_iterations);
    EXPECT_EQ(r.factorizations, 0);
    EXPECT_EQ(s.positions()[static_cast<std::size_t>(b)], t);  // hard constraints: exact
  }
  const DeformResult r = s.settle();
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_EQ(s.factorizations(), f0);
  // The mesh followed the handle.
  EXPECT_GT((s.positions()[static_cast<std::size_t>(vertex_at(s.rest(), {3, 0}))] - Vec2(3, 0)).norm(), 0.1);
}

TEST(ServeSession, StateTextIsStateJson) {
  serve::DeformSession s(bar(), "bar");
  s.set_handles({0, s.rest().n_vertices() - 1});
  s.drag({s.rest().points[0], Vec2(4.1, 1.7)});
  serve::Json a = serve::Json::parse(s.state_text({{"server_ms", 1.5}}));
  serve::Json b = s.state_json();
  b["server_ms"] = 1.5;
  EXPECT_EQ(a, b);  // the positions read back bit for bit
  EXPECT_EQ(a.at("positions").size(), 2 * s.positions().size());
}

TEST(ServeSession, DragIsBoundedAndSettleConverges) {
  serve::DeformSession s(bar(), "bar");
  s.drag_settings().max_iterations = 2;
  const Index a = vertex_at(s.rest(), {0, 0}), b = vertex_at(s.rest(), {4, 1});
  s.set_handles({a, b});
  const DeformResult d = s.drag({Vec2(0, 0), Vec2(2.5, 3.0)});
  EXPECT_LE(d.iterations, 2);
  const DeformResult r = s.settle();
  EXPECT_TRUE(r.converged);
  EXPECT_GT(r.iterations, 0);
}

TEST(ServeSession, NewHandlesStartWhereTheVerticesAre) {
  serve::DeformSession s(bar(), "bar");
  const Index a = vertex_at(s.rest(), {0, 0}), b = vertex_at(s.rest(), {4, 1}),
              c = vertex_at(s.rest(), {2, 1});
  s.set_handles({a, b});
  s.settle({Vec2(0, 0), Vec2(3, 2.5)});
  const std::vector<Vec2> before = s.positions();
  s.set_handles({a, b, c});  // c's target: its current (deformed) position
  EXPECT_EQ(s.targets()[2], before[static_cast<std::size_t>(c)]);
  double change = 0;
  for (std::size_t v = 0; v < before.size(); ++v)
    change = std::max(change, (s.positions()[v] - before[v]).norm());
  EXPECT_LT(change, 1e-3);  // adding a handle where it is barely moves anything
}

TEST(ServeSession, BadRequestsLeaveTheSessionAsItWas) {
  serve::DeformSession s(bar(), "bar");
  const Index n = s.rest().n_vertices();
  EXPECT_THROW(s.set_handles({0, n}), HandleError);
  EXPECT_THROW(s.set_handles({-1}), HandleError);
  EXPECT_THROW(s.set_handles({2, 2}), HandleError);
  EXPECT_THROW(s.drag({}), HandleError);  // no handles yet
  s.set_handles({0, n - 1});
  EXPECT_THROW(s.drag({Vec2(0, 0)}), HandleError);
  EXPECT_THROW(s.drag({Vec2(0, 0), Vec2(std::nan(""), 0)}), HandleError);
  DeformOptions bad = s.options();
  bad.omega = -1;
  EXPECT_THROW(s.set_options(bad), InvalidInputError);
  EXPECT_EQ(s.options().omega, DeformOptions{}.omega);
  EXPECT_EQ(s.handles().size(), 2u);
  EXPECT_NO_THROW(
      s.drag({s.rest().points[0], s.rest().points[static_cast<std::size_t>(n - 1)] + Vec2(0, 0.5)}));
}

TEST(ServeSession, MethodChangeRefactorisesOnce) {
  serve::DeformSession s(bar(), "bar");
  s.set_handles({0, s.rest().n_vertices() - 1});
  const int f0 = s.factorizations();
  DeformOptions o = s.options();
  o.method = Method::arap;
  s.set_options(o);
  s.settle();
  EXPECT_EQ(s.factorizations(), f0 + 1);
  s.drag({s.rest().points[0], Vec2(4.5, 1.5)});
  EXPECT_EQ(s.factorizations(), f0 + 1);
}

TEST(ServeSession, HandleFileIsTheCliFormat) {
  serve::DeformSession s(bar(), "bar");
  const Index a = vertex_at(s.rest(), {0, 0}), b = vertex_at(s.rest(), {4, 1});
  s.set_handles({a, b});
  DeformOptions o = s.options();
  o.method = Method::arap;
  s.set_options(o);
  s.settle({Vec2(0, 0), Vec2(3.25, 2.125)});
  const HandleFile h = parse_handle_file(s.handle_file_json(), "saved.json", s.rest());
  ASSERT_EQ(h.handles.size(), 2u);
  EXPECT_EQ(h.handles[0].vertex, a);
  EXPECT_EQ(h.handles[1].vertex, b);
  EXPECT_EQ(h.handles[1].position, Vec2(3.25, 2.125));
  EXPECT_EQ(h.options.method, Method::arap);
}

TEST(ServeSession, SweepListsTheWorstHexes) {
  const std::filesystem::path spec =
      std::filesystem::path(RIGIDSWEEP_SOURCE_DIR) / "examples/sweep_circle_to_square.json";
  serve::SweepSession s(spec);
  const serve::Json j = s.json();
  const auto& sj = j.at("scaled_jacobian");
  ASSERT_EQ(sj.size(), s.result().mesh.hexes.size());
  ASSERT_FALSE(j.at("worst").empty());
  double min = 2;
  for (const auto& x : sj) min = std::min(min, x.get<double>());
  EXPECT_EQ(j.at("worst")[0].at("scaled_jacobian").get<double>(), min);
  // One source and one target outline per boundary loop, the target at the end of the path.
  ASSERT_EQ(j.at("outlines").at("source").size(), 1u);
  for (const auto& p : j.at("outlines").at("target")[0]) EXPECT_NEAR(p[2].get<double>(), 2.0, 1e-12);
  for (const auto& p : j.at("outlines").at("source")[0]) EXPECT_NEAR(p[2].get<double>(), 0.0, 1e-12);
}

}  // namespace
}  // namespace rigidsweep
