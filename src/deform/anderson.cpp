#include "anderson.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <vector>

#include "parallel.hpp"

namespace rigidsweep::detail {

Anderson::Anderson(std::size_t n, int depth) : n_(n), depth_(std::max(depth, 0)) {
  if (depth_ == 0) return;
  f_prev_.resize(n);
  g_prev_.resize(n);
  df_.resize(n * static_cast<std::size_t>(depth_));
  dg_.resize(n * static_cast<std::size_t>(depth_));
  gram_.setZero(depth_, depth_);
}

bool Anderson::mix(const double* u, const double* g, double* mixed) {
  if (depth_ == 0) return false;
  // Two fused passes over the n-vectors (threaded, summed in a fixed order): the residual
  // F = g − u, the new difference columns, the Gram column and dFᵀF, chunk by chunk while the
  // chunk is in cache; then the mixed iterate.
  const int col = next_col_;
  const bool add = have_prev_;
  double* dfc = df(static_cast<std::size_t>(col));
  double* dgc = dg(static_cast<std::size_t>(col));
  double* fp = f_prev_.data();
  double* gq = g_prev_.data();
  if (add) {
    cols_ = std::min(cols_ + 1, depth_);
    next_col_ = (next_col_ + 1) % depth_;
  }
  have_prev_ = true;
  // sums[k] = dF_k · dF_col (the Gram column), sums[cols + k] = dF_k · F
  const auto kc = static_cast<std::size_t>(cols_);
  const std::vector<double> sums =
      parallel_chunk_sums(n_, 2 * kc, [&](std::size_t lo, std::size_t hi, double* acc) {
        for (std::size_t i = lo; i < hi; ++i) {
          const double F = g[i] - u[i];
          if (add) {
            dfc[i] = F - fp[i];
            dgc[i] = g[i] - gq[i];
          }
          fp[i] = F;
          gq[i] = g[i];
        }
        for (std::size_t k = 0; k < kc; ++k) {
          const double* dk = df(k);
          double a = 0.0, b = 0.0;
          for (std::size_t i = lo; i < hi; ++i) {
            a += dk[i] * dfc[i];
            b += dk[i] * fp[i];
          }
          acc[k] += a;
          acc[kc + k] += b;
        }
      });
  if (cols_ == 0) return false;
  for (std::size_t k = 0; k < kc; ++k)
    gram_(static_cast<Eigen::Index>(k), col) = gram_(col, static_cast<Eigen::Index>(k)) = sums[k];
  Eigen::VectorXd dFtF(cols_);
  for (std::size_t k = 0; k < kc; ++k) dFtF[static_cast<Eigen::Index>(k)] = sums[kc + k];
  Eigen::MatrixXd Gm = gram_.topLeftCorner(cols_, cols_);
  Gm.diagonal().array() += 1e-12 * Gm.diagonal().maxCoeff() + 1e-300;
  const Eigen::VectorXd gamma = Gm.ldlt().solve(dFtF);
  if (!gamma.allFinite()) return false;
  parallel_ranges(n_, [&](std::size_t lo, std::size_t hi) {
    for (std::size_t i = lo; i < hi; ++i) mixed[i] = g[i];
    for (std::size_t k = 0; k < kc; ++k) {
      const double* gk = dg(k);
      const double c = gamma[static_cast<Eigen::Index>(k)];
      for (std::size_t i = lo; i < hi; ++i) mixed[i] -= c * gk[i];
    }
  });
  return true;
}

}  // namespace rigidsweep::detail
