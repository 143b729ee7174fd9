#include "igarashi.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <rigidsweep/error.hpp>

#include "complex_math.hpp"
#include "util/index.hpp"

namespace rigidsweep::detail {
namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

using util::sz;

/// Eliminates or penalises the handle dofs `fixed` of the symmetric matrix the triplets `t` sum to
/// (n_dof × n_dof, every diagonal entry among them) and factorises the rest; false if nothing is free.
bool build_reduced(ConstrainedQuadratic& sys, Index n_dof, const Triplets& t, std::span<const Index> fixed,
                   ConstraintMode mode, double soft_weight) {
  Eigen::SparseMatrix<double> A(n_dof, n_dof);
  A.setFromTriplets(t.begin(), t.end());
  const Eigen::SparseMatrix<double> lower = A.triangularView<Eigen::Lower>();
  const std::vector<Complex> values(lower.valuePtr(), lower.valuePtr() + lower.nonZeros());
  const LowerTriangle view{
      {lower.outerIndexPtr(), sz(n_dof) + 1}, {lower.innerIndexPtr(), sz(lower.nonZeros())}, values};
  return sys.precompute(view, true, fixed, mode, soft_weight);
}

/// The unknowns of both coordinates of every handle, as step 1 numbers them (x0 y0 x1 y1 ...).
std::vector<Index> coordinate_dofs(std::span<const Index> handles) {
  std::vector<Index> d;
  d.reserve(2 * handles.size());
  for (Index h : handles) {
    d.push_back(2 * h);
    d.push_back(2 * h + 1);
  }
  return d;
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
  auto checked = [&](ConstrainedQuadratic& sys, Index n_dof, const Triplets& t, std::span<const Index> fixed,
                     int dof_per_vertex, const char* step, const char* needs) {
    try {
      if (build_reduced(sys, n_dof, t, fixed, mode_, soft_weight_)) ++factorizations_;
    } catch (const SolverError& e) {
      const Index u = sys.failed_unknown();
      const Index v = u >= 0 ? u / dof_per_vertex : -1;
      throw SolverError(
          fmt::format("igarashi {}: {}: the deformation is not determined near vertex {}; it needs {} "
                      "in every component and no degenerate element",
                      step, e.what(), v, needs));
    }
  };
  if (!step1_valid_) {
    shape1_.assign(shape1.begin(), shape1.end());
    Triplets t;
    t.reserve(sz(2 * n_) + tris_.size() * 3 * 36);
    for (Index d = 0; d < 2 * n_; ++d) t.emplace_back(d, d, 0.0);  // every diagonal entry present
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
    checked(step1_, 2 * n_, t, coordinate_dofs(handles_), 2, "step 1", "two handles");
    step1_valid_ = true;
  }
  if (!step2_valid_) {
    Triplets t;
    t.reserve(sz(n_) + tris_.size() * 12);
    for (Index d = 0; d < n_; ++d) t.emplace_back(d, d, 0.0);
    for (const auto& tri : tris_)
      for (int k = 0; k < 3; ++k) {
        const Index i = tri[sz(k)], j = tri[sz((k + 1) % 3)];
        t.emplace_back(i, i, 1.0);
        t.emplace_back(j, j, 1.0);
        t.emplace_back(i, j, -1.0);
        t.emplace_back(j, i, -1.0);
      }
    checked(step2_, n_, t, handles_, 1, "step 2", "a handle");
    step2_valid_ = true;
  }
}

IgarashiOutput IgarashiSolver::solve(std::span<const Complex> targets, std::span<const Complex> shape2) {
  if (!step1_valid_ || !step2_valid_) throw SolverError("internal: igarashi solve before prepare");
  IgarashiOutput o;
  const double kappa1 = step1_.kappa(), kappa2 = step2_.kappa();
  auto soft = [&](std::span<const Complex> z, double kappa) {
    double e = 0.0;
    if (mode_ == ConstraintMode::soft)
      for (std::size_t h = 0; h < handles_.size(); ++h) e += norm2(z[sz(handles_[h])] - targets[h]);
    return kappa * e;
  };

  // Step 1: the similarity-invariant solve (real unknowns x0 y0 x1 y1 ...).
  std::vector<Complex> rhs(sz(2 * n_), 0.0), fixed(2 * handles_.size(), 0.0), u(sz(2 * n_), 0.0);
  for (std::size_t h = 0; h < handles_.size(); ++h) {
    fixed[2 * h] = targets[h].real();
    fixed[2 * h + 1] = targets[h].imag();
  }
  step1_.solve(rhs, fixed, u, &o.linear);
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
  std::vector<Complex> rhs2(sz(n_), 0.0);
  for (std::size_t t = 0; t < tris_.size(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Index i = tris_[t][sz(k)], j = tris_[t][sz((k + 1) % 3)];
      const Complex g = R[t] * (shape2[sz(i)] - shape2[sz(j)]);
      rhs2[sz(i)] += g;
      rhs2[sz(j)] -= g;
    }
  o.step2.assign(sz(n_), 0.0);
  step2_.solve(rhs2, targets, o.step2, &o.linear);
  o.energy2 = energy2(o.step2);
  return o;
}

}  // namespace rigidsweep::detail
