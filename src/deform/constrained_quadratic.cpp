#include "constrained_quadratic.hpp"

#include <chrono>
#include <cmath>
#include <rigidsweep/error.hpp>
#include <type_traits>

#include "parallel.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep::detail {

using util::sz;

template <class Scalar>
Eigen::SparseMatrix<Scalar> ConstrainedQuadratic::free_block(const LowerTriangle& A,
                                                             std::span<const Index> free_index) const {
  // Free unknowns keep their order, so the lower triangle stays lower.
  const auto nf = static_cast<Index>(free_list_.size());
  Eigen::SparseMatrix<Scalar> M(nf, nf);
  std::size_t nnz = 0;
  for (int r : A.inner) nnz += free_index[sz(r)] >= 0 ? 1 : 0;
  M.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  int* mo = M.outerIndexPtr();
  int* mi = M.innerIndexPtr();
  Scalar* mv = M.valuePtr();
  std::size_t at = 0;
  mo[0] = 0;
  for (Index c = 0, fc = 0; c < n_; ++c) {
    if (free_index[sz(c)] < 0) continue;
    for (int k = A.outer[sz(c)]; k < A.outer[sz(c) + 1]; ++k) {
      const Index fr = free_index[sz(A.inner[sz(k)])];
      if (fr < 0) continue;
      mi[at] = static_cast<int>(fr);
      if constexpr (std::is_same_v<Scalar, double>)
        mv[at] = A.values[sz(k)].real();
      else
        mv[at] = A.values[sz(k)];
      ++at;
    }
    mo[++fc] = static_cast<int>(at);
  }
  if (!hard_)
    for (Index v : fixed_) mv[mo[free_index[sz(v)]]] += kappa_;  // the diagonal comes first
  return M;
}

bool ConstrainedQuadratic::precompute(const LowerTriangle& A, bool real, std::span<const Index> fixed,
                                      ConstraintMode mode, double soft_weight) {
  n_ = A.size();
  real_ = real;
  hard_ = mode == ConstraintMode::hard;
  fixed_.assign(fixed.begin(), fixed.end());
  double diag_sum = 0.0;
  for (Index i = 0; i < n_; ++i) diag_sum += std::abs(A.values[sz(A.outer[sz(i)])]);
  const double mean_diag = diag_sum / static_cast<double>(std::max<Index>(n_, 1));
  kappa_ = hard_ ? 0.0 : soft_weight * mean_diag;

  std::vector<Index> value_of(sz(n_), -1), cons_index(sz(n_), -1);
  if (hard_)
    for (std::size_t i = 0; i < fixed_.size(); ++i) value_of[sz(fixed_[i])] = static_cast<Index>(i);
  std::vector<Index> free_index(sz(n_), -1);
  free_list_.clear();
  constrained_value_.clear();
  for (Index v = 0; v < n_; ++v) {
    if (value_of[sz(v)] >= 0) {
      cons_index[sz(v)] = static_cast<Index>(constrained_value_.size());
      constrained_value_.push_back(value_of[sz(v)]);
    } else {
      free_index[sz(v)] = static_cast<Index>(free_list_.size());
      free_list_.push_back(v);
    }
  }
  const auto nf = static_cast<Index>(free_list_.size());
  const auto nc = static_cast<Index>(constrained_value_.size());
  // A_fc from both triangles of the stored lower half: (r, c) and its conjugate (c, r).
  std::vector<Eigen::Triplet<Complex>> fc;
  if (nc > 0) {
    for (Index c = 0; c < n_; ++c) {
      for (int k = A.outer[sz(c)]; k < A.outer[sz(c) + 1]; ++k) {
        const Index r = A.inner[sz(k)];
        if (free_index[sz(r)] >= 0 && cons_index[sz(c)] >= 0)
          fc.emplace_back(free_index[sz(r)], cons_index[sz(c)], A.values[sz(k)]);
        else if (free_index[sz(c)] >= 0 && cons_index[sz(r)] >= 0)
          fc.emplace_back(free_index[sz(c)], cons_index[sz(r)], std::conj(A.values[sz(k)]));
      }
    }
  }
  afc_.resize(nf, nc);
  afc_.setFromTriplets(fc.begin(), fc.end());
  b_.assign(sz(nf), 0.0);
  x_.assign(sz(nf), 0.0);
  if (nf == 0) return false;
  if (real_)
    factor_.factorize(free_block<double>(A, free_index));
  else
    factor_.factorize(free_block<Complex>(A, free_index));
  return true;
}

Index ConstrainedQuadratic::failed_unknown() const noexcept {
  const auto col = factor_.failed_column();
  return col >= 0 && col < static_cast<Eigen::Index>(free_list_.size())
             ? free_list_[static_cast<std::size_t>(col)]
             : -1;
}

void ConstrainedQuadratic::solve(std::span<Complex> b, std::span<const Complex> p, std::span<Complex> z,
                                 LinearSolveStats* stats) {
  if (!hard_)
    for (std::size_t i = 0; i < fixed_.size(); ++i) b[sz(fixed_[i])] += kappa_ * p[i];
  // The gathers and scatters around the solve run on every core: at a million unknowns they are
  // a visible part of an iteration.
  parallel_ranges(free_list_.size(), [&](std::size_t lo, std::size_t hi) {
    for (std::size_t f = lo; f < hi; ++f) b_[f] = b[sz(free_list_[f])];
  });
  // b_f −= A_fc p
  for (Eigen::Index c = 0; c < afc_.outerSize(); ++c) {
    const Complex pc = p[sz(constrained_value_[static_cast<std::size_t>(c)])];
    for (Eigen::SparseMatrix<Complex>::InnerIterator it(afc_, c); it; ++it)
      b_[static_cast<std::size_t>(it.row())] -= it.value() * pc;
  }
  if (!free_list_.empty()) {
    const auto t0 = std::chrono::steady_clock::now();
    factor_.solve(b_, x_);
    if (stats) {
      stats->seconds += util::seconds_since(t0);
      ++stats->solves;
    }
  }
  parallel_ranges(free_list_.size(), [&](std::size_t lo, std::size_t hi) {
    for (std::size_t f = lo; f < hi; ++f) z[sz(free_list_[f])] = x_[f];
  });
  if (hard_)
    for (std::size_t i = 0; i < fixed_.size(); ++i) z[sz(fixed_[i])] = p[i];
}

}  // namespace rigidsweep::detail
