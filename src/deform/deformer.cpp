#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/planar.hpp>

#include "anderson.hpp"
#include "assembly.hpp"
#include "blas_threads.hpp"
#include "complex_math.hpp"
#include "constrained_quadratic.hpp"
#include "huge_pages.hpp"
#include "igarashi.hpp"
#include "initial_guess.hpp"
#include "lbfgs.hpp"
#include "method_energy.hpp"
#include "newton.hpp"
#include "parallel.hpp"
#include "util/disjoint_sets.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using detail::norm2;
using Clock = std::chrono::steady_clock;
// Vertex-sized vectors of a solve, on huge pages when large (huge_pages.hpp).
using CVec = detail::HugeVector<Complex>;

using detail::to_c;
using detail::to_v;
using util::seconds_since;
using util::sz;

CVec as_complex(std::span<const Vec2> p) {
  CVec out(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) out[i] = to_c(p[i]);
  return out;
}

/// One energy's quadric, factorised with the handles eliminated (hard) or penalised (soft).
struct System {
  std::unique_ptr<detail::MethodEnergy> energy;
  detail::ConstrainedQuadratic quadratic;
  CVec values;  // the quadric's lower triangle on the face pattern (kept for L-BFGS's gradient)
  bool valid = false;
  bool holds(std::string_view name) const { return valid && energy->name() == name; }
};

std::vector<Index> vertex_components(const PolyMesh2& mesh, Index& n_comp) {
  util::DisjointSets sets(sz(mesh.n_vertices()));
  for (const Face& f : mesh.faces)
    for (int k = 1; k < f.size(); ++k) sets.unite(sz(f[k]), sz(f[0]));
  std::vector<Index> label(sets.size(), -1), comp(sets.size(), -1);
  n_comp = 0;
  for (Index v = 0; v < mesh.n_vertices(); ++v) {
    const std::size_t r = sets.find(sz(v));
    if (label[r] < 0) label[r] = n_comp++;
    comp[sz(v)] = label[r];
  }
  return comp;
}

}  // namespace

struct Deformer::Impl {
  PolyMesh2 rest;
  DeformOptions opt;
  CVec s_rest;
  std::vector<Index> component;
  Index n_components = 0;
  double diag = 1.0;
  // Far from the origin every solve would lose |centre| / size of its digits (1e6 away: 5 of
  // them), so the mesh is moved to the origin inside and every position in or out by `origin`
  // (docs/RELIABILITY.md, scale invariance). `given` keeps the caller's mesh for rest().
  Vec2 origin = Vec2::Zero();
  std::optional<PolyMesh2> given;

  std::vector<Index> handles;
  std::vector<Index> handle_slot;  // vertex -> index in handles, or -1

  // Reference shape the terms were built from, and the one the matrix was built from.
  CVec s_ref;
  bool terms_built = false;
  bool siiv_built = false;
  Affine2 terms_map, matrix_map;
  detail::EnergyTerms terms;
  detail::FacePattern pattern;  // all systems live on it

  System main;  // the method's energy
  System init;  // the energy of a start that solves another one (siiv, harmonic)
  // Newton (Solver::newton): the direct form's energy and matrix (main's when main is direct),
  // and the Hessian's pattern and factor, kept per handle set.
  std::unique_ptr<detail::MethodEnergy> newton_energy;
  CVec newton_values;
  bool newton_ready = false;
  detail::NewtonSystem newton;
  std::vector<Vec2> previous;
  int n_factorizations = 0;
  std::unique_ptr<detail::IgarashiSolver> igarashi;  // Method::igarashi keeps both factors here
  detail::LinearSolveStats linear;                   // since the current solve() began

  Impl(PolyMesh2 mesh, DeformOptions o) : rest(std::move(mesh)), opt(std::move(o)) {
    check_options(opt);
    if (rest.faces.empty()) throw InvalidMeshError("the mesh has no elements");
    if (!rest.points.empty()) {
      Vec2 lo = rest.points.front(), hi = lo;
      for (const Vec2& p : rest.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const Vec2 centre = 0.5 * (lo + hi);
      if (centre.allFinite() && centre.norm() > (hi - lo).norm()) {
        given = rest;
        origin = centre;
        for (Vec2& p : rest.points) p -= origin;  // exact near the centre (Sterbenz)
      }
    }
    s_rest = as_complex(rest.points);
    component = vertex_components(rest, n_components);
    diag = std::max(bbox_diagonal(rest.points), 1e-300);
    terms.mesh = &rest;
  }

  Formulation formulation() const {
    if (opt.formulation != Formulation::automatic) return opt.formulation;
    return rest.n_vertices() >= opt.local_global_min_vertices ? Formulation::local_global
                                                              : Formulation::direct;
  }
  /// The solver that runs. Auto: Newton for the paper energy with the area model where the direct
  /// form is used (below local_global_min_vertices unless a form is chosen: above, its 2n×2n
  /// Hessian factor costs more than local/global's extra iterations), unless the solve continues
  /// the previous result (a drag: from there local/global needs few iterations and no
  /// factorisation, where Newton refactorises its Hessian). Measured in docs/DEFORM.md, "Solvers".
  Solver solver() const {
    if (opt.solver != Solver::automatic) return opt.solver;
    const bool use_newton =
        newton_applies() && formulation() == Formulation::direct && opt.initial != InitialGuess::previous;
    return use_newton ? Solver::newton : Solver::local_global;
  }
  bool uses_siiv() const { return opt.method == Method::paper || opt.method == Method::siiv; }
  Index min_handles_per_component() const {
    return opt.method == Method::siiv || opt.method == Method::igarashi ? 2 : 1;  // similarity-invariant
  }

  void set_handles(std::span<const Index> vertices) {
    std::vector<Index> slot(sz(rest.n_vertices()), -1);
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Index v = vertices[i];
      if (v < 0 || v >= rest.n_vertices())
        throw HandleError(
            fmt::format("handle {} refers to vertex {}, which is out of range (the mesh has {} vertices)", i,
                        v, rest.n_vertices()));
      if (slot[sz(v)] >= 0)
        throw HandleError(
            fmt::format("vertex {} is given as a handle twice (handles {} and {})", v, slot[sz(v)], i));
      slot[sz(v)] = static_cast<Index>(i);
    }
    if (opt.method != Method::affine) {
      std::vector<Index> count(sz(n_components), 0);
      for (Index v : vertices) ++count[sz(component[sz(v)])];
      for (Index c = 0; c < n_components; ++c) {
        if (count[sz(c)] < min_handles_per_component()) {
          const auto first = std::find(component.begin(), component.end(), c) - component.begin();
          const auto size = std::count(component.begin(), component.end(), c);
          throw HandleError(
              fmt::format("component {} of the mesh ({} vertices, e.g. vertex {}) has {} handle(s); method "
                          "'{}' needs at least {} "
                          "in every component, or the component is free to move",
                          c, size, first, count[sz(c)], to_string(opt.method), min_handles_per_component()));
        }
      }
    }
    if (vertices.empty() && opt.method == Method::affine)
      throw HandleError("the affine method needs at least one handle");
    handles.assign(vertices.begin(), vertices.end());
    handle_slot = std::move(slot);
    invalidate();
    previous.clear();
  }

  void invalidate() {
    main.valid = false;
    init.valid = false;
    newton_ready = false;
  }

  /// Rest shape of the energies for these targets (docs/METHOD.md §4, "Reference shape").
  Affine2 reference_map(std::span<const Vec2> targets) const {
    if (opt.reference == Reference::none || handles.empty()) return Affine2{};
    std::vector<Vec2> from;
    from.reserve(handles.size());
    for (Index v : handles) from.push_back(rest.points[sz(v)]);
    return opt.reference == Reference::affine ? fit_affine(from, targets) : fit_similarity(from, targets);
  }

  void build_terms(const Affine2& map) {
    if (terms_built && map == terms_map) return;
    s_ref.resize(s_rest.size());
    for (std::size_t i = 0; i < s_rest.size(); ++i) s_ref[i] = to_c(map(rest.points[i]));
    siiv_built = false;  // built when a system needs it: arap and laplace never do
    terms.elastic.build(rest, s_ref, opt.elastic_weights,
                        opt.method == Method::paper ? opt.elastic_model : ElasticModel::rigid);
    terms_map = map;
    terms_built = true;
    if (uses_siiv()) ensure_siiv();  // the local step may use it before any rebuild
  }

  void ensure_siiv() {
    if (siiv_built) return;
    terms.siiv.build(rest, s_ref, opt.quad_diagonals);
    siiv_built = true;
  }

  /// Assembles and factorises the quadric of `energy` into `sys`.
  void build_system(System& sys, std::unique_ptr<detail::MethodEnergy> energy) {
    if (pattern.size() != rest.n_vertices()) pattern.build(rest);
    detail::HermitianAccumulator acc(pattern);
    if (energy->uses_siiv()) ensure_siiv();
    energy->assemble(acc);
    // Kept for Newton and L-BFGS; under auto whenever the direct form runs, since the initial
    // guess and the elastic model, which also decide, change without a rebuild.
    const bool keep = opt.solver == Solver::automatic ? formulation() == Formulation::direct
                                                      : opt.solver != Solver::local_global;
    if (keep && energy->iterative())
      sys.values.assign(acc.values().begin(), acc.values().end());
    else
      sys.values = CVec();
    sys.energy = std::move(energy);
    sys.valid = false;
    const detail::LowerTriangle A{pattern.outer(), pattern.inner(), acc.values()};
    bool factorised = false;
    try {
      factorised =
          sys.quadratic.precompute(A, sys.energy->real_system(), handles, opt.constraints, opt.soft_weight);
    } catch (const SolverError& e) {
      const Index v = sys.quadratic.failed_unknown();
      // With every component holding a handle and valid elements (both checked before), only a
      // penalty too weak for double precision can leave the system numerically singular.
      const std::string hint =
          opt.constraints == ConstraintMode::hard
              ? std::string("check that every component has enough handles and that no element is degenerate")
              : fmt::format(
                    "soft constraints of weight {:g} are too weak to hold the mesh in double precision: "
                    "raise the soft weight (default {:g}) or use hard constraints",
                    opt.soft_weight, DeformOptions{}.soft_weight);
      throw SolverError(fmt::format("{}: the deformation is not determined near vertex {} (component {}); {}",
                                    e.what(), v, v >= 0 ? component[sz(v)] : -1, hint));
    }
    if (factorised) ++n_factorizations;
    sys.valid = true;
  }

  /// The system of `method` (direct form) in `sys`, unless it already holds it.
  void ensure_system(System& sys, Method method) {
    auto energy = detail::make_energy(method, Formulation::direct, opt.omega, terms);
    if (!sys.holds(energy->name())) build_system(sys, std::move(energy));
  }

  /// Minimiser of the system's quadric for right-hand side `rhs` (full length) and handle targets.
  void solve_system(System& sys, std::span<Complex> rhs, std::span<const Complex> targets,
                    std::span<Complex> z) {
    sys.quadratic.solve(rhs, targets, z, &linear);
  }

  double soft_energy(std::span<const Complex> z, std::span<const Vec2> targets) const {
    if (opt.constraints == ConstraintMode::hard) return 0.0;
    double e = 0.0;
    for (std::size_t h = 0; h < handles.size(); ++h) e += norm2(z[sz(handles[h])] - to_c(targets[h]));
    return main.quadratic.kappa() * e;
  }

  /// Local step at z: updates the method's local variables and returns the energy.
  double local_step(std::span<const Complex> z, std::span<const Vec2> targets) {
    double e = soft_energy(z, targets);
    e += main.energy->local_step(z);
    return e;
  }

  DeformResult solve(std::span<const Vec2> targets, std::span<const Vec2> initial) {
    if (targets.size() != handles.size())
      throw HandleError(fmt::format("{} targets given for {} handles", targets.size(), handles.size()));
    for (std::size_t h = 0; h < targets.size(); ++h)
      if (!std::isfinite(targets[h].x()) || !std::isfinite(targets[h].y()))
        throw HandleError(fmt::format("the target of handle {} (vertex {}) is not finite", h, handles[h]));
    if (!initial.empty() && initial.size() != rest.points.size())
      throw InvalidInputError(fmt::format("the initial guess has {} positions for {} vertices",
                                          initial.size(), rest.points.size()));
    // Held for the whole solve, not per CHOLMOD call: a restore between calls can wake OpenBLAS's
    // worker, which then spins (sched_yield) beside the local step and the serial solve.
    const detail::BlasThreads blas(FactorOptions{}.blas_threads);
    linear = {};
    const auto t0 = Clock::now();
    auto t1 = t0;  // end of the setup (assembly, factorisation, initial guess)
    DeformResult res;
    if (opt.method == Method::igarashi)
      res = solve_igarashi(targets, t1);
    else if (opt.method == Method::affine)
      res = solve_affine(targets);
    else
      res = solve_energy(targets, initial, t1);
    return finish(std::move(res), targets, t0, t1);
  }

  /// The least-squares affine map of the handles, applied to the rest mesh.
  DeformResult solve_affine(std::span<const Vec2> targets) const {
    std::vector<Vec2> from;
    for (Index v : handles) from.push_back(rest.points[sz(v)]);
    DeformResult res;
    res.positions = apply_map(fit_affine(from, targets), rest.points);
    res.stop_reason = StopReason::single_solve;
    res.converged = true;
    return res;
  }

  /// The energy methods (paper, siiv, arap, laplace): factorise if needed, start, then one solve
  /// or the iterations.
  DeformResult solve_energy(std::span<const Vec2> targets, std::span<const Vec2> initial,
                            Clock::time_point& t1) {
    DeformResult res;
    const Index n = rest.n_vertices();
    const Affine2 map = reference_map(targets);
    build_terms(map);
    if (opt.reference == Reference::affine && main.valid && !(map == matrix_map)) invalidate();
    const int factor_before = n_factorizations;
    if (!main.valid) {
      build_system(main, detail::make_energy(opt.method, formulation(), opt.omega, terms));
      matrix_map = map;
    }
    const CVec tc = as_complex(targets);
    CVec z = initial.empty() ? start(targets, tc) : as_complex(initial);
    if (opt.constraints == ConstraintMode::hard)
      for (std::size_t h = 0; h < handles.size(); ++h) z[sz(handles[h])] = tc[h];
    res.factorizations = n_factorizations - factor_before;
    t1 = Clock::now();

    if (!main.energy->iterative()) {
      CVec rhs(sz(n));
      solve_system(main, rhs, tc, z);
      res.energy = local_step(z, targets);
      res.energy_history.push_back(res.energy);
      res.iterations = 1;
      res.stop_reason = StopReason::single_solve;
      res.converged = true;
    } else if (solver() == Solver::newton && newton_applies()) {
      res.solver = Solver::newton;
      iterate_newton(z, tc, targets, res);
    } else if (solver() != Solver::local_global) {
      res.solver = Solver::lbfgs;
      iterate_lbfgs(z, tc, targets, res);
    } else {
      iterate(z, tc, targets, res);
    }
    res.positions.resize(sz(n));
    for (Index v = 0; v < n; ++v) res.positions[sz(v)] = to_v(z[sz(v)]);
    res.direct_formulation = main.energy->direct_formulation();
    return res;
  }

  /// The initial guess of the options (initial_guess.hpp).
  CVec start(std::span<const Vec2> targets, std::span<const Complex> tc) {
    const detail::StartInputs in{rest,    s_rest,      s_ref, component, n_components,
                                 handles, handle_slot, diag,  opt};
    const InitialGuess guess =
        detail::resolve_initial_guess(in, opt.initial, previous.size() == rest.points.size());
    detail::StartSystems systems{*main.energy, terms,
                                 [&](std::span<Complex> b, std::span<const Complex> p, std::span<Complex> z) {
                                   solve_system(main, b, p, z);
                                 },
                                 [&](std::span<Complex> b, std::span<const Complex> p, std::span<Complex> z) {
                                   ensure_system(init, Method::siiv);
                                   solve_system(init, b, p, z);
                                 },
                                 [&](std::span<Complex> b, std::span<const Complex> p, std::span<Complex> z) {
                                   System& sys = main.holds("arap") ? main : init;
                                   ensure_system(sys, Method::arap);
                                   solve_system(sys, b, p, z);
                                 }};
    return detail::initial_guess(in, guess, main.energy->iterative(), targets, tc, previous, systems);
  }

  /// Igarashi et al. 2005 (igarashi.hpp): step 1 is the initial guess, step 2 the result. Step 1
  /// is similarity-invariant, so only an affine reference changes its matrix; step 2 restores the
  /// size of the reference triangles.
  DeformResult solve_igarashi(std::span<const Vec2> targets, Clock::time_point& t1) {
    if (!igarashi) igarashi = std::make_unique<detail::IgarashiSolver>(rest);
    const Affine2 map = reference_map(targets);
    std::vector<Complex> shape2(s_rest.size());
    for (std::size_t i = 0; i < s_rest.size(); ++i) shape2[i] = to_c(map(rest.points[i]));
    const int before = igarashi->factorizations();
    igarashi->prepare(handles, opt.constraints, opt.soft_weight,
                      opt.reference == Reference::affine ? std::span<const Complex>(shape2)
                                                         : std::span<const Complex>(s_rest));
    DeformResult res;
    res.factorizations = igarashi->factorizations() - before;
    n_factorizations += res.factorizations;
    t1 = Clock::now();
    const detail::IgarashiOutput o = igarashi->solve(as_complex(targets), shape2);
    linear = o.linear;
    res.positions.resize(o.step2.size());
    for (std::size_t v = 0; v < o.step2.size(); ++v) res.positions[v] = to_v(o.step2[v]);
    res.energy_history = {o.energy2_initial, o.energy2};
    res.energy = o.energy2;
    res.iterations = 1;
    res.stop_reason = StopReason::single_solve;
    res.converged = true;
    return res;
  }

  /// Local/global block descent with Anderson acceleration (anderson.hpp): an accelerated
  /// iterate is kept only if it lowers the energy.
  void iterate(CVec& u, std::span<const Complex> tc, std::span<const Vec2> targets, DeformResult& res) {
    const std::size_t n = u.size();
    auto reals = [](CVec& v) { return reinterpret_cast<double*>(v.data()); };
    double E = local_step(u, targets);
    res.energy_history.push_back(E);
    CVec rhs(n), g(n), cand(n);
    detail::Anderson anderson(2 * n, opt.anderson ? opt.anderson_depth : 0);
    int plateau_at = 0;  // first iteration at which the energy rule held with elements inverted
    res.stop_reason = StopReason::max_iterations;
    for (int it = 1; it <= opt.max_iterations; ++it) {
      main.energy->rhs(rhs);
      solve_system(main, rhs, tc, g);
      double E_new = 0.0;
      bool accepted = false;
      if (anderson.mix(reals(u), reals(g), reals(cand))) {
        E_new = local_step(cand, targets);
        accepted = std::isfinite(E_new) && E_new <= E;
      }
      if (!accepted) {
        anderson.restart();  // the history misled (or there is none yet)
        cand = g;
        E_new = local_step(cand, targets);
      }
      const double move =
          std::sqrt(detail::parallel_chunk_max(n, [&](std::size_t i) { return norm2(cand[i] - u[i]); }));
      std::swap(u, cand);
      const double E_old = E;
      E = E_new;
      res.energy_history.push_back(E);
      res.iterations = it;
      if (opt.on_iteration && !opt.on_iteration(IterationInfo{it, E, move})) {
        res.stop_reason = StopReason::interrupted;
        break;
      }
      if (stops(it, move, E_old, E, u, plateau_at, res)) break;
    }
    res.energy = E;
  }

  /// The stopping rules after iteration `it` (docs/METHOD.md §4.6); sets the result's reason.
  bool stops(int it, double move, double E_old, double E, std::span<const Complex> u, int& plateau_at,
             DeformResult& res) const {
    if (move < opt.move_tolerance * diag) {
      res.stop_reason = StopReason::small_move;
      res.converged = true;
      return true;
    }
    if (E_old - E <= opt.energy_tolerance * E_old) {
      // A plateau is not the end while elements are inverted: on large bends the energy can
      // pause for a few iterations with elements folded, then fall on to the fold-free
      // minimum. The extension is bounded: at most as many iterations again as had run when
      // the rule first held.
      const bool valid = detail::count_invalid(rest, u) == 0;
      if (valid || (plateau_at > 0 && it >= 2 * plateau_at)) {
        res.stop_reason = StopReason::small_decrease;
        res.converged = true;
        return true;
      }
      if (plateau_at == 0) plateau_at = it;
    }
    return false;
  }

  /// Half the gradient of the energy at the point of the last local step, g = A z − b(local
  /// variables): by the envelope theorem the fitted local variables' own derivative drops out.
  /// Hard handles get 0 (they do not move); soft ones their penalty's κ (z_k − p_k).
  void gradient(std::span<const Complex> z, std::span<const Complex> tc, CVec& rhs, CVec& g) {
    gradient(*main.energy, main.values, z, tc, rhs, g);
  }
  void gradient(const detail::MethodEnergy& energy, const CVec& a, std::span<const Complex> z,
                std::span<const Complex> tc, CVec& rhs, CVec& g) const {
    energy.rhs(rhs);
    const auto& outer = pattern.outer();
    const auto& inner = pattern.inner();
    const std::size_t n = z.size();
    // Lower triangle, diagonal first in each column: y_r += a z_c and y_c += conj(a) z_r.
    for (std::size_t i = 0; i < n; ++i) g[i] = -rhs[i];
    for (std::size_t c = 0; c < n; ++c) {
      const int k0 = outer[c], k1 = outer[c + 1];
      Complex acc = a[sz(k0)] * z[c];
      for (int k = k0 + 1; k < k1; ++k) {
        const std::size_t r = sz(inner[sz(k)]);
        g[r] += a[sz(k)] * z[c];
        acc += std::conj(a[sz(k)]) * z[r];
      }
      g[c] += acc;
    }
    const bool hard = opt.constraints == ConstraintMode::hard;
    for (std::size_t h = 0; h < handles.size(); ++h) {
      Complex& gh = g[sz(handles[h])];
      gh = hard ? Complex(0.0) : gh + main.quadratic.kappa() * (z[sz(handles[h])] - tc[h]);
    }
  }

  /// Newton applies to the paper energy with the area model; elsewhere Solver::newton means L-BFGS.
  bool newton_applies() const {
    return opt.method == Method::paper && opt.elastic_model == ElasticModel::area;
  }

  void ensure_newton() {
    if (newton_ready && newton.built_for(pattern, handles, opt.constraints)) return;
    if (main.energy->direct_formulation()) {
      newton_energy.reset();
    } else {
      newton_energy = detail::make_energy(Method::paper, Formulation::direct, opt.omega, terms);
      detail::HermitianAccumulator acc(pattern);
      newton_energy->assemble(acc);
      newton_values.assign(acc.values().begin(), acc.values().end());
    }
    newton.build(rest, pattern, handles, opt.constraints, main.quadratic.kappa());
    newton_ready = true;
  }

  /// The largest t ≤ 1 such that no element valid at u has a corner cross product reaching 0 on
  /// [u, u + t d], times 0.9 (Smith and Schaefer 2015): each corner's cross product is a
  /// quadratic in t.
  double step_bound(std::span<const Complex> u, std::span<const Complex> d) const {
    auto cross = [](Complex a, Complex b) { return a.real() * b.imag() - a.imag() * b.real(); };
    const double inv = detail::parallel_chunk_max(rest.faces.size(), [&](std::size_t t) {
      const Face& f = rest.faces[t];
      const int corners = f.size() == 3 ? 1 : f.size();
      double worst = 0.0;  // 1 / the first root in (0, ∞)
      for (int k = 0; k < corners; ++k) {
        const Index v = f[k], a = f.next(k), b = f.prev(k);
        const Complex p = u[sz(a)] - u[sz(v)], q = u[sz(b)] - u[sz(v)];
        const Complex dp = d[sz(a)] - d[sz(v)], dq = d[sz(b)] - d[sz(v)];
        const double c0 = cross(p, q), c1 = cross(p, dq) + cross(dp, q), c2 = cross(dp, dq);
        if (!(c0 > 0.0)) return 0.0;  // already inverted: not bounded by this element
        // Roots of c0 + c1 t + c2 t² as 1/t: of c2 + c1 s + c0 s² in s = 1/t (c0 > 0).
        const double disc = c1 * c1 - 4.0 * c0 * c2;
        if (disc < 0.0) continue;
        const double sq = std::sqrt(disc);
        const double s1 = (-c1 + sq) / (2.0 * c0);  // the larger root in s: the first in t
        if (s1 > worst) worst = s1;
      }
      return worst;
    });
    return inv > 0.0 ? std::min(1.0, 0.9 / inv) : 1.0;
  }

  /// Newton's method on the energy (docs/METHOD.md §4.8): the Hessian with each element's
  /// elastic curvature projected to PSD, refactorised numerically every `hessian_every`
  /// iterations on a pattern analysed once per handle set, L-BFGS updates on that factor in
  /// between, optionally the step bounded so that no valid element inverts, and a backtracking
  /// (Armijo) line search on the true energy. When the search fails, the local/global step (a
  /// block descent) is taken, so the energy never increases.
  void iterate_newton(CVec& u, std::span<const Complex> tc, std::span<const Vec2> targets,
                      DeformResult& res) {
    ensure_newton();
    detail::MethodEnergy& energy = newton_energy ? *newton_energy : *main.energy;
    const CVec& values = newton_energy ? newton_values : main.values;
    const std::size_t n = u.size();
    auto dot = [](const CVec& a, const CVec& b) { return detail::LbfgsHistory<CVec>::dot(a, b); };
    auto energy_at = [&](std::span<const Complex> z) {
      return soft_energy(z, targets) + energy.local_step(z);
    };
    CVec rhs(n), g(n), g_new(n), d(n), cand(n);
    double E = energy_at(u);
    res.energy_history.push_back(E);
    gradient(energy, values, u, tc, rhs, g);
    int plateau_at = 0;
    res.stop_reason = StopReason::max_iterations;
    detail::LbfgsHistory<CVec> history(opt.lbfgs_history);
    int last_factor = 0;
    bool need_factor = true;
    const int every = opt.hessian_every;
    // d = −H g, H the factor's inverse corrected by the pairs since it was made.
    auto direction = [&] {
      history.direction(g, d, [&](CVec& q) {
        newton.solve(q, q);  // q := −H0⁻¹ q
        for (Complex& v : q) v = -v;
      });
    };
    for (int it = 1; it <= opt.max_iterations; ++it) {
      bool factored = false;
      auto refactor = [&] {
        newton.factorize(values, terms.elastic, opt.omega, u);
        ++res.factorizations;
        history.clear();
        last_factor = it;
        need_factor = false;
        factored = true;
      };
      if (need_factor || it - last_factor >= every) refactor();
      direction();
      double slope = 2.0 * dot(g, d);
      if (!(slope < 0.0) && !factored) {
        refactor();
        direction();
        slope = 2.0 * dot(g, d);
      }
      bool accepted = false;
      double E_new = E;
      if (slope < 0.0) {
        double t = opt.newton_step_bound ? step_bound(u, d) : 1.0;
        for (int ls = 0; ls < 30 && !accepted; ++ls, t *= 0.5) {
          for (std::size_t i = 0; i < n; ++i) cand[i] = u[i] + t * d[i];
          E_new = energy_at(cand);
          accepted = std::isfinite(E_new) && E_new <= E + 1e-4 * t * slope;
          if (accepted) break;
        }
      }
      if (!accepted) {
        // The local/global step from u: never raises the energy.
        need_factor = true;
        local_step(u, targets);
        main.energy->rhs(rhs);
        solve_system(main, rhs, tc, cand);
        E_new = energy_at(cand);
        if (!(E_new <= E)) {  // round-off level: nothing left to gain
          cand = u;
          E_new = energy_at(cand);
        }
      }
      gradient(energy, values, cand, tc, rhs, g_new);
      history.push(u, cand, g, g_new);
      std::swap(g, g_new);
      const double move =
          std::sqrt(detail::parallel_chunk_max(n, [&](std::size_t i) { return norm2(cand[i] - u[i]); }));
      std::swap(u, cand);
      const double E_old = E;
      E = E_new;
      res.energy_history.push_back(E);
      res.iterations = it;
      if (opt.on_iteration && !opt.on_iteration(IterationInfo{it, E, move})) {
        res.stop_reason = StopReason::interrupted;
        break;
      }
      if (stops(it, move, E_old, E, u, plateau_at, res)) break;
    }
    res.energy = E;
  }

  /// L-BFGS on the energy (Liu, Bouaziz and Kavan 2017): the two-loop recursion with the
  /// prefactored quadric A as its initial Hessian, so a step with no history is exactly the
  /// local/global step, and a backtracking (Armijo) line search on the true energy. The energy
  /// never increases: a step is taken only if it lowers the energy, and when the search fails
  /// the history is dropped and the local/global step, a block descent, is taken instead.
  void iterate_lbfgs(CVec& u, std::span<const Complex> tc, std::span<const Vec2> targets, DeformResult& res) {
    const std::size_t n = u.size();
    auto dot = [](const CVec& a, const CVec& b) { return detail::LbfgsHistory<CVec>::dot(a, b); };
    detail::LbfgsHistory<CVec> history(opt.lbfgs_history);
    const CVec zero_targets(handles.size(), Complex(0.0));
    CVec rhs(n), g(n), g_new(n), d(n), cand(n);
    double E = local_step(u, targets);
    res.energy_history.push_back(E);
    gradient(u, tc, rhs, g);
    int plateau_at = 0;
    res.stop_reason = StopReason::max_iterations;
    auto precondition = [&](CVec& q) {  // q := A⁻¹ q with the handles' rows held at 0
      solve_system(main, q, zero_targets, q);
    };
    for (int it = 1; it <= opt.max_iterations; ++it) {
      history.direction(g, d, precondition);  // d = −H g
      double slope = 2.0 * dot(g, d);         // dE/dt along d at t = 0
      if (!(slope < 0.0) && history.size() > 0) {
        history.clear();  // the history misled: restart from the local/global direction
        for (std::size_t i = 0; i < n; ++i) d[i] = -g[i];
        precondition(d);
        slope = 2.0 * dot(g, d);
      }
      // Backtracking on the true energy. With no history the full step is the local/global
      // step, which never raises the energy, so it is taken whenever it does not.
      double t = 1.0, E_new = E;
      bool accepted = false;
      for (int ls = 0; ls < 12 && !accepted; ++ls, t *= 0.5) {
        for (std::size_t i = 0; i < n; ++i) cand[i] = u[i] + t * d[i];
        E_new = local_step(cand, targets);
        accepted = std::isfinite(E_new) &&
                   (E_new <= E + 1e-4 * t * slope || (history.size() == 0 && ls == 0 && E_new <= E));
        if (accepted) break;
      }
      if (!accepted) {
        // Fall back on the local/global step from u (block descent: never raises the energy).
        history.clear();
        local_step(u, targets);
        gradient(u, tc, rhs, g);
        for (std::size_t i = 0; i < n; ++i) d[i] = -g[i];
        precondition(d);
        t = 1.0;
        for (std::size_t i = 0; i < n; ++i) cand[i] = u[i] + d[i];
        E_new = local_step(cand, targets);
        if (!(E_new <= E)) {  // round-off level: nothing left to gain
          local_step(u, targets);
          E_new = E;
          cand = u;
        }
      }
      gradient(cand, tc, rhs, g_new);
      history.push(u, cand, g, g_new);  // kept when its curvature is positive
      const double move =
          std::sqrt(detail::parallel_chunk_max(n, [&](std::size_t i) { return norm2(cand[i] - u[i]); }));
      std::swap(u, cand);
      std::swap(g, g_new);
      const double E_old = E;
      E = E_new;
      res.energy_history.push_back(E);
      res.iterations = it;
      if (opt.on_iteration && !opt.on_iteration(IterationInfo{it, E, move})) {
        res.stop_reason = StopReason::interrupted;
        break;
      }
      if (stops(it, move, E_old, E, u, plateau_at, res)) break;
    }
    res.energy = E;
  }

  DeformResult finish(DeformResult res, std::span<const Vec2> targets, Clock::time_point t0,
                      Clock::time_point t1) {
    Index bad = 0, first_bad = -1;
    for (std::size_t v = 0; v < res.positions.size(); ++v)
      if (!res.positions[v].allFinite() && bad++ == 0) first_bad = static_cast<Index>(v);
    if (bad > 0)
      throw NoValidResultError(
          fmt::format("the solve produced non-finite positions at {} vertices (first: vertex {}, "
                      "component {}): the system is ill-conditioned",
                      bad, first_bad, component[sz(first_bad)]));
    res.inverted_elements = inverted_elements(rest, res.positions);
    res.inverted_count = static_cast<Index>(res.inverted_elements.size());
    const AreaRatioRange ar = area_ratio_range(rest, res.positions);
    res.area_ratio_min = ar.min;
    res.area_ratio_max = ar.max;
    res.max_handle_error = 0.0;
    for (std::size_t h = 0; h < handles.size(); ++h)
      res.max_handle_error =
          std::max(res.max_handle_error, (res.positions[sz(handles[h])] - targets[h]).norm());
    res.solve_seconds = seconds_since(t1);
    res.linear_solves = linear.solves;
    res.linear_solve_seconds = linear.seconds;
    res.setup_seconds = std::chrono::duration<double>(t1 - t0).count();
    if (res.energy_history.empty()) res.energy_history.push_back(res.energy);
    previous = res.positions;
    return res;
  }
};

namespace {
/// Impl::solve in the caller's coordinates: targets and initial guess moved to the inside frame,
/// positions moved back.
template <class Impl>
DeformResult solve_moved(Impl& s, std::span<const Vec2> targets, std::span<const Vec2> initial) {
  if (s.origin == Vec2::Zero()) return s.solve(targets, initial);
  std::vector<Vec2> t(targets.begin(), targets.end()), x(initial.begin(), initial.end());
  for (Vec2& p : t) p -= s.origin;
  for (Vec2& p : x) p -= s.origin;
  DeformResult r = s.solve(t, x);
  for (Vec2& p : r.positions) p += s.origin;
  return r;
}
}  // namespace

Deformer::Deformer(PolyMesh2 rest, DeformOptions options)
    : impl_(std::make_unique<Impl>(std::move(rest), std::move(options))) {}
Deformer::~Deformer() = default;
Deformer::Deformer(Deformer&&) noexcept = default;
Deformer& Deformer::operator=(Deformer&&) noexcept = default;

void Deformer::set_handles(std::span<const Index> vertices) {
  impl_->set_handles(vertices);
}
DeformResult Deformer::solve(std::span<const Vec2> targets) {
  return solve_moved(*impl_, targets, {});
}
DeformResult Deformer::solve(std::span<const Vec2> targets, std::span<const Vec2> initial) {
  if (initial.empty()) throw InvalidInputError("the initial guess is empty");
  return solve_moved(*impl_, targets, initial);
}
const PolyMesh2& Deformer::rest() const noexcept {
  return impl_->given ? *impl_->given : impl_->rest;
}
const DeformOptions& Deformer::options() const noexcept {
  return impl_->opt;
}
std::span<const Index> Deformer::handle_vertices() const noexcept {
  return impl_->handles;
}
int Deformer::factorizations() const noexcept {
  return impl_->n_factorizations;
}
int Deformer::symbolic_analyses() const noexcept {
  return impl_->main.quadratic.symbolic_analyses() + impl_->init.quadratic.symbolic_analyses() +
         impl_->newton.symbolic_analyses();
}

void Deformer::set_options(const DeformOptions& o) {
  check_options(o);
  Impl& s = *impl_;
  const bool system_changes =
      o.method != s.opt.method || o.omega != s.opt.omega || o.elastic_weights != s.opt.elastic_weights ||
      o.constraints != s.opt.constraints || o.formulation != s.opt.formulation ||
      o.quad_diagonals != s.opt.quad_diagonals || o.soft_weight != s.opt.soft_weight ||
      o.reference != s.opt.reference || o.local_global_min_vertices != s.opt.local_global_min_vertices ||
      o.solver != s.opt.solver;
  const bool terms_change = o.quad_diagonals != s.opt.quad_diagonals ||
                            o.elastic_weights != s.opt.elastic_weights || o.reference != s.opt.reference ||
                            o.elastic_model != s.opt.elastic_model || o.method != s.opt.method;
  const bool method_changes = o.method != s.opt.method;
  s.opt = o;
  if (terms_change) s.terms_built = false;
  if (system_changes) s.invalidate();
  if (method_changes && !s.handles.empty()) {
    const std::vector<Index> h = s.handles;
    s.set_handles(h);  // re-checks the per-component handle count for the new method
  }
}

DeformResult deform(const PolyMesh2& rest, std::span<const Handle> handles, const DeformOptions& options) {
  Deformer d(rest, options);
  std::vector<Index> v;
  std::vector<Vec2> p;
  v.reserve(handles.size());
  p.reserve(handles.size());
  for (const Handle& h : handles) {
    v.push_back(h.vertex);
    p.push_back(h.position);
  }
  d.set_handles(v);
  return d.solve(p);
}

}  // namespace rigidsweep
