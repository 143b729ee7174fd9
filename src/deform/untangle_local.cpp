// The local pass of the untangler (docs/UNTANGLE.md): a free vertex of an invalid face moves to
// the centroid of the kernel of its star, where every corner that contains it is valid.
#include <algorithm>
#include <limits>
#include <rigidsweep/mesh/topology.hpp>
#include <utility>

#include "untangle_stages.hpp"
#include "util/index.hpp"

namespace rigidsweep::untangling {
namespace {

using util::sz;
constexpr double kInf = std::numeric_limits<double>::infinity();

bool star_valid_at(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x, Index v) {
  for (Index fi : topo.vertex_faces[sz(v)]) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if ((t.p == v || t.n == v || t.q == v) && !triple_valid(t, x)) return false;
    }
  }
  return true;
}

/// The free vertices of the invalid faces, sorted, without repeats.
std::vector<Index> free_vertices_of_invalid_faces(const PolyMesh2& mesh, std::span<const Vec2> x,
                                                  const std::vector<char>& fixed) {
  std::vector<Index> cand;
  for (Index fi : invalid_faces(mesh, x)) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k)
      if (!fixed[sz(f[k])]) cand.push_back(f[k]);
  }
  std::sort(cand.begin(), cand.end());
  cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
  return cand;
}

}  // namespace

std::vector<Vec2> star_kernel(const PolyMesh2& mesh, const MeshTopology& topo, std::span<const Vec2> x,
                              Index v) {
  // For the triple (v, a, b) in counter-clockwise order, v must lie strictly left of a -> b.
  std::vector<std::pair<Vec2, Vec2>> lines;
  Vec2 lo = Vec2::Constant(kInf), hi = Vec2::Constant(-kInf);
  // In face order, not fan order: the clipping below is not associative in floating point, and
  // face order keeps the kernel independent of where the fan starts.
  std::vector<Index> star = topo.vertex_faces[sz(v)];
  std::sort(star.begin(), star.end());
  for (Index fi : star) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) {
      lo = lo.cwiseMin(x[sz(f[k])]);
      hi = hi.cwiseMax(x[sz(f[k])]);
    }
    for (int k = 0; k < n_triples(f); ++k) {
      const Triple t = triple(f, k);
      if (t.p == v)
        lines.emplace_back(x[sz(t.n)], x[sz(t.q)]);
      else if (t.n == v)
        lines.emplace_back(x[sz(t.q)], x[sz(t.p)]);
      else if (t.q == v)
        lines.emplace_back(x[sz(t.p)], x[sz(t.n)]);
    }
  }
  if (lines.empty()) return {};
  const Vec2 pad = Vec2::Constant(std::max((hi - lo).norm(), 1e-300));
  lo -= pad;
  hi += pad;
  std::vector<Vec2> poly{lo, Vec2(hi.x(), lo.y()), hi, Vec2(lo.x(), hi.y())};
  std::vector<Vec2> next;
  for (const auto& [a, b] : lines) {
    next.clear();
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Vec2& P = poly[i];
      const Vec2& Q = poly[(i + 1) % poly.size()];
      const double sP = orient(a, b, P), sQ = orient(a, b, Q);
      if (sP >= 0.0) next.push_back(P);
      if ((sP > 0.0 && sQ < 0.0) || (sP < 0.0 && sQ > 0.0)) next.push_back(P + (Q - P) * (sP / (sP - sQ)));
    }
    poly.swap(next);
    if (poly.size() < 3) return {};
  }
  return poly;
}

std::optional<Vec2> polygon_centroid(const std::vector<Vec2>& poly) {
  if (poly.size() < 3) return std::nullopt;
  const Vec2 o = poly[0];
  double a2 = 0.0;
  Vec2 c = Vec2::Zero();
  double ext = 0.0;
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) {
    const double t = cross2(poly[i] - o, poly[i + 1] - o);
    a2 += t;
    c += t * (poly[i] + poly[i + 1] - 2.0 * o) / 3.0;
    ext = std::max(ext, (poly[i] - o).squaredNorm());
  }
  if (!(a2 > 1e-24 * ext)) return std::nullopt;
  return Vec2(o + c / a2);
}

// The number of invalid faces never grows: a move only makes corners that contain v valid.
int local_pass(const PolyMesh2& mesh, const MeshTopology& topo, std::vector<Vec2>& x,
               const std::vector<char>& fixed, int passes, std::vector<char>& moved) {
  int moves = 0;
  for (int pass = 0; pass < passes; ++pass) {
    const std::vector<Index> cand = free_vertices_of_invalid_faces(mesh, x, fixed);
    if (cand.empty()) break;
    int moved_now = 0;
    for (Index v : cand) {
      if (star_valid_at(mesh, topo, x, v)) continue;
      const auto c = polygon_centroid(star_kernel(mesh, topo, x, v));
      if (!c) continue;
      const Vec2 old = x[sz(v)];
      x[sz(v)] = *c;
      if (!star_valid_at(mesh, topo, x, v)) {  // round-off on a sliver kernel
        x[sz(v)] = old;
        continue;
      }
      moved[sz(v)] = 1;
      ++moved_now;
    }
    moves += moved_now;
    if (moved_now == 0) break;
  }
  return moves;
}

}  // namespace rigidsweep::untangling
