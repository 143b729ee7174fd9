#include "igarashi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <rigidsweep/error.hpp>

#include "complex_math.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep::detail {
namespace {

using Clock = std::chrono::steady_clock;
using Triplets = std::vector<Eigen::Triplet<double>>;

using util::sz;

/// Splits the full symmetric matrix given by `t` (n_dof × n_dof) into free/constrained blocks and
/// factorises the free block (lower triangle). `fixed[d]` marks the dofs of the handles.
void build_reduced(ReducedSystem& sys, Index n_dof, const Triplets& t, const std::vector<char>& fixed,
                   bool hard, double soft_weight, int& factorizations) {
  Eigen::SparseMatrix<double> A(n_dof, n_dof);
  A.setFromTriplets(t.begin(), t.end());
  double diag_sum = 0.0;
  for (Index i = 0; i < n_dof; ++i) diag_sum += std::abs(A.coeff(i, i));
  std::vector<Index> slot(sz(n_dof));  // >= 0 free index, < 0: −1 − constrained column
  sys.free_list.clear();
  sys.cons_list.clear();
  sys.penalised.clear();
  for (Index d = 0; d < n_dof; ++d) {
    if (hard && fixed[sz(d)]) {
      slot[sz(d)] = -1 - static_cast<Index>(sys.cons_list.size());
      sys.cons_list.push_back(d);
    } else {
      slot[sz(d)] = static_cast<Index>(sys.free_list.size());
      sys.free_list.push_back(d);
      if (fixed[sz(d)]) sys.penalised.push_back(d);
    }
  }
  sys.kappa = hard ? 0.0 : soft_weight * diag_sum / static_cast<double>(std::max<Index>(n_dof, 1));
  const auto nf = static_cast<Index>(sys.free_list.size());
  const auto nc = static_cast<Index>(sys.cons_list.size());
  Triplets ff, fc;
  for (Index c = 0; c < n_dof; ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it) {
      const Index r = static_cast<Index>(it.row()), sr = slot[sz(r)], sc = slot[sz(c)];
      if (sr < 0) continue;
      if (sc >= 0) {
        if (sr >= sc) ff.emplace_back(sr, sc, it.value());
      } else {
        fc.emplace_back(sr, -1 - sc, it.value());
      }
    }
  for (Index d : sys.penalised) ff.emplace_back(slot[sz(d)], slot[sz(d)], sys.kappa);
  sys.Afc.resize(nf, nc);
  sys.Afc.setFromTriplets(fc.begin(), fc.end());
  sys.b.assign(sz(nf), 0.0);
  sys.x.assign(sz(nf), 0.0);
  if (nf == 0) return;
  Eigen::SparseMatrix<double> Aff(nf, nf);
  Aff.setFromTriplets(ff.begin(), ff.end());
  sys.factor.factorize(Aff);
  ++factorizations;
}

/// Minimiser for the full right-hand side `rhs` with dof values `fixed_value` at the handles.
void solve_reduced(ReducedSystem& sys, std::span<Complex> rhs, std::span<const Complex> fixed_value,
                   std::span<Complex> out, IgarashiOutput& o) {
  for (Index d : sys.penalised) rhs[sz(d)] += sys.kappa * fixed_value[sz(d)];
  for (std::size_t f = 0; f < sys.free_list.size(); ++f) sys.b[f] = rhs[sz(sys.free_list[f])];
  for (Eigen::Index c = 0; c < sys.Afc.outerSize(); ++c) {
    const Complex zc = fixed_value[sz(sys.cons_list[static_cast<std::size_t>(c)])];
    for (Eigen::SparseMatrix<double>::InnerIterator it(sys.Afc, c); it; ++it)
      sys.b[static_cast<std::size_t>(it.row())] -= it.value() * zc;
  }
  if (!sys.free_list.empty()) {
    const auto t0 = Clock::now();
    sys.factor.solve(sys.b, sys.x);
    o.linear_seconds += util::seconds_since(t0);
    ++o.linear_solves;
  }
  for (std::size_t f = 0; f < sys.free_list.size(); ++f) out[sz(sys.free_list[f])] = sys.x[f];
  for (Index d : sys.cons_list) out[sz(d)] = fixed_value[sz(d)];
}

/// Step 1 for one triangle corner: vertex c in the frame of edge a→b,
/// s_c = s_a + x (s_b − s_a) + y R90 (s_b − s_a), so the residual
/// r = v_c − v_a − x (v_b − v_a) − y R90 (v_b − v_a) = M_a v_a + M_b v_b + M_c v_c with
/// M_a = (x − 1) I + y R90, M_b = −x I − y R90, M_c = I.
struct Corner1 {
  Index v[3];  // a, b, c
  Eigen::Matrix2d M[3];
};

Corner1 corner1(Index a, Index b, Index c, std::span<const Complex> s) {
  const Complex e = s[sz(b)] - s[sz(a)], d = s[sz(c)] - s[sz(a)];
  const Complex xy = d / e;
  const double x = xy.real(), y = xy.imag();
  Eigen::Matrix2d I = Eigen::Matrix2d::Identity(), R90;
  R90 << 0.0, -1.0, 1.0, 0.0;
  return Corner1{{a, b, c}, {(x - 1.0) * I + y * R90, -x * I - y * R90, I}};
}

Eigen::Vector2d vec(std::span<const Complex> z, Index v) {
  return {z[sz(v)].real(), z[sz(v)].imag()};
}

}  // namespace

IgarashiSolver::IgarashiSolver(const PolyMesh2& rest) : n_(rest.n_vertices()) {
  tris_.reserve(rest.faces.size() * 2);
  for (const Face& f : rest.faces) {
    if (f.size() == 3) {
      tris_.push_back({f[0], f[1], f[2]});
    } else {
      for (int k = 0; k < 4; ++k) tris_.push_back({f[k], f.next(k), f.prev(k)});
    }
  }
}

void IgarashiSolver::prepare(std::span<const Index> handles, ConstraintMode mode, double soft_weight,
                             std::span<const Complex> shape1) {
  const bool same_handles = std::equal(handles.begin(), handles.end(), handles_.begin(), handles_.end()) &&
                            mode == mode_ && soft_weight == soft_weight_;
  if (!same_handles) {
    handles_.assign(handles.begin(), handles.end());
    mode_ = mode;
    soft_weight_ = soft_weight;
    step1_valid_ = step2_valid_ = false;
  }
  if (step1_valid_ && !std::equal(shape1.begin(), shape1.end(), shape1_.begin(), shape1_.end()))
    step1_valid_ = false;
  const bool hard = mode_ == ConstraintMode::hard;
  auto checked = [&](ReducedSystem& sys, Index n_dof, const Triplets& t, const std::vector<char>& fixed,
                     int dof_per_vertex, const char* step, const char* needs) {
    try {
      build_reduced(sys, n_dof, t, fixed, hard, soft_weight_, factorizations_);
    } catch (const SolverError& e) {
      const auto col = sys.factor.failed_column();
      const Index v = col >= 0 && col < static_cast<Eigen::Index>(sys.free_list.size())
                          ? sys.free_list[static_cast<std::size_t>(col)] / dof_per_vertex
                          : -1;
      throw SolverError(
          fmt::format("igarashi {}: {}: the deformation is not determined near vertex {}; it needs {} "
                      "in every component and no degenerate element",
                      step, e.what(), v, needs));
    }
  };
  if (!step1_valid_) {
    shape1_.assign(shape1.begin(), shape1.end());
    Triplets t;
    t.reserve(tris_.size() * 3 * 36);
    for (const auto& tri : tris_)
      for (int k = 0; k < 3; ++k) {
        const Corner1 q = corner1(tri[sz(k)], tri[sz((k + 1) % 3)], tri[sz((k + 2) % 3)], shape1_);
        for (int p = 0; p < 3; ++p)
          for (int r = 0; r < 3; ++r) {
            const Eigen::Matrix2d G = q.M[p].transpose() * q.M[r];
            for (int i = 0; i < 2; ++i)
              for (int j = 0; j < 2; ++j) t.emplace_back(2 * q.v[p] + i, 2 * q.v[r] + j, G(i, j));
          }
      }
    std::vector<char> fixed(sz(2 * n_), 0);
    for (Index h : handles_) fixed[sz(2 * h)] = fixed[sz(2 * h + 1)] = 1;
    checked(step1_, 2 * n_, t, fixed, 2, "step 1", "two handles");
    step1_valid_ = true;
  }
  if (!step2_valid_) {
    Triplets t;
    t.reserve(tris_.size() * 12);
    for (const auto& tri : tris_)
      for (int k = 0; k < 3; ++k) {
        const Index i = tri[sz(k)], j = tri[sz((k + 1) % 3)];
        t.emplace_back(i, i, 1.0);
        t.emplace_back(j, j, 1.0);
        t.emplace_back(i, j, -1.0);
        t.emplace_back(j, i, -1.0);
      }
    std::vector<char> fixed(sz(n_), 0);
    for (Index h : handles_) fixed[sz(h)] = 1;
    checked(step2_, n_, t, fixed, 1, "step 2", "a handle");
    step2_valid_ = true;
  }
}

IgarashiOutput IgarashiSolver::solve(std::span<const Complex> targets, std::span<const Complex> shape2) {
  if (!step1_valid_ || !step2_valid_) throw SolverError("internal: igarashi solve before prepare");
  IgarashiOutput o;
  const double kappa1 = step1_.kappa, kappa2 = step2_.kappa;
  auto soft = [&](std::span<const Complex> z, double kappa) {
    double e = 0.0;
    if (mode_ == ConstraintMode::soft)
      for (std::size_t h = 0; h < handles_.size(); ++h) e += norm2(z[sz(handles_[h])] - targets[h]);
    return kappa * e;
  };

  // Step 1: the similarity-invariant solve (real unknowns x0 y0 x1 y1 ...).
  std::vector<Complex> rhs(sz(2 * n_), 0.0), fixed(sz(2 * n_), 0.0), u(sz(2 * n_), 0.0);
  for (std::size_t h = 0; h < handles_.size(); ++h) {
    fixed[sz(2 * handles_[h])] = targets[h].real();
    fixed[sz(2 * handles_[h] + 1)] = targets[h].imag();
  }
  solve_reduced(step1_, rhs, fixed, u, o);
  o.step1.resize(sz(n_));
  for (Index v = 0; v < n_; ++v) o.step1[sz(v)] = {u[sz(2 * v)].real(), u[sz(2 * v + 1)].real()};
  for (const auto& tri : tris_)
    for (int k = 0; k < 3; ++k) {
      const Corner1 q = corner1(tri[sz(k)], tri[sz((k + 1) % 3)], tri[sz((k + 2) % 3)], shape1_);
      const Eigen::Vector2d r =
          q.M[0] * vec(o.step1, q.v[0]) + q.M[1] * vec(o.step1, q.v[1]) + q.M[2] * vec(o.step1, q.v[2]);
      o.energy1 += r.squaredNorm();
    }
  o.energy1 += soft(o.step1, kappa1);

  // Step 2a: fit a similar copy of each rest triangle to its step-1 image (least squares, closed
  // form), then scale it back to the rest size: what remains of the fit is its rotation.
  std::vector<Complex> R(tris_.size());
  for (std::size_t t = 0; t < tris_.size(); ++t) {
    const auto& tri = tris_[t];
    const Complex sc = (shape2[sz(tri[0])] + shape2[sz(tri[1])] + shape2[sz(tri[2])]) / 3.0;
    const Complex uc = (o.step1[sz(tri[0])] + o.step1[sz(tri[1])] + o.step1[sz(tri[2])]) / 3.0;
    Complex S = 0.0;
    for (Index v : tri) S += std::conj(shape2[sz(v)] - sc) * (o.step1[sz(v)] - uc);
    const double m = std::abs(S);
    R[t] = m > 0.0 ? S / m : Complex(1.0);
  }
  auto energy2 = [&](std::span<const Complex> z) {
    double e = 0.0;
    for (std::size_t t = 0; t < tris_.size(); ++t)
      for (int k = 0; k < 3; ++k) {
        const Index i = tris_[t][sz(k)], j = tris_[t][sz((k + 1) % 3)];
        e += norm2((z[sz(i)] - z[sz(j)]) - R[t] * (shape2[sz(i)] - shape2[sz(j)]));
      }
    return e + soft(z, kappa2);
  };
  o.energy2_initial = energy2(o.step1);

  // Step 2b: the edge-Laplacian solve towards the fitted edges, x and y as two columns.
  std::vector<Complex> rhs2(sz(n_), 0.0), fixed2(sz(n_), 0.0);
  for (std::size_t h = 0; h < handles_.size(); ++h) fixed2[sz(handles_[h])] = targets[h];
  for (std::size_t t = 0; t < tris_.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index i = tris_[t][sz(k)], j = tris_[t][sz((k + 1) % 3)];
      const Complex g = R[t] * (shape2[sz(i)] - shape2[sz(j)]);
      rhs2[sz(i)] += g;
      rhs2[sz(j)] -= g;
    }
  o.step2.assign(sz(n_), 0.0);
  solve_reduced(step2_, rhs2, fixed2, o.step2, o);
  o.energy2 = energy2(o.step2);
  return o;
}

}  // namespace rigidsweep::detail
