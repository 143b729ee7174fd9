#include <fmt/format.h>

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <optional>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/layers.hpp>
#include <rigidsweep/sweep/path.hpp>

#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using util::sz;

using util::now_seconds;

struct Attempt {
  LayersMethod method = LayersMethod::linear;
  std::vector<std::vector<Vec2>> interior;  // layers 1 .. L-1 (in memory only: a stream remakes them)
  std::vector<LayerReport> reports;
  Index inverted = 0;
  double min_quality = 1.0;  // min planar scaled Jacobian over the interior layers
  double min_hex = 0.0;      // min hex scaled Jacobian over all hex layers (valid attempts only)
  bool hex_rule_ok = true;   // the interior hex layers keep the end layers' quality
  double skew = 0.0;         // linear: the blend parameter u = t + skew·t(1 − t)
  bool hex_done = false;     // min_hex and hex_rule_ok computed on every hex
};

// Of two valid attempts, the one whose interior layers keep the ends' quality, then the higher
// minimum hex; `a` on ties.
bool better(const Attempt& a, const Attempt& b) {
  if (a.hex_rule_ok != b.hex_rule_ok) return a.hex_rule_ok;
  return a.min_hex >= b.min_hex - 1e-9;
}

// `a` keeps the rule where `b` does not, or gains on the minimum hex by more than noise.
bool strictly_better(const Attempt& a, const Attempt& b, double margin = 1e-6) {
  if (a.hex_rule_ok != b.hex_rule_ok) return a.hex_rule_ok;
  return a.min_hex > b.min_hex + margin;
}

double planar_min(const PolyMesh2& mesh, std::span<const Vec2> x) {
  double q = 1.0;
  for (const Face& f : mesh.faces) q = std::min(q, planar_scaled_jacobian(f, x));
  return q;
}

}  // namespace

Vec2 linking_side_point(const PathSpec& path, const Vec2& source, const Vec2& target, double t) {
  const Vec2 blend = t == 0.0 ? source : (t == 1.0 ? target : Vec2((1.0 - t) * source + t * target));
  return twist_rotation(path, t) * blend;
}

// build_layers() and LayerStream share this: the same layers, the same choice. In memory (`keep`)
// the attempts hold their layers; a stream holds none and remakes a layer whenever it needs one
// (the blends cost O(n) a layer; a deform layer is solved again, in order, by a fresh deformer).
struct LayerStream::Impl {
  const PolyMesh2& source;
  std::vector<Index> boundary;
  std::vector<Vec2> boundary_targets, projected;
  PathSpec path;
  LayersMethod method;
  DeformOptions deform_options;
  UntangleOptions untangle_options;
  bool keep;
  std::vector<double> t;
  std::size_t L = 0, n = 0, nb = 0;
  std::vector<Vec2> end, src_b, end_b;
  std::vector<SectionFrame> frames;
  std::optional<Deformer> deformer;
  Attempt chosen;
  std::vector<LayersMethod> tried;
  double seconds = 0.0;
  std::size_t next = 0;              // the stream's next layer
  std::vector<LayerReport> reports;  // the stream's interior layers so far

  Impl(const PolyMesh2& src, std::span<const Index> b, std::span<const Vec2> bt, std::span<const Vec2> proj,
       const PathSpec& p, LayersMethod m, const DeformOptions& d, const UntangleOptions& u, bool k)
      : source(src),
        boundary(b.begin(), b.end()),
        boundary_targets(bt.begin(), bt.end()),
        projected(proj.begin(), proj.end()),
        path(p),
        method(m),
        deform_options(d),
        untangle_options(u),
        keep(k) {
    if (boundary.size() != boundary_targets.size() || projected.size() != source.points.size())
      throw InvalidInputError(
          "layers: the boundary, its targets and the projected face do not match the source");
    t = layer_parameters(path);
    L = t.size() - 1;
    n = source.points.size();
    nb = boundary.size();
    end.resize(n);
    const Eigen::Matrix2d R1 = twist_rotation(path, 1.0);
    for (std::size_t j = 0; j < n; ++j) end[j] = R1 * projected[j];
    // The end face's boundary is the linking sides' end: identical bits, not a second rounding.
    for (std::size_t i = 0; i < nb; ++i)
      end[sz(boundary[i])] =
          linking_side_point(path, source.points[sz(boundary[i])], boundary_targets[i], 1.0);
    src_b.resize(nb);
    end_b.resize(nb);
    for (std::size_t i = 0; i < nb; ++i) {
      src_b[i] = source.points[sz(boundary[i])];
      end_b[i] = end[sz(boundary[i])];
    }
    frames = path_frames(path, t);
  }

  // The linking sides at t, their nodes blended by u (u = t: linking_side_point, to the bit).
  std::vector<Vec2> layer_boundary(double tk, double u) const {
    std::vector<Vec2> b(nb);
    const Eigen::Matrix2d R = twist_rotation(path, tk);
    for (std::size_t i = 0; i < nb; ++i)
      b[i] = u == tk ? linking_side_point(path, src_b[i], boundary_targets[i], tk)
                     : Vec2(R * Vec2((1.0 - u) * src_b[i] + u * boundary_targets[i]));
    return b;
  }

  // Interior layer k (1 .. L-1) by method m, its report filled (before any untangling).
  std::vector<Vec2> make_layer(LayersMethod m, std::size_t k, double skew, LayerReport& rep) {
    const double t0 = now_seconds();
    const double tk = t[k];
    const double u = skew == 0.0 ? tk : tk + skew * tk * (1.0 - tk);
    const std::vector<Vec2> b = layer_boundary(tk, u);
    rep = LayerReport{};
    rep.layer = static_cast<Index>(k);
    rep.t = tk;
    rep.stage.method = std::string(to_string(m));
    std::vector<Vec2> x(n);
    switch (m) {
      case LayersMethod::linear: {
        // In the section's turning frame, as the linking sides are: each node moves on a straight
        // line there, by equal steps for equal steps of t, so the twist folds nothing.
        const Eigen::Matrix2d R = twist_rotation(path, tk);
        for (std::size_t j = 0; j < n; ++j) {
          x[j] = (1.0 - u) * source.points[j] + u * projected[j];
          if (path.twist_deg != 0.0) x[j] = R * x[j];
        }
        break;
      }
      case LayersMethod::affine_blend: {
        const Affine2 from_src = fit_affine(src_b, b);
        const Affine2 from_end = fit_affine(end_b, b);
        for (std::size_t j = 0; j < n; ++j)
          x[j] = (1.0 - tk) * from_src(source.points[j]) + tk * from_end(end[j]);
        break;
      }
      case LayersMethod::deform:
      case LayersMethod::automatic: {
        if (!deformer) {
          DeformOptions o = deform_options;
          o.constraints = ConstraintMode::hard;
          o.reference = o.method == Method::laplace ? Reference::none : Reference::affine;
          // One-shot methods without an elastic term would ignore the rest shape's twist.
          if (o.method == Method::affine || o.method == Method::siiv || o.method == Method::igarashi)
            o.method = Method::paper;
          deformer.emplace(source, o);
          deformer->set_handles(boundary);
        }
        DeformResult r = deformer->solve(b);
        x = std::move(r.positions);
        rep.stage.iterations = r.iterations;
        rep.stage.energy = r.energy;
        rep.stage.converged = r.converged;
        for (std::size_t i = 0; i < nb; ++i)
          rep.stage.max_boundary_error =
              std::max(rep.stage.max_boundary_error, (x[sz(boundary[i])] - b[i]).norm());
        break;
      }
    }
    for (std::size_t i = 0; i < nb; ++i) x[sz(boundary[i])] = b[i];
    const auto bad = inverted_elements(source, x);
    rep.stage.inverted_before = rep.stage.inverted_after = static_cast<Index>(bad.size());
    rep.stage.inverted_elements_before = bad;
    double q = 1.0;
    for (const Face& f : source.faces) q = std::min(q, planar_scaled_jacobian(f, x));
    rep.stage.min_quality = q;
    rep.stage.seconds = now_seconds() - t0;
    return x;
  }

  Attempt run(LayersMethod m, double skew = 0.0) {
    Attempt a;
    a.method = m;
    a.skew = skew;
    for (std::size_t k = 1; k < L; ++k) {
      LayerReport rep;
      std::vector<Vec2> x = make_layer(m, k, skew, rep);
      a.min_quality = std::min(a.min_quality, rep.stage.min_quality);
      a.inverted += rep.stage.inverted_before;
      if (keep) a.interior.push_back(std::move(x));
      a.reports.push_back(std::move(rep));
    }
    return a;
  }

  // Layer k (0 .. L) of a blend attempt: held, or remade into `scratch`.
  const std::vector<Vec2>& layer_of(const Attempt& a, std::size_t k, std::vector<Vec2>& scratch) {
    if (k == 0) return source.points;
    if (k == L) return end;
    if (keep) return a.interior[k - 1];
    LayerReport rep;
    scratch = make_layer(a.method, k, a.skew, rep);
    return scratch;
  }

  // assemble_hexes()'s orientation test: Σ ((b−a)×(c−a))·(a₁−a) over the first layer.
  double hex_orientation_sign(const Attempt& a) {
    std::vector<Vec2> scratch;
    const std::vector<Vec2>& first = layer_of(a, 1, scratch);
    double sign = 0.0;
    for (const Face& f : source.faces) {
      const Vec3 p0 = frames[0].map(source.points[sz(f[0])]), p1 = frames[0].map(source.points[sz(f[1])]),
                 p2 = frames[0].map(source.points[sz(f[2])]), q0 = frames[1].map(first[sz(f[0])]);
      sign += (p1 - p0).cross(p2 - p0).dot(q0 - p0);
    }
    return sign;
  }

  // The hexes an attempt would give, layer by layer (as assemble_hexes() orients them): the choice
  // between blends is made on these, since the shear between layers costs as much as the planar
  // shape. Only the source quads `columns` count when it is not empty; `column_min` (if given) gets
  // each quad's minimum over the layers.
  LayerHexQuality hex_figures(Attempt& a, std::span<const Index> columns = {},
                              std::vector<double>* column_min = nullptr) {
    const double sign = hex_orientation_sign(a);
    const std::size_t m = columns.empty() ? source.faces.size() : columns.size();
    LayerQualityAccumulator acc;
    if (column_min) column_min->assign(m, 2.0);
    std::vector<Vec2> s0, s1;
    const std::vector<Vec2>* lo = &layer_of(a, 0, s0);
    for (std::size_t k = 0; k < L; ++k) {
      std::vector<Vec2>& scratch = (k % 2 == 0) ? s1 : s0;  // not the one `lo` may point into
      const std::vector<Vec2>* hi = &layer_of(a, k + 1, scratch);
      for (std::size_t c = 0; c < m; ++c) {
        const Face& f = source.faces[columns.empty() ? c : sz(columns[c])];
        std::array<Vec3, 8> p;
        for (int i = 0; i < 4; ++i) {
          const Index v = f[sign < 0.0 ? (4 - i) % 4 : i];
          p[sz(i)] = frames[k].map((*lo)[sz(v)]);
          p[sz(i + 4)] = frames[k + 1].map((*hi)[sz(v)]);
        }
        const double q = hex_scaled_jacobian(p);
        acc.add(static_cast<Index>(k), q, static_cast<Index>(k * m + c));
        if (column_min) (*column_min)[c] = std::min((*column_min)[c], q);
      }
      lo = hi;
    }
    const LayerHexQuality q = acc.finish();
    a.min_hex = *std::min_element(q.min_sj.begin(), q.min_sj.end());
    a.hex_rule_ok = q.interior_ok;
    a.hex_done = true;
    return q;
  }

  // The linear blend with its lateral motion shifted towards the end face that can afford it: a hex
  // corner of planar SJ q on a vertical edge tilted by d over h has SJ about q·h/sqrt(h² + d²), and
  // equal steps of t give every layer the same tilt, so the worse end face (usually the projected
  // one) loses as much as the better. u = t + skew·t(1 − t) (monotone for |skew| < 1) moves
  // steps from one end to the other; the skew maximises the minimum hex SJ (the interior rule
  // first), and stays 0 unless that gains. Measured on the columns that matter (the worst and the
  // most sheared source quads), then confirmed on every hex.
  Attempt skewed_linear() {
    Attempt base = run(LayersMethod::linear);
    if (base.inverted != 0 || L < 3) return base;
    std::vector<double> column_min;
    const LayerHexQuality q0 = hex_figures(base, {}, &column_min);
    // Only a difference between the end layers can be traded, the worse end says which way, and
    // its hexes can at best reach its face's own planar minimum: skip what cannot gain.
    const double first = q0.min_sj.front(), last = q0.min_sj.back();
    if (std::abs(first - last) < 0.005 || std::min(first, last) > base.min_hex + 0.005) return base;
    const double direction = last < first ? 1.0 : -1.0;
    const double face = last < first ? planar_min(source, end) : planar_min(source, source.points);
    if (face - std::min(first, last) < 0.002) return base;
    // The columns that matter: all of them on small meshes, else the worst and the most sheared.
    std::vector<Index> columns;
    const std::size_t m = source.faces.size();
    if (m <= 2000) {
      for (std::size_t c = 0; c < m; ++c) columns.push_back(static_cast<Index>(c));
    } else {
      const std::size_t keep_n = std::min<std::size_t>(m, 500);
      std::vector<Index> order(m);
      for (std::size_t c = 0; c < m; ++c) order[c] = static_cast<Index>(c);
      const auto top = order.begin() + static_cast<std::ptrdiff_t>(keep_n);
      std::partial_sort(order.begin(), top, order.end(),
                        [&](Index a, Index b) { return column_min[sz(a)] < column_min[sz(b)]; });
      columns.assign(order.begin(), top);
      std::vector<double> motion(m, 0.0);
      for (std::size_t c = 0; c < m; ++c)
        for (int i = 0; i < 4; ++i) {
          const Index v = source.faces[c][i];
          motion[c] = std::max(motion[c], (projected[sz(v)] - source.points[sz(v)]).norm());
        }
      std::partial_sort(order.begin(), top, order.end(),
                        [&](Index a, Index b) { return motion[sz(a)] > motion[sz(b)]; });
      columns.insert(columns.end(), order.begin(), top);
      std::sort(columns.begin(), columns.end());
      columns.erase(std::unique(columns.begin(), columns.end()), columns.end());
    }
    // A trial places only these columns' nodes (the same formula as run()), and scores the rule
    // and the minimum over them.
    std::vector<Eigen::Matrix2d> rot(L + 1);
    for (std::size_t k = 0; k <= L; ++k) rot[k] = twist_rotation(path, t[k]);
    const bool flip = hex_orientation_sign(base) < 0.0;
    auto trial = [&](double skew) {
      LayerQualityAccumulator acc;
      const auto node = [&](std::size_t k, Index v) {
        if (k == 0) return frames[0].map(source.points[sz(v)]);
        if (k == L) return frames[L].map(end[sz(v)]);
        const double tk = t[k], u = tk + skew * tk * (1.0 - tk);
        return frames[k].map(rot[k] * Vec2((1.0 - u) * source.points[sz(v)] + u * projected[sz(v)]));
      };
      Index id = 0;
      for (std::size_t k = 0; k < L; ++k)
        for (Index c : columns) {
          const Face& f = source.faces[sz(c)];
          std::array<Vec3, 8> p;
          for (int i = 0; i < 4; ++i) {
            const Index v = f[flip ? (4 - i) % 4 : i];
            p[sz(i)] = node(k, v);
            p[sz(i + 4)] = node(k + 1, v);
          }
          acc.add(static_cast<Index>(k), hex_scaled_jacobian(p), id++);
        }
      const LayerHexQuality q = acc.finish();
      Attempt a;
      a.skew = skew;
      a.min_hex = *std::min_element(q.min_sj.begin(), q.min_sj.end());
      a.hex_rule_ok = q.interior_ok;
      return a;
    };
    // Golden-section search of the skew in [0, 0.95] on the worse end's side.
    Attempt best = trial(0.0);
    const double g = 0.5 * (std::sqrt(5.0) - 1.0);
    double lo = 0.0, hi = 0.95;
    double x1 = hi - g * (hi - lo), x2 = lo + g * (hi - lo);
    Attempt a1 = trial(direction * x1), a2 = trial(direction * x2);
    for (int it = 0; it < 5; ++it) {
      if (strictly_better(a2, a1)) {
        lo = x1;
        x1 = x2;
        a1 = a2;
        x2 = lo + g * (hi - lo);
        a2 = trial(direction * x2);
      } else {
        hi = x2;
        x2 = x1;
        a2 = a1;
        x1 = hi - g * (hi - lo);
        a1 = trial(direction * x1);
      }
    }
    const Attempt none = best;
    for (Attempt* a : {&a1, &a2})
      if (strictly_better(*a, best, 5e-3)) best = *a;
    if (best.skew == 0.0) return base;
    // The skew tilts the source's side more and lowers the mean: take the smallest one that keeps
    // nine tenths of the gain in the minimum.
    {
      const double want = none.min_hex + 0.9 * (best.min_hex - none.min_hex);
      double lo_s = 0.0, hi_s = std::abs(best.skew);
      for (int it = 0; it < 5; ++it) {
        const double mid = 0.5 * (lo_s + hi_s);
        Attempt a = trial(direction * mid);
        if (a.hex_rule_ok && a.min_hex >= want) {
          hi_s = mid;
          best = std::move(a);
        } else {
          lo_s = mid;
        }
      }
    }
    // Confirmed on every hex of a full run.
    Attempt skewed = run(LayersMethod::linear, best.skew);
    if (skewed.inverted != 0) return base;
    hex_figures(skewed);
    return strictly_better(skewed, base) ? skewed : base;
  }

  void choose() {
    const double t0 = now_seconds();
    if (method != LayersMethod::automatic) {
      tried.push_back(method);
      if (method == LayersMethod::linear) {
        chosen = skewed_linear();
      } else if (keep) {
        chosen = run(method);
      } else {
        // Nothing to choose: the stream makes each layer once.
        chosen.method = method;
      }
    } else {
      // The two blends cost next to nothing: run both and keep the better valid one (a linear
      // blend that stays valid can still shear a twisted sweep badly). Deform only if both fold.
      Attempt lin = skewed_linear();
      Attempt aff = run(LayersMethod::affine_blend);
      tried = {LayersMethod::linear, LayersMethod::affine_blend};
      if (lin.inverted == 0 && aff.inverted == 0) {
        if (!lin.hex_done) hex_figures(lin);
        hex_figures(aff);
        chosen = better(lin, aff) ? std::move(lin) : std::move(aff);
      } else if (lin.inverted == 0)
        chosen = std::move(lin);
      else if (aff.inverted == 0)
        chosen = std::move(aff);
      else {
        tried.push_back(LayersMethod::deform);
        Attempt def = run(LayersMethod::deform);
        if (def.inverted <= std::min(lin.inverted, aff.inverted))
          chosen = std::move(def);
        else
          chosen = lin.inverted <= aff.inverted ? std::move(lin) : std::move(aff);
      }
    }
    // A stream solves the deform layers again from the start, as the first deformer did.
    if (!keep) deformer.reset();
    seconds += now_seconds() - t0;
  }

  // Whatever is still inverted is untangled layer by layer, the boundary fixed.
  void untangle(std::vector<Vec2>& x, LayerReport& rep) {
    const double t0 = now_seconds();
    make_valid(source, x, boundary, untangle_options,
               fmt::format("layer {} of {} (t = {:.4g}, {})", rep.layer, L, rep.t, rep.stage.method),
               rep.stage);
    rep.stage.seconds += now_seconds() - t0;
  }
};

LayerStack build_layers(const PolyMesh2& source, std::span<const Index> boundary,
                        std::span<const Vec2> boundary_targets, std::span<const Vec2> projected,
                        const PathSpec& path, LayersMethod method, const DeformOptions& deform_options,
                        const UntangleOptions& untangle_options) {
  const double t_start = now_seconds();
  LayerStream::Impl s(source, boundary, boundary_targets, projected, path, method, deform_options,
                      untangle_options, true);
  s.choose();
  LayerStack out;
  out.t = s.t;
  out.tried = s.tried;
  out.method = s.chosen.method;
  out.skew = s.chosen.skew;
  for (std::size_t k = 0; k < s.chosen.interior.size(); ++k)
    s.untangle(s.chosen.interior[k], s.chosen.reports[k]);
  out.positions.reserve(s.L + 1);
  out.positions.push_back(source.points);
  for (auto& x : s.chosen.interior) out.positions.push_back(std::move(x));
  out.positions.push_back(std::move(s.end));
  out.reports = std::move(s.chosen.reports);
  out.seconds = now_seconds() - t_start;
  return out;
}

LayerStream::LayerStream(const PolyMesh2& source, std::span<const Index> boundary,
                         std::span<const Vec2> boundary_targets, std::span<const Vec2> projected,
                         const PathSpec& path, LayersMethod method, const DeformOptions& deform,
                         const UntangleOptions& untangle_options)
    : impl_(std::make_unique<Impl>(source, boundary, boundary_targets, projected, path, method, deform,
                                   untangle_options, false)) {
  impl_->choose();
}
LayerStream::~LayerStream() = default;
LayerStream::LayerStream(LayerStream&&) noexcept = default;
LayerStream& LayerStream::operator=(LayerStream&&) noexcept = default;

const std::vector<double>& LayerStream::t() const noexcept {
  return impl_->t;
}
Index LayerStream::n_layers() const noexcept {
  return static_cast<Index>(impl_->L);
}
LayersMethod LayerStream::method() const noexcept {
  return impl_->chosen.method;
}
const std::vector<LayersMethod>& LayerStream::tried() const noexcept {
  return impl_->tried;
}
double LayerStream::skew() const noexcept {
  return impl_->chosen.skew;
}
const std::vector<LayerReport>& LayerStream::reports() const noexcept {
  return impl_->reports;
}
double LayerStream::seconds() const noexcept {
  return impl_->seconds;
}

std::vector<Vec2> LayerStream::next() {
  Impl& s = *impl_;
  if (s.next > s.L) throw InvalidInputError(fmt::format("layers: all {} layers were given", s.L + 1));
  const double t0 = now_seconds();
  const std::size_t k = s.next;
  std::vector<Vec2> x;
  if (k == 0) {
    x = s.source.points;
  } else if (k == s.L) {
    x = s.end;
  } else {
    LayerReport rep;
    x = s.make_layer(s.chosen.method, k, s.chosen.skew, rep);
    s.untangle(x, rep);
    s.reports.push_back(std::move(rep));
  }
  ++s.next;
  s.seconds += now_seconds() - t0;
  return x;
}

void LayerQualityAccumulator::add(Index layer, double sj, Index id) {
  if (layer < 0) throw InvalidInputError(fmt::format("layer quality: hex {} has layer {}", id, layer));
  const std::size_t k = sz(layer);
  if (k >= min_.size()) {
    min_.resize(k + 1, std::numeric_limits<double>::quiet_NaN());
    sum_.resize(k + 1, 0.0);
    worst_.resize(k + 1, -1);
    count_.resize(k + 1, 0);
  }
  // NaN (a degenerate hex) counts as the worst.
  if (worst_[k] < 0 || (!std::isnan(min_[k]) && (sj < min_[k] || std::isnan(sj)))) {
    min_[k] = sj;
    worst_[k] = id;
  }
  sum_[k] += sj;
  ++count_[k];
}

LayerHexQuality LayerQualityAccumulator::finish(double tolerance) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t L = min_.size();
  LayerHexQuality q;
  q.min_sj = min_;
  q.worst_hex = worst_;
  q.mean_sj.assign(L, 0.0);
  for (std::size_t k = 0; k < L; ++k)
    q.mean_sj[k] = count_[k] ? sum_[k] / static_cast<double>(count_[k]) : nan;
  if (L == 0) return q;
  q.ends_min = std::min(q.min_sj.front(), q.min_sj.back());
  q.interior_min = q.ends_min;
  for (std::size_t k = 1; k + 1 < L; ++k)
    if (q.worst_interior_layer < 0 || q.min_sj[k] < q.interior_min || std::isnan(q.min_sj[k])) {
      q.interior_min = q.min_sj[k];
      q.worst_interior_layer = static_cast<Index>(k);
    }
  q.interior_ok = L < 3 || q.interior_min >= q.ends_min - tolerance;
  return q;
}

LayerHexQuality layer_hex_quality(std::span<const double> sj, std::span<const Index> layer,
                                  std::span<const Index> block, Index which, double tolerance) {
  if (sj.size() != layer.size() || (!block.empty() && block.size() != sj.size()))
    throw InvalidInputError(
        fmt::format("layer quality: {} scaled Jacobians, {} layer numbers, {} block numbers", sj.size(),
                    layer.size(), block.size()));
  LayerQualityAccumulator acc;
  for (std::size_t i = 0; i < sj.size(); ++i)
    if (block.empty() || block[i] == which) acc.add(layer[i], sj[i], static_cast<Index>(i));
  return acc.finish(tolerance);
}

std::string layer_quality_note(const LayerHexQuality& q, double tolerance) {
  if (q.interior_ok) return {};
  const std::size_t L = q.min_sj.size();
  return fmt::format(
      "interior hex layer {} of 0..{} has min scaled Jacobian {:.4g}, below the end layers' {:.4g} (layer 0: "
      "{:.4g}, layer {}: {:.4g}) by more than {:g}",
      q.worst_interior_layer, L - 1, q.interior_min, q.ends_min, q.min_sj.front(), L - 1, q.min_sj.back(),
      tolerance);
}

}  // namespace rigidsweep
