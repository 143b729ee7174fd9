// Max-min shape optimisation by vertex-wise pattern search (docs/SHAPE.md). The objective of a
// vertex is the smallest scaled Jacobian of the corners it changes; boundary vertices on a sliding
// loop move by arc length along their curve and never reach a neighbour.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <rigidsweep/deform/shape_optimize.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/quality/planar.hpp>

#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using util::sz;
constexpr double kInf = std::numeric_limits<double>::infinity();
/// Weight of the mean of a vertex's corners beside their minimum in its score.
constexpr double kMeanWeight = 1e-3;
/// Smallest compass step, relative to the first (a quarter of the shortest edge).
constexpr double kMinStep = 1e-3;

/// A closed polyline by arc length.
struct Curve {
  std::vector<Vec2> p;
  std::vector<double> cum;  // cum[j] = arc length at p[j]; cum.back() = total (closing segment)
  double length = 0.0;

  explicit Curve(const std::vector<Vec2>& pts) : p(pts), cum(pts.size() + 1, 0.0) {
    for (std::size_t j = 0; j < p.size(); ++j) cum[j + 1] = cum[j] + (p[(j + 1) % p.size()] - p[j]).norm();
    length = cum.back();
  }
  double wrap(double s) const {
    s = std::fmod(s, length);
    return s < 0.0 ? s + length : s;
  }
  Vec2 at(double s) const {
    s = wrap(s);
    const auto it = std::upper_bound(cum.begin(), cum.end(), s);
    std::size_t j = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - cum.begin() - 1, 0));
    j = std::min(j, p.size() - 1);
    const double seg = cum[j + 1] - cum[j];
    const double u = seg > 0.0 ? std::clamp((s - cum[j]) / seg, 0.0, 1.0) : 0.0;
    const Vec2& a = p[j];
    const Vec2& b = p[(j + 1) % p.size()];
    return u == 0.0 ? a : (u == 1.0 ? b : Vec2(a + u * (b - a)));
  }
  /// Arc length of the point of the curve nearest q, and the distance.
  std::pair<double, double> project(const Vec2& q) const {
    double best = kInf, s = 0.0;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const Vec2& a = p[j];
      const Vec2& b = p[(j + 1) % p.size()];
      const Vec2 d = b - a;
      const double l2 = d.squaredNorm();
      const double u = l2 > 0.0 ? std::clamp((q - a).dot(d) / l2, 0.0, 1.0) : 0.0;
      const double dist = (a + u * d - q).norm();
      if (dist < best) best = dist, s = cum[j] + u * std::sqrt(l2);
    }
    return {wrap(s), best};
  }
};

struct Slider {
  std::size_t loop = 0;
  std::size_t index = 0;  // position in the loop's node list
};

/// A corner value: the scaled Jacobian of corner k of f (the triangle's normalised so that 60°
/// scores 1; capped at 1 like planar_scaled_jacobian).
double corner_sj(const Face& f, int k, std::span<const Vec2> x) {
  const Vec2& v = x[sz(f[k])];
  const Vec2 a = x[sz(f.next(k))] - v;
  const Vec2 b = x[sz(f.prev(k))] - v;
  const double len = a.norm() * b.norm();
  const double s = len > 0.0 ? cross2(a, b) / len : 0.0;
  return std::min(f.size() == 3 ? s * 2.0 / std::sqrt(3.0) : s, 1.0);
}

class Optimiser {
public:
  Optimiser(const PolyMesh2& mesh, std::vector<Vec2>& x, const ShapeOptions& opt)
      : mesh_(mesh), x_(x), opt_(opt), topo_(build_topology(mesh)), x0_(x) {}

  void setup(std::span<const Index> fixed, std::span<const SlidingLoop> sliding,
             std::span<const Index> region) {
    const Index n = mesh_.n_vertices();
    kind_.assign(sz(n), Kind::free);
    auto check_id = [&](Index v, const char* what) {
      if (v < 0 || v >= n)
        throw InvalidInputError(
            fmt::format("shape optimisation: {} vertex {} out of range (mesh has {} vertices)", what, v, n));
    };
    for (Index v = 0; v < n; ++v)
      if (topo_.vertex_faces[sz(v)].empty()) kind_[sz(v)] = Kind::fixed;
    if (!region.empty()) {
      std::vector<char> in(sz(n), 0);
      for (Index v : region) {
        check_id(v, "region");
        in[sz(v)] = 1;
      }
      for (Index v = 0; v < n; ++v)
        if (!in[sz(v)]) kind_[sz(v)] = Kind::fixed;
    }
    slider_.assign(sz(n), Slider{});
    for (std::size_t l = 0; l < sliding.size(); ++l) {
      const SlidingLoop& L = sliding[l];
      if (L.curve.size() < 2)
        throw InvalidInputError(
            fmt::format("shape optimisation: sliding loop {} has a curve of {} points", l, L.curve.size()));
      curves_.emplace_back(L.curve);
      const Curve& c = curves_.back();
      std::vector<double> s(L.nodes.size());
      double scale = 0.0;
      for (const Vec2& q : L.curve) scale = std::max(scale, q.cwiseAbs().maxCoeff());
      for (std::size_t i = 0; i < L.nodes.size(); ++i) {
        const Index v = L.nodes[i];
        check_id(v, "sliding");
        const auto [si, d] = c.project(x_[sz(v)]);
        if (d > 1e-6 * std::max(c.length, scale))
          throw InvalidInputError(fmt::format(
              "shape optimisation: sliding vertex {} (loop {}) is {:.3g} away from its curve", v, l, d));
        s[i] = si;
        if (opt_.slide_boundary && kind_[sz(v)] == Kind::free && L.nodes.size() >= 3) {
          kind_[sz(v)] = Kind::slide;
          slider_[sz(v)] = {l, i};
        } else if (kind_[sz(v)] == Kind::free) {
          kind_[sz(v)] = Kind::fixed;  // on the outline but not sliding: it stays
        }
      }
      nodes_.push_back(L.nodes);
      param_.push_back(std::move(s));
    }
    for (Index v : fixed) {
      check_id(v, "fixed");
      kind_[sz(v)] = Kind::fixed;
    }
    for (Index fi = 0; fi < mesh_.n_faces(); ++fi)
      if (!is_valid_element(mesh_.faces[sz(fi)], x_))
        throw InvalidInputError(fmt::format(
            "shape optimisation needs a valid mesh, but element {} is inverted or degenerate; untangle first",
            fi));
  }

  ShapeResult run() {
    const auto t0 = std::chrono::steady_clock::now();
    ShapeResult r;
    std::vector<double> q(sz(mesh_.n_faces()));
    auto measure = [&](double& mn, double& mean, Index* worst) {
      mn = kInf;
      double sum = 0.0;
      for (Index f = 0; f < mesh_.n_faces(); ++f) {
        q[sz(f)] = planar_scaled_jacobian(mesh_.faces[sz(f)], x_);
        sum += q[sz(f)];
        if (q[sz(f)] < mn) {
          mn = q[sz(f)];
          if (worst) *worst = f;
        }
      }
      mean = mesh_.n_faces() > 0 ? sum / static_cast<double>(mesh_.n_faces()) : 0.0;
      if (mesh_.n_faces() == 0) mn = 0.0;
    };
    measure(r.min_sj_before, r.mean_sj_before, nullptr);
    std::vector<double> q_rest(sz(mesh_.n_faces()), 1.0);
    if (opt_.rest_level)
      for (Index f = 0; f < mesh_.n_faces(); ++f)
        q_rest[sz(f)] = planar_scaled_jacobian(mesh_.faces[sz(f)], mesh_.points);
    for (Kind k : kind_) {
      if (k != Kind::fixed) ++r.optimised_vertices;
      if (k == Kind::slide) ++r.sliding_vertices;
    }
    double prev_min = r.min_sj_before;
    std::vector<char> active(sz(mesh_.n_vertices()), 0);
    std::vector<Index> order;
    for (int pass = 0; pass < opt_.max_passes && r.optimised_vertices > 0; ++pass) {
      if (opt_.max_seconds > 0.0 && util::seconds_since(t0) > opt_.max_seconds) {
        r.time_limit = true;
        break;
      }
      const double cut = std::min(opt_.good, prev_min + opt_.band);
      order.clear();
      for (Index f = 0; f < mesh_.n_faces(); ++f) {
        if (q[sz(f)] >= cut) continue;
        if (opt_.rest_level && q[sz(f)] >= q_rest[sz(f)] - 1e-9) continue;
        const Face& face = mesh_.faces[sz(f)];
        for (int k = 0; k < face.size(); ++k) {
          const Index v = face[k];
          if (kind_[sz(v)] != Kind::fixed && !active[sz(v)]) active[sz(v)] = 1, order.push_back(v);
        }
      }
      if (order.empty()) break;
      std::vector<double> key(order.size());
      for (std::size_t i = 0; i < order.size(); ++i) key[i] = objective(order[i], x_[sz(order[i])]).first;
      std::vector<std::size_t> idx(order.size());
      std::iota(idx.begin(), idx.end(), 0);
      std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return key[a] < key[b]; });
      for (std::size_t i : idx) {
        r.moves += improve(order[i]);
        active[sz(order[i])] = 0;
      }
      ++r.passes;
      double mn = 0.0, mean = 0.0;
      measure(mn, mean, nullptr);
      const double gain = mn - prev_min;
      prev_min = mn;
      if (pass + 1 >= opt_.min_passes && gain < opt_.tolerance) break;
    }
    measure(r.min_sj_after, r.mean_sj_after, &r.worst_element);
    r.min_edge_ratio = 1.0;
    for (Index v = 0; v < mesh_.n_vertices(); ++v) {
      if (kind_[sz(v)] == Kind::fixed) continue;
      for (Index u : topo_.one_rings[sz(v)]) {
        const double l0 = (x0_[sz(v)] - x0_[sz(u)]).norm();
        if (l0 > 0.0) r.min_edge_ratio = std::min(r.min_edge_ratio, (x_[sz(v)] - x_[sz(u)]).norm() / l0);
      }
    }
    for (std::size_t l = 0; l < curves_.size(); ++l)
      for (Index v : nodes_[l])
        r.max_curve_distance = std::max(r.max_curve_distance, curves_[l].project(x_[sz(v)]).second);
    r.seconds = util::seconds_since(t0);
    return r;
  }

private:
  enum class Kind : unsigned char { fixed, free, slide };

  /// (min, mean) of the corner values that depend on v, with v at p; min = -inf when an edge at v
  /// would be shorter than min_edge_ratio of its length at the start.
  std::pair<double, double> objective(Index v, const Vec2& p) {
    for (Index u : topo_.one_rings[sz(v)]) {
      const double l0 = (x0_[sz(v)] - x0_[sz(u)]).norm();
      if ((p - x_[sz(u)]).norm() < opt_.min_edge_ratio * l0) return {-kInf, -kInf};
    }
    const Vec2 keep = x_[sz(v)];
    x_[sz(v)] = p;
    double mn = kInf, sum = 0.0;
    int count = 0;
    for (Index fi : topo_.vertex_faces[sz(v)]) {
      const Face& f = mesh_.faces[sz(fi)];
      int kv = 0;
      while (f[kv] != v) ++kv;
      const std::array<int, 3> ks{kv, (kv + 1) % f.size(), (kv + f.size() - 1) % f.size()};
      for (int k : ks) {
        const double c = corner_sj(f, k, x_);
        mn = std::min(mn, c);
        sum += c;
        ++count;
      }
    }
    x_[sz(v)] = keep;
    return {mn, count > 0 ? sum / count : 0.0};
  }

  static double score(const std::pair<double, double>& o) { return o.first + kMeanWeight * o.second; }

  /// The first candidate within kTie of the best, if it beats `current` by more than kTie: gains
  /// and ties below round-off would otherwise pick directions by the last bits of the
  /// coordinates, and a scaled or moved copy of the mesh would take another path.
  template <std::size_t N>
  static int pick(const std::array<double, N>& sc, double current) {
    constexpr double kTie = 1e-9;
    const double top = *std::max_element(sc.begin(), sc.end());
    if (!(top > current + kTie)) return -1;
    for (std::size_t k = 0; k < N; ++k)
      if (sc[k] >= top - kTie) return static_cast<int>(k);
    return -1;
  }

  /// Pattern search at v; the number of accepted moves.
  int improve(Index v) {
    double h = kInf;
    for (Index u : topo_.one_rings[sz(v)]) h = std::min(h, (x_[sz(v)] - x_[sz(u)]).norm());
    if (!(h > 0.0) || !std::isfinite(h)) return 0;
    h *= 0.25;
    const double h_min = kMinStep * h;
    auto cur = objective(v, x_[sz(v)]);
    if (cur.first <= 0.0) return 0;  // cannot happen for a valid mesh; never make it worse
    int moves = 0;
    const bool slide = kind_[sz(v)] == Kind::slide;
    static const std::array<Vec2, 8> dirs = [] {
      std::array<Vec2, 8> d;
      for (int k = 0; k < 8; ++k)
        d[k] = Vec2(std::cos(k * 0.25 * 3.141592653589793), std::sin(k * 0.25 * 3.141592653589793));
      return d;
    }();
    int evals = 0;
    // The smoothed position first (centroid of the neighbours; for a sliding node the middle of
    // the arc between its neighbours): a good start the compass steps refine.
    {
      Vec2 p = Vec2::Zero();
      double s_mid = 0.0;
      if (slide) {
        const Slider& sl = slider_[sz(v)];
        const Curve& c = curves_[sl.loop];
        const auto& s = param_[sl.loop];
        const std::size_t m = s.size();
        const double a = s[(sl.index + m - 1) % m];
        s_mid = c.wrap(a + 0.5 * c.wrap(s[(sl.index + 1) % m] - a));
        p = c.at(s_mid);
      } else {
        for (Index u : topo_.one_rings[sz(v)]) p += x_[sz(u)];
        p /= static_cast<double>(topo_.one_rings[sz(v)].size());
      }
      const auto o = objective(v, p);
      ++evals;
      if (o.first >= cur.first && score(o) > score(cur) + 1e-9) {
        x_[sz(v)] = p;
        if (slide) param_[slider_[sz(v)].loop][slider_[sz(v)].index] = s_mid;
        cur = o;
        ++moves;
      }
    }
    // Directions turned by half a step every other round: a max-min objective has kinks where a
    // fixed set of eight directions can all fail.
    bool turned = false;
    while (h >= h_min && evals < 400) {
      const Eigen::Rotation2Dd rot(turned ? 0.125 * 3.141592653589793 : 0.0);
      double best = score(cur);
      Vec2 best_p = x_[sz(v)];
      double best_s = 0.0;
      bool found = false;
      if (slide) {
        const Slider& sl = slider_[sz(v)];
        const Curve& c = curves_[sl.loop];
        const auto& s = param_[sl.loop];
        const std::size_t m = s.size();
        const double si = s[sl.index];
        const double lo = c.wrap(si - s[(sl.index + m - 1) % m]);  // room behind
        const double hi = c.wrap(s[(sl.index + 1) % m] - si);      // room ahead
        std::array<double, 2> sc{-kInf, -kInf};
        std::array<Vec2, 2> ps;
        const std::array<double, 2> ds{h, -h};
        for (int k = 0; k < 2; ++k) {
          if (!(ds[k] < hi && -ds[k] < lo)) continue;
          ps[k] = c.at(si + ds[k]);
          const auto o = objective(v, ps[k]);
          ++evals;
          if (o.first >= cur.first) sc[k] = score(o);
        }
        const int k = pick(sc, best);
        if (k >= 0) best_p = ps[sz(k)], best_s = c.wrap(si + ds[sz(k)]), found = true;
        if (found) {
          param_[sl.loop][sl.index] = best_s;
        }
      } else {
        std::array<double, 8> sc;
        std::array<Vec2, 8> ps;
        for (std::size_t k = 0; k < dirs.size(); ++k) {
          ps[k] = x_[sz(v)] + h * (rot * dirs[k]);
          const auto o = objective(v, ps[k]);
          ++evals;
          sc[k] = o.first >= cur.first ? score(o) : -kInf;
        }
        const int k = pick(sc, best);
        if (k >= 0) best_p = ps[sz(k)], found = true;
      }
      if (found) {
        x_[sz(v)] = best_p;
        cur = objective(v, best_p);
        ++moves;
      } else if (!turned && !slide) {
        turned = true;  // the same step along the turned directions first
        continue;
      } else {
        h *= 0.5;
      }
      turned = false;
    }
    return moves;
  }

  const PolyMesh2& mesh_;
  std::vector<Vec2>& x_;
  const ShapeOptions& opt_;
  MeshTopology topo_;
  std::vector<Vec2> x0_;
  std::vector<Kind> kind_;
  std::vector<Slider> slider_;
  std::vector<Curve> curves_;
  std::vector<std::vector<Index>> nodes_;
  std::vector<std::vector<double>> param_;
};

}  // namespace

void check_options(const ShapeOptions& o) {
  auto bad = [](const std::string& what) { throw InvalidInputError("shape optimisation options: " + what); };
  if (o.max_passes < 0) bad(fmt::format("max_passes must be >= 0 (got {})", o.max_passes));
  if (o.min_passes < 0) bad(fmt::format("min_passes must be >= 0 (got {})", o.min_passes));
  if (!(o.band >= 0.0) || !std::isfinite(o.band)) bad(fmt::format("band must be >= 0 (got {})", o.band));
  if (!(o.good > 0.0 && o.good <= 1.0)) bad(fmt::format("good must be in (0, 1] (got {})", o.good));
  if (!(o.tolerance >= 0.0)) bad(fmt::format("tolerance must be >= 0 (got {})", o.tolerance));
  if (!(o.min_edge_ratio >= 0.0 && o.min_edge_ratio < 1.0))
    bad(fmt::format("min_edge_ratio must be in [0, 1) (got {})", o.min_edge_ratio));
  if (std::isnan(o.max_seconds)) bad("max_seconds is NaN");
}

ShapeResult optimize_shape(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> fixed,
                           std::span<const SlidingLoop> sliding, const ShapeOptions& options,
                           std::span<const Index> region) {
  check_options(options);
  if (x.size() != sz(mesh.n_vertices()))
    throw InvalidInputError(fmt::format("shape optimisation: {} positions for a mesh of {} vertices",
                                        x.size(), mesh.n_vertices()));
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!x[i].allFinite())
      throw InvalidInputError(fmt::format("shape optimisation: vertex {} has a non-finite position", i));
  Optimiser o(mesh, x, options);
  o.setup(fixed, sliding, region);
  return o.run();
}

}  // namespace rigidsweep
