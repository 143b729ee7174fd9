// "3, 7, 12, ... (40 more)": element ids in a message, shared by the CLI and the Python module.
#pragma once

#include <cstddef>
#include <rigidsweep/mesh/types.hpp>
#include <string>
#include <vector>

namespace rigidsweep::util {

/// The first `max_shown` ids, comma-separated, and how many more there are.
inline std::string id_list(const std::vector<Index>& ids, std::size_t max_shown = 20) {
  std::string s;
  for (std::size_t i = 0; i < ids.size() && i < max_shown; ++i) s += (i ? ", " : "") + std::to_string(ids[i]);
  if (ids.size() > max_shown) s += ", ... (" + std::to_string(ids.size() - max_shown) + " more)";
  return s;
}

}  // namespace rigidsweep::util
