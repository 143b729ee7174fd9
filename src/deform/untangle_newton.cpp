// The Newton solver of the untangler (docs/UNTANGLE.md): the outer ε iterations of Garanzha et al.
// 2021 around damped Newton steps with a backtracking line search, within the wall-clock budget.
#include <algorithm>
#include <cmath>
#include <limits>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/error.hpp>

#include "untangle_stages.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep::untangling {
namespace {

using util::sz;

/// The library's sparse factor on the Newton matrix: simplicial below cholmod_min_vertices
/// optimised vertices (or with linear_solver = eigen), supernodal from there (or with cholmod).
/// The pattern of R.H is fixed per region, so every Newton step refactorises numerically only.
class NewtonSolver {
public:
  explicit NewtonSolver(bool supernodal)
      : factor_(FactorOptions{.kind = supernodal ? FactorKind::supernodal : FactorKind::simplicial}) {}
  bool factorize(const Eigen::SparseMatrix<double>& H) {
    try {
      factor_.factorize(H);
      return true;
    } catch (const SolverError&) {
      return false;  // not positive definite: the caller shifts the diagonal and retries
    }
  }
  void solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    x.resize(b.size());
    factor_.solve(std::span<const double>(b.data(), static_cast<std::size_t>(b.size())),
                  std::span<double>(x.data(), static_cast<std::size_t>(x.size())));
  }

private:
  SparseFactor factor_;
};

/// Factorises R.H after a tiny diagonal shift (which keeps the factorisation defined where the
/// projection zeroed a direction), retrying once with a larger one; false if both fail.
bool factorize_shifted(Region& R, NewtonSolver& solver) {
  double* hv = R.H.valuePtr();
  double tr = 0.0;
  for (int d : R.diag) tr += hv[d];
  const double shift = 1e-10 * (tr / std::max<double>(1.0, static_cast<double>(R.diag.size()))) + 1e-300;
  for (int d : R.diag) hv[d] += shift;
  if (solver.factorize(R.H)) return true;
  for (int d : R.diag) hv[d] += 1e-6 * tr / static_cast<double>(R.diag.size());
  return solver.factorize(R.H);
}

/// Backtracking (Armijo) line search along `step` from R's vertices at x; on success x holds the
/// accepted point and e_cur its energy, else x is restored.
bool line_search(Region& R, std::vector<Vec2>& x, const Eigen::VectorXd& step, double dec, double eps,
                 double lambda, double& e_cur, std::vector<Vec2>& x0) {
  const std::size_t m = R.verts.size();
  for (std::size_t i = 0; i < m; ++i) x0[i] = x[sz(R.verts[i])];
  double alpha = 1.0;
  for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
    for (std::size_t i = 0; i < m; ++i)
      x[sz(R.verts[i])] = x0[i] + alpha * Vec2(step(2 * static_cast<Eigen::Index>(i)),
                                               step(2 * static_cast<Eigen::Index>(i) + 1));
    const double e1 = evaluate(R, x, eps, lambda, nullptr, false).energy;
    if (e1 <= e_cur - 1e-4 * alpha * dec) {
      e_cur = e1;
      return true;
    }
  }
  for (std::size_t i = 0; i < m; ++i) x[sz(R.verts[i])] = x0[i];
  return false;
}

/// Newton iterations on the ε-regularised energy until the decrement is small, a step fails or
/// the budget is spent.
void newton_iterations(Region& R, std::vector<Vec2>& x, double eps, const UntangleOptions& opt,
                       const Budget& budget, NewtonSolver& solver, UntangleResult& res) {
  Eigen::VectorXd g, step;
  std::vector<Vec2> x0(R.verts.size());
  for (int inner = 0; inner < opt.max_inner; ++inner) {
    double e_cur = evaluate(R, x, eps, opt.lambda, &g, true).energy;
    if (!factorize_shifted(R, solver)) break;
    solver.solve(g, step);
    step = -step;
    ++res.newton_iterations;
    const double dec = -g.dot(step);
    if (!(dec > opt.inner_tolerance * std::abs(e_cur))) break;
    if (!line_search(R, x, step, dec, eps, opt.lambda, e_cur, x0)) break;
    if (budget.out()) break;
  }
}

/// Reports an outer iteration to should_continue; false if it asks to stop.
bool report_progress(const PolyMesh2& mesh, std::span<const Vec2> x, const Region& R, const Eval& ev,
                     double eps, const UntangleOptions& opt, const UntangleResult& res) {
  if (!opt.should_continue) return true;
  UntangleProgress p;
  p.outer = res.iterations;
  p.newton = res.newton_iterations;
  p.inverted = static_cast<Index>(invalid_faces(mesh, x).size());
  p.energy = ev.energy;
  p.epsilon = eps;
  p.min_det = ev.min_det;
  p.region_vertices = static_cast<Index>(R.verts.size());
  return opt.should_continue(p);
}

/// The ε update of Garanzha et al. 2021: keep the regularised minimum within reach of the current
/// one while driving ε to 0 as soon as every det J > 0.
double next_epsilon(const Eval& ev, double e_prev, double eps, double epsilon_floor) {
  const double sigma = std::max(1.0 - ev.energy / e_prev, 0.1);
  const double mu = (1.0 - sigma) * detail::untangle_chi(ev.min_det, eps);
  return ev.min_det < mu ? std::max(epsilon_floor, 2.0 * std::sqrt(mu * (mu - ev.min_det))) : epsilon_floor;
}

}  // namespace

bool Budget::out() const {
  return max_seconds > 0.0 && util::seconds_since(t0) > max_seconds;
}

RegionOutcome solve_region(const PolyMesh2& mesh, std::vector<Vec2>& x, Region& R, const UntangleOptions& opt,
                           const Budget& budget, UntangleResult& res, int patience) {
  RegionOutcome out;
  const std::size_t m = R.verts.size();
  if (m == 0 || R.simplices.empty()) return out;
  build_pattern(R);
  const bool supernodal = opt.linear_solver == UntangleLinearSolver::cholmod ||
                          (opt.linear_solver == UntangleLinearSolver::automatic &&
                           static_cast<Index>(m) >= opt.cholmod_min_vertices);
  NewtonSolver solver(supernodal);
  const double lambda = opt.lambda;

  Eval ev = evaluate(R, x, opt.epsilon_floor, lambda, nullptr, false);
  // ε⁰: the paper starts at 1 (det J is relative to the reference, so ~1); a start far from the
  // reference (det J of -1000 after a random or collapsed guess) needs a larger one, or the first
  // regularised problem is already a barrier that freezes the fold (docs/UNTANGLE.md).
  double eps = ev.min_det > 0.0 ? opt.epsilon_floor : std::max(1.0, -0.1 * ev.min_det);
  Index best_bad = std::numeric_limits<Index>::max();
  int stalled = 0;
  for (int outer = 0; outer < opt.max_outer; ++outer) {
    const double e_prev = evaluate(R, x, eps, lambda, nullptr, false).energy;
    newton_iterations(R, x, eps, opt, budget, solver, res);
    ++res.iterations;
    ev = evaluate(R, x, eps, lambda, nullptr, false);
    out.energy = ev.energy;
    if (!report_progress(mesh, x, R, ev, eps, opt, res)) {
      out.stop = RegionStop::interrupted;
      return out;
    }
    if (budget.out()) {
      out.stop = ev.min_det > 0.0 ? RegionStop::converged : RegionStop::time_limit;
      return out;
    }
    if (ev.min_det > 0.0 && std::abs(e_prev - ev.energy) <= opt.outer_tolerance * std::abs(ev.energy)) {
      out.stop = RegionStop::converged;
      return out;
    }
    eps = next_epsilon(ev, e_prev, eps, opt.epsilon_floor);
    // Stalled: the count of non-positive triangles no longer falls (with ε at its floor, or for
    // `patience` iterations).
    if (ev.n_bad < best_bad) {
      best_bad = ev.n_bad;
      stalled = 0;
    } else if (ev.n_bad > 0) {
      ++stalled;
      if ((patience > 0 && stalled >= patience) || (eps <= opt.epsilon_floor * 1.000001 && stalled >= 10))
        break;
    }
  }
  out.stop = ev.min_det > 0.0 ? RegionStop::converged : RegionStop::not_converged;
  return out;
}

}  // namespace rigidsweep::untangling
