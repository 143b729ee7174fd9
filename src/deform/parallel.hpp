#pragma once
// Element loops of the local steps, split over threads (OpenMP when the build has it). Sums are
// taken per fixed-size chunk and then in chunk order, so a result does not depend on the number
// of threads. Internal to src/deform.
#include <cstddef>
#include <vector>

namespace rigidsweep::detail {

inline constexpr std::size_t parallel_chunk = 4096;
/// Fewer chunks than this run on the calling thread: waking (and then spinning) OpenMP's workers
/// cost more than they saved on small meshes (docs/DEFORM.md, docs/BENCHMARKS.md).
inline constexpr std::size_t parallel_min_chunks = 8;

/// f(lo, hi) for consecutive ranges [lo, hi) covering [0, n), possibly concurrently.
template <class F>
void parallel_ranges(std::size_t n, F&& f) {
  const std::size_t chunks = (n + parallel_chunk - 1) / parallel_chunk;
  if (chunks < parallel_min_chunks) {
    f(std::size_t{0}, n);
    return;
  }
  const auto nc = static_cast<long>(chunks);
#pragma omp parallel for schedule(static)
  for (long c = 0; c < nc; ++c) {
    const std::size_t lo = static_cast<std::size_t>(c) * parallel_chunk;
    f(lo, lo + parallel_chunk < n ? lo + parallel_chunk : n);
  }
}

/// K sums at once: f(lo, hi, acc) adds its range's terms into acc[0..K); the partial sums are
/// combined in chunk order, so the result does not depend on the number of threads.
template <class F>
std::vector<double> parallel_chunk_sums(std::size_t n, std::size_t k, F&& f) {
  const std::size_t chunks = (n + parallel_chunk - 1) / parallel_chunk;
  std::vector<double> part(chunks * k, 0.0), out(k, 0.0);
  const auto nc = static_cast<long>(chunks);
#pragma omp parallel for schedule(static) if (chunks >= parallel_min_chunks)
  for (long c = 0; c < nc; ++c) {
    const std::size_t lo = static_cast<std::size_t>(c) * parallel_chunk;
    f(lo, lo + parallel_chunk < n ? lo + parallel_chunk : n, part.data() + static_cast<std::size_t>(c) * k);
  }
  for (std::size_t c = 0; c < chunks; ++c)
    for (std::size_t j = 0; j < k; ++j) out[j] += part[c * k + j];
  return out;
}

/// max(0, max_{i<n} f(i)), f called once per i, possibly concurrently (a max does not depend on
/// the order it is taken in).
template <class F>
double parallel_chunk_max(std::size_t n, F&& f) {
  const std::size_t chunks = (n + parallel_chunk - 1) / parallel_chunk;
  std::vector<double> part(chunks, 0.0);
  const auto nc = static_cast<long>(chunks);
#pragma omp parallel for schedule(static) if (chunks >= parallel_min_chunks)
  for (long c = 0; c < nc; ++c) {
    const std::size_t lo = static_cast<std::size_t>(c) * parallel_chunk;
    const std::size_t hi = lo + parallel_chunk < n ? lo + parallel_chunk : n;
    double m = 0.0;
    for (std::size_t i = lo; i < hi; ++i) {
      const double v = f(i);
      m = v > m ? v : m;
    }
    part[static_cast<std::size_t>(c)] = m;
  }
  double m = 0.0;
  for (double v : part) m = v > m ? v : m;
  return m;
}

/// Σ_{i<n} f(i), f called once per i, possibly concurrently for different i.
template <class F>
double parallel_chunk_sum(std::size_t n, F&& f) {
  return parallel_chunk_sums(n, 1, [&](std::size_t lo, std::size_t hi, double* acc) {
    double e = 0.0;
    for (std::size_t i = lo; i < hi; ++i) e += f(i);
    acc[0] += e;
  })[0];
}

}  // namespace rigidsweep::detail
