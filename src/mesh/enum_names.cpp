// The message of an unknown enum name, out of line so that the public header needs no fmt
// (include/rigidsweep/enum_names.hpp). In the mesh floor: the lowest library, below every user.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <rigidsweep/enum_names.hpp>
#include <rigidsweep/error.hpp>

namespace rigidsweep::enum_names {

void throw_unknown_name(std::string_view what, std::string_view name,
                        std::span<const std::string_view> accepted) {
  throw InvalidInputError(
      fmt::format("unknown {} '{}' (expected one of: {})", what, name, fmt::join(accepted, ", ")));
}

}  // namespace rigidsweep::enum_names
