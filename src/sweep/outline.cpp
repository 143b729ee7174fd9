#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/outline.hpp>

namespace rigidsweep {
namespace {

/// Orientation of c relative to the line a-b with a tolerance scaled by the lengths involved.
int orient(const Vec2& a, const Vec2& b, const Vec2& c, double tol) {
  const double v = cross2(b - a, c - a);
  return v > tol ? 1 : (v < -tol ? -1 : 0);
}

bool on_segment(const Vec2& a, const Vec2& b, const Vec2& p, double tol) {
  return p.x() >= std::min(a.x(), b.x()) - tol && p.x() <= std::max(a.x(), b.x()) + tol &&
         p.y() >= std::min(a.y(), b.y()) - tol && p.y() <= std::max(a.y(), b.y()) + tol;
}

/// Closed segments p1-p2 and q1-q2 share a point; returns one such point.
std::optional<Vec2> segments_touch(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2,
                                   double scale) {
  const double tol = 1e-12 * scale * scale;
  const double ltol = 1e-12 * scale;
  const int o1 = orient(p1, p2, q1, tol), o2 = orient(p1, p2, q2, tol);
  const int o3 = orient(q1, q2, p1, tol), o4 = orient(q1, q2, p2, tol);
  if (o1 * o2 < 0 && o3 * o4 < 0) {
    const Vec2 r = p2 - p1, s = q2 - q1;
    const double t = cross2(q1 - p1, s) / cross2(r, s);
    return p1 + t * r;
  }
  if (o1 == 0 && on_segment(p1, p2, q1, ltol)) return q1;
  if (o2 == 0 && on_segment(p1, p2, q2, ltol)) return q2;
  if (o3 == 0 && on_segment(q1, q2, p1, ltol)) return p1;
  if (o4 == 0 && on_segment(q1, q2, p2, ltol)) return p2;
  return std::nullopt;
}

struct Seg {
  std::size_t loop, index;
  Vec2 a, b;
  double xmin, xmax;
};

std::string loop_label(std::string_view what, std::size_t l) {
  return fmt::format("{}[{}]{}", what, l, l == 0 ? " (outer)" : "");
}

}  // namespace

double loop_signed_area(std::span<const Vec2> loop) {
  const std::size_t n = loop.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (std::size_t i = 0; i < n; ++i) twice += cross2(loop[i] - loop[0], loop[(i + 1) % n] - loop[0]);
  return 0.5 * twice;
}

Vec2 loop_centroid(std::span<const Vec2> loop) {
  const std::size_t n = loop.size();
  if (n == 0) return Vec2::Zero();
  Vec2 mean = Vec2::Zero();
  for (const Vec2& p : loop) mean += p;
  mean /= static_cast<double>(n);
  double a = 0.0;
  Vec2 c = Vec2::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 p = loop[i] - mean, q = loop[(i + 1) % n] - mean;
    const double w = cross2(p, q);
    a += w;
    c += w * (p + q);
  }
  if (std::abs(a) <= 1e-300) return mean;
  return mean + c / (3.0 * a);
}

double loop_length(std::span<const Vec2> loop) {
  const std::size_t n = loop.size();
  double len = 0.0;
  for (std::size_t i = 0; i < n && n > 1; ++i) len += (loop[(i + 1) % n] - loop[i]).norm();
  return len;
}

bool point_in_loop(const Vec2& p, std::span<const Vec2> loop) {
  bool inside = false;
  const std::size_t n = loop.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2 &a = loop[i], &b = loop[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
  }
  return inside;
}

void validate_outline(const std::vector<Loop2>& loops, std::string_view what) {
  auto bad = [](const std::string& m) { throw InvalidInputError(m); };
  if (loops.empty()) bad(fmt::format("{}: the outline has no loop", what));
  double scale = 0.0;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const Loop2& loop = loops[l];
    if (loop.size() < 3)
      bad(fmt::format("{}: a loop needs at least 3 points (got {})", loop_label(what, l), loop.size()));
    for (std::size_t i = 0; i < loop.size(); ++i)
      if (!std::isfinite(loop[i].x()) || !std::isfinite(loop[i].y()))
        bad(fmt::format("{}: point {} is not finite", loop_label(what, l), i));
    scale = std::max(scale, bbox_diagonal(loop));
  }
  if (!(scale > 0.0)) bad(fmt::format("{}: every point is the same", what));
  // Squared lengths must neither overflow nor underflow (as for meshes, mesh/topology.hpp).
  if (!(scale <= 1e100) || scale < 1e-100)
    bad(
        fmt::format("{}: the outline spans {:.3g}, outside [1e-100, 1e100] where squared lengths would {} a "
                    "double; scale the coordinates",
                    what, scale, scale > 1.0 ? "overflow" : "underflow"));
  std::vector<Seg> segs;
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const Loop2& loop = loops[l];
    const std::size_t n = loop.size();
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 &a = loop[i], &b = loop[(i + 1) % n];
      if ((b - a).norm() <= 1e-12 * scale)
        bad(fmt::format("{}: segment {} (points {} and {}) has zero length; remove the repeated point{}",
                        loop_label(what, l), i, i, (i + 1) % n,
                        i + 1 == n ? " (do not repeat the first point at the end)" : ""));
      segs.push_back({l, i, a, b, std::min(a.x(), b.x()), std::max(a.x(), b.x())});
    }
  }
  // Crossings: sort by x extent and test the overlapping pairs.
  std::vector<std::size_t> order(segs.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](std::size_t i, std::size_t j) { return segs[i].xmin < segs[j].xmin; });
  const double xtol = 1e-12 * scale;
  for (std::size_t oi = 0; oi < order.size(); ++oi) {
    const Seg& s = segs[order[oi]];
    for (std::size_t oj = oi + 1; oj < order.size() && segs[order[oj]].xmin <= s.xmax + xtol; ++oj) {
      const Seg& r = segs[order[oj]];
      const Seg& p = s.loop < r.loop || (s.loop == r.loop && s.index < r.index) ? s : r;
      const Seg& q = &p == &s ? r : s;
      if (p.loop == q.loop) {
        const std::size_t n = loops[p.loop].size();
        const bool adjacent = q.index == p.index + 1 || (p.index == 0 && q.index == n - 1);
        if (adjacent) {
          // Adjacent segments share one point; they overlap only if the loop folds back.
          const Vec2 shared = q.index == p.index + 1 ? p.b : p.a;
          const Vec2 u = (q.index == p.index + 1 ? p.a : p.b) - shared;
          const Vec2 w = (q.index == p.index + 1 ? q.b : q.a) - shared;
          if (std::abs(cross2(u, w)) <= 1e-12 * u.norm() * w.norm() && u.dot(w) > 0.0)
            bad(fmt::format("{}: segments {} and {} fold back onto each other at point {} ({}, {})",
                            loop_label(what, p.loop), p.index, q.index,
                            q.index == p.index + 1 ? q.index : p.index, shared.x(), shared.y()));
          continue;
        }
        if (auto x = segments_touch(p.a, p.b, q.a, q.b, scale))
          bad(fmt::format("{} intersects itself: segments {} and {} meet at ({:.6g}, {:.6g})",
                          loop_label(what, p.loop), p.index, q.index, x->x(), x->y()));
      } else if (auto x = segments_touch(p.a, p.b, q.a, q.b, scale)) {
        bad(fmt::format(
            "{} and {} touch or cross: segment {} of the first and segment {} of the second meet at "
            "({:.6g}, {:.6g})",
            loop_label(what, p.loop), loop_label(what, q.loop), p.index, q.index, x->x(), x->y()));
      }
    }
  }
  if (loop_signed_area(loops[0]) <= 0.0)
    bad(fmt::format("{}: the outer loop is clockwise; list its points counter-clockwise (reverse them)",
                    loop_label(what, 0)));
  for (std::size_t l = 1; l < loops.size(); ++l) {
    if (!point_in_loop(loops[l][0], loops[0]))
      bad(fmt::format("{}: the hole lies outside the outer loop {}[0]", loop_label(what, l), what));
    for (std::size_t k = 1; k < loops.size(); ++k)
      if (k != l && point_in_loop(loops[l][0], loops[k]))
        bad(fmt::format("{}: the hole lies inside another hole, {}[{}]", loop_label(what, l), what, k));
  }
}

std::vector<Loop2> oriented_outline(std::vector<Loop2> loops) {
  for (std::size_t l = 0; l < loops.size(); ++l) {
    const double a = loop_signed_area(loops[l]);
    if ((l == 0 && a < 0.0) || (l > 0 && a > 0.0)) std::reverse(loops[l].begin(), loops[l].end());
  }
  return loops;
}

}  // namespace rigidsweep
