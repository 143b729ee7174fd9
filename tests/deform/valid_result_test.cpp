// Tests of make_deform_valid() (docs/DEFORM.md "Valid results"): a deformation's inverted elements
// untangled with the handles fixed bit for bit, or the raw result kept and the element named.
// Validity is recomputed here from corner cross products.
#include <gtest/gtest.h>

#include <rigidsweep/deform/valid_result.hpp>
#include <rigidsweep/error.hpp>
#include <set>
#include <string>
#include <vector>

#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

std::vector<Index> invalid_faces(const PolyMesh2& m, const std::vector<Vec2>& x) {
  std::vector<Index> bad;
  for (Index i = 0; i < m.n_faces(); ++i) {
    const Face& f = m.faces[sz(i)];
    bool ok = true;
    for (int k = 0; k < f.size(); ++k) {
      const Vec2& p = x[sz(f[k])];
      const Vec2 a = x[sz(f.next(k))] - p, b = x[sz(f.prev(k))] - p;
      ok = ok && a.x() * b.y() - a.y() * b.x() > 0.0;
    }
    if (!ok) bad.push_back(i);
  }
  return bad;
}

PolyMesh2 quad_grid(int n) {
  PolyMesh2 m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.points.emplace_back(double(i) / n, double(j) / n);
  auto id = [&](int i, int j) { return static_cast<Index>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      m.faces.push_back(Face::quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)));
  return m;
}

/// A result as the deformer would return it at positions x (its own counts, computed here).
DeformResult result_at(const PolyMesh2& m, std::vector<Vec2> x) {
  DeformResult r;
  r.positions = std::move(x);
  r.inverted_elements = invalid_faces(m, r.positions);
  r.inverted_count = static_cast<Index>(r.inverted_elements.size());
  return r;
}

TEST(DeformValid, FoldedResultIsUntangledWithTheHandlesBitExact) {
  const int n = 8;
  const PolyMesh2 m = quad_grid(n);
  auto id = [&](int i, int j) { return static_cast<Index>(j * (n + 1) + i); };
  std::vector<Index> handles;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i)
      if (i == 0 || j == 0 || i == n || j == n) handles.push_back(id(i, j));
  handles.push_back(id(2, 2));  // an interior handle, moved a little
  std::vector<Vec2> x = m.points;
  x[sz(id(2, 2))] += Vec2(0.01, 0.02);
  x[sz(id(4, 4))] = m.points[sz(id(6, 5))];  // a free vertex dragged over two neighbours
  x[sz(id(5, 4))] = m.points[sz(id(3, 3))];
  DeformResult r = result_at(m, x);
  const Index before = r.inverted_count;
  ASSERT_GT(before, 0);

  const ValidResultReport rep = make_deform_valid(m, r, handles);
  EXPECT_TRUE(rep.attempted);
  EXPECT_TRUE(rep.success) << rep.message;
  EXPECT_EQ(rep.status, UntangleStatus::untangled);
  EXPECT_EQ(rep.inverted_before, before);
  EXPECT_EQ(rep.inverted_after, 0);
  EXPECT_EQ(rep.fixed_vertices, static_cast<Index>(handles.size()));
  EXPECT_LT(rep.min_quality_before, 0.0);
  EXPECT_GT(rep.min_quality_after, 0.0);
  EXPECT_GT(rep.max_move, 0.0);
  EXPECT_EQ(rep.element, -1);
  EXPECT_TRUE(invalid_faces(m, r.positions).empty());
  EXPECT_EQ(r.inverted_count, 0);
  EXPECT_TRUE(r.inverted_elements.empty());
  EXPECT_GT(r.area_ratio_min, 0.0);
  for (Index h : handles) {
    EXPECT_EQ(r.positions[sz(h)].x(), x[sz(h)].x()) << "handle " << h;
    EXPECT_EQ(r.positions[sz(h)].y(), x[sz(h)].y()) << "handle " << h;
  }
  EXPECT_NO_THROW(require_valid(rep));
}

TEST(DeformValid, NothingInvertedIsLeftAlone) {
  const PolyMesh2 m = quad_grid(4);
  std::vector<Vec2> x = m.points;
  for (Vec2& p : x) p = Vec2(2.0 * p.x() + 0.3 * p.y(), p.y());
  DeformResult r = result_at(m, x);
  const ValidResultReport rep = make_deform_valid(m, r, std::vector<Index>{0, 24});
  EXPECT_FALSE(rep.attempted);
  EXPECT_TRUE(rep.success);
  EXPECT_EQ(rep.status, UntangleStatus::already_valid);
  EXPECT_GT(rep.min_quality_before, 0.0);
  EXPECT_EQ(rep.min_quality_before, rep.min_quality_after);
  EXPECT_EQ(r.positions, x);
}

TEST(DeformValid, ImpossibleKeepsTheRawResultAndNamesTheElement) {
  // Two squares as four triangles; every vertex but 1 is a handle and the right square is mirrored
  // over x = 1: no position of vertex 1 makes all its triangles positive.
  PolyMesh2 m;
  m.points = {{0, 0}, {1, 0}, {1, 1}, {0, 1}, {2, 0}, {2, 1}};
  m.faces = {Face::tri(0, 1, 2), Face::tri(0, 2, 3), Face::tri(1, 4, 5), Face::tri(1, 5, 2)};
  std::vector<Vec2> x = m.points;
  x[4] = Vec2(-1, 0);
  x[5] = Vec2(-1, 1);
  DeformResult r = result_at(m, x);
  ASSERT_GT(r.inverted_count, 0);
  const std::vector<Index> raw_inverted = r.inverted_elements;
  std::vector<Handle> handles;
  for (Index v : {0, 2, 3, 4, 5}) handles.push_back(Handle{v, x[sz(v)]});

  const ValidResultReport rep = make_deform_valid(m, r, handles);
  EXPECT_TRUE(rep.attempted);
  EXPECT_FALSE(rep.success);
  EXPECT_EQ(rep.status, UntangleStatus::boundary_obstruction);
  ASSERT_FALSE(rep.obstructions.empty());
  EXPECT_GE(rep.element, 0);
  EXPECT_LT(rep.element, m.n_faces());
  EXPECT_NE(rep.message.find("no valid result (element " + std::to_string(rep.element) + ")"),
            std::string::npos)
      << rep.message;
  EXPECT_NE(rep.message.find("vertex 1"), std::string::npos) << rep.message;
  EXPECT_EQ(r.positions, x);  // the raw result, untouched
  EXPECT_EQ(r.inverted_elements, raw_inverted);
  try {
    require_valid(rep);
    ADD_FAILURE() << "require_valid did not throw";
  } catch (const NoValidResultError& e) {
    EXPECT_EQ(e.element(), rep.element);
    EXPECT_EQ(std::string(e.what()), rep.message);
  }
}

TEST(DeformValid, BadArgumentsThrow) {
  const PolyMesh2 m = quad_grid(2);
  DeformResult r;
  r.positions.assign(3, Vec2::Zero());  // 3 positions for 9 vertices
  EXPECT_THROW(make_deform_valid(m, r, std::vector<Index>{0}), InvalidInputError);
  DeformResult ok = result_at(m, m.points);
  UntangleOptions bad;
  bad.max_inner = 0;
  EXPECT_THROW(make_deform_valid(m, ok, std::vector<Index>{0}, bad), InvalidInputError);
}

}  // namespace
}  // namespace rigidsweep
