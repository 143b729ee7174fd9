#pragma once
// Element loops of the local steps, split over threads (OpenMP when the build has it). Sums are
// taken per fixed-size chunk and then in chunk order, so a result does not depend on the number
// of threads. Internal to src/deform.
#include <cstddef>
#include <vector>

namespace rigidsweep::detail {

inline constexpr std::size_t parallel_chunk = 4096;

/// Σ_{i<n} f(i), f called once per i, possibly concurrently for different i.
template <class F>
double parallel_chunk_sum(std::size_t n, F&& f) {
  const std::size_t chunks = (n + parallel_chunk - 1) / parallel_chunk;
  if (chunks <= 1) {
    double e = 0.0;
    for (std::size_t i = 0; i < n; ++i) e += f(i);
    return e;
  }
  std::vector<double> part(chunks, 0.0);
  const auto nc = static_cast<long>(chunks);
#pragma omp parallel for schedule(static)
  for (long c = 0; c < nc; ++c) {
    const std::size_t lo = static_cast<std::size_t>(c) * parallel_chunk;
    const std::size_t hi = lo + parallel_chunk < n ? lo + parallel_chunk : n;
    double e = 0.0;
    for (std::size_t i = lo; i < hi; ++i) e += f(i);
    part[static_cast<std::size_t>(c)] = e;
  }
  double e = 0.0;
  for (double p : part) e += p;
  return e;
}

}  // namespace rigidsweep::detail
