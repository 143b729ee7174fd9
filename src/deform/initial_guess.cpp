#include "initial_guess.hpp"

#include <algorithm>
#include <cmath>
#include <rigidsweep/error.hpp>

#include "complex_math.hpp"
#include "parallel.hpp"
#include "util/disjoint_sets.hpp"
#include "util/index.hpp"

namespace rigidsweep::detail {
namespace {

using util::sz;
using CVec = HugeVector<Complex>;

/// Per component: the similarity taking the handles of shape s closest to their targets.
std::vector<Affine2> component_similarities(const StartInputs& in, std::span<const Complex> s,
                                            std::span<const Vec2> targets) {
  std::vector<std::vector<Vec2>> from(sz(in.n_components)), to(sz(in.n_components));
  for (std::size_t h = 0; h < in.handles.size(); ++h) {
    const Index c = in.component[sz(in.handles[h])];
    from[sz(c)].push_back(to_v(s[sz(in.handles[h])]));
    to[sz(c)].push_back(targets[h]);
  }
  std::vector<Affine2> maps(sz(in.n_components));
  for (Index c = 0; c < in.n_components; ++c)
    if (!from[sz(c)].empty()) maps[sz(c)] = fit_similarity(from[sz(c)], to[sz(c)]);
  return maps;
}

/// InitialGuess::rest: the reference shape if one is used, else, per component, the rest shape
/// moved by the similarity fitted to its handles.
CVec similarity_start(const StartInputs& in, std::span<const Vec2> targets) {
  if (in.opt.reference != Reference::none) return CVec(in.s_ref.begin(), in.s_ref.end());
  const std::vector<Affine2> maps = component_similarities(in, in.s_rest, targets);
  CVec z(in.s_rest.size());
  for (std::size_t v = 0; v < in.s_rest.size(); ++v)
    z[v] = to_c(maps[sz(in.component[v])](to_v(in.s_rest[v])));
  return z;
}

/// InitialGuess::guided (after Zayer et al. 2005, "harmonic guidance"): the handles are split
/// into groups joined by element edges, a similarity is fitted to each group of two or more,
/// and its complex logarithm relative to the component's similarity is extended over the mesh
/// by one solve of the main system (the handles' values as Dirichlet data; for arap that is the
/// harmonic extension). Element t gets the similarity of the mean logarithm over its vertices,
/// a SIIV corner that of its three vertices. A rigid motion of all handles gives every group the
/// component's rotation, so the start is then that motion.
void guided_maps(const StartInputs& in, std::span<const Vec2> targets, std::span<Complex> work,
                 StartSystems& sys) {
  const std::size_t nh = in.handles.size();
  util::DisjointSets groups(nh);
  for (const Face& f : in.rest.faces)
    for (int k = 0; k < f.size(); ++k) {
      const Index a = in.handle_slot[sz(f[k])], b = in.handle_slot[sz(f.next(k))];
      if (a >= 0 && b >= 0) groups.unite(sz(a), sz(b));
    }
  auto find = [&groups](std::size_t h) { return groups.find(h); };
  std::vector<Complex> s_mean(nh, 0.0), p_mean(nh, 0.0), cross(nh, 0.0);
  std::vector<double> count(nh, 0.0), spread(nh, 0.0);
  for (std::size_t h = 0; h < nh; ++h) {
    const std::size_t g = find(h);
    s_mean[g] += in.s_ref[sz(in.handles[h])];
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
    const Complex a = in.s_ref[sz(in.handles[h])] - s_mean[g];
    cross[g] += std::conj(a) * (to_c(targets[h]) - p_mean[g]);
    spread[g] += norm2(a);
  }
  const std::vector<Affine2> comp = component_similarities(in, in.s_ref, targets);
  std::vector<Complex> base(comp.size());
  for (std::size_t c = 0; c < comp.size(); ++c) base[c] = {comp[c].A(0, 0), comp[c].A(1, 0)};
  std::vector<Complex> delta(nh, 0.0);  // log of the group's similarity over the component's
  for (std::size_t h = 0; h < nh; ++h) {
    const std::size_t g = find(h);
    const Complex bc = base[sz(in.component[sz(in.handles[h])])];
    // A group of coincident points (or a single one) fixes no rotation: it follows its component.
    if (count[g] < 2.0 || !(spread[g] > 1e-24 * in.diag * in.diag * count[g]) || bc == 0.0) continue;
    const Complex ag = cross[g] / spread[g];
    if (ag == 0.0) continue;
    delta[h] = std::log(ag / bc);
  }
  CVec d(in.s_ref.size());
  std::fill(work.begin(), work.end(), Complex(0.0));
  sys.main(work, delta, d);
  // The similarity of a set of vertices: the component's times exp(mean of d).
  auto map_of = [&](auto&& vertices, int m) {
    Complex sum = 0.0;
    for (int k = 0; k < m; ++k) sum += d[sz(vertices(k))];
    return base[sz(in.component[sz(vertices(0))])] * std::exp(sum / static_cast<double>(m));
  };
  SimilarityField field;
  field.element = [&](std::size_t t) {
    const Face& f = in.rest.faces[t];
    return map_of([&](int k) { return f[k]; }, f.size());
  };
  field.corner = [&](std::size_t i) {
    const SiivCorner& q = sys.terms.siiv.corner(i);
    const Index vab[3] = {q.v, q.a, q.b};
    return map_of([&](int k) { return vab[k]; }, 3);
  };
  sys.energy.set_similarities(field);
}

}  // namespace

bool every_component_has(const StartInputs& in, Index k) {
  std::vector<Index> count(sz(in.n_components), 0);
  for (Index v : in.handles) ++count[sz(in.component[sz(v)])];
  return std::all_of(count.begin(), count.end(), [k](Index c) { return c >= k; });
}

InitialGuess resolve_initial_guess(const StartInputs& in, InitialGuess guess, bool have_previous) {
  if (guess == InitialGuess::previous && !have_previous) guess = InitialGuess::automatic;
  if (guess == InitialGuess::automatic) {
    if (in.opt.method == Method::arap)
      guess = InitialGuess::guided;
    else if (in.opt.reference != Reference::none)
      guess = InitialGuess::rest;
    else if (in.opt.method == Method::paper && every_component_has(in, 2))
      guess = InitialGuess::siiv;
    else
      guess = InitialGuess::rest;
  }
  if (guess == InitialGuess::siiv && !every_component_has(in, 2))
    throw HandleError("the SIIV initial guess needs at least two handles in every component");
  return guess;
}

HugeVector<Complex> initial_guess(const StartInputs& in, InitialGuess guess, bool iterative,
                                  std::span<const Vec2> targets, std::span<const Complex> tc,
                                  std::span<const Vec2> previous, StartSystems& sys) {
  const std::size_t n = in.s_rest.size();
  CVec z(n), rhs(n);
  if (guess == InitialGuess::previous) {
    for (std::size_t v = 0; v < n; ++v) z[v] = to_c(previous[v]);
    return z;
  }
  const bool solved = iterative && (guess == InitialGuess::siiv || guess == InitialGuess::guided ||
                                    guess == InitialGuess::harmonic);
  if (!solved) return similarity_start(in, targets);
  if (guess == InitialGuess::siiv) {
    sys.siiv(rhs, tc, z);
  } else if (guess == InitialGuess::guided) {
    // The global step of the method's own system with every element's map (and, in the
    // local/global form, every corner's similarity) taken from the field of similarities the
    // handle groups give: two solves with the factor it already has.
    guided_maps(in, targets, rhs, sys);
    sys.energy.rhs(rhs);
    sys.main(rhs, tc, z);
  } else {
    // InitialGuess::harmonic: the similarity fitted to the handles, plus the harmonic extension
    // (cotangent Laplacian) of what the handles still lack: the global step with every
    // element's map set to that similarity. A start that bends with the handles and is exact
    // for a rigid motion of them.
    const std::vector<Affine2> maps = component_similarities(in, in.s_ref, targets);
    HugeVector<Eigen::Matrix2d> L(in.rest.faces.size());
    for (std::size_t t = 0; t < in.rest.faces.size(); ++t)
      L[t] = maps[sz(in.component[sz(in.rest.faces[t][0])])].A;
    sys.terms.elastic.add_rhs(L, rhs, 1.0);
    sys.arap(rhs, tc, z);
  }
  if (guess == InitialGuess::siiv) return z;
  // Either start can fold elements: the harmonic one near the corners where fixed and free
  // boundary meet, which the iterations unfold slowly; the similarity start next to the
  // handles it does not reach. The start that folds fewer is kept.
  const Index folded = count_invalid(in.rest, z);
  if (folded > 0) {
    CVec alt = similarity_start(in, targets);
    if (in.opt.constraints == ConstraintMode::hard)
      for (std::size_t h = 0; h < in.handles.size(); ++h) alt[sz(in.handles[h])] = tc[h];
    if (count_invalid(in.rest, alt) < folded) z = std::move(alt);
  }
  return z;
}

Index count_invalid(const PolyMesh2& mesh, std::span<const Complex> z) {
  auto cross = [](Complex a, Complex b) { return a.real() * b.imag() - a.imag() * b.real(); };
  const double bad = parallel_chunk_sum(mesh.faces.size(), [&](std::size_t t) {
    const Face& f = mesh.faces[t];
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

}  // namespace rigidsweep::detail
