#include <fmt/format.h>

#include <array>
#include <cmath>
#include <rigidsweep/enum_names.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <utility>

namespace rigidsweep {
namespace {

using enum_names::name_of;
using enum_names::Names;
using enum_names::parse_name;

constexpr Names<PathType, 3> path_names{
    {{PathType::extrude, "extrude"}, {PathType::revolve, "revolve"}, {PathType::guide, "guide"}}};
constexpr Names<HoleMatching, 2> hole_names{
    {{HoleMatching::centroid, "centroid"}, {HoleMatching::order, "order"}}};
constexpr Names<ProjectionMethod, 6> projection_names{{{ProjectionMethod::paper, "paper"},
                                                       {ProjectionMethod::arap, "arap"},
                                                       {ProjectionMethod::affine, "affine"},
                                                       {ProjectionMethod::laplace, "laplace"},
                                                       {ProjectionMethod::siiv, "siiv"},
                                                       {ProjectionMethod::igarashi, "igarashi"}}};
constexpr Names<LayersMethod, 4> layers_names{{{LayersMethod::automatic, "auto"},
                                               {LayersMethod::linear, "linear"},
                                               {LayersMethod::affine_blend, "affine_blend"},
                                               {LayersMethod::deform, "deform"}}};

bool finite3(const Vec3& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

void check_path(const PathSpec& p) {
  auto bad = [](const std::string& what) { throw InvalidInputError(what); };
  switch (p.type) {
    case PathType::extrude: {
      if (!finite3(p.direction) || p.direction.norm() == 0.0)
        bad("path.direction must be a non-zero vector of three finite numbers");
      if (!(p.length > 0.0) || !std::isfinite(p.length))
        bad(fmt::format("path.length must be positive (got {}): a zero-length path makes flat hexes",
                        p.length));
      if (std::abs(p.direction.z()) <= 1e-12 * p.direction.norm())
        bad(fmt::format(
            "path.direction ({}, {}, {}) lies in the section plane z = 0: the extrusion would be flat",
            p.direction.x(), p.direction.y(), p.direction.z()));
      break;
    }
    case PathType::revolve: {
      if (!finite3(p.axis_point)) bad("path.axis_point must be three finite numbers");
      if (!finite3(p.axis_direction) || p.axis_direction.norm() == 0.0)
        bad("path.axis_direction must be a non-zero vector of three finite numbers");
      if (!std::isfinite(p.angle_deg) || p.angle_deg == 0.0 || std::abs(p.angle_deg) > 360.0)
        bad(fmt::format("path.angle_deg must be non-zero and at most 360 in magnitude (got {})",
                        p.angle_deg));
      const Vec3 d = p.axis_direction.normalized();
      if (std::abs(d.z()) >= 1.0 - 1e-12)
        bad("path.axis_direction is normal to the section plane: the section would turn in its own plane");
      break;
    }
    case PathType::guide: {
      if (p.guide.size() < 2) bad(fmt::format("path.guide needs at least 2 points (got {})", p.guide.size()));
      for (std::size_t i = 0; i < p.guide.size(); ++i)
        if (!finite3(p.guide[i])) bad(fmt::format("path.guide[{}] is not three finite numbers", i));
      double total = 0.0;
      for (std::size_t i = 0; i + 1 < p.guide.size(); ++i) total += (p.guide[i + 1] - p.guide[i]).norm();
      if (!(total > 0.0)) bad("path.guide has zero length");
      for (std::size_t i = 0; i + 1 < p.guide.size(); ++i) {
        const double len = (p.guide[i + 1] - p.guide[i]).norm();
        if (len <= 1e-12 * total)
          bad(fmt::format(
              "path.guide: segment {} (points {} and {}) has zero length; remove the repeated point", i, i,
              i + 1));
      }
      for (std::size_t i = 1; i + 1 < p.guide.size(); ++i) {
        const Vec3 a = (p.guide[i] - p.guide[i - 1]).normalized();
        const Vec3 b = (p.guide[i + 1] - p.guide[i]).normalized();
        if (a.dot(b) <= -1.0 + 1e-9)
          bad(fmt::format("path.guide turns back on itself at point {}: a guide cannot reverse", i));
      }
      break;
    }
  }
  if (p.layer_weights.empty()) {
    if (p.layers < 1) bad(fmt::format("path.layers must be at least 1 (got {})", p.layers));
  } else {
    for (std::size_t i = 0; i < p.layer_weights.size(); ++i)
      if (!(p.layer_weights[i] > 0.0) || !std::isfinite(p.layer_weights[i]))
        bad(fmt::format("path.layers[{}] must be a positive relative thickness (got {})", i,
                        p.layer_weights[i]));
  }
  if (!std::isfinite(p.twist_deg)) bad("path.twist_deg must be a finite number");
}

}  // namespace

std::string_view to_string(PathType t) {
  return name_of(path_names, t);
}
std::string_view to_string(HoleMatching m) {
  return name_of(hole_names, m);
}
std::string_view to_string(ProjectionMethod m) {
  return name_of(projection_names, m);
}
std::string_view to_string(LayersMethod m) {
  return name_of(layers_names, m);
}
PathType parse_path_type(std::string_view s) {
  return parse_name(path_names, s, "path type");
}
HoleMatching parse_hole_matching(std::string_view s) {
  return parse_name(hole_names, s, "hole matching");
}
ProjectionMethod parse_projection_method(std::string_view s) {
  return parse_name(projection_names, s, "projection");
}
LayersMethod parse_layers_method(std::string_view s) {
  return parse_name(layers_names, s, "layers method");
}

DeformOptions default_sweep_deform_options() {
  DeformOptions o;
  o.method = Method::paper;
  o.elastic_model = ElasticModel::rigid;
  o.omega = 100.0;
  return o;
}

std::vector<double> layer_parameters(const PathSpec& p) {
  std::vector<double> t;
  if (p.layer_weights.empty()) {
    if (p.layers < 1)
      throw InvalidInputError(fmt::format("path.layers must be at least 1 (got {})", p.layers));
    t.resize(static_cast<std::size_t>(p.layers) + 1);
    for (Index k = 0; k <= p.layers; ++k) t[static_cast<std::size_t>(k)] = static_cast<double>(k) / p.layers;
  } else {
    double total = 0.0;
    for (std::size_t i = 0; i < p.layer_weights.size(); ++i) {
      if (!(p.layer_weights[i] > 0.0) || !std::isfinite(p.layer_weights[i]))
        throw InvalidInputError(fmt::format("path.layers[{}] must be a positive relative thickness (got {})",
                                            i, p.layer_weights[i]));
      total += p.layer_weights[i];
    }
    t.push_back(0.0);
    double acc = 0.0;
    for (double w : p.layer_weights) {
      acc += w;
      t.push_back(acc / total);
    }
  }
  t.back() = 1.0;
  return t;
}

void check_spec(const SweepSpec& s) {
  auto bad = [](const std::string& what) { throw InvalidInputError(what); };
  const bool src_mesh = s.source.mesh.has_value(), src_loops = !s.source.loops.empty();
  if (src_mesh == src_loops)
    bad(src_mesh ? "source: give either a mesh or loops, not both"
                 : "source: give a mesh or loops (with a size)");
  if (src_loops) {
    validate_outline(s.source.loops, "source.loops");
    if (!(s.source.size > 0.0) || !std::isfinite(s.source.size))
      bad(fmt::format("source.size must be a positive element size (got {})", s.source.size));
  }
  const bool tgt_mesh = s.target.mesh.has_value(), tgt_loops = !s.target.loops.empty();
  if (tgt_mesh == tgt_loops)
    bad(tgt_mesh ? "target: give either a mesh or loops, not both" : "target: give loops or a mesh");
  if (tgt_loops) validate_outline(s.target.loops, "target.loops");
  check_path(s.path);
  if (!(s.correspondence.corner_angle_deg > 0.0) || !(s.correspondence.corner_angle_deg < 180.0))
    bad(fmt::format("correspondence.corner_angle_deg must lie in (0, 180) (got {})",
                    s.correspondence.corner_angle_deg));
  if (!(s.correspondence.unmatched_source_corner_cost >= 0.0) ||
      !std::isfinite(s.correspondence.unmatched_source_corner_cost))
    bad("correspondence.unmatched_source_corner_cost must be >= 0");
  check_options(s.deform);
  check_options(s.untangle);
}

}  // namespace rigidsweep
