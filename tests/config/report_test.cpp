// The deform report and the options object: the report holds every documented field, and options
// written by deform_options_json() read back to the same options.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/error.hpp>
#include <sstream>

namespace rigidsweep {
namespace {

DeformResult sample_result() {
  DeformResult r;
  r.positions = {Vec2(0, 0), Vec2(1, 0), Vec2(0, 1)};
  r.iterations = 4;
  r.energy_history = {3.0, 2.0, 1.5, 1.25, 1.2};
  r.energy = 1.2;
  r.converged = true;
  r.stop_reason = StopReason::small_move;
  r.inverted_count = 2;
  r.inverted_elements = {7, 9};
  r.max_handle_error = 2e-16;
  r.area_ratio_min = 0.97;
  r.area_ratio_max = 1.02;
  r.setup_seconds = 0.01;
  r.solve_seconds = 0.02;
  r.factorizations = 1;
  return r;
}

TEST(DeformReport, HasEveryField) {
  DeformReportContext c;
  c.mesh_file = "bar.obj";
  c.n_vertices = 3;
  c.n_faces = 1;
  c.n_triangles = 1;
  c.n_handles = 2;
  c.bbox_diagonal = 2.0;
  DeformOptions o;
  o.method = Method::arap;
  const auto j = nlohmann::json::parse(deform_report_json(sample_result(), o, c));
  for (const char* key :
       {"files", "mesh", "handles", "method", "options", "iterations", "energy", "energy_initial",
        "energy_history", "converged", "stop_reason", "inverted_count", "inverted_elements",
        "max_handle_error", "area_ratio_min", "area_ratio_max", "times"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["mesh"]["vertices"], 3);
  EXPECT_EQ(j["method"], "arap");
  EXPECT_EQ(j["options"]["method"], "arap");
  EXPECT_EQ(j["iterations"], 4);
  EXPECT_EQ(j["energy_history"].size(), 5u);
  EXPECT_EQ(j["energy_initial"], 3.0);
  EXPECT_EQ(j["stop_reason"], "small-move");
  EXPECT_EQ(j["inverted_count"], 2);
  EXPECT_EQ(j["inverted_elements"], nlohmann::json::array({7, 9}));
  EXPECT_DOUBLE_EQ(j["max_handle_error_relative"].get<double>(), 1e-16);
  EXPECT_TRUE(j["times"].contains("solve_seconds"));
  EXPECT_EQ(j["solver_used"], "local-global");
}

TEST(DeformReport, SolverUsedIsTheOneThatRanAndNullForOneSolve) {
  DeformResult r = sample_result();
  r.solver = Solver::newton;
  EXPECT_EQ(nlohmann::json::parse(deform_report_json(r, DeformOptions{}, {}))["solver_used"], "newton");
  r.stop_reason = StopReason::single_solve;
  EXPECT_TRUE(nlohmann::json::parse(deform_report_json(r, DeformOptions{}, {}))["solver_used"].is_null());
}

TEST(DeformReport, NonFiniteNumbersBecomeNull) {
  DeformResult r = sample_result();
  r.energy = std::numeric_limits<double>::quiet_NaN();
  r.area_ratio_min = -std::numeric_limits<double>::infinity();
  const auto j = nlohmann::json::parse(deform_report_json(r, {}, {}));
  EXPECT_TRUE(j["energy"].is_null());
  EXPECT_TRUE(j["area_ratio_min"].is_null());
}

TEST(DeformReport, OptionsRoundTrip) {
  DeformOptions o;
  o.method = Method::igarashi;
  o.omega = 0.25;
  o.constraints = ConstraintMode::soft;
  o.soft_weight = 123.0;
  o.reference = Reference::similarity;
  o.formulation = Formulation::local_global;
  o.elastic_weights = ElasticWeights::uniform;
  o.elastic_model = ElasticModel::rigid;
  o.initial = InitialGuess::siiv;
  o.max_iterations = 17;
  o.move_tolerance = 3e-6;
  o.energy_tolerance = 4e-9;
  o.quad_diagonals = true;
  o.anderson = false;
  o.anderson_depth = 3;
  o.local_global_min_vertices = 1234;
  const DeformOptions back = deform_options_from_json(deform_options_json(o), "report.json");
  EXPECT_EQ(back.method, o.method);
  EXPECT_EQ(back.omega, o.omega);
  EXPECT_EQ(back.constraints, o.constraints);
  EXPECT_EQ(back.soft_weight, o.soft_weight);
  EXPECT_EQ(back.reference, o.reference);
  EXPECT_EQ(back.formulation, o.formulation);
  EXPECT_EQ(back.elastic_weights, o.elastic_weights);
  EXPECT_EQ(back.elastic_model, o.elastic_model);
  EXPECT_EQ(back.initial, o.initial);
  EXPECT_EQ(back.max_iterations, o.max_iterations);
  EXPECT_EQ(back.move_tolerance, o.move_tolerance);
  EXPECT_EQ(back.energy_tolerance, o.energy_tolerance);
  EXPECT_EQ(back.quad_diagonals, o.quad_diagonals);
  EXPECT_EQ(back.anderson, o.anderson);
  EXPECT_EQ(back.anderson_depth, o.anderson_depth);
  EXPECT_EQ(back.local_global_min_vertices, o.local_global_min_vertices);
}

TEST(DeformReport, WriteIsAtomicAndFailsCleanly) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("rs_report_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::create_directories(dir);
  const auto path = dir / "r.json";
  write_deform_report(path, sample_result(), {}, {});
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(nlohmann::json::parse(ss.str())["iterations"], 4);
  EXPECT_THROW(write_deform_report(dir / "missing" / "r.json", sample_result(), {}, {}), IoError);
  std::size_t files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1u);  // no temporary left behind
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rigidsweep
