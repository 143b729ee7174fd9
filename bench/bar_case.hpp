#pragma once
// The bar bend shared by bench_deform_bars and bench_speed_vs_cgal, so both time the same problem:
// a 4:1 triangle bar, left end fixed, right end placed rigidly (rotated by 90°) at the end of the
// isometric 90° arc whose centre lies above the bar.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/generators.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/mesh/triangulate.hpp>
#include <vector>

namespace bar_case {

/// The 4×1 bar with about n_vertices vertices: (nx + 1)(ny + 1) ≈ n with nx = 4 ny.
inline rigidsweep::PolyMesh2 bar_with(long n_vertices) {
  using namespace rigidsweep;
  const auto ny = static_cast<Index>(std::max(1.0, std::round((std::sqrt(4.0 * n_vertices) - 1.0) / 4.0)));
  PolyMesh2 m = split_quads(make_grid(4 * ny, ny, Vec2(0, 0), Vec2(4, 1)), DiagonalRule::alternate);
  validate_mesh(m);
  return m;
}

/// Handles: every vertex at x = 0 stays, every vertex at x = 4 goes to the end of the arc of
/// radius 8/π centred at (0, 0.5 + 8/π), rotated by 90°.
inline std::vector<rigidsweep::Handle> bend(const rigidsweep::PolyMesh2& bar) {
  using namespace rigidsweep;
  const double theta = std::numbers::pi / 2, r = 4.0 / theta;
  const Vec2 c(0.0, 0.5 + r), end = c + r * Vec2(std::sin(theta), -std::cos(theta));
  std::vector<Handle> h;
  for (Index v = 0; v < bar.n_vertices(); ++v) {
    const Vec2& p = bar.points[static_cast<std::size_t>(v)];
    if (p.x() < 1e-12) h.push_back({v, p});
    if (p.x() > 4 - 1e-12) {
      const Vec2 d = p - Vec2(4, 0.5);
      h.push_back({v, end + Vec2(-d.y(), d.x())});  // rotated by 90°
    }
  }
  return h;
}

}  // namespace bar_case
