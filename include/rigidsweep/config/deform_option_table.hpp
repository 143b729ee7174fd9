#pragma once
// The one table of the deformation options (docs/CLI.md, "Deformation options"): every front end
// (the CLI's flags and --help, the "options" object of handle files, the sweep spec's "deform"
// object, the report's "options", the Python keywords) is generated from it, so an option has one
// name everywhere: snake_case in JSON and Python (`max_iterations`), kebab-case on the command
// line (`--max-iterations`). Earlier spellings stay accepted as aliases.
#include <cstdint>
#include <rigidsweep/deform/options.hpp>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace rigidsweep {

enum class OptionType {
  number,   ///< a finite double
  integer,  ///< an integer; the readers accept [DeformOptionRow::min_integer, INT_MAX]
  boolean,
  choice,  ///< an enumerator, by its to_string() name
};

/// One option's value as the front ends carry it: a choice by name. The alternative matches the
/// row's OptionType (double, std::int64_t, bool, std::string).
using OptionValue = std::variant<double, std::int64_t, bool, std::string>;

struct DeformOptionRow {
  std::string_view name;                  ///< snake_case: JSON key, Python keyword, `--kebab-case` flag
  std::vector<std::string_view> aliases;  ///< earlier snake_case spellings: deprecated, still accepted
  std::string_view member;                ///< the DeformOptions member it sets
  OptionType type = OptionType::number;
  std::string_view help;         ///< one line; choices() and the default are added by the front ends
  std::int64_t min_integer = 0;  ///< integer options: the smallest value the readers accept
  /// The member's value in `o` (a choice as its to_string() name).
  OptionValue (*get)(const DeformOptions& o) = nullptr;
  /// Sets the member (ranges are left to check_options(), see integer_range_error()).
  /// \pre `v` holds the alternative of `type`
  /// \throw InvalidInputError for an unknown choice (listing the accepted names) or an integer
  ///   that does not fit the member
  void (*set)(DeformOptions& o, const OptionValue& v) = nullptr;
  /// The accepted names of a choice option, in declaration order (empty for other types).
  std::vector<std::string_view> (*choices)() = nullptr;
};

/// Every deformation option (the iteration callback is not one), in the order of docs/CLI.md.
std::span<const DeformOptionRow> deform_option_table();

/// The row whose name or alias is `key` (snake_case), or nullptr.
const DeformOptionRow* find_deform_option(std::string_view key);

/// The option an unknown `key` was probably meant to be (a name or alias within a small edit
/// distance, case and '-'/'_' ignored), or nullptr if none is close.
const DeformOptionRow* closest_deform_option(std::string_view key);

/// What is wrong with `v` for an integer row ("must be at least 0, got -3"), or "" if nothing.
/// The JSON and Python readers refuse such values naming the key as written.
std::string integer_range_error(const DeformOptionRow& row, std::int64_t v);

/// "max_iterations" -> "--max-iterations".
std::string option_flag(std::string_view name);

/// The value as a user writes it: numbers in shortest round-trip form, true/false, a choice's name.
std::string option_value_text(const OptionValue& v);

/// The canonical names, comma-separated (for "the accepted options are: ..." messages).
std::string deform_option_names();

}  // namespace rigidsweep
