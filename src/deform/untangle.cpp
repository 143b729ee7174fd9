// The untangler's driver (docs/UNTANGLE.md): input checks, the boundary obstructions, the local
// pass, then the global pass on regions that grow until the mesh is valid. The stages live in
// untangle_obstructions.cpp, untangle_local.cpp, untangle_energy.cpp and untangle_newton.cpp.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <utility>

#include "untangle_stages.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace untangling {
using util::sz;

bool face_valid(const Face& f, std::span<const Vec2> x) {
  for (int k = 0; k < n_triples(f); ++k)
    if (!triple_valid(triple(f, k), x)) return false;
  return true;
}

std::vector<Index> invalid_faces(const PolyMesh2& mesh, std::span<const Vec2> x) {
  std::vector<Index> bad;
  for (Index f = 0; f < mesh.n_faces(); ++f)
    if (!face_valid(mesh.faces[sz(f)], x)) bad.push_back(f);
  return bad;
}

std::vector<char> check_and_mask(const PolyMesh2& mesh, std::span<const Vec2> x,
                                 std::span<const Index> fixed) {
  const Index n = mesh.n_vertices();
  if (static_cast<Index>(x.size()) != n)
    throw InvalidInputError(
        fmt::format("untangle: {} positions given for a mesh of {} vertices", x.size(), n));
  for (Index i = 0; i < mesh.n_faces(); ++i) {
    const Face& f = mesh.faces[sz(i)];
    for (int k = 0; k < f.size(); ++k)
      if (f[k] < 0 || f[k] >= n)
        throw InvalidMeshError(
            fmt::format("face {} refers to vertex {}, but the mesh has {} vertices", i, f[k], n), i, f[k]);
  }
  for (Index v = 0; v < n; ++v)
    if (!x[sz(v)].allFinite())
      throw InvalidInputError(fmt::format("untangle: vertex {} has a non-finite position", v));
  std::vector<char> mask(sz(n), 0);
  for (Index v : fixed) {
    if (v < 0 || v >= n)
      throw InvalidInputError(
          fmt::format("untangle: fixed vertex {} out of range (mesh has {} vertices)", v, n));
    mask[sz(v)] = 1;
  }
  return mask;
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double min_quality(const PolyMesh2& mesh, std::span<const Vec2> x) {
  double q = kInf;
  for (const Face& f : mesh.faces) q = std::min(q, planar_scaled_jacobian(f, x));
  return mesh.faces.empty() ? 0.0 : q;
}

/// Free vertices within `rings` face-rings of the seeds (all free vertices when rings <= 0).
Region make_region(const PolyMesh2& mesh, const MeshTopology& topo, const std::vector<char>& fixed,
                   const std::vector<Index>& seeds, int rings, bool& whole) {
  const Index n = mesh.n_vertices();
  std::vector<char> in(sz(n), 0);
  if (rings <= 0) {
    std::fill(in.begin(), in.end(), 1);
  } else {
    std::vector<Index> front = seeds;
    for (Index v : seeds) in[sz(v)] = 1;
    for (int r = 0; r < rings && !front.empty(); ++r) {
      std::vector<Index> nxt;
      for (Index v : front)
        for (Index fi : topo.vertex_faces[sz(v)]) {
          const Face& f = mesh.faces[sz(fi)];
          for (int k = 0; k < f.size(); ++k)
            if (!in[sz(f[k])]) {
              in[sz(f[k])] = 1;
              nxt.push_back(f[k]);
            }
        }
      front.swap(nxt);
    }
  }
  Region R;
  R.dof.assign(sz(n), -1);
  whole = true;
  for (Index v = 0; v < n; ++v) {
    if (fixed[sz(v)] || topo.vertex_faces[sz(v)].empty()) continue;
    if (!in[sz(v)]) {
      whole = false;
      continue;
    }
    R.dof[sz(v)] = static_cast<Index>(R.verts.size());
    R.verts.push_back(v);
  }
  return R;
}

std::vector<Index> seeds_of(const PolyMesh2& mesh, std::span<const Vec2> x, const std::vector<char>& moved) {
  std::vector<Index> s;
  for (Index fi : invalid_faces(mesh, x)) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) s.push_back(f[k]);
  }
  for (std::size_t v = 0; v < moved.size(); ++v)
    if (moved[v]) s.push_back(static_cast<Index>(v));
  std::sort(s.begin(), s.end());
  s.erase(std::unique(s.begin(), s.end()), s.end());
  return s;
}

}  // namespace
}  // namespace untangling

std::string_view to_string(UntangleStatus s) {
  switch (s) {
    case UntangleStatus::already_valid:
      return "already-valid";
    case UntangleStatus::untangled:
      return "untangled";
    case UntangleStatus::boundary_obstruction:
      return "boundary-obstruction";
    case UntangleStatus::not_converged:
      return "not-converged";
    case UntangleStatus::interrupted:
      return "interrupted";
    case UntangleStatus::time_limit:
      return "time-limit";
  }
  return "?";
}

std::string_view to_string(UntangleReference r) {
  switch (r) {
    case UntangleReference::rest_scaled:
      return "rest-scaled";
    case UntangleReference::rest:
      return "rest";
    case UntangleReference::ideal:
      return "ideal";
  }
  return "?";
}

std::string_view to_string(ObstructionKind k) {
  switch (k) {
    case ObstructionKind::fixed_element_invalid:
      return "fixed-element-invalid";
    case ObstructionKind::empty_kernel:
      return "empty-kernel";
    case ObstructionKind::boundary_crossing:
      return "boundary-crossing";
    case ObstructionKind::nonpositive_area:
      return "nonpositive-area";
  }
  return "?";
}

std::string_view to_string(UntangleLinearSolver s) {
  switch (s) {
    case UntangleLinearSolver::automatic:
      return "auto";
    case UntangleLinearSolver::eigen:
      return "eigen";
    case UntangleLinearSolver::cholmod:
      return "cholmod";
  }
  return "?";
}

UntangleLinearSolver parse_untangle_linear_solver(std::string_view s) {
  for (UntangleLinearSolver v :
       {UntangleLinearSolver::automatic, UntangleLinearSolver::eigen, UntangleLinearSolver::cholmod})
    if (to_string(v) == s) return v;
  throw InvalidInputError(
      fmt::format("unknown untangle linear solver '{}' (expected one of: auto, eigen, cholmod)", s));
}

UntangleReference parse_untangle_reference(std::string_view s) {
  for (UntangleReference r :
       {UntangleReference::rest_scaled, UntangleReference::rest, UntangleReference::ideal})
    if (to_string(r) == s) return r;
  throw InvalidInputError(
      fmt::format("unknown untangle reference '{}' (expected one of: rest-scaled, rest, ideal)", s));
}

void check_options(const UntangleOptions& o) {
  auto bad = [](const std::string& what) { throw InvalidInputError("untangle options: " + what); };
  if (!(o.lambda >= 0.0) || !std::isfinite(o.lambda))
    bad(fmt::format("lambda must be >= 0 (got {})", o.lambda));
  if (o.max_outer < 0) bad(fmt::format("max_outer must be >= 0 (got {})", o.max_outer));
  if (o.max_inner < 1) bad(fmt::format("max_inner must be >= 1 (got {})", o.max_inner));
  if (o.local_passes < 0) bad(fmt::format("local_passes must be >= 0 (got {})", o.local_passes));
  if (!(o.outer_tolerance >= 0.0))
    bad(fmt::format("outer_tolerance must be >= 0 (got {})", o.outer_tolerance));
  if (!(o.inner_tolerance >= 0.0))
    bad(fmt::format("inner_tolerance must be >= 0 (got {})", o.inner_tolerance));
  if (!(o.epsilon_floor > 0.0) || !std::isfinite(o.epsilon_floor))
    bad(fmt::format("epsilon_floor must be > 0 (got {})", o.epsilon_floor));
  if (std::isnan(o.max_seconds)) bad("max_seconds is NaN");
  if (o.shape_rings < 0) bad(fmt::format("shape_rings must be >= 0 (got {})", o.shape_rings));
  check_options(o.shape);
}

namespace untangling {
namespace {

/// Fills the "after" half of the result.
UntangleResult& finish(UntangleResult& res, const PolyMesh2& mesh, std::span<const Vec2> x,
                       const Budget& budget, UntangleStatus status, std::string msg) {
  res.status = status;
  res.still_inverted = invalid_faces(mesh, x);
  res.inverted_after = static_cast<Index>(res.still_inverted.size());
  res.success = res.inverted_after == 0 && status != UntangleStatus::boundary_obstruction;
  res.min_quality_after = min_quality(mesh, x);
  res.seconds = util::seconds_since(budget.t0);
  res.message = std::move(msg);
  return res;
}

std::string summary(const PolyMesh2& mesh, const UntangleResult& res) {
  return fmt::format(
             "{} of {} elements were inverted; local pass: {} moves; global pass: {} region(s), {} outer "
             "and {} Newton iterations",
             res.inverted_before, mesh.n_faces(), res.local_moves, res.regions, res.iterations,
             res.newton_iterations) +
         (res.shape_ran
              ? fmt::format("; shape optimisation of {} vertices: min planar SJ {:.3f} -> {:.3f}",
                            res.shape.optimised_vertices, res.shape.min_sj_before, res.shape.min_sj_after)
              : std::string());
}

/// After the local pass made everything valid: optimise the energy around the moved vertices
/// (the iterates never leave the valid set). False if should_continue stopped it.
bool polish(const PolyMesh2& mesh, const MeshTopology& topo, std::vector<Vec2>& x,
            const std::vector<char>& fixed, const std::vector<char>& moved, const UntangleOptions& opt,
            const Budget& budget, UntangleResult& res) {
  const std::vector<Vec2> valid = x;
  bool whole = false;
  Region R = make_region(mesh, topo, fixed, seeds_of(mesh, x, moved), std::max(opt.region_rings, 3), whole);
  build_simplices(mesh, x, R, opt.reference);
  ++res.regions;
  const RegionOutcome o = solve_region(mesh, x, R, opt, budget, res, 0);
  res.energy = o.energy;
  if (!invalid_faces(mesh, x).empty()) x = valid;  // cannot happen (barrier); keep the promise anyway
  return o.stop != RegionStop::interrupted;
}

/// The global pass: regions of region_rings rings around the invalid faces (and the moved
/// vertices), doubled until the mesh is valid or the region is the whole mesh. x ends at the
/// iterate with the fewest invalid faces.
UntangleStatus global_pass(const PolyMesh2& mesh, const MeshTopology& topo, std::vector<Vec2>& x,
                           const std::vector<char>& fixed, const std::vector<char>& moved, Index best_bad,
                           const UntangleOptions& opt, const Budget& budget, UntangleResult& res) {
  std::vector<Vec2> best = x;
  int rings = opt.region_rings;
  UntangleStatus status = UntangleStatus::not_converged;
  std::size_t prev_size = 0;
  std::vector<Index> prev_verts;
  for (;;) {
    bool whole = false;
    std::vector<Index> seeds = seeds_of(mesh, x, moved);
    seeds.insert(seeds.end(), prev_verts.begin(), prev_verts.end());  // regions only grow
    Region R = make_region(mesh, topo, fixed, seeds, rings, whole);
    // Rings reach no further (the rest lies in other components): this region is all there is.
    if (res.regions > 0 && R.verts.size() <= prev_size) whole = true;
    prev_size = R.verts.size();
    prev_verts = R.verts;
    build_simplices(mesh, x, R, opt.reference);
    ++res.regions;
    const RegionOutcome o = solve_region(mesh, x, R, opt, budget, res, whole ? 0 : 5);
    res.energy = o.energy;
    const auto bad = static_cast<Index>(invalid_faces(mesh, x).size());
    if (bad < best_bad || bad == 0) {
      best_bad = bad;
      best = x;
    } else {
      x = best;  // a failed region must not leave things worse for the next, larger one
    }
    if (bad == 0) {
      status = UntangleStatus::untangled;
      break;
    }
    if (o.stop == RegionStop::interrupted) {
      status = UntangleStatus::interrupted;
      break;
    }
    if (o.stop == RegionStop::time_limit || budget.out()) {
      status = UntangleStatus::time_limit;
      break;
    }
    if (whole) break;
    rings = rings <= 0 ? 0 : 2 * rings;
  }
  x = best;
  return status;
}

/// After success: the max-min shape optimisation on the free vertices near what changed.
void finish_shape(const PolyMesh2& mesh, const MeshTopology& topo, std::vector<Vec2>& x,
                  const std::vector<Vec2>& x_in, const std::vector<Index>& was_invalid,
                  std::span<const Index> fixed_ids, const std::vector<char>& fixed,
                  const UntangleOptions& opt, UntangleResult& res) {
  const Index n = mesh.n_vertices();
  std::vector<char> in(sz(n), 0);
  std::vector<Index> front;
  auto add = [&](Index v) {
    if (!in[sz(v)]) in[sz(v)] = 1, front.push_back(v);
  };
  for (Index v = 0; v < n; ++v)
    if (x[sz(v)] != x_in[sz(v)]) add(v);
  for (Index fi : was_invalid) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) add(f[k]);
  }
  for (int r = 0; r < opt.shape_rings && !front.empty(); ++r) {
    std::vector<Index> seeds;
    seeds.swap(front);
    for (Index v : seeds)
      for (Index u : topo.one_rings[sz(v)]) add(u);
  }
  std::vector<Index> region;
  for (Index v = 0; v < n; ++v)
    if (in[sz(v)] && !fixed[sz(v)]) region.push_back(v);
  if (region.empty()) return;
  res.shape = optimize_shape(mesh, x, fixed_ids, {}, opt.shape, region);
  res.shape_ran = true;
}

}  // namespace
}  // namespace untangling

UntangleResult untangle(const PolyMesh2& mesh, std::vector<Vec2>& x, std::span<const Index> fixed_ids,
                        const UntangleOptions& opt) {
  using namespace untangling;
  check_options(opt);
  const std::vector<char> fixed = check_and_mask(mesh, x, fixed_ids);
  const Budget budget{std::chrono::steady_clock::now(), opt.max_seconds};
  UntangleResult res;
  auto done = [&](UntangleStatus status, std::string msg) {
    return finish(res, mesh, x, budget, status, std::move(msg));
  };

  const std::vector<Index> was_invalid = invalid_faces(mesh, x);
  const std::vector<Vec2> x_in = x;
  res.inverted_before = static_cast<Index>(was_invalid.size());
  res.min_quality_before = min_quality(mesh, x);
  if (res.inverted_before == 0)
    return done(UntangleStatus::already_valid, "no element is inverted; nothing to do");

  const MeshTopology topo = build_topology(mesh);
  if (opt.check_boundary) {
    res.obstructions = find_obstructions(mesh, topo, x, fixed);
    if (!res.obstructions.empty())
      return done(UntangleStatus::boundary_obstruction, summarise_obstructions(res.obstructions));
  }

  std::vector<char> moved(sz(mesh.n_vertices()), 0);
  if (opt.local_first) res.local_moves = local_pass(mesh, topo, x, fixed, opt.local_passes, moved);

  const auto bad = static_cast<Index>(invalid_faces(mesh, x).size());
  if (bad == 0) {
    if (opt.global && opt.polish && res.local_moves > 0 &&
        !polish(mesh, topo, x, fixed, moved, opt, budget, res))
      return done(UntangleStatus::interrupted, summary(mesh, res) + "; interrupted");
    if (opt.shape_optimize) finish_shape(mesh, topo, x, x_in, was_invalid, fixed_ids, fixed, opt, res);
    return done(UntangleStatus::untangled, summary(mesh, res));
  }
  if (!opt.global)
    return done(
        UntangleStatus::not_converged,
        fmt::format("{}; {} elements are still inverted (first: face {}) and the global pass is disabled",
                    summary(mesh, res), bad, invalid_faces(mesh, x).front()));

  const UntangleStatus status = global_pass(mesh, topo, x, fixed, moved, bad, opt, budget, res);
  if (status == UntangleStatus::untangled) {
    if (opt.shape_optimize) finish_shape(mesh, topo, x, x_in, was_invalid, fixed_ids, fixed, opt, res);
    return done(status, summary(mesh, res));
  }
  const std::vector<Index> left = invalid_faces(mesh, x);
  const std::string why = status == UntangleStatus::interrupted ? "interrupted"
                          : status == UntangleStatus::time_limit
                              ? fmt::format("time limit of {} s reached", opt.max_seconds)
                              : "no valid mesh found";
  return done(status,
              fmt::format("{}; {}: {} elements are still inverted (first: face {}); the fixed nodes may "
                          "admit no valid mesh: redistribute the boundary nodes near it or refine there",
                          summary(mesh, res), why, left.size(), left.empty() ? -1 : left.front()));
}

}  // namespace rigidsweep
