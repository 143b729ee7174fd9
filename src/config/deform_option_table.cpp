#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <limits>
#include <rigidsweep/config/deform_option_table.hpp>
#include <rigidsweep/error.hpp>
#include <type_traits>
#include <utility>

namespace rigidsweep {
namespace {

template <auto M>
using MemberType = std::remove_cvref_t<decltype(std::declval<DeformOptions&>().*M)>;

template <auto M>
OptionValue get_number(const DeformOptions& o) {
  return static_cast<double>(o.*M);
}
template <auto M>
void set_number(DeformOptions& o, const OptionValue& v) {
  o.*M = std::get<double>(v);
}

template <auto M>
OptionValue get_integer(const DeformOptions& o) {
  return static_cast<std::int64_t>(o.*M);
}
template <auto M>
void set_integer(DeformOptions& o, const OptionValue& v) {
  using T = MemberType<M>;
  const std::int64_t x = std::get<std::int64_t>(v);
  if (x < std::numeric_limits<T>::min() || x > std::numeric_limits<T>::max())
    throw InvalidInputError(fmt::format("{} is out of range (at most {})", x, std::numeric_limits<T>::max()));
  o.*M = static_cast<T>(x);
}

template <auto M>
OptionValue get_bool(const DeformOptions& o) {
  return o.*M;
}
template <auto M>
void set_bool(DeformOptions& o, const OptionValue& v) {
  o.*M = std::get<bool>(v);
}

template <auto M>
OptionValue get_choice(const DeformOptions& o) {
  return std::string(to_string(o.*M));
}
template <auto M, auto Parse>
void set_choice(DeformOptions& o, const OptionValue& v) {
  o.*M = Parse(std::get<std::string>(v));
}
// The option enums are contiguous from 0 and to_string() answers "?" past the last enumerator, so
// the names come from the library's own table (src/deform/options.cpp) rather than a copy.
template <auto M>
std::vector<std::string_view> choice_names() {
  std::vector<std::string_view> names;
  for (int i = 0;; ++i) {
    const std::string_view s = to_string(static_cast<MemberType<M>>(i));
    if (s == "?") return names;
    names.push_back(s);
  }
}

using Aliases = std::vector<std::string_view>;

template <auto M>
DeformOptionRow number_row(std::string_view name, Aliases aliases, std::string_view member,
                           std::string_view help) {
  return {name,           std::move(aliases), member, OptionType::number, help, 0,
          &get_number<M>, &set_number<M>,     nullptr};
}
template <auto M>
DeformOptionRow integer_row(std::string_view name, Aliases aliases, std::string_view member,
                            std::string_view help, std::int64_t min_value) {
  return {name,   std::move(aliases), member,          OptionType::integer,
          help,   min_value,          &get_integer<M>, &set_integer<M>,
          nullptr};
}
template <auto M>
DeformOptionRow bool_row(std::string_view name, std::string_view member, std::string_view help) {
  return {name, {}, member, OptionType::boolean, help, 0, &get_bool<M>, &set_bool<M>, nullptr};
}
template <auto M, auto Parse>
DeformOptionRow choice_row(std::string_view name, Aliases aliases, std::string_view member,
                           std::string_view help) {
  return {name,           std::move(aliases),    member,          OptionType::choice, help, 0,
          &get_choice<M>, &set_choice<M, Parse>, &choice_names<M>};
}

using O = DeformOptions;

// One row per option. The user-facing name is the member's; the aliases are the names the CLI,
// handle files and Python used before the table (docs/CLI.md lists them as deprecated).
const std::vector<DeformOptionRow>& rows() {
  static const std::vector<DeformOptionRow> table{
      choice_row<&O::method, parse_method>("method", {}, "method",
                                           "The energy (paper: E_SIIV + omega x E_EL)"),
      number_row<&O::omega>("omega", {}, "omega",
                            "Weight of the elastic energy against SIIV (paper method), > 0"),
      integer_row<&O::max_iterations>("max_iterations", {"iterations"}, "max_iterations",
                                      "Maximum number of iterations", 0),
      number_row<&O::move_tolerance>("move_tolerance", {"tolerance"}, "move_tolerance",
                                     "Stop when the largest vertex move < this x the rest bbox diagonal"),
      number_row<&O::energy_tolerance>("energy_tolerance", {}, "energy_tolerance",
                                       "Stop when the relative energy decrease < this"),
      choice_row<&O::constraints, parse_constraint_mode>(
          "constraints", {}, "constraints", "Handles met to round-off (hard) or by penalties (soft)"),
      number_row<&O::soft_weight>("soft_weight", {}, "soft_weight",
                                  "Penalty weight of soft constraints, x the mean diagonal of the system"),
      choice_row<&O::reference, parse_reference>("reference", {}, "reference",
                                                 "Rest shape of both energies (fitted to the handles)"),
      choice_row<&O::formulation, parse_formulation>("formulation", {}, "formulation",
                                                     "How the quadric is solved"),
      choice_row<&O::elastic_weights, parse_elastic_weights>("elastic_weights", {"weights"},
                                                             "elastic_weights", "Elastic edge weights"),
      choice_row<&O::elastic_model, parse_elastic_model>(
          "elastic_model", {"elastic"}, "elastic_model",
          "Elastic term of the paper method: area-preserving fit or rotations"),
      choice_row<&O::initial, parse_initial_guess>(
          "initial", {}, "initial",
          "Initial guess (auto: arap guided, else siiv; previous: the last result)"),
      bool_row<&O::quad_diagonals>("quad_diagonals", "quad_diagonals",
                                   "SIIV on quads also ties each corner to its diagonal vertex"),
      bool_row<&O::anderson>("anderson", "anderson",
                             "Anderson acceleration of the iterations (monotone safeguard)"),
      integer_row<&O::anderson_depth>("anderson_depth", {}, "anderson_depth",
                                      "Anderson history length, 1..50", 0),
      choice_row<&O::solver, parse_solver>("solver", {}, "solver",
                                           "How paper and arap are minimised: auto (newton for paper with "
                                           "the area model where the direct form "
                                           "runs, except from the previous result; else local-global), "
                                           "local-global (Anderson), lbfgs, newton"),
      integer_row<&O::lbfgs_history>("lbfgs_history", {}, "lbfgs_history", "L-BFGS history length, 1..50", 0),
      integer_row<&O::hessian_every>("hessian_every", {}, "hessian_every",
                                     "newton: refactorise the Hessian every this many iterations", 0),
      bool_row<&O::newton_step_bound>("newton_step_bound", "newton_step_bound",
                                      "newton: bound each step so that no valid element inverts along it"),
      integer_row<&O::local_global_min_vertices>(
          "local_global_min_vertices", {}, "local_global_min_vertices",
          "Formulation auto switches to local/global from this many vertices", 0),
  };
  return table;
}

std::string normalised(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = c == '-' ? '_' : static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Optimal string alignment distance: a transposition ("omgea") costs one edit, as a typo does.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      d[i][j] =
          std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[n][m];
}

}  // namespace

std::span<const DeformOptionRow> deform_option_table() {
  return rows();
}

const DeformOptionRow* find_deform_option(std::string_view key) {
  for (const DeformOptionRow& row : rows()) {
    if (row.name == key) return &row;
    if (std::find(row.aliases.begin(), row.aliases.end(), key) != row.aliases.end()) return &row;
  }
  return nullptr;
}

const DeformOptionRow* closest_deform_option(std::string_view key) {
  const std::string k = normalised(key);
  const DeformOptionRow* best = nullptr;
  std::size_t best_distance = std::numeric_limits<std::size_t>::max();
  for (const DeformOptionRow& row : rows()) {
    auto consider = [&](std::string_view name) {
      const std::size_t d = edit_distance(k, std::string(name));
      if (d < best_distance) best_distance = d, best = &row;
    };
    consider(row.name);
    for (std::string_view a : row.aliases) consider(a);
  }
  // At most two edits, and fewer than half the word: "omga" means omega, "x" means nothing.
  return best_distance <= 2 && 2 * best_distance < k.size() ? best : nullptr;
}

std::string integer_range_error(const DeformOptionRow& row, std::int64_t v) {
  if (v < row.min_integer) return fmt::format("must be at least {}, got {}", row.min_integer, v);
  if (v > std::numeric_limits<int>::max()) return fmt::format("is too large ({})", v);
  return {};
}

std::string option_flag(std::string_view name) {
  std::string flag = "--" + std::string(name);
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

std::string option_value_text(const OptionValue& v) {
  return std::visit(
      [](const auto& x) -> std::string {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>)
          return x ? "true" : "false";
        else if constexpr (std::is_same_v<T, std::string>)
          return x;
        else
          return fmt::format("{}", x);
      },
      v);
}

std::string deform_option_names() {
  std::string s;
  for (const DeformOptionRow& row : rows()) s += (s.empty() ? "" : ", ") + std::string(row.name);
  return s;
}

}  // namespace rigidsweep
