#include <fmt/format.h>
#include <rigidsweep/deform/affine_fit.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/factor.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/planar.hpp>

#include <Eigen/QR>
#include <Eigen/SparseCore>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <type_traits>
#include <optional>

#include "complex_math.hpp"
#include "elastic.hpp"
#include "huge_pages.hpp"
#include "blas_threads.hpp"
#include "igarashi.hpp"
#include "parallel.hpp"
#include "siiv.hpp"
#include "util/disjoint_sets.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

using detail::ElasticTerm;
using detail::norm2;
using detail::SiivTerm;
using Clock = std::chrono::steady_clock;
// Vertex-sized vectors of a solve, on huge pages when large (huge_pages.hpp).
using CVec = detail::HugeVector<Complex>;

using util::sz;
using util::seconds_since;
Complex to_c(const Vec2& p) { return {p.x(), p.y()}; }
Vec2 to_v(Complex z) { return {z.real(), z.imag()}; }

/// Which quadric a system holds.
enum class SystemKind { paper_direct, paper_local_global, siiv, arap, laplace };

/// One factorised system: the matrix restricted to the free unknowns (hard constraints
/// eliminated) or the whole matrix with penalties (soft), and the coupling to the handles.
struct System {
  SystemKind kind{};
  bool valid = false;
  bool real = false;
  SparseFactor factor;
  Eigen::SparseMatrix<Complex> Afc;  // free × constrained (hard mode)
  std::vector<Index> free_list;      // free unknown -> vertex
  std::vector<Index> cons_handle;    // constrained column -> handle index (hard mode)
  double kappa = 0.0;                // soft-constraint weight (soft mode)
  CVec b, x;                         // workspaces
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
  SiivTerm siiv;
  ElasticTerm elastic;
  detail::FacePattern pattern;  // all systems live on it

  System main, init;
  detail::HugeVector<Eigen::Matrix2d> L;  // local maps per element (rotations or area-preserving)
  CVec S;                          // similarities per corner (local/global form)
  CVec R;                          // arap's rotations per element, as unit complex numbers
  std::vector<Vec2> previous;
  int n_factorizations = 0;
  std::unique_ptr<detail::IgarashiSolver> igarashi;  // Method::igarashi keeps both factors here
  int linear_solves = 0;  // since the current solve() began
  double linear_seconds = 0.0;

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
    s_rest.reserve(rest.points.size());
    for (const Vec2& p : rest.points) s_rest.push_back(to_c(p));
    component = vertex_components(rest, n_components);
    diag = std::max(bbox_diagonal(rest.points), 1e-300);
  }

  Formulation formulation() const {
    if (opt.formulation != Formulation::automatic) return opt.formulation;
    return rest.n_vertices() >= opt.local_global_min_vertices ? Formulation::local_global : Formulation::direct;
  }
  SystemKind main_kind() const {
    switch (opt.method) {
      case Method::paper:
        return formulation() == Formulation::local_global ? SystemKind::paper_local_global : SystemKind::paper_direct;
      case Method::siiv: return SystemKind::siiv;
      case Method::arap: return SystemKind::arap;
      case Method::laplace: return SystemKind::laplace;
      default: return SystemKind::paper_direct;
    }
  }
  bool iterative() const { return opt.method == Method::paper || opt.method == Method::arap; }
  Index min_handles_per_component() const {
    return opt.method == Method::siiv || opt.method == Method::igarashi ? 2 : 1;  // similarity-invariant
  }

  void set_handles(std::span<const Index> vertices) {
    std::vector<Index> slot(sz(rest.n_vertices()), -1);
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Index v = vertices[i];
      if (v < 0 || v >= rest.n_vertices())
        throw HandleError(fmt::format("handle {} refers to vertex {}, which is out of range (the mesh has {} vertices)",
                                      i, v, rest.n_vertices()));
      if (slot[sz(v)] >= 0)
        throw HandleError(fmt::format("vertex {} is given as a handle twice (handles {} and {})", v, slot[sz(v)], i));
      slot[sz(v)] = static_cast<Index>(i);
    }
    if (opt.method != Method::affine) {
      std::vector<Index> count(sz(n_components), 0);
      for (Index v : vertices) ++count[sz(component[sz(v)])];
      for (Index c = 0; c < n_components; ++c) {
        if (count[sz(c)] < min_handles_per_component()) {
          const auto first = std::find(component.begin(), component.end(), c) - component.begin();
          const auto size = std::count(component.begin(), component.end(), c);
          throw HandleError(fmt::format(
              "component {} of the mesh ({} vertices, e.g. vertex {}) has {} handle(s); method '{}' needs at least {} "
              "in every component, or the component is free to move",
              c, size, first, count[sz(c)], to_string(opt.method), min_handles_per_component()));
        }
      }
    }
    if (vertices.empty() && opt.method == Method::affine) throw HandleError("the affine method needs at least one handle");
    handles.assign(vertices.begin(), vertices.end());
    handle_slot = std::move(slot);
    invalidate();
    previous.clear();
  }

  void invalidate() {
    main.valid = false;
    init.valid = false;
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
    elastic.build(rest, s_ref, opt.elastic_weights,
                  opt.method == Method::paper ? opt.elastic_model : ElasticModel::rigid);
    terms_map = map;
    terms_built = true;
    if (needs_siiv(main_kind())) ensure_siiv();  // the local step may use it before any rebuild
  }

  static bool needs_siiv(SystemKind k) {
    return k == SystemKind::paper_direct || k == SystemKind::paper_local_global || k == SystemKind::siiv;
  }

  void ensure_siiv() {
    if (siiv_built) return;
    siiv.build(rest, s_ref, opt.quad_diagonals);
    siiv_built = true;
  }

  void add_uniform_laplacian(detail::HermitianAccumulator& acc) const {
    std::vector<std::pair<Index, Index>> edges;
    for (const Face& f : rest.faces)
      for (int k = 0; k < f.size(); ++k) edges.emplace_back(std::min(f[k], f.next(k)), std::max(f[k], f.next(k)));
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (auto [i, j] : edges) acc.add_edge(i, j, 1.0);
  }

  /// The restriction of a pattern-assembled matrix to the free unknowns, as Eigen's compressed
  /// lower triangle (free vertices keep their order, so lower stays lower).
  template <class Scalar>
  static Eigen::SparseMatrix<Scalar> free_block(const detail::HermitianAccumulator& acc,
                                                std::span<const Index> free_index, Index nf,
                                                std::span<const Index> diag_bump, double kappa) {
    const auto& outer = acc.pattern().outer();
    const auto& inner = acc.pattern().inner();
    const auto& val = acc.values();
    Eigen::SparseMatrix<Scalar> M(nf, nf);
    std::size_t nnz = 0;
    for (std::size_t k = 0; k < inner.size(); ++k) nnz += free_index[sz(inner[k])] >= 0 ? 1 : 0;
    M.resizeNonZeros(static_cast<Eigen::Index>(nnz));
    int* mo = M.outerIndexPtr();
    int* mi = M.innerIndexPtr();
    Scalar* mv = M.valuePtr();
    std::size_t at = 0;
    mo[0] = 0;
    for (Index c = 0, fc = 0; c < static_cast<Index>(free_index.size()); ++c) {
      if (free_index[sz(c)] < 0) continue;
      for (int k = outer[sz(c)]; k < outer[sz(c) + 1]; ++k) {
        const Index fr = free_index[sz(inner[sz(k)])];
        if (fr < 0) continue;
        mi[at] = fr;
        if constexpr (std::is_same_v<Scalar, double>)
          mv[at] = val[sz(k)].real();
        else
          mv[at] = val[sz(k)];
        ++at;
      }
      mo[++fc] = static_cast<int>(at);
    }
    for (Index v : diag_bump) M.valuePtr()[mo[free_index[sz(v)]]] += kappa;  // diagonal comes first
    return M;
  }

  void build_system(System& sys, SystemKind kind) {
    const Index n = rest.n_vertices();
    if (pattern.size() != n) pattern.build(rest);
    detail::HermitianAccumulator acc(pattern);
    if (needs_siiv(kind)) ensure_siiv();
    switch (kind) {
      case SystemKind::paper_direct:
        siiv.add_direct(acc, 1.0);
        elastic.add_laplacian(acc, opt.omega);
        break;
      case SystemKind::paper_local_global:
        siiv.add_local_global(acc, 1.0);
        elastic.add_laplacian(acc, opt.omega);
        break;
      case SystemKind::siiv: siiv.add_direct(acc, 1.0); break;
      case SystemKind::arap: elastic.add_laplacian(acc, 1.0); break;
      case SystemKind::laplace: add_uniform_laplacian(acc); break;
    }
    sys.kind = kind;
    sys.real = kind != SystemKind::paper_direct && kind != SystemKind::siiv;
    const auto& outer = pattern.outer();
    const auto& inner = pattern.inner();
    const auto& val = acc.values();
    double diag_sum = 0.0;
    for (Index i = 0; i < n; ++i) diag_sum += std::abs(val[sz(outer[sz(i)])]);
    const double mean_diag = diag_sum / std::max<Index>(n, 1);

    const bool hard = opt.constraints == ConstraintMode::hard;
    std::vector<Index> free_index(sz(n), -1), cons_index(sz(n), -1);
    sys.free_list.clear();
    sys.cons_handle.clear();
    Index nc = 0;
    for (Index v = 0; v < n; ++v) {
      if (hard && handle_slot[sz(v)] >= 0) {
        cons_index[sz(v)] = nc++;
        sys.cons_handle.push_back(handle_slot[sz(v)]);
      } else {
        free_index[sz(v)] = static_cast<Index>(sys.free_list.size());
        sys.free_list.push_back(v);
      }
    }
    const Index nf = static_cast<Index>(sys.free_list.size());
    sys.kappa = hard ? 0.0 : opt.soft_weight * mean_diag;
    // A_fc from both triangles of the stored lower half: (r, c) and its conjugate (c, r).
    std::vector<Eigen::Triplet<Complex>> fc;
    if (hard) {
      for (Index c = 0; c < n; ++c) {
        for (int k = outer[sz(c)]; k < outer[sz(c) + 1]; ++k) {
          const Index r = inner[sz(k)];
          if (free_index[sz(r)] >= 0 && cons_index[sz(c)] >= 0)
            fc.emplace_back(free_index[sz(r)], cons_index[sz(c)], val[sz(k)]);
          else if (free_index[sz(c)] >= 0 && cons_index[sz(r)] >= 0)
            fc.emplace_back(free_index[sz(c)], cons_index[sz(r)], std::conj(val[sz(k)]));
        }
      }
    }
    sys.Afc.resize(nf, nc);
    sys.Afc.setFromTriplets(fc.begin(), fc.end());
    sys.b.assign(sz(nf), 0.0);
    sys.x.assign(sz(nf), 0.0);
    if (nf == 0) {
      sys.valid = true;
      return;
    }
    const std::span<const Index> bump = hard ? std::span<const Index>{} : std::span<const Index>(handles);
    try {
      if (sys.real)
        sys.factor.factorize(free_block<double>(acc, free_index, nf, bump, sys.kappa));
      else
        sys.factor.factorize(free_block<Complex>(acc, free_index, nf, bump, sys.kappa));
    } catch (const SolverError& e) {
      const auto col = sys.factor.failed_column();
      const Index v = col >= 0 && col < nf ? sys.free_list[sz(col)] : -1;
      // With every component holding a handle and valid elements (both checked before), only a
      // penalty too weak for double precision can leave the system numerically singular.
      const std::string hint =
          hard ? std::string("check that every component has enough handles and that no element is degenerate")
               : fmt::format("soft constraints of weight {:g} are too weak to hold the mesh in double precision: "
                             "raise the soft weight (default {:g}) or use hard constraints",
                             opt.soft_weight, DeformOptions{}.soft_weight);
      throw SolverError(fmt::format("{}: the deformation is not determined near vertex {} (component {}); {}", e.what(),
                                    v, v >= 0 ? component[sz(v)] : -1, hint));
    }
    ++n_factorizations;
    sys.valid = true;
  }

  /// Minimiser of the system's quadric for right-hand side `rhs` (full length) and handle targets.
  void solve_system(System& sys, std::span<Complex> rhs, std::span<const Complex> targets, std::span<Complex> z) {
    const bool hard = opt.constraints == ConstraintMode::hard;
    if (!hard)
      for (std::size_t h = 0; h < handles.size(); ++h) rhs[sz(handles[h])] += sys.kappa * targets[h];
    // The gathers and scatters around the solve run on every core: serial, they were ~4 % of an
    // arap iteration at 1M vertices.
    detail::parallel_ranges(sys.free_list.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t f = lo; f < hi; ++f) sys.b[f] = rhs[sz(sys.free_list[f])];
    });
    if (hard && sys.Afc.cols() > 0) {
      // b_f −= A_fc z_c
      for (Eigen::Index c = 0; c < sys.Afc.outerSize(); ++c) {
        const Complex zc = targets[sz(sys.cons_handle[static_cast<std::size_t>(c)])];
        for (Eigen::SparseMatrix<Complex>::InnerIterator it(sys.Afc, c); it; ++it)
          sys.b[static_cast<std::size_t>(it.row())] -= it.value() * zc;
      }
    }
    if (!sys.free_list.empty()) {
      const auto t0 = Clock::now();
      sys.factor.solve(sys.b, sys.x);
      linear_seconds += seconds_since(t0);
      ++linear_solves;
    }
    detail::parallel_ranges(sys.free_list.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t f = lo; f < hi; ++f) z[sz(sys.free_list[f])] = sys.x[f];
    });
    if (hard)
      for (std::size_t h = 0; h < handles.size(); ++h) z[sz(handles[h])] = targets[h];
  }

  static std::vector<Complex> as_complex(std::span<const Vec2> p) {
    std::vector<Complex> out;
    out.reserve(p.size());
    for (const Vec2& q : p) out.push_back(to_c(q));
    return out;
  }

  double soft_energy(std::span<const Complex> z, std::span<const Vec2> targets) const {
    if (opt.constraints == ConstraintMode::hard) return 0.0;
    double e = 0.0;
    for (std::size_t h = 0; h < handles.size(); ++h) e += norm2(z[sz(handles[h])] - to_c(targets[h]));
    return main.kappa * e;
  }

  /// Local step at z: updates the rotations (and similarities) and returns the energy.
  double local_step(std::span<const Complex> z, std::span<const Vec2> targets) {
    double e = soft_energy(z, targets);
    switch (main.kind) {
      case SystemKind::paper_direct: e += siiv.energy(z) + opt.omega * elastic.fit_maps(z, L); break;
      case SystemKind::paper_local_global:
        e += siiv.fit_similarities(z, S) + opt.omega * elastic.fit_maps(z, L);
        break;
      case SystemKind::arap: e += elastic.fit_rotations(z, R); break;
      case SystemKind::siiv: e += siiv.energy(z); break;
      case SystemKind::laplace: break;
    }
    return e;
  }

  void global_rhs(std::span<Complex> rhs) const {
    std::fill(rhs.begin(), rhs.end(), Complex(0.0));
    switch (main.kind) {
      case SystemKind::paper_direct: elastic.add_rhs(L, rhs, opt.omega); break;
      case SystemKind::paper_local_global:
        siiv.add_local_global_rhs(S, rhs, 1.0);
        elastic.add_rhs(L, rhs, opt.omega);
        break;
      case SystemKind::arap: elastic.add_rhs(std::span<const Complex>(R), rhs, 1.0); break;
      default: break;
    }
  }

  /// Per component: the rest shape moved by the similarity fitted to its handles.
  CVec rest_guess(std::span<const Complex> s, std::span<const Vec2> targets) const {
    const std::vector<Affine2> maps = component_similarities(s, targets);
    CVec z(s.size());
    for (std::size_t v = 0; v < s.size(); ++v) z[v] = to_c(maps[sz(component[v])](to_v(s[v])));
    return z;
  }

  /// InitialGuess::rest: the reference shape if one is used, else the rest shape moved by the
  /// similarity of its handles.
  CVec similarity_start(std::span<const Vec2> targets) const {
    return opt.reference != Reference::none ? s_ref : rest_guess(s_rest, targets);
  }

  /// Per component: the similarity taking the handles of shape s closest to their targets.
  std::vector<Affine2> component_similarities(std::span<const Complex> s, std::span<const Vec2> targets) const {
    std::vector<std::vector<Vec2>> from(sz(n_components)), to(sz(n_components));
    for (std::size_t h = 0; h < handles.size(); ++h) {
      const Index c = component[sz(handles[h])];
      from[sz(c)].push_back(to_v(s[sz(handles[h])]));
      to[sz(c)].push_back(targets[h]);
    }
    std::vector<Affine2> maps(sz(n_components));
    for (Index c = 0; c < n_components; ++c)
      if (!from[sz(c)].empty()) maps[sz(c)] = fit_similarity(from[sz(c)], to[sz(c)]);
    return maps;
  }

  DeformResult solve(std::span<const Vec2> targets, std::span<const Vec2> initial) {
    if (targets.size() != handles.size())
      throw HandleError(fmt::format("{} targets given for {} handles", targets.size(), handles.size()));
    for (std::size_t h = 0; h < targets.size(); ++h)
      if (!std::isfinite(targets[h].x()) || !std::isfinite(targets[h].y()))
        throw HandleError(fmt::format("the target of handle {} (vertex {}) is not finite", h, handles[h]));
    if (!initial.empty() && initial.size() != rest.points.size())
      throw InvalidInputError(fmt::format("the initial guess has {} positions for {} vertices", initial.size(),
                                          rest.points.size()));
    // Held for the whole solve, not per CHOLMOD call: a restore between calls can wake OpenBLAS's
    // worker, which then spins (sched_yield) beside the local step and the serial solve. 10k arap
    // iterations: 2.2 ms with a guard per call, 1.6–2.0 ms with one per solve (perf still shows
    // the worker spinning for the first ~0.1 s of a process, as OpenBLAS starts its threads).
    const detail::BlasThreads blas(FactorOptions{}.blas_threads);
    if (opt.method == Method::igarashi) return solve_igarashi(targets);
    const auto t0 = Clock::now();
    DeformResult res;
    const Index n = rest.n_vertices();
    linear_solves = 0;
    linear_seconds = 0.0;

    if (opt.method == Method::affine) {
      std::vector<Vec2> from;
      for (Index v : handles) from.push_back(rest.points[sz(v)]);
      res.positions = apply_map(fit_affine(from, targets), rest.points);
      res.stop_reason = StopReason::single_solve;
      res.converged = true;
      return finish(std::move(res), targets, t0, t0);
    }

    const Affine2 map = reference_map(targets);
    build_terms(map);
    if (opt.reference == Reference::affine && main.valid && !(map == matrix_map)) invalidate();
    const int factor_before = n_factorizations;
    if (!main.valid) {
      build_system(main, main_kind());
      matrix_map = map;
    }
    CVec rhs(sz(n)), z(sz(n));
    const std::vector<Complex> tc = as_complex(targets);

    // Initial guess.
    InitialGuess guess = opt.initial;
    if (!initial.empty()) {
      for (Index v = 0; v < n; ++v) z[sz(v)] = to_c(initial[sz(v)]);
    } else {
      if (guess == InitialGuess::previous && previous.size() != rest.points.size()) guess = InitialGuess::automatic;
      if (guess == InitialGuess::automatic) {
        if (opt.method == Method::arap)
          guess = InitialGuess::guided;
        else if (opt.reference != Reference::none)
          guess = InitialGuess::rest;
        else if (opt.method == Method::paper && every_component_has(2))
          guess = InitialGuess::siiv;
        else
          guess = InitialGuess::rest;
      }
      if (guess == InitialGuess::siiv && !every_component_has(2))
        throw HandleError("the SIIV initial guess needs at least two handles in every component");
      if (guess == InitialGuess::previous) {
        for (Index v = 0; v < n; ++v) z[sz(v)] = to_c(previous[sz(v)]);
      } else if (guess == InitialGuess::siiv && iterative()) {
        if (main.kind == SystemKind::siiv) {
          solve_system(main, rhs, tc, z);
        } else {
          if (!init.valid || init.kind != SystemKind::siiv) build_system(init, SystemKind::siiv);
          solve_system(init, rhs, tc, z);
        }
      } else if (guess == InitialGuess::guided && iterative()) {
        // The global step of the method's own system with every element's map (and, in the
        // local/global form, every corner's similarity) taken from the field of similarities the
        // handle groups give: two solves with the factor it already has.
        guided_maps(targets, rhs);
        global_rhs(rhs);
        solve_system(main, rhs, tc, z);
      } else if (guess == InitialGuess::harmonic && iterative()) {
        // The similarity fitted to the handles, plus the harmonic extension (cotangent Laplacian)
        // of what the handles still lack: the global step with every element's map set to that
        // similarity. A start that bends with the handles and is exact for a rigid motion of
        // them; for arap one more solve with the factor it already has.
        const std::vector<Affine2> maps = component_similarities(s_ref, targets);
        L.resize(rest.faces.size());
        for (std::size_t t = 0; t < rest.faces.size(); ++t) L[t] = maps[sz(component[sz(rest.faces[t][0])])].A;
        std::fill(rhs.begin(), rhs.end(), Complex(0.0));
        elastic.add_rhs(L, rhs, 1.0);
        if (main.kind == SystemKind::arap) {
          solve_system(main, rhs, tc, z);
        } else {
          if (!init.valid || init.kind != SystemKind::arap) build_system(init, SystemKind::arap);
          solve_system(init, rhs, tc, z);
        }
      } else {
        z = similarity_start(targets);
      }
      // Either start can fold elements: the harmonic one near the corners where fixed and free
      // boundary meet (on the 90° bar bend: 92 of 20k triangles, 9,070 of 2M), which the
      // iterations unfold slowly (1M: 52 iterations against 38 from the similarity start). The
      // similarity start folds elements too, next to the handles it does not reach (94 of 20k, 304
      // of 200k), so the start that folds fewer is kept.
      if ((guess == InitialGuess::guided || guess == InitialGuess::harmonic) && iterative()) {
        const Index folded = count_invalid(z);
        if (folded > 0) {
          CVec alt = similarity_start(targets);
          if (opt.constraints == ConstraintMode::hard)
            for (std::size_t h = 0; h < handles.size(); ++h) alt[sz(handles[h])] = tc[h];
          if (count_invalid(alt) < folded) z = std::move(alt);
        }
      }
    }
    if (opt.constraints == ConstraintMode::hard)
      for (std::size_t h = 0; h < handles.size(); ++h) z[sz(handles[h])] = to_c(targets[h]);
    res.factorizations = n_factorizations - factor_before;
    const auto t1 = Clock::now();

    if (!iterative()) {
      std::fill(rhs.begin(), rhs.end(), Complex(0.0));
      solve_system(main, rhs, tc, z);
      res.energy = local_step(z, targets);
      res.energy_history.push_back(res.energy);
      res.iterations = 1;
      res.stop_reason = StopReason::single_solve;
      res.converged = true;
    } else {
      iterate(z, rhs, tc, targets, res);
    }
    res.positions.resize(sz(n));
    for (Index v = 0; v < n; ++v) res.positions[sz(v)] = to_v(z[sz(v)]);
    return finish(std::move(res), targets, t0, t1);
  }

  /// Igarashi et al. 2005 (igarashi.hpp): step 1 is the initial guess, step 2 the result. Step 1
  /// is similarity-invariant, so only an affine reference changes its matrix; step 2 restores the
  /// size of the reference triangles.
  DeformResult solve_igarashi(std::span<const Vec2> targets) {
    const auto t0 = Clock::now();
    if (!igarashi) igarashi = std::make_unique<detail::IgarashiSolver>(rest);
    const Affine2 map = reference_map(targets);
    std::vector<Complex> shape2(s_rest.size());
    for (std::size_t i = 0; i < s_rest.size(); ++i) shape2[i] = to_c(map(rest.points[i]));
    const int before = igarashi->factorizations();
    igarashi->prepare(handles, opt.constraints, opt.soft_weight,
                      opt.reference == Reference::affine ? std::span<const Complex>(shape2) : std::span<const Complex>(s_rest));
    DeformResult res;
    res.factorizations = igarashi->factorizations() - before;
    n_factorizations += res.factorizations;
    const auto t1 = Clock::now();
    const detail::IgarashiOutput o = igarashi->solve(as_complex(targets), shape2);
    linear_solves = o.linear_solves;
    linear_seconds = o.linear_seconds;
    res.positions.resize(o.step2.size());
    for (std::size_t v = 0; v < o.step2.size(); ++v) res.positions[v] = to_v(o.step2[v]);
    res.energy_history = {o.energy2_initial, o.energy2};
    res.energy = o.energy2;
    res.iterations = 1;
    res.stop_reason = StopReason::single_solve;
    res.converged = true;
    return finish(std::move(res), targets, t0, t1);
  }

  /// InitialGuess::guided (after Zayer et al. 2005, "harmonic guidance"): the handles are split
  /// into groups joined by element edges, a similarity is fitted to each group of two or more,
  /// and its complex logarithm relative to the component's similarity is extended over the mesh
  /// by one solve of the main system (the handles' values as Dirichlet data; for arap that is the
  /// harmonic extension). Element t gets the similarity of the mean logarithm over its vertices
  /// (into L), a SIIV corner that of its three vertices (into S, local/global form). A rigid
  /// motion of all handles gives every group the component's rotation, so the start is then
  /// that motion.
  void guided_maps(std::span<const Vec2> targets, CVec& work) {
    const std::size_t nh = handles.size();
    util::DisjointSets groups(nh);
    for (const Face& f : rest.faces)
      for (int k = 0; k < f.size(); ++k) {
        const Index a = handle_slot[sz(f[k])], b = handle_slot[sz(f.next(k))];
        if (a >= 0 && b >= 0) groups.unite(sz(a), sz(b));
      }
    auto find = [&groups](std::size_t h) { return groups.find(h); };
    std::vector<Complex> s_mean(nh, 0.0), p_mean(nh, 0.0), cross(nh, 0.0);
    std::vector<double> count(nh, 0.0), spread(nh, 0.0);
    for (std::size_t h = 0; h < nh; ++h) {
      const std::size_t g = find(h);
      s_mean[g] += s_ref[sz(handles[h])];
      p_mean[g] += to_c(targets[h]);
      count[g] += 1.0;
    }
    for (std::size_t g = 0; g < nh; ++g)
      if (count[g] > 0.0) {
        s_mean[g] /= count[g];
        p_mean[g] /= count[g];
      }
    for (std::size_t h = 0; h < nh; ++h) {
      const std::size_t g = find(h);
      const Complex a = s_ref[sz(handles[h])] - s_mean[g];
      cross[g] += std::conj(a) * (to_c(targets[h]) - p_mean[g]);
      spread[g] += norm2(a);
    }
    const std::vector<Affine2> comp = component_similarities(s_ref, targets);
    std::vector<Complex> base(comp.size());
    for (std::size_t c = 0; c < comp.size(); ++c) base[c] = {comp[c].A(0, 0), comp[c].A(1, 0)};
    std::vector<Complex> delta(nh, 0.0);  // log of the group's similarity over the component's
    for (std::size_t h = 0; h < nh; ++h) {
      const std::size_t g = find(h);
      const Complex bc = base[sz(component[sz(handles[h])])];
      // A group of coincident points (or a single one) fixes no rotation: it follows its component.
      if (count[g] < 2.0 || !(spread[g] > 1e-24 * diag * diag * count[g]) || bc == 0.0) continue;
      const Complex ag = cross[g] / spread[g];
      if (ag == 0.0) continue;
      delta[h] = std::log(ag / bc);
    }
    CVec d(s_ref.size());
    std::fill(work.begin(), work.end(), Complex(0.0));
    solve_system(main, work, delta, d);
    // The similarity of a set of vertices: the component's times exp(mean of d).
    auto map_of = [&](auto&& vertices, int m) {
      Complex sum = 0.0;
      for (int k = 0; k < m; ++k) sum += d[sz(vertices(k))];
      return base[sz(component[sz(vertices(0))])] * std::exp(sum / static_cast<double>(m));
    };
    // arap's global step reads its maps as complex numbers (R), the others' as 2×2 matrices (L).
    const bool as_complex_maps = main.kind == SystemKind::arap;
    if (as_complex_maps)
      R.resize(rest.faces.size());
    else
      L.resize(rest.faces.size());
    detail::parallel_ranges(rest.faces.size(), [&](std::size_t lo, std::size_t hi) {
      for (std::size_t t = lo; t < hi; ++t) {
        const Face& f = rest.faces[t];
        const Complex a = map_of([&](int k) { return f[k]; }, f.size());
        if (as_complex_maps)
          R[t] = a;
        else
          L[t] << a.real(), -a.imag(), a.imag(), a.real();
      }
    });
    if (main.kind == SystemKind::paper_local_global) {
      S.resize(siiv.size());
      detail::parallel_ranges(siiv.size(), [&](std::size_t lo, std::size_t hi) {
        for (std::size_t i = lo; i < hi; ++i) {
          const detail::SiivCorner& q = siiv.corner(i);
          const Index vab[3] = {q.v, q.a, q.b};
          S[i] = map_of([&](int k) { return vab[k]; }, 3);
        }
      });
    }
  }

  /// Elements not valid at z: the rule of quality/planar.hpp's is_valid_element (a non-positive
  /// signed area; for quads any corner that is not strictly convex), on the complex positions.
  Index count_invalid(std::span<const Complex> z) const {
    auto cross = [](Complex a, Complex b) { return a.real() * b.imag() - a.imag() * b.real(); };
    const double bad = detail::parallel_chunk_sum(rest.faces.size(), [&](std::size_t t) {
      const Face& f = rest.faces[t];
      const int m = f.size();
      if (m == 3) return cross(z[sz(f[1])] - z[sz(f[0])], z[sz(f[2])] - z[sz(f[0])]) > 0.0 ? 0.0 : 1.0;
      for (int k = 0; k < m; ++k) {
        const Complex v = z[sz(f[k])];
        if (!(cross(z[sz(f.next(k))] - v, z[sz(f.prev(k))] - v) > 0.0)) return 1.0;
      }
      return 0.0;
    });
    return static_cast<Index>(bad);
  }

  bool every_component_has(Index k) const {
    std::vector<Index> count(sz(n_components), 0);
    for (Index v : handles) ++count[sz(component[sz(v)])];
    return std::all_of(count.begin(), count.end(), [k](Index c) { return c >= k; });
  }

  /// Local/global block descent with Anderson acceleration and a monotone safeguard
  /// (Peng et al. 2018): an accelerated iterate is kept only if it lowers the energy. The least-squares
  /// problem of the mixing weights is solved through its small Gram matrix, updated one column per
  /// iteration, so an iteration costs O(depth·n) beyond the local and global steps.
  void iterate(CVec& u, CVec& rhs, std::span<const Complex> tc,
               std::span<const Vec2> targets, DeformResult& res) {
    const std::size_t n = u.size();
    const auto N = 2 * static_cast<Eigen::Index>(n);
    double E = local_step(u, targets);
    res.energy_history.push_back(E);
    const int depth = opt.anderson ? opt.anderson_depth : 0;
    CVec g(n), cand(n), f_prev, g_prev;
    // The difference columns live on huge pages too: first touches of fresh 4 KiB pages were
    // a fifth of a short run's iteration time at 100k vertices.
    detail::HugeVector<double> dF_store, dG_store;
    Eigen::Map<Eigen::MatrixXd> dF(nullptr, 0, 0), dG(nullptr, 0, 0);
    Eigen::MatrixXd gram;
    if (depth > 0) {
      f_prev.resize(n);
      g_prev.resize(n);
      dF_store.resize(static_cast<std::size_t>(N * depth));
      dG_store.resize(static_cast<std::size_t>(N * depth));
      new (&dF) Eigen::Map<Eigen::MatrixXd>(dF_store.data(), N, depth);  // Eigen's way to re-seat a Map
      new (&dG) Eigen::Map<Eigen::MatrixXd>(dG_store.data(), N, depth);
      gram.setZero(depth, depth);
    }
    bool have_prev = false;
    int cols = 0, next_col = 0;
    int plateau_at = 0;  // first iteration at which the energy rule held with elements inverted
    res.stop_reason = StopReason::max_iterations;
    for (int it = 1; it <= opt.max_iterations; ++it) {
      global_rhs(rhs);
      solve_system(main, rhs, tc, g);
      double E_new = 0.0;
      bool accepted = false;
      if (depth > 0) {
        // Two fused passes over the n-vectors (threaded, summed in a fixed order): the residual
        // F = g − u, the new difference columns, the Gram column and dFᵀF, chunk by chunk while
        // the chunk is in cache; then the mixed iterate.
        const int col = next_col;
        const bool add = have_prev;
        double* dfc = dF.col(col).data();
        double* dgc = dG.col(col).data();
        const double* gp = reinterpret_cast<const double*>(g.data());
        const double* up = reinterpret_cast<const double*>(u.data());
        double* fp = reinterpret_cast<double*>(f_prev.data());
        double* gq = reinterpret_cast<double*>(g_prev.data());
        if (add) {
          cols = std::min(cols + 1, depth);
          next_col = (next_col + 1) % depth;
        }
        have_prev = true;
        // sums[k] = dF_k · dF_col (the Gram column), sums[cols + k] = dF_k · F
        const auto kc = static_cast<std::size_t>(cols);
        const std::vector<double> sums = detail::parallel_chunk_sums(
            static_cast<std::size_t>(N), 2 * kc, [&](std::size_t lo, std::size_t hi, double* acc) {
              for (std::size_t i = lo; i < hi; ++i) {
                const double F = gp[i] - up[i];
                if (add) {
                  dfc[i] = F - fp[i];
                  dgc[i] = gp[i] - gq[i];
                }
                fp[i] = F;
                gq[i] = gp[i];
              }
              for (std::size_t k = 0; k < kc; ++k) {
                const double* dk = dF.col(static_cast<Eigen::Index>(k)).data();
                double a = 0.0, b = 0.0;
                for (std::size_t i = lo; i < hi; ++i) {
                  a += dk[i] * dfc[i];
                  b += dk[i] * fp[i];
                }
                acc[k] += a;
                acc[kc + k] += b;
              }
            });
        if (cols > 0) {
          for (std::size_t k = 0; k < kc; ++k) {
            gram(static_cast<Eigen::Index>(k), col) = gram(col, static_cast<Eigen::Index>(k)) = sums[k];
          }
          Eigen::VectorXd dFtF(cols);
          for (std::size_t k = 0; k < kc; ++k) dFtF[static_cast<Eigen::Index>(k)] = sums[kc + k];
          Eigen::MatrixXd Gm = gram.topLeftCorner(cols, cols);
          Gm.diagonal().array() += 1e-12 * Gm.diagonal().maxCoeff() + 1e-300;
          const Eigen::VectorXd gamma = Gm.ldlt().solve(dFtF);
          if (gamma.allFinite()) {
            double* cp = reinterpret_cast<double*>(cand.data());
            detail::parallel_ranges(static_cast<std::size_t>(N), [&](std::size_t lo, std::size_t hi) {
              for (std::size_t i = lo; i < hi; ++i) cp[i] = gp[i];
              for (std::size_t k = 0; k < kc; ++k) {
                const double* gk = dG.col(static_cast<Eigen::Index>(k)).data();
                const double c = gamma[static_cast<Eigen::Index>(k)];
                for (std::size_t i = lo; i < hi; ++i) cp[i] -= c * gk[i];
              }
            });
            E_new = local_step(cand, targets);
            accepted = std::isfinite(E_new) && E_new <= E;
          }
          if (!accepted) cols = next_col = 0;  // the history misled: restart it
        }
      }
      if (!accepted) {
        cand = g;
        E_new = local_step(cand, targets);
      }
      const double move = std::sqrt(detail::parallel_chunk_max(n, [&](std::size_t i) { return norm2(cand[i] - u[i]); }));
      std::swap(u, cand);
      const double E_old = E;
      E = E_new;
      res.energy_history.push_back(E);
      res.iterations = it;
      if (opt.on_iteration && !opt.on_iteration(IterationInfo{it, E, move})) {
        res.stop_reason = StopReason::interrupted;
        break;
      }
      if (move < opt.move_tolerance * diag) {
        res.stop_reason = StopReason::small_move;
        res.converged = true;
        break;
      }
      if (E_old - E <= opt.energy_tolerance * E_old) {
        // A plateau is not the end while elements are inverted: on the 1M bar bend the energy
        // paused for ten iterations with 4 triangles folded, then fell on to the fold-free
        // minimum. The extension is bounded: at most as many iterations again as had run when
        // the rule first held.
        const bool valid = count_invalid(u) == 0;
        if (valid || (plateau_at > 0 && it >= 2 * plateau_at)) {
          res.stop_reason = StopReason::small_decrease;
          res.converged = true;
          break;
        }
        if (plateau_at == 0) plateau_at = it;
      }
    }
    res.energy = E;
  }

  DeformResult finish(DeformResult res, std::span<const Vec2> targets, Clock::time_point t0, Clock::time_point t1) {
    Index bad = 0, first_bad = -1;
    for (std::size_t v = 0; v < res.positions.size(); ++v)
      if (!res.positions[v].allFinite() && bad++ == 0) first_bad = static_cast<Index>(v);
    if (bad > 0)
      throw NoValidResultError(fmt::format("the solve produced non-finite positions at {} vertices (first: vertex {}, "
                                           "component {}): the system is ill-conditioned",
                                           bad, first_bad, component[sz(first_bad)]));
    res.inverted_elements = inverted_elements(rest, res.positions);
    res.inverted_count = static_cast<Index>(res.inverted_elements.size());
    const AreaRatioRange ar = area_ratio_range(rest, res.positions);
    res.area_ratio_min = ar.min;
    res.area_ratio_max = ar.max;
    res.max_handle_error = 0.0;
    for (std::size_t h = 0; h < handles.size(); ++h)
      res.max_handle_error = std::max(res.max_handle_error, (res.positions[sz(handles[h])] - targets[h]).norm());
    res.solve_seconds = seconds_since(t1);
    res.linear_solves = linear_solves;
    res.linear_solve_seconds = linear_seconds;
    res.direct_formulation = main.kind != SystemKind::paper_local_global;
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

void Deformer::set_handles(std::span<const Index> vertices) { impl_->set_handles(vertices); }
DeformResult Deformer::solve(std::span<const Vec2> targets) { return solve_moved(*impl_, targets, {}); }
DeformResult Deformer::solve(std::span<const Vec2> targets, std::span<const Vec2> initial) {
  if (initial.empty()) throw InvalidInputError("the initial guess is empty");
  return solve_moved(*impl_, targets, initial);
}
const PolyMesh2& Deformer::rest() const noexcept { return impl_->given ? *impl_->given : impl_->rest; }
const DeformOptions& Deformer::options() const noexcept { return impl_->opt; }
std::span<const Index> Deformer::handle_vertices() const noexcept { return impl_->handles; }
int Deformer::factorizations() const noexcept { return impl_->n_factorizations; }

void Deformer::set_options(const DeformOptions& o) {
  check_options(o);
  Impl& s = *impl_;
  const bool system_changes = o.method != s.opt.method || o.omega != s.opt.omega ||
                              o.elastic_weights != s.opt.elastic_weights || o.constraints != s.opt.constraints ||
                              o.formulation != s.opt.formulation || o.quad_diagonals != s.opt.quad_diagonals ||
                              o.soft_weight != s.opt.soft_weight || o.reference != s.opt.reference ||
                              o.local_global_min_vertices != s.opt.local_global_min_vertices;
  const bool terms_change = o.quad_diagonals != s.opt.quad_diagonals || o.elastic_weights != s.opt.elastic_weights ||
                            o.reference != s.opt.reference || o.elastic_model != s.opt.elastic_model ||
                            o.method != s.opt.method;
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
