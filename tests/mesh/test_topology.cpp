#include <gtest/gtest.h>

#include <algorithm>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <string>

#include "test_util.hpp"

namespace rigidsweep {
namespace {

PolyMesh2 two_triangles() {
  PolyMesh2 m;
  m.points = {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  m.faces = {Face::tri(0, 1, 2), Face::tri(0, 2, 3)};
  return m;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InvalidMeshError& e) {
    return e.what();
  }
  return "";
}

using test::contains;

TEST(Validation, AcceptsAGridAndCountsNothing) {
  PolyMesh2 m = make_grid(4, 3);
  const ValidationReport r = validate_mesh(m);
  EXPECT_EQ(r.flipped_faces, 0);
  EXPECT_EQ(r.n_components, 1);
}

TEST(Validation, OrientsClockwiseAndInconsistentFacesCounterClockwise) {
  PolyMesh2 m = split_quads(make_grid(3, 3));
  std::swap(m.faces[4].v[1], m.faces[4].v[2]);  // one face against its neighbours
  PolyMesh2 all_cw = m;
  for (Face& f : all_cw.faces) std::swap(f.v[1], f.v[2]);
  for (PolyMesh2* p : {&m, &all_cw}) {
    const ValidationReport r = validate_mesh(*p);
    EXPECT_GT(r.flipped_faces, 0);
    EXPECT_FALSE(r.notes.empty());
    for (const Face& f : p->faces) EXPECT_GT(signed_area(f, p->points), 0.0);
  }
  PolyMesh2 strict = split_quads(make_grid(2, 2));
  std::swap(strict.faces[0].v[1], strict.faces[0].v[2]);
  ValidationOptions o;
  o.fix_orientation = false;
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(strict, o); }), "element 0"));
}

TEST(Validation, NamesTheBadElement) {
  PolyMesh2 m = two_triangles();
  m.faces[1] = Face::tri(0, 2, 7);
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "element 1 refers to vertex 7"));
  m = two_triangles();
  m.faces[1] = Face::tri(0, -2, 3);
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "element 1 refers to vertex -2"));
  m = two_triangles();
  m.faces[0] = Face::tri(0, 1, 1);
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "element 0 uses vertex 1 twice"));
  m = two_triangles();
  m.points[2] = Vec2(0.5, 0.5);  // element 0 becomes (0,0) (1,0) (0.5,0.5): fine; make it degenerate:
  m.points[2] = Vec2(2, 0);
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "element 0 is degenerate"));
  m = two_triangles();
  m.points[1] = Vec2(std::nan(""), 0);
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "vertex 1 has a non-finite"));
  m = PolyMesh2{};
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "empty"));
}

TEST(Validation, RejectsNonManifoldEdgesAndVertices) {
  PolyMesh2 m = two_triangles();
  m.points.push_back(Vec2(2, 2));
  m.faces.push_back(Face::tri(0, 2, 4));  // a third element on edge (0, 2)
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "edge (0, 2) is shared by 3 elements"));

  PolyMesh2 bowtie;
  bowtie.points = {Vec2(0, 0), Vec2(1, -1), Vec2(1, 1), Vec2(-1, 1), Vec2(-1, -1)};
  bowtie.faces = {Face::tri(0, 1, 2), Face::tri(0, 3, 4)};
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(bowtie); }), "vertex 0 is non-manifold"));
}

TEST(Validation, RejectsNonConvexQuadsAndIsolatedVertices) {
  PolyMesh2 m;
  m.points = {Vec2(0, 0), Vec2(2, 0), Vec2(0.5, 0.5), Vec2(0, 2)};
  m.faces = {Face::quad(0, 1, 2, 3)};
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(m); }), "quad 0 is not convex at vertex 2"));
  PolyMesh2 iso = two_triangles();
  iso.points.push_back(Vec2(5, 5));
  EXPECT_TRUE(contains(error_of([&] { validate_mesh(iso); }), "vertex 4 is not used"));
  ValidationOptions o;
  o.allow_isolated_vertices = true;
  EXPECT_EQ(validate_mesh(iso, o).isolated_vertices, 1);
}

TEST(Topology, AnnulusHasAnOuterLoopAndAHole) {
  PolyMesh2 m = make_annulus(24, 3, 0.5, 1.0);
  validate_mesh(m);
  const MeshTopology t = build_topology(m);
  ASSERT_EQ(t.boundary_loops.size(), 2u);
  EXPECT_TRUE(t.loop_is_outer[0]);
  EXPECT_FALSE(t.loop_is_outer[1]);
  EXPECT_EQ(t.boundary_loops[0].size(), 24u);
  EXPECT_EQ(t.boundary_loops[1].size(), 24u);
  for (Index v : t.boundary_loops[0]) EXPECT_NEAR(m.points[static_cast<std::size_t>(v)].norm(), 1.0, 1e-12);
  for (Index v : t.boundary_loops[1]) EXPECT_NEAR(m.points[static_cast<std::size_t>(v)].norm(), 0.5, 1e-12);
}

TEST(Topology, OneRingsAreCounterClockwise) {
  PolyMesh2 m = split_quads(make_grid(4, 4));
  validate_mesh(m);
  const MeshTopology t = build_topology(m);
  for (Index v = 0; v < m.n_vertices(); ++v) {
    const auto& ring = t.one_rings[static_cast<std::size_t>(v)];
    const auto& faces = t.vertex_faces[static_cast<std::size_t>(v)];
    const bool boundary = t.is_boundary_vertex[static_cast<std::size_t>(v)];
    EXPECT_EQ(ring.size(), faces.size() + (boundary ? 1 : 0)) << "vertex " << v;
    const Vec2 c = m.points[static_cast<std::size_t>(v)];
    for (std::size_t i = 0; i + 1 < ring.size(); ++i) {
      const Vec2 a = m.points[static_cast<std::size_t>(ring[i])] - c,
                 b = m.points[static_cast<std::size_t>(ring[i + 1])] - c;
      EXPECT_GT(cross2(a, b), 0.0) << "vertex " << v << " sector " << i;
    }
  }
}

TEST(Topology, CornersOfAGridAreItsFourCorners) {
  PolyMesh2 m = make_grid(5, 3);
  validate_mesh(m);
  std::vector<Index> c = boundary_corners(m, build_topology(m));
  std::sort(c.begin(), c.end());
  EXPECT_EQ(c, (std::vector<Index>{0, 5, 18, 23}));
}

TEST(Topology, CountsComponents) {
  PolyMesh2 m = two_triangles();
  const Index n = m.n_vertices();
  for (Index v = 0; v < n; ++v) m.points.push_back(m.points[static_cast<std::size_t>(v)] + Vec2(3, 0));
  m.faces.push_back(Face::tri(4, 5, 6));
  m.faces.push_back(Face::tri(4, 6, 7));
  EXPECT_EQ(validate_mesh(m).n_components, 2);
  const MeshTopology t = build_topology(m);
  EXPECT_EQ(t.n_components, 2);
  EXPECT_EQ(t.boundary_loops.size(), 2u);
  EXPECT_EQ(t.component_of_vertex[5], 1);
}

}  // namespace
}  // namespace rigidsweep
