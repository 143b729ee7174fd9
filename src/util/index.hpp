// Small helpers shared by every floor; private to the build (not installed, not public API).
#pragma once

#include <cstddef>
#include <rigidsweep/mesh/types.hpp>

namespace rigidsweep::util {

/// A mesh index as a container subscript (indices are checked non-negative where they are read).
constexpr std::size_t sz(Index i) {
  return static_cast<std::size_t>(i);
}

}  // namespace rigidsweep::util
