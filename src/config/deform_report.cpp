#include <cmath>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/io/atomic_file.hpp>

#include "deform_options_json.hpp"
#include "shape_json.hpp"

namespace rigidsweep {
namespace {

using Json = nlohmann::ordered_json;

Json number(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

Json untangle_json(const ValidResultReport& u) {
  Json j = Json::object();
  j["enabled"] = true;
  j["attempted"] = u.attempted;
  j["success"] = u.success;
  j["status"] = std::string(to_string(u.status));
  j["inverted_before"] = u.inverted_before;
  j["inverted_after"] = u.inverted_after;
  j["still_inverted"] = u.still_inverted;
  j["fixed_vertices"] = u.fixed_vertices;
  j["iterations"] = u.iterations;
  j["newton_iterations"] = u.newton_iterations;
  j["local_moves"] = u.local_moves;
  j["regions"] = u.regions;
  j["min_planar_sj_before"] = number(u.min_quality_before);
  j["min_planar_sj_after"] = number(u.min_quality_after);
  j["max_move"] = number(u.max_move);
  j["seconds"] = number(u.seconds);
  j["start"] = u.start;
  // The shape optimisation that ran after a successful untangling (docs/SHAPE.md).
  if (u.shape_ran) {
    Json shape = {{"ran", true}};
    shape.update(config_detail::shape_result_json(u.shape));
    j["shape"] = std::move(shape);
  } else {
    j["shape"] = {{"ran", false}};
  }
  if (!u.first_attempt.empty()) j["first_attempt"] = u.first_attempt;
  Json obstructions = Json::array();
  for (const BoundaryObstruction& o : u.obstructions)
    obstructions.push_back({{"kind", std::string(to_string(o.kind))},
                            {"element", o.element},
                            {"vertex", o.vertex},
                            {"message", o.message}});
  j["obstructions"] = std::move(obstructions);
  j["element"] = u.element;
  j["message"] = u.message;
  return j;
}

}  // namespace

std::string valid_result_json(const ValidResultReport& report) {
  return untangle_json(report).dump(2);
}

std::string deform_report_json(const DeformResult& r, const DeformOptions& o, const DeformReportContext& c) {
  Json j = Json::object();
  j["program"] = c.version.empty() ? std::string("rigidsweep") : "rigidsweep " + c.version;
  j["files"] = {
      {"mesh", c.mesh_file}, {"handles", c.handles_file}, {"output", c.output_file}, {"svg", c.svg_file}};
  j["mesh"] = {{"vertices", c.n_vertices},
               {"faces", c.n_faces},
               {"triangles", c.n_triangles},
               {"quads", c.n_quads},
               {"components", c.n_components},
               {"flipped_faces", c.flipped_faces},
               {"bbox_diagonal", number(c.bbox_diagonal)}};
  j["notes"] = c.notes;
  j["handles"] = c.n_handles;
  j["method"] = std::string(to_string(o.method));
  j["options"] = config_detail::deform_options_to_json(o);
  j["iterations"] = r.iterations;
  j["energy"] = number(r.energy);
  j["energy_initial"] = r.energy_history.empty() ? Json(nullptr) : number(r.energy_history.front());
  Json history = Json::array();
  for (double e : r.energy_history) history.push_back(number(e));
  j["energy_history"] = std::move(history);
  j["converged"] = r.converged;
  j["stop_reason"] = std::string(to_string(r.stop_reason));
  j["inverted_count"] = r.inverted_count;
  j["inverted_elements"] = r.inverted_elements;
  j["max_handle_error"] = number(r.max_handle_error);
  j["max_handle_error_relative"] =
      c.bbox_diagonal > 0.0 ? number(r.max_handle_error / c.bbox_diagonal) : Json(nullptr);
  if (c.untangle) {
    j["untangle"] = untangle_json(*c.untangle);
    j["untangle"].erase("seconds");           // in "times", with the other clocks
    j["untangle"]["shape"].erase("seconds");  // part of times.untangle_seconds
  } else
    j["untangle"] = {{"enabled", c.untangle_enabled}};
  j["area_ratio_min"] = number(r.area_ratio_min);
  j["area_ratio_max"] = number(r.area_ratio_max);
  j["formulation_used"] = r.direct_formulation ? "direct" : "local-global";
  // A one-solve method (siiv, laplace, ...) has no iteration for a solver to run.
  j["solver_used"] =
      r.stop_reason == StopReason::single_solve ? Json(nullptr) : Json(std::string(to_string(r.solver)));
  j["factorizations"] = r.factorizations;
  j["linear_solves"] = r.linear_solves;
  j["times"] = {{"read_seconds", number(c.read_seconds)},
                {"setup_seconds", number(r.setup_seconds)},
                {"solve_seconds", number(r.solve_seconds)},
                {"linear_solve_seconds", number(r.linear_solve_seconds)},
                {"untangle_seconds", number(c.untangle ? c.untangle->seconds : 0.0)},
                {"total_seconds", number(c.total_seconds)}};
  if (c.threads > 0) j["times"]["threads"] = c.threads;
  return j.dump(2) + "\n";
}

void write_deform_report(const std::filesystem::path& path, const DeformResult& result,
                         const DeformOptions& options, const DeformReportContext& context) {
  const std::string text = deform_report_json(result, options, context);
  AtomicFile file(path);
  file.stream() << text;
  file.commit();
}

std::string deform_options_json(const DeformOptions& options) {
  return config_detail::deform_options_to_json(options).dump(2);
}

}  // namespace rigidsweep
