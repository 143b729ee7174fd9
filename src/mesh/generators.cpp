#include <fmt/format.h>

#include <cmath>
#include <numbers>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/generators.hpp>

#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

/// Appends quad (a b c d), reversed if it is clockwise at the given positions.
void add_quad(PolyMesh2& m, Index a, Index b, Index c, Index d) {
  Face f = Face::quad(a, b, c, d);
  if (signed_area(f, m.points) < 0.0) f = Face::quad(a, d, c, b);
  m.faces.push_back(f);
}

}  // namespace

PolyMesh2 make_grid(Index nx, Index ny, const Vec2& lo, const Vec2& hi) {
  if (nx < 1 || ny < 1)
    throw InvalidInputError(fmt::format("a grid needs at least 1×1 cells (got {}×{})", nx, ny));
  if (!(hi.x() > lo.x()) || !(hi.y() > lo.y()))
    throw InvalidInputError(
        fmt::format("the grid rectangle [{}, {}]×[{}, {}] is empty", lo.x(), hi.x(), lo.y(), hi.y()));
  PolyMesh2 m;
  m.points.reserve(sz((nx + 1) * (ny + 1)));
  for (Index j = 0; j <= ny; ++j)
    for (Index i = 0; i <= nx; ++i) {
      // Ends are set exactly so that the outline is exactly the rectangle.
      const double x = i == nx ? hi.x() : lo.x() + (hi.x() - lo.x()) * i / nx;
      const double y = j == ny ? hi.y() : lo.y() + (hi.y() - lo.y()) * j / ny;
      m.points.emplace_back(x, y);
    }
  for (Index j = 0; j < ny; ++j)
    for (Index i = 0; i < nx; ++i) {
      const Index a = i + j * (nx + 1);
      m.faces.push_back(Face::quad(a, a + 1, a + nx + 2, a + nx + 1));
    }
  return m;
}

PolyMesh2 make_ogrid_disk(const OGridOptions& o) {
  const Index n = o.n_core, nr = o.n_radial;
  if (n < 1 || nr < 1)
    throw InvalidInputError(
        fmt::format("an O-grid disk needs n_core >= 1 and n_radial >= 1 (got {}, {})", n, nr));
  if (!(o.radius > 0.0) || !std::isfinite(o.radius))
    throw InvalidInputError(fmt::format("the disk radius must be positive (got {})", o.radius));
  if (!(o.core_fraction > 0.0) || !(o.core_fraction < std::numbers::sqrt2 / 2))
    throw InvalidInputError(
        fmt::format("the O-grid core fraction must lie in (0, 1/sqrt(2)) (got {})", o.core_fraction));
  const double a = o.core_fraction * o.radius;
  PolyMesh2 m;
  const Index nc = n + 1, np = 4 * n;
  for (Index j = 0; j <= n; ++j)
    for (Index i = 0; i <= n; ++i)
      m.points.push_back(o.centre + Vec2(-a + 2.0 * a * i / n, -a + 2.0 * a * j / n));
  // Perimeter index p of the central block (counter-clockwise from (-a, -a)) -> grid vertex.
  auto core = [&](Index p) -> Index {
    p %= np;
    const Index s = p / n, k = p % n;
    switch (s) {
      case 0:
        return k;
      case 1:
        return n + k * nc;
      case 2:
        return (n - k) + n * nc;
      default:
        return (n - k) * nc;
    }
  };
  const double rot = o.start_angle + 0.75 * std::numbers::pi;  // 0 for the default start angle
  for (Index r = 1; r <= nr; ++r) {
    const double w = static_cast<double>(r) / nr;
    for (Index p = 0; p < np; ++p) {
      const double th = o.start_angle + 2.0 * std::numbers::pi * p / np;
      const Vec2 c = o.centre + o.radius * Vec2(std::cos(th), std::sin(th));
      Vec2 q = m.points[sz(core(p))] - o.centre;
      q = Vec2(std::cos(rot) * q.x() - std::sin(rot) * q.y(), std::sin(rot) * q.x() + std::cos(rot) * q.y());
      m.points.push_back(r == nr ? c : Vec2((1.0 - w) * (o.centre + q) + w * c));
    }
  }
  // Rotate the central block with the start angle so the rings do not shear.
  if (rot != 0.0)
    for (Index v = 0; v < nc * nc; ++v) {
      const Vec2 q = m.points[sz(v)] - o.centre;
      m.points[sz(v)] = o.centre + Vec2(std::cos(rot) * q.x() - std::sin(rot) * q.y(),
                                        std::sin(rot) * q.x() + std::cos(rot) * q.y());
    }
  for (Index j = 0; j < n; ++j)
    for (Index i = 0; i < n; ++i) {
      const Index v = i + j * nc;
      m.faces.push_back(Face::quad(v, v + 1, v + nc + 1, v + nc));
    }
  auto ring = [&](Index r, Index p) -> Index { return r == 0 ? core(p) : nc * nc + (r - 1) * np + (p % np); };
  for (Index r = 0; r < nr; ++r)
    for (Index p = 0; p < np; ++p)
      add_quad(m, ring(r, p), ring(r + 1, p), ring(r + 1, p + 1), ring(r, p + 1));
  return m;
}

PolyMesh2 make_annulus(Index n_around, Index n_radial, double r_inner, double r_outer, const Vec2& centre) {
  if (n_around < 3 || n_radial < 1)
    throw InvalidInputError(
        fmt::format("an annulus needs n_around >= 3 and n_radial >= 1 (got {}, {})", n_around, n_radial));
  if (!(r_inner > 0.0) || !(r_outer > r_inner) || !std::isfinite(r_outer))
    throw InvalidInputError(
        fmt::format("an annulus needs 0 < r_inner < r_outer (got {}, {})", r_inner, r_outer));
  PolyMesh2 m;
  for (Index r = 0; r <= n_radial; ++r) {
    const double rad = r == n_radial ? r_outer : r_inner + (r_outer - r_inner) * r / n_radial;
    for (Index j = 0; j < n_around; ++j) {
      const double th = 2.0 * std::numbers::pi * j / n_around;
      m.points.push_back(centre + rad * Vec2(std::cos(th), std::sin(th)));
    }
  }
  auto id = [&](Index r, Index j) { return r * n_around + (j % n_around); };
  for (Index r = 0; r < n_radial; ++r)
    for (Index j = 0; j < n_around; ++j) add_quad(m, id(r, j), id(r + 1, j), id(r + 1, j + 1), id(r, j + 1));
  return m;
}

}  // namespace rigidsweep
