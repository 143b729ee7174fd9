#pragma once
// Shared by the libFuzzer targets (docs/FUZZING.md). A target returns normally for any input the
// library accepts or rejects with one of its typed exceptions (rigidsweep::Error); anything else
// -- another exception type, a sanitizer report, a broken invariant checked with fuzz_require() --
// ends the process, which is what libFuzzer counts as a crash.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <rigidsweep/error.hpp>
#include <string>

namespace rigidsweep::fuzz {

inline std::string as_string(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

/// Aborts with a message: an invariant the library promises did not hold.
[[noreturn]] inline void fuzz_fail(const char* what) {
  std::fprintf(stderr, "fuzz invariant broken: %s\n", what);
  std::abort();
}

inline void fuzz_require(bool ok, const char* what) {
  if (!ok) fuzz_fail(what);
}

/// Runs f(); the library's own exceptions are an accepted outcome.
template <class F>
void expect_clean(F&& f) {
  try {
    f();
  } catch (const rigidsweep::Error&) {
    // A clear, typed error: fine.
  }
}

}  // namespace rigidsweep::fuzz
