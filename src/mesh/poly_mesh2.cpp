#include <algorithm>
#include <limits>
#include <rigidsweep/mesh/poly_mesh2.hpp>

namespace rigidsweep {

bool PolyMesh2::all_triangles() const noexcept {
  return std::all_of(faces.begin(), faces.end(), [](const Face& f) { return f.size() == 3; });
}

bool PolyMesh2::all_quads() const noexcept {
  return std::all_of(faces.begin(), faces.end(), [](const Face& f) { return f.size() == 4; });
}

double signed_area(const Face& f, std::span<const Vec2> x) {
  // Shoelace about the first vertex: exact for triangles, the bilinear quad's area for quads.
  const Vec2& p0 = x[static_cast<std::size_t>(f[0])];
  double twice = 0.0;
  for (int k = 1; k + 1 < f.size(); ++k) {
    twice += cross2(x[static_cast<std::size_t>(f[k])] - p0, x[static_cast<std::size_t>(f[k + 1])] - p0);
  }
  return 0.5 * twice;
}

double bbox_diagonal(std::span<const Vec2> x) {
  if (x.size() < 2) return 0.0;
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = -lo;
  for (const Vec2& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  return (hi - lo).norm();
}

}  // namespace rigidsweep
