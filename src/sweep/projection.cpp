#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/projection.hpp>

#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using util::sz;

using util::now_seconds;

double min_planar_quality(const PolyMesh2& mesh, std::span<const Vec2> x) {
  double q = 1.0;
  for (const Face& f : mesh.faces) q = std::min(q, planar_scaled_jacobian(f, x));
  return q;
}

}  // namespace

void check_boundary_feasible(const PolyMesh2& mesh, std::span<const Index> boundary,
                             std::span<const Vec2> targets, std::string_view stage) {
  std::vector<Vec2> x = mesh.points;
  for (std::size_t i = 0; i < boundary.size(); ++i) x[sz(boundary[i])] = targets[i];
  const auto obstructions = find_boundary_obstructions(mesh, x, boundary);
  if (obstructions.empty()) return;
  const BoundaryObstruction& o = obstructions.front();
  std::string more = obstructions.size() > 1
                         ? fmt::format(" ({} more such problem{})", obstructions.size() - 1,
                                       obstructions.size() == 2 ? "" : "s")
                         : std::string();
  throw NoValidResultError(
      fmt::format("{}: no valid mesh can exist with these boundary nodes: {}{}", stage, o.message, more),
      o.element);
}

void make_valid(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> boundary,
                const UntangleOptions& options, std::string_view stage, StageReport& report) {
  const auto bad = inverted_elements(mesh, x);
  report.inverted_before = static_cast<Index>(bad.size());
  report.inverted_elements_before = bad;
  report.inverted_after = report.inverted_before;
  if (!bad.empty()) {
    const UntangleResult u = untangle(mesh, x, boundary, options);
    report.untangle_iterations = u.iterations;
    report.untangle_local_moves = u.local_moves;
    report.untangle_seconds = u.seconds;
    report.inverted_after = static_cast<Index>(inverted_elements(mesh, x).size());
    if (!u.success || report.inverted_after > 0) {
      const Index e = !u.still_inverted.empty()
                          ? u.still_inverted.front()
                          : (u.obstructions.empty() ? -1 : u.obstructions.front().element);
      std::string why = u.obstructions.empty() ? u.message : u.obstructions.front().message;
      throw NoValidResultError(
          fmt::format("{}: {} of {} elements were inverted and untangling failed ({}); element {} is still "
                      "invalid. {}",
                      stage, bad.size(), mesh.n_faces(), to_string(u.status), e,
                      why.empty() ? "Try more boundary nodes near it or a different projection" : why),
          e);
    }
    report.untangled = true;
  }
  report.min_quality = min_planar_quality(mesh, x);
}

ProjectionResult project_face(const PolyMesh2& source, std::span<const Index> boundary,
                              std::span<const Vec2> targets, ProjectionMethod method,
                              const DeformOptions& deform_options, const UntangleOptions& untangle_options,
                              bool untangle_result, const ShapeStage* shape) {
  if (boundary.size() != targets.size())
    throw InvalidInputError(
        fmt::format("projection: {} boundary nodes but {} targets", boundary.size(), targets.size()));
  const double t0 = now_seconds();
  check_boundary_feasible(source, boundary, targets, "projection");
  ProjectionResult out;
  out.report.method = std::string(to_string(method));
  if (method == ProjectionMethod::affine) {
    std::vector<Vec2> from(boundary.size());
    for (std::size_t i = 0; i < boundary.size(); ++i) from[i] = source.points[sz(boundary[i])];
    const Affine2 map = fit_affine(from, targets);
    out.positions = apply_map(map, source.points);
  } else {
    DeformOptions o = deform_options;
    o.constraints = ConstraintMode::hard;
    o.method = method == ProjectionMethod::paper      ? Method::paper
               : method == ProjectionMethod::arap     ? Method::arap
               : method == ProjectionMethod::siiv     ? Method::siiv
               : method == ProjectionMethod::igarashi ? Method::igarashi
                                                      : Method::laplace;
    o.reference = method == ProjectionMethod::laplace ? Reference::none : Reference::affine;
    std::vector<Handle> handles(boundary.size());
    for (std::size_t i = 0; i < boundary.size(); ++i) handles[i] = Handle{boundary[i], targets[i]};
    DeformResult r = deform(source, handles, o);
    out.positions = std::move(r.positions);
    out.report.iterations = r.iterations;
    out.report.energy = r.energy;
    out.report.converged = r.converged;
  }
  // Hard constraints hold to round-off; set them exactly so the end face sits on the outline.
  double err = 0.0;
  for (std::size_t i = 0; i < boundary.size(); ++i) {
    Vec2& p = out.positions[sz(boundary[i])];
    if (method != ProjectionMethod::affine) err = std::max(err, (p - targets[i]).norm());
    p = targets[i];
  }
  out.report.max_boundary_error = err;
  if (untangle_result) {
    make_valid(source, out.positions, boundary, untangle_options, "projection", out.report);
    if (shape && shape->enabled) {
      // Every boundary node not on a sliding loop stays on its target.
      std::vector<char> slides(source.points.size(), 0);
      if (shape->options.slide_boundary)
        for (const SlidingLoop& l : shape->sliding)
          for (Index v : l.nodes) slides[sz(v)] = 1;
      for (Index v : shape->fixed) slides[sz(v)] = 0;
      std::vector<Index> fixed;
      for (Index v : boundary)
        if (!slides[sz(v)]) fixed.push_back(v);
      out.report.shape = optimize_shape(source, out.positions, fixed, shape->sliding, shape->options);
      out.report.shape_ran = true;
      out.report.shape_slide = shape->options.slide_boundary && !shape->sliding.empty();
      out.report.min_quality = out.report.shape.min_sj_after;
    }
  } else {
    const auto bad = inverted_elements(source, out.positions);
    out.report.inverted_before = out.report.inverted_after = static_cast<Index>(bad.size());
    out.report.inverted_elements_before = bad;
    out.report.min_quality = min_planar_quality(source, out.positions);
  }
  out.boundary_positions.resize(boundary.size());
  for (std::size_t i = 0; i < boundary.size(); ++i)
    out.boundary_positions[i] = out.positions[sz(boundary[i])];
  out.report.seconds = now_seconds() - t0;
  return out;
}

}  // namespace rigidsweep
