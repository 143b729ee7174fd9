// Boundary obstructions (docs/UNTANGLE.md): necessary conditions on the fixed vertices for a
// valid mesh to exist, each with a message that names the element and the fix.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <rigidsweep/deform/untangle.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <utility>

#include "untangle_stages.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace untangling {
namespace {

using util::sz;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// Interior angle (degrees, in [0, 360)) of the corner p between its next n and previous q.
double corner_angle_deg(const Vec2& p, const Vec2& n, const Vec2& q) {
  double a = std::atan2(cross2(n - p, q - p), (n - p).dot(q - p)) * 180.0 / std::numbers::pi;
  return a < 0.0 ? a + 360.0 : a;
}

std::string face_vertices(const Face& f) {
  return f.size() == 3 ? fmt::format("{} {} {}", f[0], f[1], f[2])
                       : fmt::format("{} {} {} {}", f[0], f[1], f[2], f[3]);
}

bool segments_intersect(const Vec2& p1, const Vec2& p2, const Vec2& q1, const Vec2& q2) {
  // Segments whose bounding boxes are apart do not meet. Checked first: on nearly collinear
  // segments (a straight side of an outline) the orientations below are round-off with any sign.
  if (std::max(p1.x(), p2.x()) < std::min(q1.x(), q2.x()) ||
      std::max(q1.x(), q2.x()) < std::min(p1.x(), p2.x()) ||
      std::max(p1.y(), p2.y()) < std::min(q1.y(), q2.y()) ||
      std::max(q1.y(), q2.y()) < std::min(p1.y(), p2.y()))
    return false;
  const double o1 = orient(p1, p2, q1), o2 = orient(p1, p2, q2);
  const double o3 = orient(q1, q2, p1), o4 = orient(q1, q2, p2);
  if (o1 == 0.0 && o2 == 0.0) {  // collinear: overlap of the projections
    const Vec2 d = p2 - p1;
    double a = (q1 - p1).dot(d), b = (q2 - p1).dot(d);
    if (a > b) std::swap(a, b);
    return b >= 0.0 && a <= d.squaredNorm();
  }
  return ((o1 <= 0.0 && o2 >= 0.0) || (o1 >= 0.0 && o2 <= 0.0)) &&
         ((o3 <= 0.0 && o4 >= 0.0) || (o3 >= 0.0 && o4 <= 0.0));
}

/// A boundary edge a -> b (mesh on the left) and the face it belongs to.
struct BoundaryEdge {
  Index a, b, face;
};

/// The boundary edges of the topology's loops, in the order of their faces (and of the edge in its
/// face), so that the messages list crossings in face order.
std::vector<BoundaryEdge> boundary_edges(const PolyMesh2& mesh, const MeshTopology& topo) {
  struct Keyed {
    BoundaryEdge e;
    int corner;
  };
  std::vector<Keyed> edges;
  for (const std::vector<Index>& loop : topo.boundary_loops)
    for (std::size_t i = 0; i < loop.size(); ++i) {
      const Index a = loop[i], b = loop[(i + 1) % loop.size()];
      const Index fi = topo.vertex_faces[sz(a)].front();  // a boundary fan starts at a -> b
      const Face& f = mesh.faces[sz(fi)];
      int k = 0;
      while (f[k] != a) ++k;
      edges.push_back({{a, b, fi}, k});
    }
  std::sort(edges.begin(), edges.end(), [](const Keyed& l, const Keyed& r) {
    return l.e.face != r.e.face ? l.e.face < r.e.face : l.corner < r.corner;
  });
  std::vector<BoundaryEdge> out(edges.size());
  std::transform(edges.begin(), edges.end(), out.begin(), [](const Keyed& k) { return k.e; });
  return out;
}

/// 1. A corner (triangle) whose three vertices are fixed and which is not strictly convex.
void find_fixed_invalid_elements(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x,
                                 const std::vector<char>& fixed, std::vector<BoundaryObstruction>& out) {
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if (!fixed[sz(t.p)] || !fixed[sz(t.n)] || !fixed[sz(t.q)] || triple_valid(t, x)) continue;
      BoundaryObstruction o{ObstructionKind::fixed_element_invalid, fi, t.p, {}};
      if (f.size() == 3) {
        const double a = signed_area(f, x);
        o.message = fmt::format(
            "triangle {} (vertices {}) has all its vertices fixed and is {} (signed area {:.3g}): no valid "
            "mesh "
            "exists with these node positions; redistribute the boundary nodes (or free some of them)",
            fi, face_vertices(f), a < 0.0 ? "inverted" : "degenerate", a);
      } else {
        const double ang = corner_angle_deg(x[sz(t.p)], x[sz(t.n)], x[sz(t.q)]);
        const auto valence = static_cast<Index>(topo.vertex_faces[sz(t.p)].size());
        const std::string angle = ang > 1e-9
                                      ? fmt::format("has an interior angle of {:.1f} degrees (>= 180)", ang)
                                      : std::string("is degenerate (its two edges overlap)");
        o.message = fmt::format(
            "quad {} (vertices {}) cannot be made strictly convex: its corner at fixed vertex {} between "
            "fixed "
            "vertices {} and {} {}{}; redistribute the boundary nodes so that this element does not span a "
            "reflex corner, or put a node with at least 2 incident elements at that corner",
            fi, face_vertices(f), t.p, t.n, t.q, angle,
            valence == 1 ? fmt::format(" and vertex {} belongs to this quad only", t.p) : std::string());
      }
      out.push_back(std::move(o));
      break;
    }
  }
}

/// 2. A free vertex whose star is all fixed and has an empty kernel.
void find_empty_kernels(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x,
                        const std::vector<char>& fixed, std::vector<BoundaryObstruction>& out) {
  for (Index v = 0; v < mesh.n_vertices(); ++v) {
    const std::vector<Index>& star = topo.vertex_faces[sz(v)];
    if (fixed[sz(v)] || star.empty()) continue;
    bool all_fixed = true;
    for (Index fi : star) {
      const Face& f = mesh.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k)
        if (f[k] != v && !fixed[sz(f[k])]) all_fixed = false;
    }
    if (!all_fixed || polygon_centroid(star_kernel(mesh, topo, x, v))) continue;
    const Index first = *std::min_element(star.begin(), star.end());
    out.push_back(
        {ObstructionKind::empty_kernel, first, v,
         fmt::format("vertex {} is free, but every other vertex of its {} elements (first: face {}) is fixed "
                     "and no position of vertex {} makes all of them valid (the kernel of its star is "
                     "empty); redistribute the fixed nodes around it or free some of them",
                     v, star.size(), first, v)});
  }
}

/// Pairs (i < j) of edges that share no vertex and intersect, found through a uniform grid of
/// about two mean edge lengths (the edges are the fixed part of the boundary only, so no
/// mesh-wide structure serves).
std::vector<std::pair<int, int>> crossing_pairs(const std::vector<BoundaryEdge>& be,
                                                std::span<const Vec2> x) {
  Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
  double mean_len = 0.0;
  for (const BoundaryEdge& e : be) {
    lo = lo.cwiseMin(x[sz(e.a)]).cwiseMin(x[sz(e.b)]);
    hi = hi.cwiseMax(x[sz(e.a)]).cwiseMax(x[sz(e.b)]);
    mean_len += (x[sz(e.b)] - x[sz(e.a)]).norm();
  }
  mean_len /= static_cast<double>(be.size());
  const Vec2 ext = hi - lo;
  const double h = std::max({2.0 * mean_len, ext.maxCoeff() / 2048.0, 1e-300});
  const auto nx = static_cast<std::int64_t>(ext.x() / h) + 1, ny = static_cast<std::int64_t>(ext.y() / h) + 1;
  auto cell = [&](double c, double origin, std::int64_t count) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>((c - origin) / h), 0, count - 1);
  };
  std::vector<std::pair<std::int64_t, int>> cells;
  for (std::size_t i = 0; i < be.size(); ++i) {
    const Vec2 a = x[sz(be[i].a)], b = x[sz(be[i].b)];
    const auto x0 = cell(std::min(a.x(), b.x()), lo.x(), nx), x1 = cell(std::max(a.x(), b.x()), lo.x(), nx);
    const auto y0 = cell(std::min(a.y(), b.y()), lo.y(), ny), y1 = cell(std::max(a.y(), b.y()), lo.y(), ny);
    for (auto cx = x0; cx <= x1; ++cx)
      for (auto cy = y0; cy <= y1; ++cy) cells.emplace_back(cy * nx + cx, static_cast<int>(i));
  }
  std::sort(cells.begin(), cells.end());
  std::vector<std::pair<int, int>> hits;
  for (std::size_t s = 0; s < cells.size();) {
    std::size_t e = s;
    while (e < cells.size() && cells[e].first == cells[s].first) ++e;
    for (std::size_t i = s; i < e; ++i)
      for (std::size_t j = i + 1; j < e; ++j) {
        const BoundaryEdge &A = be[sz(cells[i].second)], &B = be[sz(cells[j].second)];
        if (A.a == B.a || A.a == B.b || A.b == B.a || A.b == B.b) continue;
        if (segments_intersect(x[sz(A.a)], x[sz(A.b)], x[sz(B.a)], x[sz(B.b)]))
          hits.emplace_back(std::min(cells[i].second, cells[j].second),
                            std::max(cells[i].second, cells[j].second));
      }
    s = e;
  }
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  return hits;
}

/// 3. Fixed boundary edges that cross (no injective map can exist); at most 20 are reported.
void find_boundary_crossings(const std::vector<BoundaryEdge>& boundary, std::span<const Vec2> x,
                             const std::vector<char>& fixed, std::vector<BoundaryObstruction>& out) {
  std::vector<BoundaryEdge> be;
  for (const BoundaryEdge& e : boundary)
    if (fixed[sz(e.a)] && fixed[sz(e.b)]) be.push_back(e);
  if (be.size() < 2) return;
  const std::vector<std::pair<int, int>> hits = crossing_pairs(be, x);
  for (std::size_t h = 0; h < hits.size() && h < 20; ++h) {
    const BoundaryEdge &A = be[sz(hits[h].first)], &B = be[sz(hits[h].second)];
    out.push_back(
        {ObstructionKind::boundary_crossing, A.face, A.a,
         fmt::format("boundary edge {}-{} (face {}) and boundary edge {}-{} (face {}) cross: the fixed "
                     "boundary nodes make the outline self-intersecting, so no valid injective mesh "
                     "exists; fix the target outline or the node distribution along it",
                     A.a, A.b, A.face, B.a, B.b, B.face)});
  }
}

/// 4. A component whose boundary is entirely fixed must enclose positive area.
void find_nonpositive_components(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x,
                                 const std::vector<char>& fixed, std::vector<BoundaryObstruction>& out) {
  const auto nc = sz(topo.n_components);
  std::vector<char> free_boundary(nc, 0);
  for (std::size_t l = 0; l < topo.boundary_loops.size(); ++l)
    for (Index v : topo.boundary_loops[l])
      if (!fixed[sz(v)]) free_boundary[sz(topo.loop_component[l])] = 1;
  std::vector<double> area(nc, 0.0);
  std::vector<Index> first_face(nc, -1);
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const auto c = sz(topo.component_of_face[sz(fi)]);
    area[c] += signed_area(mesh.faces[sz(fi)], x);
    if (first_face[c] < 0) first_face[c] = fi;
  }
  for (std::size_t c = 0; c < nc; ++c) {
    if (first_face[c] < 0 || free_boundary[c] || area[c] > 0.0) continue;
    out.push_back(
        {ObstructionKind::nonpositive_area, first_face[c], -1,
         fmt::format("the component containing face {} has all its boundary nodes fixed, and they "
                     "enclose an area of {:.3g} (<= 0): the boundary is clockwise or folded over itself; "
                     "check the orientation of the target outline",
                     first_face[c], area[c])});
  }
}

}  // namespace

std::vector<BoundaryObstruction> find_obstructions(const PolyMesh2& mesh, const MeshTopology& topo,
                                                   std::span<const Vec2> x, const std::vector<char>& fixed) {
  std::vector<BoundaryObstruction> out;
  find_fixed_invalid_elements(mesh, topo, x, fixed, out);
  find_empty_kernels(mesh, topo, x, fixed, out);
  find_boundary_crossings(boundary_edges(mesh, topo), x, fixed, out);
  find_nonpositive_components(mesh, topo, x, fixed, out);
  return out;
}

std::string summarise_obstructions(const std::vector<BoundaryObstruction>& obs) {
  if (obs.size() == 1) return obs.front().message;
  return fmt::format("{} (and {} more problem{})", obs.front().message, obs.size() - 1,
                     obs.size() > 2 ? "s" : "");
}

}  // namespace untangling

std::vector<BoundaryObstruction> find_boundary_obstructions(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                            std::span<const Index> fixed) {
  const std::vector<char> mask = untangling::check_and_mask(mesh, x, fixed);
  return untangling::find_obstructions(mesh, build_topology(mesh), x, mask);
}

std::optional<std::string> boundary_forces_inversion(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                     std::span<const Index> fixed) {
  const auto obs = find_boundary_obstructions(mesh, x, fixed);
  if (obs.empty()) return std::nullopt;
  return untangling::summarise_obstructions(obs);
}

}  // namespace rigidsweep
