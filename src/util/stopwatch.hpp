// Wall-clock timing of the stages a report names; private to the build.
#pragma once

#include <chrono>

namespace rigidsweep::util {

/// The steady clock in seconds, for differences only.
inline double now_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

/// Seconds on the steady clock since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Seconds since construction (or the last restart), on the steady clock.
class Stopwatch {
public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  [[nodiscard]] double seconds() const { return seconds_since(start_); }
  [[nodiscard]] double milliseconds() const { return 1e3 * seconds(); }
  void restart() { start_ = std::chrono::steady_clock::now(); }

private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace rigidsweep::util
