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
  std::vector<std::vector<Vec2>> interior;  // layers 1 .. L-1
  std::vector<LayerReport> reports;
  Index inverted = 0;
  double min_quality = 1.0;  // min planar scaled Jacobian over the interior layers
  double min_hex = 0.0;      // min hex scaled Jacobian over all hex layers (valid attempts only)
  bool hex_rule_ok = true;   // the interior hex layers keep the end layers' quality
  double skew = 0.0;         // linear: the blend parameter u = t + skew·t(1 − t)
  bool hex_done = false;     // min_hex and hex_rule_ok computed on every hex
};

// The hexes an attempt would give, layer by layer (as assemble_hexes() orients them): the choice
// between blends is made on these, since the shear between layers costs as much as the planar shape.
// Only the source quads `columns` count when it is not empty; `column_min` (if given) gets each
// quad's minimum over the layers.
// assemble_hexes()'s orientation test: Σ ((b−a)×(c−a))·(a₁−a) over the first layer.
double hex_orientation_sign(const PolyMesh2& source, const std::vector<Vec2>& end,
                            std::span<const SectionFrame> frames, const Attempt& a) {
  const std::vector<Vec2>& first = a.interior.empty() ? end : a.interior.front();
  double sign = 0.0;
  for (const Face& f : source.faces) {
    const Vec3 p0 = frames[0].map(source.points[sz(f[0])]), p1 = frames[0].map(source.points[sz(f[1])]),
               p2 = frames[0].map(source.points[sz(f[2])]), q0 = frames[1].map(first[sz(f[0])]);
    sign += (p1 - p0).cross(p2 - p0).dot(q0 - p0);
  }
  return sign;
}

LayerHexQuality hex_figures(Attempt& a, const PolyMesh2& source, const std::vector<Vec2>& end,
                            std::span<const SectionFrame> frames, std::span<const Index> columns = {},
                            std::vector<double>* column_min = nullptr) {
  const std::size_t L = a.interior.size() + 1;
  const auto layer = [&](std::size_t k) -> const std::vector<Vec2>& {
    return k == 0 ? source.points : (k == L ? end : a.interior[k - 1]);
  };
  const double sign = hex_orientation_sign(source, end, frames, a);
  const std::size_t m = columns.empty() ? source.faces.size() : columns.size();
  std::vector<double> sj;
  std::vector<Index> lay;
  sj.reserve(m * L);
  lay.reserve(m * L);
  if (column_min) column_min->assign(m, 2.0);
  for (std::size_t k = 0; k < L; ++k)
    for (std::size_t c = 0; c < m; ++c) {
      const Face& f = source.faces[columns.empty() ? c : sz(columns[c])];
      std::array<Vec3, 8> p;
      for (int i = 0; i < 4; ++i) {
        const Index v = f[sign < 0.0 ? (4 - i) % 4 : i];
        p[sz(i)] = frames[k].map(layer(k)[sz(v)]);
        p[sz(i + 4)] = frames[k + 1].map(layer(k + 1)[sz(v)]);
      }
      sj.push_back(hex_scaled_jacobian(p));
      lay.push_back(static_cast<Index>(k));
      if (column_min) (*column_min)[c] = std::min((*column_min)[c], sj.back());
    }
  const LayerHexQuality q = layer_hex_quality(sj, lay);
  a.min_hex = *std::min_element(q.min_sj.begin(), q.min_sj.end());
  a.hex_rule_ok = q.interior_ok;
  a.hex_done = true;
  return q;
}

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

LayerStack build_layers(const PolyMesh2& source, std::span<const Index> boundary,
                        std::span<const Vec2> boundary_targets, std::span<const Vec2> projected,
                        const PathSpec& path, LayersMethod method, const DeformOptions& deform_options,
                        const UntangleOptions& untangle_options) {
  const double t_start = now_seconds();
  if (boundary.size() != boundary_targets.size() || projected.size() != source.points.size())
    throw InvalidInputError(
        "layers: the boundary, its targets and the projected face do not match the source");
  LayerStack out;
  out.t = layer_parameters(path);
  const std::size_t L = out.t.size() - 1;
  const std::size_t n = source.points.size(), nb = boundary.size();

  std::vector<Vec2> end(n);
  const Eigen::Matrix2d R1 = twist_rotation(path, 1.0);
  for (std::size_t j = 0; j < n; ++j) end[j] = R1 * projected[j];
  // The end face's boundary is the linking sides' end: identical bits, not a second rounding.
  for (std::size_t i = 0; i < nb; ++i)
    end[sz(boundary[i])] = linking_side_point(path, source.points[sz(boundary[i])], boundary_targets[i], 1.0);

  std::vector<Vec2> src_b(nb), end_b(nb);
  for (std::size_t i = 0; i < nb; ++i) {
    src_b[i] = source.points[sz(boundary[i])];
    end_b[i] = end[sz(boundary[i])];
  }
  // The linking sides at t, their nodes blended by u (u = t: linking_side_point, to the bit).
  auto layer_boundary = [&](double t, double u) {
    std::vector<Vec2> b(nb);
    const Eigen::Matrix2d R = twist_rotation(path, t);
    for (std::size_t i = 0; i < nb; ++i)
      b[i] = u == t ? linking_side_point(path, src_b[i], boundary_targets[i], t)
                    : Vec2(R * Vec2((1.0 - u) * src_b[i] + u * boundary_targets[i]));
    return b;
  };

  std::optional<Deformer> deformer;
  auto run = [&](LayersMethod m, double skew = 0.0) {
    Attempt a;
    a.method = m;
    a.skew = skew;
    for (std::size_t k = 1; k < L; ++k) {
      const double t0 = now_seconds();
      const double t = out.t[k];
      const double u = skew == 0.0 ? t : t + skew * t * (1.0 - t);
      const std::vector<Vec2> b = layer_boundary(t, u);
      LayerReport rep;
      rep.layer = static_cast<Index>(k);
      rep.t = t;
      rep.stage.method = std::string(to_string(m));
      std::vector<Vec2> x(n);
      switch (m) {
        case LayersMethod::linear: {
          // In the section's turning frame, as the linking sides are: each node moves on a straight
          // line there, by equal steps for equal steps of t, so the twist folds nothing.
          const Eigen::Matrix2d R = twist_rotation(path, t);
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
            x[j] = (1.0 - t) * from_src(source.points[j]) + t * from_end(end[j]);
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
      a.min_quality = std::min(a.min_quality, q);
      rep.stage.seconds = now_seconds() - t0;
      a.inverted += rep.stage.inverted_before;
      a.interior.push_back(std::move(x));
      a.reports.push_back(std::move(rep));
    }
    return a;
  };

  const std::vector<SectionFrame> frames = path_frames(path, out.t);
  // The linear blend with its lateral motion shifted towards the end face that can afford it: a hex
  // corner of planar SJ q on a vertical edge tilted by d over h has SJ about q·h/sqrt(h² + d²), and
  // equal steps of t give every layer the same tilt, so the worse end face (usually the projected
  // one) loses as much as the better. u = t + skew·t(1 − t) (monotone for |skew| < 1) moves
  // steps from one end to the other; the skew maximises the minimum hex SJ (the interior rule
  // first), and stays 0 unless that gains. Measured on the columns that matter (the worst and the
  // most sheared source quads), then confirmed on every hex.
  auto skewed_linear = [&]() {
    Attempt base = run(LayersMethod::linear);
    if (base.inverted != 0 || L < 3) return base;
    std::vector<double> column_min;
    const LayerHexQuality q0 = hex_figures(base, source, end, frames, {}, &column_min);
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
      const std::size_t keep = std::min<std::size_t>(m, 500);
      std::vector<Index> order(m);
      for (std::size_t c = 0; c < m; ++c) order[c] = static_cast<Index>(c);
      const auto top = order.begin() + static_cast<std::ptrdiff_t>(keep);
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
    for (std::size_t k = 0; k <= L; ++k) rot[k] = twist_rotation(path, out.t[k]);
    const bool flip = hex_orientation_sign(source, end, frames, base) < 0.0;
    auto trial = [&](double skew) {
      std::vector<std::vector<Vec3>> xs(L + 1);
      std::vector<double> sj;
      std::vector<Index> lay;
      const auto node = [&](std::size_t k, Index v) {
        if (k == 0) return frames[0].map(source.points[sz(v)]);
        if (k == L) return frames[L].map(end[sz(v)]);
        const double t = out.t[k], u = t + skew * t * (1.0 - t);
        return frames[k].map(rot[k] * Vec2((1.0 - u) * source.points[sz(v)] + u * projected[sz(v)]));
      };
      for (std::size_t k = 0; k < L; ++k)
        for (Index c : columns) {
          const Face& f = source.faces[sz(c)];
          std::array<Vec3, 8> p;
          for (int i = 0; i < 4; ++i) {
            const Index v = f[flip ? (4 - i) % 4 : i];
            p[sz(i)] = node(k, v);
            p[sz(i + 4)] = node(k + 1, v);
          }
          sj.push_back(hex_scaled_jacobian(p));
          lay.push_back(static_cast<Index>(k));
        }
      const LayerHexQuality q = layer_hex_quality(sj, lay);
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
    hex_figures(skewed, source, end, frames);
    return strictly_better(skewed, base) ? skewed : base;
  };

  Attempt chosen;
  if (method != LayersMethod::automatic) {
    out.tried.push_back(method);
    chosen = method == LayersMethod::linear ? skewed_linear() : run(method);
  } else {
    // The two blends cost next to nothing: run both and keep the better valid one (a linear
    // blend that stays valid can still shear a twisted sweep badly). Deform only if both fold.
    Attempt lin = skewed_linear();
    Attempt aff = run(LayersMethod::affine_blend);
    out.tried = {LayersMethod::linear, LayersMethod::affine_blend};
    if (lin.inverted == 0 && aff.inverted == 0) {
      if (!lin.hex_done) hex_figures(lin, source, end, frames);
      hex_figures(aff, source, end, frames);
      chosen = better(lin, aff) ? std::move(lin) : std::move(aff);
    } else if (lin.inverted == 0)
      chosen = std::move(lin);
    else if (aff.inverted == 0)
      chosen = std::move(aff);
    else {
      out.tried.push_back(LayersMethod::deform);
      Attempt def = run(LayersMethod::deform);
      if (def.inverted <= std::min(lin.inverted, aff.inverted))
        chosen = std::move(def);
      else
        chosen = lin.inverted <= aff.inverted ? std::move(lin) : std::move(aff);
    }
  }
  out.method = chosen.method;
  out.skew = chosen.skew;
  // Whatever is still inverted is untangled layer by layer, the boundary fixed.
  for (std::size_t k = 0; k < chosen.interior.size(); ++k) {
    LayerReport& rep = chosen.reports[k];
    const double t0 = now_seconds();
    make_valid(source, chosen.interior[k], boundary, untangle_options,
               fmt::format("layer {} of {} (t = {:.4g}, {})", rep.layer, L, rep.t, rep.stage.method),
               rep.stage);
    rep.stage.seconds += now_seconds() - t0;
  }
  out.positions.reserve(L + 1);
  out.positions.push_back(source.points);
  for (auto& x : chosen.interior) out.positions.push_back(std::move(x));
  out.positions.push_back(std::move(end));
  out.reports = std::move(chosen.reports);
  out.seconds = now_seconds() - t_start;
  return out;
}

LayerHexQuality layer_hex_quality(std::span<const double> sj, std::span<const Index> layer,
                                  std::span<const Index> block, Index which, double tolerance) {
  if (sj.size() != layer.size() || (!block.empty() && block.size() != sj.size()))
    throw InvalidInputError(
        fmt::format("layer quality: {} scaled Jacobians, {} layer numbers, {} block numbers", sj.size(),
                    layer.size(), block.size()));
  const auto selected = [&](std::size_t i) { return block.empty() || block[i] == which; };
  Index L = 0;
  for (std::size_t i = 0; i < sj.size(); ++i) {
    if (!selected(i)) continue;
    if (layer[i] < 0) throw InvalidInputError(fmt::format("layer quality: hex {} has layer {}", i, layer[i]));
    L = std::max(L, layer[i] + 1);
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  LayerHexQuality q;
  q.min_sj.assign(sz(L), nan);
  q.mean_sj.assign(sz(L), 0.0);
  q.worst_hex.assign(sz(L), -1);
  std::vector<std::size_t> count(sz(L), 0);
  for (std::size_t i = 0; i < sj.size(); ++i) {
    if (!selected(i)) continue;
    const std::size_t k = sz(layer[i]);
    // NaN (a degenerate hex) counts as the worst.
    if (q.worst_hex[k] < 0 || (!std::isnan(q.min_sj[k]) && (sj[i] < q.min_sj[k] || std::isnan(sj[i])))) {
      q.min_sj[k] = sj[i];
      q.worst_hex[k] = static_cast<Index>(i);
    }
    q.mean_sj[k] += sj[i];
    ++count[k];
  }
  for (std::size_t k = 0; k < sz(L); ++k) q.mean_sj[k] = count[k] ? q.mean_sj[k] / count[k] : nan;
  if (L == 0) return q;
  q.ends_min = std::min(q.min_sj.front(), q.min_sj.back());
  q.interior_min = q.ends_min;
  for (Index k = 1; k + 1 < L; ++k)
    if (q.worst_interior_layer < 0 || q.min_sj[sz(k)] < q.interior_min || std::isnan(q.min_sj[sz(k)])) {
      q.interior_min = q.min_sj[sz(k)];
      q.worst_interior_layer = k;
    }
  q.interior_ok = L < 3 || q.interior_min >= q.ends_min - tolerance;
  return q;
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
