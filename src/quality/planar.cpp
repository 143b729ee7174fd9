#include <algorithm>
#include <cmath>
#include <numbers>
#include <rigidsweep/quality/planar.hpp>

namespace rigidsweep {
namespace {
const Vec2& at(std::span<const Vec2> x, Index i) {
  return x[static_cast<std::size_t>(i)];
}
}  // namespace

bool is_valid_element(const Face& f, std::span<const Vec2> x) {
  const int n = f.size();
  if (n == 3) return signed_area(f, x) > 0.0;
  for (int k = 0; k < n; ++k) {
    const Vec2& v = at(x, f[k]);
    if (!(cross2(at(x, f.next(k)) - v, at(x, f.prev(k)) - v) > 0.0)) return false;
  }
  return true;
}

std::vector<Index> inverted_elements(const PolyMesh2& mesh, std::span<const Vec2> x) {
  std::vector<Index> bad;
  for (Index f = 0; f < mesh.n_faces(); ++f) {
    if (!is_valid_element(mesh.faces[static_cast<std::size_t>(f)], x)) bad.push_back(f);
  }
  return bad;
}

AreaRatioRange area_ratio_range(const PolyMesh2& rest, std::span<const Vec2> x) {
  AreaRatioRange r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  if (rest.faces.empty()) return AreaRatioRange{};
  for (const Face& f : rest.faces) {
    const double q = signed_area(f, x) / signed_area(f, rest.points);
    r.min = std::min(r.min, q);
    r.max = std::max(r.max, q);
  }
  return r;
}

double planar_scaled_jacobian(const Face& f, std::span<const Vec2> x) {
  // Triangles: Verdict's 2/sqrt(3) normalisation, so the equilateral triangle scores 1.
  const double scale = f.size() == 3 ? 2.0 / std::sqrt(3.0) : 1.0;
  double worst = std::numeric_limits<double>::infinity();
  for (int k = 0; k < f.size(); ++k) {
    const Vec2& v = at(x, f[k]);
    const Vec2 a = at(x, f.next(k)) - v;
    const Vec2 b = at(x, f.prev(k)) - v;
    const double len = a.norm() * b.norm();
    const double sj = len > 0.0 ? cross2(a, b) / len : 0.0;
    worst = std::min(worst, sj * scale);
  }
  return std::clamp(worst, -1.0, 1.0);
}

double min_angle_deg(const Face& f, std::span<const Vec2> x) {
  double worst = std::numeric_limits<double>::infinity();
  for (int k = 0; k < f.size(); ++k) {
    const Vec2& v = at(x, f[k]);
    const Vec2 a = at(x, f.next(k)) - v;
    const Vec2 b = at(x, f.prev(k)) - v;
    worst = std::min(worst, std::atan2(cross2(a, b), a.dot(b)) * 180.0 / std::numbers::pi);
  }
  return worst;
}

}  // namespace rigidsweep
