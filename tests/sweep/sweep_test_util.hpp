#pragma once
// Shared helpers of the sweep tests: outlines and an independent hex scaled Jacobian (Verdict's
// nine samples, written from the definition in docs/METHOD.md §6.5, not from quality/).
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <vector>

namespace rigidsweep::test {

inline Loop2 circle_loop(int n, double r, Vec2 c = Vec2::Zero(), double start = 0.0) {
  Loop2 l;
  for (int i = 0; i < n; ++i) {
    const double a = start + 2.0 * std::numbers::pi * i / n;
    l.push_back(c + r * Vec2(std::cos(a), std::sin(a)));
  }
  return l;
}

/// Axis-aligned square of half-width h about c, counter-clockwise from the lower-left corner.
inline Loop2 square_loop(double h, Vec2 c = Vec2::Zero()) {
  return {c + Vec2(-h, -h), c + Vec2(h, -h), c + Vec2(h, h), c + Vec2(-h, h)};
}

/// Five-point star, tips at radius ro, inner corners at ri, first tip at 90°.
inline Loop2 star_loop(double ro, double ri, int points = 5) {
  Loop2 l;
  for (int i = 0; i < 2 * points; ++i) {
    const double a = std::numbers::pi / 2 + std::numbers::pi * i / points;
    const double r = i % 2 == 0 ? ro : ri;
    l.push_back(r * Vec2(std::cos(a), std::sin(a)));
  }
  return l;
}

/// Distance from p to the closed polyline.
inline double distance_to_loop(const Vec2& p, const Loop2& loop) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < loop.size(); ++i) {
    const Vec2& a = loop[i];
    const Vec2& b = loop[(i + 1) % loop.size()];
    const Vec2 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
  }
  return best;
}

inline double scaled_det(const Vec3& a, const Vec3& b, const Vec3& c) {
  const double l = a.norm() * b.norm() * c.norm();
  return l > 0.0 ? a.dot(b.cross(c)) / l : 0.0;
}

/// Verdict's hex scaled Jacobian: min over the 8 corners and the centre.
inline double hex_sj(const std::array<Vec3, 8>& p) {
  static constexpr int nb[8][3] = {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7},
                                   {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}};
  double m = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 8; ++c)
    m = std::min(m, scaled_det(p[nb[c][0]] - p[c], p[nb[c][1]] - p[c], p[nb[c][2]] - p[c]));
  const Vec3 x1 = (p[1] - p[0]) + (p[2] - p[3]) + (p[5] - p[4]) + (p[6] - p[7]);
  const Vec3 x2 = (p[3] - p[0]) + (p[2] - p[1]) + (p[7] - p[4]) + (p[6] - p[5]);
  const Vec3 x3 = (p[4] - p[0]) + (p[5] - p[1]) + (p[6] - p[2]) + (p[7] - p[3]);
  return std::min(m, scaled_det(x1, x2, x3));
}

struct HexFigures {
  double min_sj = std::numeric_limits<double>::infinity();
  int inverted = 0;
};

inline HexFigures hex_figures(const HexMesh& m) {
  HexFigures f;
  for (const Hex& h : m.hexes) {
    std::array<Vec3, 8> p;
    for (int k = 0; k < 8; ++k)
      p[static_cast<std::size_t>(k)] = m.nodes[static_cast<std::size_t>(h[static_cast<std::size_t>(k)])];
    const double s = hex_sj(p);
    f.min_sj = std::min(f.min_sj, s);
    if (!(s > 0.0)) ++f.inverted;
  }
  return f;
}

}  // namespace rigidsweep::test
