// The session behind `rigidsweep serve` (apps/serve_session.hpp): drags keep the factorisation,
// handles meet their targets, bad requests leave the session as it was, and the handle file it
// saves is the one the CLI reads.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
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

#ifdef RIGIDSWEEP_HAVE_GMSH
// ---- CAD models (serve opens a STEP file and shows its faces by role, then meshes it) ----------

CadSweepSpec cad_example(const char* name) {
  CadSweepSpec spec;
  spec.file = (std::filesystem::path(RIGIDSWEEP_SOURCE_DIR) / "examples/cad" / name).string();
  return spec;
}

/// rod_in_tube.step is a rod (r 0.4) in a tube (r 0.8), both from z = 0 to z = 2: every point of
/// its surface is on one of the two planes or one of the two cylinders.
double rod_in_tube_distance(const Vec3& p) {
  const double r = std::hypot(p.x(), p.y());
  return std::min({std::abs(p.z()), std::abs(p.z() - 2.0), std::abs(r - 0.4), std::abs(r - 0.8)});
}

TEST(ServeCad, RodInTubeShowsEachVolumesFaces) {
  const CadSweepSpec spec = cad_example("rod_in_tube.step");
  serve::CadSession s(spec, "rod_in_tube");
  const CadClassification direct = classify_cad(spec);  // what `rigidsweep sweep --dry-run` prints
  const serve::Json j = s.json();
  ASSERT_EQ(j.at("volumes").size(), 2u);
  EXPECT_EQ(j.at("sweepable_volumes"), 2);
  EXPECT_EQ(j.at("classification"), serve::Json::parse(cad_classification_json(direct)));
  for (std::size_t i = 0; i < 2; ++i) {
    const serve::Json& v = j.at("volumes")[i];
    const CadVolumeClass& c = direct.volumes[i];
    EXPECT_TRUE(v.at("sweepable"));
    EXPECT_EQ(v.at("volume"), c.volume);
    EXPECT_EQ(v.at("source"), c.source);
    EXPECT_EQ(v.at("target"), c.target);
    std::vector<int> linking;
    for (const LinkingFace& l : c.linking) linking.push_back(l.face);
    EXPECT_EQ(v.at("linking").get<std::vector<int>>(), linking);
    EXPECT_EQ(v.at("layers"), direct.layers[i]);
  }
  EXPECT_EQ(j.at("volumes")[0].at("name"), "rod");
  EXPECT_EQ(j.at("volumes")[1].at("name"), "tube");

  // A triangulation for every face, its points on the model and inside its bounding box.
  const CadPreview& p = s.preview();
  ASSERT_EQ(p.faces.size(), direct.topology.faces.size());
  EXPECT_LT((p.bbox_min - Vec3(-0.8, -0.8, 0.0)).norm(), 1e-5);
  EXPECT_LT((p.bbox_max - Vec3(0.8, 0.8, 2.0)).norm(), 1e-5);
  const double tol = 1e-6 * direct.topology.model_size;
  for (const CadFaceTriangulation& f : p.faces) {
    EXPECT_TRUE(direct.topology.faces.count(f.face)) << f.face;
    EXPECT_GT(f.triangles.size(), 10u) << "face " << f.face;
    for (const auto& t : f.triangles)
      for (Index k : t) ASSERT_TRUE(k >= 0 && k < static_cast<Index>(f.points.size()));
    for (const Vec3& x : f.points) {
      EXPECT_LT(rod_in_tube_distance(x), tol) << "face " << f.face << " point " << x.transpose();
      EXPECT_TRUE((x.array() >= p.bbox_min.array() - tol).all() &&
                  (x.array() <= p.bbox_max.array() + tol).all());
    }
  }
  // Each face's role in each of its volumes; the face between rod and tube is linking in both.
  std::map<int, std::vector<std::string>> roles;
  for (const auto& f : j.at("faces"))
    for (const auto& r : f.at("roles")) roles[f.at("face").get<int>()].push_back(r.at("role"));
  const CadVolumeClass &rod = direct.volumes[0], &tube = direct.volumes[1];
  EXPECT_EQ(roles[rod.source], std::vector<std::string>{"source"});
  EXPECT_EQ(roles[tube.target], std::vector<std::string>{"target"});
  int shared = 0;
  for (const auto& [f, r] : roles)
    if (r.size() == 2) {
      ++shared;
      EXPECT_EQ(r, (std::vector<std::string>{"linking", "linking"}));
    }
  EXPECT_EQ(shared, 1);
  // The rod's caps lie on z = 0 and z = 2.
  for (const CadFaceTriangulation& f : p.faces)
    if (f.face == rod.source || f.face == rod.target) {
      const double z = f.points.front().z();
      EXPECT_TRUE(std::abs(z) < tol || std::abs(z - 2.0) < tol);
      for (const Vec3& x : f.points) EXPECT_NEAR(x.z(), z, tol);
    }
}

TEST(ServeCad, RodInTubeMeshesAsTheCli) {
  const CadSweepSpec spec = cad_example("rod_in_tube.step");
  serve::CadSession s(spec, "rod_in_tube");
  EXPECT_FALSE(s.json().at("meshed"));
  const serve::CadMeshView& m = s.mesh();
  EXPECT_EQ(&s.mesh(), &m);                       // meshed once
  const CadSweepResult direct = sweep_cad(spec);  // what `rigidsweep sweep` writes
  EXPECT_EQ(m.result().mesh.n_hexes(), direct.mesh.n_hexes());
  ASSERT_EQ(m.result().volumes.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(m.result().volumes[i].hexes, direct.volumes[i].hexes);
    EXPECT_EQ(m.result().volumes[i].hexes, m.result().volumes[i].source_quads * m.result().volumes[i].layers);
  }
  const serve::Json j = m.json();
  EXPECT_EQ(j.at("hexes").size(), 8 * static_cast<std::size_t>(direct.mesh.n_hexes()));
  EXPECT_EQ(j.at("scaled_jacobian").size(), static_cast<std::size_t>(direct.mesh.n_hexes()));
  EXPECT_EQ(j.at("n_inverted"), 0);
  EXPECT_EQ(j.at("report").at("hexes").at("hexes"), direct.mesh.n_hexes());
  // Outlines: the rod's source circle and the tube's two, at z = 0 or z = 2.
  EXPECT_EQ(j.at("outlines").at("source").size(), 3u);
  EXPECT_EQ(j.at("outlines").at("target").size(), 3u);
  for (const char* k : {"source", "target"})
    for (const auto& loop : j.at("outlines").at(k)) {
      EXPECT_GT(loop.size(), 8u);
      const double z0 = loop[0][2].get<double>();
      for (const auto& q : loop) EXPECT_NEAR(q[2].get<double>(), z0, 1e-9);
    }
  EXPECT_TRUE(s.json().at("meshed"));
}

TEST(ServeCad, BoxBossIsShownAsNotSweepable) {
  serve::CadSession s(cad_example("box_boss.step"), "box_boss");  // opens: nothing thrown
  const serve::Json j = s.json();
  ASSERT_EQ(j.at("volumes").size(), 1u);
  const serve::Json& v = j.at("volumes")[0];
  EXPECT_FALSE(v.at("sweepable"));
  EXPECT_EQ(j.at("sweepable_volumes"), 0);
  const std::string reason = v.at("reason");
  EXPECT_NE(reason.find("face "), std::string::npos) << reason;
  for (const auto& f : j.at("faces")) {
    EXPECT_GT(f.at("triangles").size(), 0u);
    EXPECT_EQ(f.at("roles")[0].at("role"), "unsweepable");
  }
  try {
    s.mesh();
    ADD_FAILURE() << "box_boss was meshed";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot be swept"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(s.json().at("meshed"));  // and the session still answers
}

TEST(ServeCad, MissingAndNonCadFiles) {
  EXPECT_THROW(serve::CadSession(cad_example("no_such.step"), "x"), IoError);
  CadSweepSpec spec;
  spec.file = (std::filesystem::path(RIGIDSWEEP_SOURCE_DIR) / "examples/bar.obj").string();
  EXPECT_THROW(serve::CadSession(spec, "x"), InvalidInputError);
}
#endif  // RIGIDSWEEP_HAVE_GMSH

}  // namespace
}  // namespace rigidsweep
