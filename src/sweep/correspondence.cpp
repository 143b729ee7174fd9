#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/correspondence.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <set>

#include "util/index.hpp"

namespace rigidsweep {
namespace {

constexpr double pi = std::numbers::pi;
constexpr double to_deg = 180.0 / pi;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double forbidden = 1e6;  // a cost that is only paid when nothing else is possible

using util::sz;

/// A closed polyline with arc length, normalisation and interior angles (region on the left).
struct LoopGeom {
  std::vector<Vec2> pts;
  std::vector<double> cum;  // n + 1 entries, cum[n] = length
  double length = 0.0;
  Vec2 centroid = Vec2::Zero();
  double rms = 1.0;
  std::vector<double> angle;  // interior angle at each vertex, (0, 2π)

  explicit LoopGeom(std::vector<Vec2> p) : pts(std::move(p)) {
    const std::size_t n = pts.size();
    cum.assign(n + 1, 0.0);
    for (std::size_t i = 0; i < n; ++i) cum[i + 1] = cum[i] + (pts[(i + 1) % n] - pts[i]).norm();
    length = cum[n];
    centroid = loop_centroid(pts);
    double s = 0.0;
    for (const Vec2& q : pts) s += (q - centroid).squaredNorm();
    rms = std::sqrt(s / static_cast<double>(n));
    if (!(rms > 0.0)) rms = 1.0;
    angle.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 back = pts[(i + n - 1) % n] - pts[i], fwd = pts[(i + 1) % n] - pts[i];
      double a = std::atan2(cross2(fwd, back), fwd.dot(back));
      if (a <= 0.0) a += 2.0 * pi;
      angle[i] = a;
    }
  }
  std::size_t size() const { return pts.size(); }
  Vec2 normalised(const Vec2& p) const { return (p - centroid) / rms; }
  /// Point at arc length s (taken modulo the length).
  Vec2 at(double s) const {
    s = std::fmod(s, length);
    if (s < 0.0) s += length;
    auto it = std::upper_bound(cum.begin(), cum.end(), s);
    std::size_t i = static_cast<std::size_t>(it - cum.begin());
    i = i == 0 ? 0 : i - 1;
    if (i >= pts.size()) i = pts.size() - 1;
    const double len = cum[i + 1] - cum[i];
    const double f = len > 0.0 ? (s - cum[i]) / len : 0.0;
    if (f <= 0.0) return pts[i];
    const Vec2& b = pts[(i + 1) % pts.size()];
    if (f >= 1.0) return b;
    return pts[i] + f * (b - pts[i]);
  }
};

/// A matched pair that fixes the placement: source loop position and target arc length.
struct Anchor {
  std::size_t src = 0;        // index in the source loop
  double arc = 0.0;           // target arc length
  std::ptrdiff_t tvert = -1;  // target vertex, if the anchor is one
};

struct SourceLoop {
  std::vector<Index> nodes;
  std::vector<Index> elems;
  std::vector<bool> corner;
  std::vector<Index> first_face;  // an incident element of each node
};

double wrap(double x, double period) {
  x = std::fmod(x, period);
  return x < 0.0 ? x + period : x;
}

/// Pairs of (source index, target index) minimising the matching cost: order-preserving and
/// cyclic; a source corner may stay unmatched at `skip[i]`, a target corner for free.
std::vector<std::pair<std::size_t, std::size_t>> match_corners_cyclic(
    const std::vector<std::vector<double>>& cost, const std::vector<double>& skip) {
  const std::size_t a = cost.size();
  const std::size_t b = a ? cost[0].size() : 0;
  std::vector<std::pair<std::size_t, std::size_t>> best_pairs;
  if (a == 0) return best_pairs;
  double best = inf;
  for (std::size_t i = 0; i < a; ++i) best = i == 0 ? skip[i] : best + skip[i];  // nothing matched
  if (b == 0) return best_pairs;
  std::vector<std::vector<double>> D(a + 1, std::vector<double>(b + 1));
  std::vector<std::vector<int>> how(a + 1, std::vector<int>(b + 1));
  for (std::size_t r = 0; r < b; ++r) {
    D[0][0] = 0.0;
    for (std::size_t j = 1; j <= b; ++j) D[0][j] = 0.0, how[0][j] = 2;
    for (std::size_t i = 1; i <= a; ++i) {
      D[i][0] = D[i - 1][0] + skip[i - 1];
      how[i][0] = 1;
      for (std::size_t j = 1; j <= b; ++j) {
        double v = D[i - 1][j] + skip[i - 1];
        int h = 1;
        if (D[i][j - 1] < v) v = D[i][j - 1], h = 2;
        const double m = D[i - 1][j - 1] + cost[i - 1][(j - 1 + r) % b];
        if (m < v) v = m, h = 3;
        D[i][j] = v;
        how[i][j] = h;
      }
    }
    if (D[a][b] < best - 1e-12) {
      best = D[a][b];
      best_pairs.clear();
      for (std::size_t i = a, j = b; i > 0 || j > 0;) {
        const int h = how[i][j];
        if (i == 0)
          --j;
        else if (h == 1)
          --i;
        else if (h == 2)
          --j;
        else {
          best_pairs.push_back({i - 1, (j - 1 + r) % b});
          --i, --j;
        }
      }
      std::reverse(best_pairs.begin(), best_pairs.end());
    }
  }
  return best_pairs;
}

/// Assigns corners (preferred positions increasing) to distinct increasing candidates,
/// minimising the summed cost. Returns the candidate of each corner.
std::vector<std::size_t> assign_in_order(std::size_t n_corners, std::size_t n_cand,
                                         const std::function<double(std::size_t, std::size_t)>& cost) {
  const std::size_t M = n_corners, K = n_cand;
  std::vector<std::vector<double>> D(M, std::vector<double>(K, inf));
  std::vector<std::vector<std::size_t>> from(M, std::vector<std::size_t>(K, 0));
  for (std::size_t k = 0; k < K; ++k) D[0][k] = cost(0, k);
  for (std::size_t c = 1; c < M; ++c) {
    double run = inf;
    std::size_t arg = 0;
    for (std::size_t k = 1; k < K; ++k) {
      if (D[c - 1][k - 1] < run) run = D[c - 1][k - 1], arg = k - 1;
      if (run < inf) {
        D[c][k] = run + cost(c, k);
        from[c][k] = arg;
      }
    }
  }
  std::size_t k = 0;
  for (std::size_t j = 1; j < K; ++j)
    if (D[M - 1][j] < D[M - 1][k]) k = j;
  std::vector<std::size_t> out(M);
  for (std::size_t c = M; c-- > 0;) {
    out[c] = k;
    if (c > 0) k = from[c][k];
  }
  return out;
}

/// Best offset δ (fraction of the loop) so that source node i goes to target arc (u_i + δ).
double best_offset(const LoopGeom& s, const LoopGeom& t) {
  const std::size_t m = s.size();
  const std::size_t N = std::clamp<std::size_t>(4 * std::max(m, t.size()), 720, 4096);
  std::vector<Vec2> sn(m);
  for (std::size_t i = 0; i < m; ++i) sn[i] = s.normalised(s.pts[i]);
  double best = inf, best_d = 0.0;
  for (std::size_t k = 0; k < N; ++k) {
    const double d = static_cast<double>(k) / static_cast<double>(N);
    double c = 0.0;
    for (std::size_t i = 0; i < m && c < best; ++i)
      c += (sn[i] - t.normalised(t.at((s.cum[i] / s.length + d) * t.length))).squaredNorm();
    if (c < best) best = c, best_d = d;
  }
  return best_d;
}

/// Cost of putting a target corner of interior angle beta on a node with e elements whose source
/// angle is phi, in units of squared node spacings: forbidden for a reflex corner on a single
/// element; otherwise it prefers element angles near 90° at both ends (the corner's ceiling
/// sin(beta/e), docs/SHAPE.md, and the source's sin(phi/e)). Weighted so that a node up to about two
/// spacings away with the better ceiling wins: the shape stage slides the spacing back.
double suitability(double beta, double phi, Index e) {
  if (e < 1) return forbidden;
  if (beta > pi && e < 2) return forbidden;
  const double ne = static_cast<double>(e);
  const double d = std::max(std::abs(beta / ne - 0.5 * pi), std::abs(phi / ne - 0.5 * pi)) / (0.5 * pi);
  return 16.0 * d * d;
}

std::string corner_kind(double beta) {
  if (beta > pi) return "reflex";
  if (beta < 0.5 * pi) return "sharp convex";
  return "convex";
}

struct LoopResult {
  std::vector<Vec2> targets;
  std::vector<CornerReport> corners;
  std::vector<std::string> notes;
};

/// The one place a corner report is filled: source node i of loop `loop` and, when j >= 0, target
/// vertex j; `target_node` names the target mesh node for CornerMatch::target_mesh.
CornerReport corner_report(Index loop, const SourceLoop& sl, const LoopGeom& s, std::size_t i,
                           const LoopGeom& t, std::ptrdiff_t j, CornerMatch how, Index target_node = -1) {
  CornerReport r;
  r.loop = loop;
  r.source_node = sl.nodes[i];
  r.source_elements = sl.elems[i];
  r.source_angle_deg = s.angle[i] * to_deg;
  r.source_is_corner = sl.corner[i];
  r.how = how;
  const auto tj = static_cast<std::size_t>(j);
  if (j >= 0) {
    r.target_vertex = static_cast<Index>(j);
    r.target_position = t.pts[tj];
    r.target_angle_deg = t.angle[tj] * to_deg;
  }
  const char* plural = r.source_elements == 1 ? "" : "s";
  switch (how) {
    case CornerMatch::source_corner:
      r.note = fmt::format("source corner {} ({} element{}, {:.1f}°) on target corner {} ({:.1f}°, {})",
                           r.source_node, r.source_elements, plural, r.source_angle_deg, j,
                           r.target_angle_deg, corner_kind(t.angle[tj]));
      break;
    case CornerMatch::unmatched:
      r.note = fmt::format(
          "source corner {} ({} elements, {:.1f}°) has no target corner: it lands on a smooth part",
          r.source_node, r.source_elements, r.source_angle_deg);
      break;
    case CornerMatch::nearest_suitable:
    case CornerMatch::nearest_unsuitable: {
      const bool unsuitable = how == CornerMatch::nearest_unsuitable;
      r.note = fmt::format("target corner {} ({:.1f}°, {}) took {}source node {} ({} element{}){}", j,
                           r.target_angle_deg, corner_kind(t.angle[tj]),
                           unsuitable ? "the unsuitable " : "nearest ", r.source_node, r.source_elements,
                           plural, unsuitable ? ": no free node with two or more elements was near" : "");
      break;
    }
    case CornerMatch::target_mesh:
      r.note = fmt::format("source node {} ({} element{}, {:.1f}°) on target mesh node {} ({:.1f}°)",
                           r.source_node, r.source_elements, plural, r.source_angle_deg, target_node,
                           r.target_angle_deg);
      break;
  }
  return r;
}

/// Places the nodes of one source loop on its target loop in four steps: source corners onto
/// target corners, the remaining target corners onto free source nodes, then chord-length
/// placement between the matched pairs (the anchors).
class LoopMatcher {
public:
  LoopMatcher(const SourceLoop& sl, const LoopGeom& s, const LoopGeom& t, Index loop_id,
              const CorrespondenceOptions& opt)
      : sl_(sl),
        s_(s),
        t_(t),
        loop_(loop_id),
        opt_(opt),
        m_(s.size()),
        h_(s.length / static_cast<double>(m_)),
        src_used_(m_, false),
        tgt_used_(t.size(), false) {}

  LoopResult run() {
    std::vector<std::size_t> cs, ct;
    for (std::size_t i = 0; i < m_; ++i)
      if (sl_.corner[i]) cs.push_back(i);
    const double thr = opt_.corner_angle_deg / to_deg;
    for (std::size_t j = 0; j < t_.size(); ++j)
      if (std::abs(t_.angle[j] - pi) > thr) ct.push_back(j);
    match_source_corners(cs, ct);
    std::vector<std::size_t> rest;
    for (std::size_t j : ct)
      if (!tgt_used_[j]) rest.push_back(j);
    if (anchors_.empty())
      assign_without_anchors(rest);
    else if (!rest.empty())
      assign_between_anchors(rest);
    place_between_anchors();
    return std::move(res_);
  }

private:
  void add(std::size_t i, std::ptrdiff_t j, CornerMatch how) {
    res_.corners.push_back(corner_report(loop_, sl_, s_, i, t_, j, how));
  }
  void anchor(std::size_t i, std::size_t j) {
    anchors_.push_back({i, t_.cum[j], static_cast<std::ptrdiff_t>(j)});
    src_used_[i] = true;
  }

  void sort_anchors() {
    std::sort(anchors_.begin(), anchors_.end(),
              [](const Anchor& x, const Anchor& y) { return x.src < y.src; });
  }

  /// Anchor a, the next one (cyclically) and the source and target arc lengths from a to it (the
  /// whole loops for a single anchor).
  struct Span {
    const Anchor& A;
    const Anchor& B;
    double s, t;
  };
  Span span_after(const std::vector<Anchor>& anchors, std::size_t a) const {
    const Anchor& A = anchors[a];
    const Anchor& B = anchors[(a + 1) % anchors.size()];
    if (anchors.size() == 1) return {A, B, s_.length, t_.length};
    return {A, B, wrap(s_.cum[B.src] - s_.cum[A.src], s_.length), wrap(B.arc - A.arc, t_.length)};
  }

  /// Step 1: source corners onto target corners (cyclic, order-preserving); a source corner of a
  /// single element that finds none is an error.
  void match_source_corners(const std::vector<std::size_t>& cs, const std::vector<std::size_t>& ct) {
    std::vector<std::vector<double>> cost(cs.size(), std::vector<double>(ct.size()));
    std::vector<double> skip(cs.size());
    for (std::size_t a = 0; a < cs.size(); ++a) {
      const std::size_t i = cs[a];
      const bool hard = sl_.elems[i] == 1;
      skip[a] = hard ? forbidden : opt_.unmatched_source_corner_cost;
      for (std::size_t b = 0; b < ct.size(); ++b) {
        const std::size_t j = ct[b];
        if (hard && t_.angle[j] >= pi) {
          cost[a][b] = 2.0 * forbidden;  // a single element cannot fill a reflex corner
          continue;
        }
        const double da = s_.angle[i] - t_.angle[j];
        cost[a][b] = (s_.normalised(s_.pts[i]) - t_.normalised(t_.pts[j])).squaredNorm() + 0.25 * da * da;
      }
    }
    for (auto [a, b] : match_corners_cyclic(cost, skip)) {
      if (cost[a][b] >= forbidden) continue;
      const std::size_t i = cs[a], j = ct[b];
      anchor(i, j);
      tgt_used_[j] = true;
      add(i, static_cast<std::ptrdiff_t>(j), CornerMatch::source_corner);
    }
    for (const std::size_t i : cs) {
      if (src_used_[i]) continue;
      if (sl_.elems[i] == 1) {
        throw NoValidResultError(
            fmt::format(
                "source boundary node {} (loop {}) belongs to a single element, {}, so it must land on a "
                "convex corner of the target outline, but no such corner is left for it: element {} would "
                "get "
                "an angle of 180° or more there. Add a corner to the target outline near ({:.4g}, {:.4g}), "
                "or "
                "use a source mesh whose boundary nodes have two or more elements there",
                sl_.nodes[i], loop_, sl_.first_face[i], sl_.first_face[i], s_.pts[i].x(), s_.pts[i].y()),
            sl_.first_face[i]);
      }
      add(i, -1, CornerMatch::unmatched);
    }
  }

  /// Target corner j takes source node i in step 2.
  void assign(std::size_t j, std::size_t i) {
    const bool unsuitable = suitability(t_.angle[j], s_.angle[i], sl_.elems[i]) >= forbidden;
    add(i, static_cast<std::ptrdiff_t>(j),
        unsuitable ? CornerMatch::nearest_unsuitable : CornerMatch::nearest_suitable);
    anchor(i, j);
  }

  [[noreturn]] void too_few(std::size_t corners, std::size_t nodes) const {
    throw NoValidResultError(
        fmt::format("loop {}: a stretch of the target outline has {} corners but the source has only {} free "
                    "boundary nodes "
                    "there; refine the source mesh along its boundary (or remove corners from the target)",
                    loop_, corners, nodes));
  }

  /// Step 2 without anchors: the best rotation of the whole loop gives each target corner a
  /// preferred source arc; the loop is cut in the largest gap between them and the corners take
  /// nodes in order after the cut. No corner at all: the best-aligned start is the one anchor.
  void assign_without_anchors(const std::vector<std::size_t>& rest) {
    const double delta = best_offset(s_, t_);
    if (rest.empty()) {
      anchors_.push_back({0, wrap(s_.cum[0] / s_.length + delta, 1.0) * t_.length, -1});
      return;
    }
    std::vector<double> pref(rest.size());
    for (std::size_t c = 0; c < rest.size(); ++c)
      pref[c] = wrap(t_.cum[rest[c]] / t_.length - delta, 1.0) * s_.length;
    std::vector<double> sorted = pref;
    std::sort(sorted.begin(), sorted.end());
    double gap = -1.0, cut = 0.0;
    for (std::size_t c = 0; c < sorted.size(); ++c) {
      const double a = sorted[c], b = c + 1 < sorted.size() ? sorted[c + 1] : sorted[0] + s_.length;
      if (b - a > gap) gap = b - a, cut = wrap(0.5 * (a + b), s_.length);
    }
    // Corners in order after the cut.
    std::vector<std::size_t> corder(rest.size());
    std::iota(corder.begin(), corder.end(), 0);
    std::sort(corder.begin(), corder.end(), [&](std::size_t x, std::size_t y) {
      return wrap(pref[x] - cut, s_.length) < wrap(pref[y] - cut, s_.length);
    });
    std::vector<std::size_t> nodes(m_);
    std::iota(nodes.begin(), nodes.end(), 0);
    std::sort(nodes.begin(), nodes.end(), [&](std::size_t x, std::size_t y) {
      return wrap(s_.cum[x] - cut, s_.length) < wrap(s_.cum[y] - cut, s_.length);
    });
    if (rest.size() > m_) too_few(rest.size(), m_);
    const auto pick = assign_in_order(rest.size(), m_, [&](std::size_t c, std::size_t k) {
      const std::size_t j = rest[corder[c]], i = nodes[k];
      const double du = (wrap(s_.cum[i] - cut, s_.length) - wrap(pref[corder[c]] - cut, s_.length)) / h_;
      return du * du + suitability(t_.angle[j], s_.angle[i], sl_.elems[i]);
    });
    for (std::size_t c = 0; c < rest.size(); ++c) assign(rest[corder[c]], nodes[pick[c]]);
  }

  /// Step 2 between anchors: the target corners strictly between two consecutive anchors take
  /// the source nodes strictly between them, near their proportional arc position.
  void assign_between_anchors(const std::vector<std::size_t>& rest) {
    sort_anchors();
    const std::vector<Anchor> fixed = anchors_;
    for (std::size_t a = 0; a < fixed.size(); ++a) {
      const Span sp = span_after(fixed, a);
      const Anchor &A = sp.A, &B = sp.B;
      const double span_s = sp.s, span_t = sp.t;
      std::vector<std::size_t> corners;  // target corners strictly inside, in order
      for (std::size_t j : rest) {
        const double d = wrap(t_.cum[j] - A.arc, t_.length);
        if (d > 0.0 && d < span_t) corners.push_back(j);
      }
      if (corners.empty()) continue;
      std::sort(corners.begin(), corners.end(), [&](std::size_t x, std::size_t y) {
        return wrap(t_.cum[x] - A.arc, t_.length) < wrap(t_.cum[y] - A.arc, t_.length);
      });
      std::vector<std::size_t> nodes;  // source nodes strictly inside
      for (std::size_t k = 1; k < m_; ++k) {
        const std::size_t i = (A.src + k) % m_;
        if (fixed.size() > 1 && i == B.src) break;
        nodes.push_back(i);
      }
      if (corners.size() > nodes.size()) too_few(corners.size(), nodes.size());
      const auto pick = assign_in_order(corners.size(), nodes.size(), [&](std::size_t c, std::size_t k) {
        const std::size_t j = corners[c], i = nodes[k];
        const double pref = wrap(t_.cum[j] - A.arc, t_.length) / span_t * span_s;
        const double du = (wrap(s_.cum[i] - s_.cum[A.src], s_.length) - pref) / h_;
        return du * du + suitability(t_.angle[j], s_.angle[i], sl_.elems[i]);
      });
      for (std::size_t c = 0; c < corners.size(); ++c) assign(corners[c], nodes[pick[c]]);
    }
  }

  /// Step 3: chord-length placement between consecutive anchors.
  void place_between_anchors() {
    sort_anchors();
    res_.targets.assign(m_, Vec2::Zero());
    for (std::size_t a = 0; a < anchors_.size(); ++a) {
      const Span sp = span_after(anchors_, a);
      const Anchor &A = sp.A, &B = sp.B;
      const double span_s = sp.s, span_t = sp.t;
      res_.targets[A.src] = A.tvert >= 0 ? t_.pts[static_cast<std::size_t>(A.tvert)] : t_.at(A.arc);
      for (std::size_t k = 1; k < m_; ++k) {
        const std::size_t i = (A.src + k) % m_;
        if (i == B.src) break;
        const double f = wrap(s_.cum[i] - s_.cum[A.src], s_.length) / span_s;
        res_.targets[i] = t_.at(A.arc + f * span_t);
      }
    }
  }

  const SourceLoop& sl_;
  const LoopGeom& s_;
  const LoopGeom& t_;
  Index loop_;
  const CorrespondenceOptions& opt_;
  std::size_t m_;
  double h_;  // mean node spacing
  std::vector<Anchor> anchors_;
  std::vector<bool> src_used_, tgt_used_;
  LoopResult res_;
};

LoopResult match_loop(const SourceLoop& sl, const LoopGeom& s, const LoopGeom& t, Index loop_id,
                      const CorrespondenceOptions& opt) {
  return LoopMatcher(sl, s, t, loop_id, opt).run();
}

/// Pairs target loops with source loops: 0 with 0, holes by centroid (relative to the outer
/// loops) or by order. Returns, for each source loop, its target loop.
std::vector<std::size_t> pair_loops(const std::vector<LoopGeom>& src, const std::vector<LoopGeom>& tgt,
                                    HoleMatching how) {
  const std::size_t n = src.size();
  std::vector<std::size_t> map(n, 0);
  if (how == HoleMatching::order || n <= 2) {
    for (std::size_t i = 0; i < n; ++i) map[i] = i;
    return map;
  }
  std::vector<bool> used_s(n, false), used_t(n, false);
  for (std::size_t done = 1; done < n; ++done) {
    double best = inf;
    std::size_t bi = 1, bj = 1;
    for (std::size_t i = 1; i < n; ++i) {
      if (used_s[i]) continue;
      const Vec2 cs = src[0].normalised(src[i].centroid);
      for (std::size_t j = 1; j < n; ++j) {
        if (used_t[j]) continue;
        const double d = (cs - tgt[0].normalised(tgt[j].centroid)).squaredNorm();
        if (d < best) best = d, bi = i, bj = j;
      }
    }
    used_s[bi] = used_t[bj] = true;
    map[bi] = bj;
  }
  return map;
}

struct SourceLoops {
  std::vector<SourceLoop> loops;
  std::vector<LoopGeom> geom;
};

SourceLoops source_loops(const PolyMesh2& source, const MeshTopology& topo,
                         const CorrespondenceOptions& opt) {
  if (topo.n_components != 1)
    throw InvalidInputError(fmt::format(
        "the source face has {} connected parts; sweep one connected section at a time", topo.n_components));
  if (topo.boundary_loops.empty() || !topo.loop_is_outer[0])
    throw InvalidInputError("the source face has no outer boundary (a closed surface cannot be swept)");
  const auto corners = boundary_corners(source, topo, opt.corner_angle_deg);
  const std::set<Index> corner_set(corners.begin(), corners.end());
  SourceLoops out;
  for (const auto& loop : topo.boundary_loops) {
    SourceLoop sl;
    sl.nodes = loop;
    std::vector<Vec2> pts;
    for (Index v : loop) {
      sl.elems.push_back(static_cast<Index>(topo.vertex_faces[sz(v)].size()));
      sl.corner.push_back(corner_set.count(v) > 0);
      sl.first_face.push_back(topo.vertex_faces[sz(v)].empty() ? -1 : topo.vertex_faces[sz(v)][0]);
      pts.push_back(source.points[sz(v)]);
    }
    out.loops.push_back(std::move(sl));
    out.geom.emplace_back(std::move(pts));
  }
  return out;
}

void check_loop_counts(std::size_t ns, std::size_t nt, std::string_view what) {
  if (ns != nt)
    throw InvalidInputError(
        fmt::format("the source face has {} hole{} but the target {} has {}: every hole must have a "
                    "partner",
                    ns - 1, ns == 2 ? "" : "s", what, nt - 1));
}

void finish(Correspondence& c) {
  // Report in outline order: loop, then target corner (unmatched source corners last).
  std::stable_sort(c.corners.begin(), c.corners.end(), [](const CornerReport& a, const CornerReport& b) {
    const auto key = [](const CornerReport& r) {
      return std::pair<Index, Index>(
          r.loop, r.target_vertex < 0 ? std::numeric_limits<Index>::max() : r.target_vertex);
    };
    return key(a) < key(b);
  });
  for (const auto& l : c.loops) {
    c.boundary_nodes.insert(c.boundary_nodes.end(), l.nodes.begin(), l.nodes.end());
    c.boundary_targets.insert(c.boundary_targets.end(), l.targets.begin(), l.targets.end());
  }
}

}  // namespace

std::string_view to_string(CornerMatch m) {
  switch (m) {
    case CornerMatch::source_corner:
      return "source-corner";
    case CornerMatch::nearest_suitable:
      return "nearest-suitable";
    case CornerMatch::nearest_unsuitable:
      return "nearest-unsuitable";
    case CornerMatch::unmatched:
      return "unmatched";
    case CornerMatch::target_mesh:
      return "target-mesh";
  }
  return "?";
}

Correspondence match_boundaries(const PolyMesh2& source, const MeshTopology& topo,
                                const std::vector<Loop2>& target_loops, HoleMatching holes,
                                const CorrespondenceOptions& opt) {
  validate_outline(target_loops, "target.loops");
  const SourceLoops sl = source_loops(source, topo, opt);
  const std::vector<Loop2> oriented = oriented_outline(target_loops);
  check_loop_counts(sl.loops.size(), oriented.size(), "outline");
  std::vector<LoopGeom> tg;
  for (const auto& l : oriented) tg.emplace_back(l);
  const auto map = pair_loops(sl.geom, tg, holes);
  Correspondence c;
  for (std::size_t i = 0; i < sl.loops.size(); ++i) {
    const std::size_t j = map[i];
    LoopResult r = match_loop(sl.loops[i], sl.geom[i], tg[j], static_cast<Index>(i), opt);
    LoopCorrespondence lc;
    lc.source_loop = static_cast<Index>(i);
    lc.target_loop = static_cast<Index>(j);
    lc.nodes = sl.loops[i].nodes;
    lc.targets = std::move(r.targets);
    lc.target_outline = oriented[j];
    c.loops.push_back(std::move(lc));
    for (auto& cr : r.corners) c.corners.push_back(std::move(cr));
    for (auto& n : r.notes) c.notes.push_back(std::move(n));
    if (i > 0 && j != i)
      c.notes.push_back(fmt::format("source hole {} matched to target hole {} (nearest centroid)", i, j));
  }
  finish(c);
  return c;
}

Correspondence match_boundaries_to_mesh(const PolyMesh2& source, const MeshTopology& topo,
                                        const PolyMesh2& target, HoleMatching holes,
                                        const CorrespondenceOptions& opt) {
  const SourceLoops sl = source_loops(source, topo, opt);
  const MeshTopology tt = build_topology(target);
  if (tt.n_components != 1)
    throw InvalidInputError(
        fmt::format("the target mesh has {} connected parts; it needs exactly one", tt.n_components));
  check_loop_counts(sl.loops.size(), tt.boundary_loops.size(), "mesh");
  std::vector<LoopGeom> tg;
  for (const auto& loop : tt.boundary_loops) {
    std::vector<Vec2> pts;
    for (Index v : loop) pts.push_back(target.points[sz(v)]);
    tg.emplace_back(std::move(pts));
  }
  const auto map = pair_loops(sl.geom, tg, holes);
  const double thr = opt.corner_angle_deg / to_deg;
  Correspondence c;
  for (std::size_t i = 0; i < sl.loops.size(); ++i) {
    const std::size_t j = map[i];
    const LoopGeom &s = sl.geom[i], &t = tg[j];
    const std::size_t m = s.size();
    if (t.size() != m)
      throw InvalidInputError(
          fmt::format("target mesh boundary loop {} has {} nodes but the source loop {} it matches has "
                      "{}: a target mesh must have the same number of boundary nodes per loop",
                      j, t.size(), i, m));
    // A target with the source's own connectivity (an affine image, an earlier projection)
    // pairs nodes by index; the boundary alone can be ambiguous (a disk turned by one node).
    const bool same_faces = target.n_vertices() == source.n_vertices() && target.faces == source.faces;
    // Otherwise the best start: the smallest residual of the least-squares affine map from the source loop to
    // the shifted target loop (0 for an exact affine image), ties broken by plain distance.
    double best = inf;
    std::size_t shift = 0;
    std::vector<Vec2> from(m), to(m);
    for (std::size_t k = 0; k < m; ++k) from[k] = s.normalised(s.pts[k]);
    for (std::size_t r = 0; r < m && !same_faces; ++r) {
      double dist = 0.0;
      for (std::size_t k = 0; k < m; ++k) {
        to[k] = t.normalised(t.pts[(k + r) % m]);
        dist += (from[k] - to[k]).squaredNorm();
      }
      const Affine2 a = fit_affine(from, to);
      double res = 0.0;
      for (std::size_t k = 0; k < m; ++k) res += (a(from[k]) - to[k]).squaredNorm();
      const double cost = res + 1e-3 * dist;
      if (cost < best) best = cost, shift = r;
    }
    LoopCorrespondence lc;
    lc.source_loop = static_cast<Index>(i);
    lc.target_loop = static_cast<Index>(j);
    lc.nodes = sl.loops[i].nodes;
    for (std::size_t k = 0; k < m; ++k) {
      std::size_t tj = (k + shift) % m;
      if (same_faces) {
        const auto it =
            std::find(tt.boundary_loops[j].begin(), tt.boundary_loops[j].end(), sl.loops[i].nodes[k]);
        if (it == tt.boundary_loops[j].end())
          throw InvalidInputError(
              fmt::format("the target mesh has the source's elements but node {} is not on its "
                          "boundary loop {}",
                          sl.loops[i].nodes[k], j));
        tj = static_cast<std::size_t>(it - tt.boundary_loops[j].begin());
      }
      lc.targets.push_back(t.pts[tj]);
      if (std::abs(t.angle[tj] - pi) > thr || sl.loops[i].corner[k]) {
        c.corners.push_back(corner_report(static_cast<Index>(i), sl.loops[i], s, k, t,
                                          static_cast<std::ptrdiff_t>(tj), CornerMatch::target_mesh,
                                          tt.boundary_loops[j][tj]));
      }
    }
    lc.target_outline = t.pts;
    c.loops.push_back(std::move(lc));
  }
  finish(c);
  return c;
}

}  // namespace rigidsweep
