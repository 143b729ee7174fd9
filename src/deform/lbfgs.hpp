#pragma once
// The L-BFGS memory shared by the paper solvers (docs/METHOD.md §4.8): the last `depth` pairs
// s = x_{k+1} − x_k, y = g_{k+1} − g_k and the two-loop recursion (Nocedal & Wright, Numerical
// Optimization, 2nd ed., Algorithm 7.4) that turns a gradient into d = −H g, H the inverse Hessian
// estimate built on a given initial inverse H0. Complex vectors are points of R^{2n}: the inner
// product is Re Σ conj(a_i) b_i. Internal to src/deform.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

#include "parallel.hpp"

namespace rigidsweep::detail {

/// CVec: a vector of std::complex<double> (any allocator).
template <class CVec>
class LbfgsHistory {
public:
  explicit LbfgsHistory(int depth)
      : depth_(std::max(depth, 1)),
        s_(static_cast<std::size_t>(depth_)),
        y_(s_.size()),
        rho_(s_.size()),
        alpha_(s_.size()) {}

  void clear() noexcept { stored_ = 0; }
  int size() const noexcept { return stored_; }

  /// Keeps s = x_new − x, y = g_new − g when the curvature s·y is positive (else the pair would
  /// make H indefinite, and it is dropped).
  void push(const CVec& x, const CVec& x_new, const CVec& g, const CVec& g_new) {
    const int slot = (newest_ + 1) % depth_;
    CVec& s = s_[idx(slot)];
    CVec& y = y_[idx(slot)];
    const std::size_t n = x.size();
    s.resize(n);
    y.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      s[i] = x_new[i] - x[i];
      y[i] = g_new[i] - g[i];
    }
    const double sy = dot(s, y);
    if (sy > 1e-300 && std::isfinite(sy)) {
      rho_[idx(slot)] = 1.0 / sy;
      newest_ = slot;
      stored_ = std::min(stored_ + 1, depth_);
    }
  }

  /// d := −H g; `h0(q)` applies the initial inverse Hessian in place (q := H0 q).
  template <class H0>
  void direction(const CVec& g, CVec& d, H0&& h0) {
    const std::size_t n = g.size();
    d.assign(g.begin(), g.end());
    for (int j = 0; j < stored_; ++j) {  // newest first
      const std::size_t k = idx((newest_ - j + depth_) % depth_);
      alpha_[k] = rho_[k] * dot(s_[k], d);
      const double a = alpha_[k];
      const CVec& y = y_[k];
      for (std::size_t i = 0; i < n; ++i) d[i] -= a * y[i];
    }
    h0(d);
    for (int j = stored_ - 1; j >= 0; --j) {  // oldest first
      const std::size_t k = idx((newest_ - j + depth_) % depth_);
      const double c = alpha_[k] - rho_[k] * dot(y_[k], d);
      const CVec& s = s_[k];
      for (std::size_t i = 0; i < n; ++i) d[i] += c * s[i];
    }
    for (std::size_t i = 0; i < n; ++i) d[i] = -d[i];
  }

  /// Re Σ conj(a_i) b_i, summed in a fixed order (parallel.hpp), so results do not depend on threads.
  static double dot(const CVec& a, const CVec& b) {
    return parallel_chunk_sum(
        a.size(), [&](std::size_t i) { return a[i].real() * b[i].real() + a[i].imag() * b[i].imag(); });
  }

private:
  static std::size_t idx(int k) noexcept { return static_cast<std::size_t>(k); }

  int depth_;
  std::vector<CVec> s_, y_;
  std::vector<double> rho_, alpha_;
  int stored_ = 0, newest_ = -1;
};

}  // namespace rigidsweep::detail
