#pragma once
// Private to src/config: DeformOptions <-> JSON through deform_option_table(), shared by handle
// files, sweep specs and reports.
#include <rigidsweep/deform/options.hpp>
#include <string>
#include <vector>

#include "json_doc.hpp"

namespace rigidsweep::config_detail {

/// Applies the keys of the options object at `pointer` (names or aliases of the table) to
/// `options`; appends the names of the options set to `keys` if given. Checks the result with
/// check_options().
/// \throw ParseError naming FILE:LINE and the key
void apply_deform_options(const JsonReader& reader, const Json& object, const std::string& pointer,
                          DeformOptions& options, std::vector<std::string>* keys = nullptr);

/// Every option under its name in the table (the callback is left out).
nlohmann::ordered_json deform_options_to_json(const DeformOptions& options);

}  // namespace rigidsweep::config_detail
