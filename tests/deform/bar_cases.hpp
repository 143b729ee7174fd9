#pragma once
// Procedural bar-bending cases shared by the deformation tests.
#include <cmath>
#include <numbers>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <span>
#include <vector>

namespace rigidsweep::test {

enum class Elements { triangles, quads, mixed };

/// A 4:1 bar [0,4]×[0,1] of nx × ny cells.
inline PolyMesh2 make_bar(Elements kind, Index nx = 40, Index ny = 10) {
  PolyMesh2 q = make_grid(nx, ny, Vec2(0, 0), Vec2(4, 1));
  PolyMesh2 m = kind == Elements::quads       ? q
                : kind == Elements::triangles ? split_quads(q, DiagonalRule::alternate)
                                              : split_quads(q, DiagonalRule::alternate, 3);
  validate_mesh(m);
  return m;
}

/// A rigid motion: rotation by `deg` degrees about `c`, then translation by `t`.
inline Vec2 rigid(const Vec2& p, double deg, const Vec2& c, const Vec2& t) {
  const double a = deg * std::numbers::pi / 180.0;
  const Vec2 d = p - c;
  return c + Vec2(std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y()) + t;
}

/// Left end fixed; the right end placed rigidly where an isometric bend by `deg` of the centre
/// line would put it (a circular arc of the bar's length).
inline std::vector<Handle> bend_handles(const PolyMesh2& bar, double deg) {
  const double theta = deg * std::numbers::pi / 180.0;
  const double r = 4.0 / theta;  // arc radius of the centre line y = 0.5
  const Vec2 centre(0.0, 0.5 + r);
  const Vec2 end_target = centre + r * Vec2(std::sin(theta), -std::cos(theta));
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12) h.push_back({v, p});
    if (p.x() > 4.0 - 1e-12) h.push_back({v, rigid(p, deg, Vec2(4.0, 0.5), end_target - Vec2(4.0, 0.5))});
  }
  return h;
}

/// Handles split into the vertex list and the target list a Deformer takes.
struct SplitHandles {
  std::vector<Index> vertices;
  std::vector<Vec2> targets;
};
inline SplitHandles split(const std::vector<Handle>& h) {
  SplitHandles s;
  for (const Handle& x : h) {
    s.vertices.push_back(x.vertex);
    s.targets.push_back(x.position);
  }
  return s;
}

/// Sum of the signed element areas at positions x.
inline double total_area(const PolyMesh2& m, std::span<const Vec2> x) {
  double a = 0;
  for (const Face& f : m.faces) a += signed_area(f, x);
  return a;
}

}  // namespace rigidsweep::test
