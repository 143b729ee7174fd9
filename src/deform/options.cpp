#include <fmt/format.h>

#include <array>
#include <cmath>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/enum_names.hpp>
#include <rigidsweep/error.hpp>
#include <utility>

namespace rigidsweep {
namespace {

using enum_names::name_of;
using enum_names::Names;
using enum_names::parse_name;

constexpr Names<Method, 6> method_names{{{Method::paper, "paper"},
                                         {Method::siiv, "siiv"},
                                         {Method::arap, "arap"},
                                         {Method::igarashi, "igarashi"},
                                         {Method::affine, "affine"},
                                         {Method::laplace, "laplace"}}};
constexpr Names<ConstraintMode, 2> constraint_names{
    {{ConstraintMode::hard, "hard"}, {ConstraintMode::soft, "soft"}}};
constexpr Names<Reference, 3> reference_names{
    {{Reference::none, "none"}, {Reference::similarity, "similarity"}, {Reference::affine, "affine"}}};
constexpr Names<Formulation, 3> formulation_names{{{Formulation::automatic, "auto"},
                                                   {Formulation::direct, "direct"},
                                                   {Formulation::local_global, "local-global"}}};
constexpr Names<Solver, 4> solver_names{{{Solver::automatic, "auto"},
                                         {Solver::local_global, "local-global"},
                                         {Solver::lbfgs, "lbfgs"},
                                         {Solver::newton, "newton"}}};
constexpr Names<ElasticWeights, 2> weight_names{
    {{ElasticWeights::cotangent, "cotangent"}, {ElasticWeights::uniform, "uniform"}}};
constexpr Names<ElasticModel, 2> model_names{{{ElasticModel::area, "area"}, {ElasticModel::rigid, "rigid"}}};
constexpr Names<InitialGuess, 6> initial_names{{{InitialGuess::automatic, "auto"},
                                                {InitialGuess::siiv, "siiv"},
                                                {InitialGuess::harmonic, "harmonic"},
                                                {InitialGuess::guided, "guided"},
                                                {InitialGuess::rest, "rest"},
                                                {InitialGuess::previous, "previous"}}};
constexpr Names<StopReason, 5> stop_names{{{StopReason::small_move, "small-move"},
                                           {StopReason::small_decrease, "small-energy-decrease"},
                                           {StopReason::max_iterations, "max-iterations"},
                                           {StopReason::single_solve, "single-solve"},
                                           {StopReason::interrupted, "interrupted"}}};

}  // namespace

std::string_view to_string(Method m) {
  return name_of(method_names, m);
}
std::string_view to_string(ConstraintMode m) {
  return name_of(constraint_names, m);
}
std::string_view to_string(Reference r) {
  return name_of(reference_names, r);
}
std::string_view to_string(Formulation f) {
  return name_of(formulation_names, f);
}
std::string_view to_string(Solver s) {
  return name_of(solver_names, s);
}
std::string_view to_string(ElasticWeights w) {
  return name_of(weight_names, w);
}
std::string_view to_string(ElasticModel m) {
  return name_of(model_names, m);
}
std::string_view to_string(InitialGuess g) {
  return name_of(initial_names, g);
}
std::string_view to_string(StopReason r) {
  return name_of(stop_names, r);
}
Method parse_method(std::string_view s) {
  return parse_name(method_names, s, "method");
}
ConstraintMode parse_constraint_mode(std::string_view s) {
  return parse_name(constraint_names, s, "constraint mode");
}
Reference parse_reference(std::string_view s) {
  return parse_name(reference_names, s, "reference shape");
}
Formulation parse_formulation(std::string_view s) {
  return parse_name(formulation_names, s, "formulation");
}
Solver parse_solver(std::string_view s) {
  return parse_name(solver_names, s, "solver");
}
ElasticWeights parse_elastic_weights(std::string_view s) {
  return parse_name(weight_names, s, "elastic weighting");
}
ElasticModel parse_elastic_model(std::string_view s) {
  return parse_name(model_names, s, "elastic model");
}
InitialGuess parse_initial_guess(std::string_view s) {
  return parse_name(initial_names, s, "initial guess");
}

void check_options(const DeformOptions& o) {
  auto bad = [](const std::string& what) { throw InvalidInputError(what); };
  if (!(o.omega > 0.0) || !std::isfinite(o.omega))
    bad(fmt::format("omega must be a positive number (got {})", o.omega));
  if (o.max_iterations < 0) bad(fmt::format("the iteration limit must be >= 0 (got {})", o.max_iterations));
  if (!(o.move_tolerance >= 0.0) || !std::isfinite(o.move_tolerance))
    bad(fmt::format("the move tolerance must be >= 0 (got {})", o.move_tolerance));
  if (!(o.energy_tolerance >= 0.0) || !std::isfinite(o.energy_tolerance))
    bad(fmt::format("the energy tolerance must be >= 0 (got {})", o.energy_tolerance));
  if (!(o.soft_weight > 0.0) || !std::isfinite(o.soft_weight))
    bad(fmt::format("the soft-constraint weight must be positive (got {})", o.soft_weight));
  if (o.anderson_depth < 1 || o.anderson_depth > 50)
    bad(fmt::format("the Anderson depth must be between 1 and 50 (got {})", o.anderson_depth));
  if (o.lbfgs_history < 1 || o.lbfgs_history > 50)
    bad(fmt::format("the L-BFGS history must be between 1 and 50 (got {})", o.lbfgs_history));
  if (o.hessian_every < 1)
    bad(fmt::format("the Hessian refactorisation period must be >= 1 (got {})", o.hessian_every));
}

}  // namespace rigidsweep
