#include <fmt/format.h>

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cmath>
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
};

// The hexes an attempt would give, layer by layer (as assemble_hexes() orients them): the choice
// between blends is made on these, since the shear between layers costs as much as the planar shape.
void hex_figures(Attempt& a, const PolyMesh2& source, const std::vector<Vec2>& end,
                 std::span<const SectionFrame> frames) {
  const std::size_t L = a.interior.size() + 1;
  const auto layer = [&](std::size_t k) -> const std::vector<Vec2>& {
    return k == 0 ? source.points : (k == L ? end : a.interior[k - 1]);
  };
  double sign = 0.0;
  for (const Face& f : source.faces) {
    const Vec3 p0 = frames[0].map(source.points[sz(f[0])]), p1 = frames[0].map(source.points[sz(f[1])]),
               p2 = frames[0].map(source.points[sz(f[2])]), q0 = frames[1].map(layer(1)[sz(f[0])]);
    sign += (p1 - p0).cross(p2 - p0).dot(q0 - p0);
  }
  std::vector<double> sj;
  std::vector<Index> lay;
  sj.reserve(source.faces.size() * L);
  lay.reserve(source.faces.size() * L);
  for (std::size_t k = 0; k < L; ++k)
    for (const Face& f : source.faces) {
      std::array<Vec3, 8> p;
      for (int i = 0; i < 4; ++i) {
        const Index v = f[sign < 0.0 ? (4 - i) % 4 : i];
        p[sz(i)] = frames[k].map(layer(k)[sz(v)]);
        p[sz(i + 4)] = frames[k + 1].map(layer(k + 1)[sz(v)]);
      }
      sj.push_back(hex_scaled_jacobian(p));
      lay.push_back(static_cast<Index>(k));
    }
  const LayerHexQuality q = layer_hex_quality(sj, lay);
  a.min_hex = *std::min_element(q.min_sj.begin(), q.min_sj.end());
  a.hex_rule_ok = q.interior_ok;
}

// Of two valid attempts, the one whose interior layers keep the ends' quality, then the higher
// minimum hex; `a` on ties.
bool better(const Attempt& a, const Attempt& b) {
  if (a.hex_rule_ok != b.hex_rule_ok) return a.hex_rule_ok;
  return a.min_hex >= b.min_hex - 1e-9;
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
  auto layer_boundary = [&](double t) {
    std::vector<Vec2> b(nb);
    for (std::size_t i = 0; i < nb; ++i) b[i] = linking_side_point(path, src_b[i], boundary_targets[i], t);
    return b;
  };

  std::optional<Deformer> deformer;
  auto run = [&](LayersMethod m) {
    Attempt a;
    a.method = m;
    for (std::size_t k = 1; k < L; ++k) {
      const double t0 = now_seconds();
      const double t = out.t[k];
      const std::vector<Vec2> b = layer_boundary(t);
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
            x[j] = (1.0 - t) * source.points[j] + t * projected[j];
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

  Attempt chosen;
  if (method != LayersMethod::automatic) {
    out.tried.push_back(method);
    chosen = run(method);
  } else {
    // The two blends cost next to nothing: run both and keep the better valid one (a linear
    // blend that stays valid can still shear a twisted sweep badly). Deform only if both fold.
    Attempt lin = run(LayersMethod::linear);
    Attempt aff = run(LayersMethod::affine_blend);
    out.tried = {LayersMethod::linear, LayersMethod::affine_blend};
    if (lin.inverted == 0 && aff.inverted == 0) {
      const auto frames = path_frames(path, out.t);
      hex_figures(lin, source, end, frames);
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
