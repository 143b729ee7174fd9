#pragma once
// Name tables for enum classes: to_string() and parse_*() of every option enum are built on these,
// so each enum's names are written once and an unknown name lists the accepted ones.
#include <array>
#include <cstddef>
#include <span>
#include <string_view>
#include <utility>

namespace rigidsweep::enum_names {

template <class E, std::size_t N>
using Names = std::array<std::pair<E, std::string_view>, N>;

/// The name of \p e in \p names, or "?" if it has none.
template <class E, std::size_t N>
std::string_view name_of(const Names<E, N>& names, E e) {
  for (const auto& [v, s] : names)
    if (v == e) return s;
  return "?";
}

/// \throw InvalidInputError "unknown WHAT 'NAME' (expected one of: A, B, ...)"
[[noreturn]] void throw_unknown_name(std::string_view what, std::string_view name,
                                     std::span<const std::string_view> accepted);

/// The enum value called \p s in \p names.
/// \throw InvalidInputError if \p s is none of them (the message lists the accepted names)
template <class E, std::size_t N>
E parse_name(const Names<E, N>& names, std::string_view s, std::string_view what) {
  std::array<std::string_view, N> accepted;
  for (std::size_t i = 0; i < N; ++i) {
    if (names[i].second == s) return names[i].first;
    accepted[i] = names[i].second;
  }
  throw_unknown_name(what, s, accepted);
}

}  // namespace rigidsweep::enum_names
