#pragma once
// Anderson acceleration of a fixed-point map u ↦ G(u) (the local/global step), with the monotone
// safeguard of Peng et al. 2018: the caller keeps a mixed iterate only if it lowers the energy
// and restarts the history otherwise. The least-squares problem of the mixing weights is solved
// through its small Gram matrix, updated one column per iteration, so an iteration costs
// O(depth·n) beyond the map itself. Internal to src/deform.
#include <Eigen/Core>
#include <cstddef>

#include "huge_pages.hpp"

namespace rigidsweep::detail {

class Anderson {
public:
  /// Iterates of `n` doubles, at most `depth` difference columns (0: no acceleration).
  Anderson(std::size_t n, int depth);

  /// Records g = G(u) and writes the mixed iterate into `mixed`; false (and `mixed` untouched)
  /// when there is no history yet or the mixing weights are not finite.
  bool mix(const double* u, const double* g, double* mixed);
  /// Forgets the history (after a rejected mixed iterate).
  void restart() noexcept { cols_ = next_col_ = 0; }
  bool enabled() const noexcept { return depth_ > 0; }

private:
  double* df(std::size_t k) noexcept { return df_.data() + k * n_; }
  double* dg(std::size_t k) noexcept { return dg_.data() + k * n_; }

  std::size_t n_ = 0;
  int depth_ = 0;
  // The difference columns live on huge pages: first touches of fresh 4 KiB pages are a
  // visible part of a short run's iteration time on large meshes.
  HugeVector<double> df_, dg_, f_prev_, g_prev_;
  Eigen::MatrixXd gram_;
  bool have_prev_ = false;
  int cols_ = 0, next_col_ = 0;
};

}  // namespace rigidsweep::detail
