#pragma once
// libstdc++'s std::norm(complex) squares a hypot() call unless -ffast-math is on, which made it
// the hot spot of every local step; these are the plain formulas.
#include <complex>
#include <rigidsweep/mesh/types.hpp>

namespace rigidsweep::detail {

inline double norm2(std::complex<double> z) {
  return z.real() * z.real() + z.imag() * z.imag();
}

/// A plane point as the complex number x + iy, and back (docs/METHOD.md §1).
inline std::complex<double> to_c(const Vec2& p) {
  return {p.x(), p.y()};
}
inline Vec2 to_v(std::complex<double> z) {
  return {z.real(), z.imag()};
}

}  // namespace rigidsweep::detail
