#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>

#include "util/disjoint_sets.hpp"
#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

constexpr double kMaxExtent = 1e100;
constexpr double kMinExtent = 1e-100;

/// Directed half-edges grouped by their start vertex (CSR), so a twin is found by scanning the
/// few outgoing edges of one vertex: no hash map, linear in the mesh size.
struct HalfedgeIndex {
  std::vector<Index> start;  // n + 1 offsets
  std::vector<Index> to;     // target vertex
  std::vector<Index> face;
  std::vector<int> corner;  // corner of the start vertex in its face

  explicit HalfedgeIndex(const PolyMesh2& m) {
    const Index n = m.n_vertices();
    start.assign(sz(n) + 1, 0);
    for (const Face& f : m.faces)
      for (int k = 0; k < f.size(); ++k) ++start[sz(f[k]) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    const auto h = static_cast<std::size_t>(start.back());
    to.resize(h);
    face.resize(h);
    corner.resize(h);
    std::vector<Index> fill(start.begin(), start.end() - 1);
    for (Index fi = 0; fi < m.n_faces(); ++fi) {
      const Face& f = m.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k) {
        const auto slot = sz(fill[sz(f[k])]++);
        to[slot] = f.next(k);
        face[slot] = fi;
        corner[slot] = k;
      }
    }
  }
  /// Half-edge u -> w, or -1.
  Index find(Index u, Index w) const {
    for (Index h = start[sz(u)]; h < start[sz(u) + 1]; ++h)
      if (to[sz(h)] == w) return h;
    return -1;
  }
  Index count_from(Index u) const { return start[sz(u) + 1] - start[sz(u)]; }
};

void flip_face(Face& f) {
  if (f.size() == 3)
    std::swap(f.v[1], f.v[2]);
  else
    std::swap(f.v[1], f.v[3]);
}

/// Phase 1: a non-empty mesh with finite coordinates whose squared lengths and areas (diag^2 and
/// beyond) neither overflow nor underflow.
void check_points(const PolyMesh2& mesh) {
  const Index n = mesh.n_vertices();
  if (n == 0 || mesh.n_faces() == 0)
    throw InvalidMeshError("the mesh is empty (it needs at least one triangle or quad)");
  for (Index i = 0; i < n; ++i) {
    const Vec2& p = mesh.points[sz(i)];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
      throw InvalidMeshError(fmt::format("vertex {} has a non-finite coordinate ({}, {})", i, p.x(), p.y()),
                             -1, i);
  }
  const double d = bbox_diagonal(mesh.points);
  if (!(d <= kMaxExtent) || (d > 0.0 && d < kMinExtent)) {
    Index far = 0;
    for (Index i = 1; i < n; ++i)
      if (mesh.points[sz(i)].cwiseAbs().maxCoeff() > mesh.points[sz(far)].cwiseAbs().maxCoeff()) far = i;
    throw InvalidMeshError(
        fmt::format("the mesh is too {}: its bounding-box diagonal is {:.3g} (vertex {} at ({:.6g}, "
                    "{:.6g})), outside "
                    "[{:g}, {:g}] where squared lengths would {} a double; scale the coordinates",
                    d > 1.0 ? "large" : "small", d, far, mesh.points[sz(far)].x(), mesh.points[sz(far)].y(),
                    kMinExtent, kMaxExtent, d > 1.0 ? "overflow" : "underflow"),
        -1, far);
  }
}

/// Phase 2: every face refers to existing vertices, each once.
void check_face_indices(const PolyMesh2& mesh) {
  const Index n = mesh.n_vertices();
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const Face& f = mesh.faces[sz(fi)];
    for (int k = 0; k < f.size(); ++k) {
      if (f[k] < 0 || f[k] >= n)
        throw InvalidMeshError(
            fmt::format("element {} refers to vertex {}, which is out of range (the mesh has {} vertices)",
                        fi, f[k], n),
            fi, f[k]);
      for (int j = 0; j < k; ++j)
        if (f[j] == f[k])
          throw InvalidMeshError(fmt::format("element {} uses vertex {} twice", fi, f[k]), fi, f[k]);
    }
  }
}

/// Neighbours across each of a face's (at most 4) edges and whether they run the same way: fixed
/// slots rather than a small vector per face, which would cost an allocation each.
struct FaceAdjacency {
  static constexpr int kSlots = 4;
  std::vector<Index> face;
  std::vector<signed char> same;
  std::vector<signed char> count;
  std::vector<Index> boundary_count;  // boundary edges at each vertex

  FaceAdjacency(Index n_faces, Index n_vertices)
      : face(sz(n_faces) * kSlots, -1),
        same(sz(n_faces) * kSlots, 0),
        count(sz(n_faces), 0),
        boundary_count(sz(n_vertices), 0) {}
  void link(Index f, Index g, bool s) {
    const auto k = sz(f) * kSlots + static_cast<std::size_t>(count[sz(f)]++);
    face[k] = g;
    same[k] = s ? 1 : 0;
  }
};

/// Phase 3: undirected edges by their lower vertex, which detects non-manifold edges and gives
/// the face adjacency whatever the faces' orientations.
FaceAdjacency face_adjacency(const PolyMesh2& mesh) {
  const Index n = mesh.n_vertices(), m = mesh.n_faces();
  struct EdgeUse {
    Index hi, face;
    bool forward;  // traversed lo -> hi in its face
  };
  std::vector<Index> start(sz(n) + 1, 0);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < f.size(); ++k) ++start[sz(std::min(f[k], f.next(k))) + 1];
  std::partial_sum(start.begin(), start.end(), start.begin());
  std::vector<EdgeUse> uses(sz(start.back()));
  {
    std::vector<Index> fill(start.begin(), start.end() - 1);
    for (Index fi = 0; fi < m; ++fi) {
      const Face& f = mesh.faces[sz(fi)];
      for (int k = 0; k < f.size(); ++k) {
        const Index a = f[k], b = f.next(k);
        uses[sz(fill[sz(std::min(a, b))]++)] = EdgeUse{std::max(a, b), fi, a < b};
      }
    }
  }
  FaceAdjacency adj(m, n);
  for (Index lo = 0; lo < n; ++lo) {
    auto first = uses.begin() + start[sz(lo)], last = uses.begin() + start[sz(lo) + 1];
    std::sort(first, last, [](const EdgeUse& a, const EdgeUse& b) { return a.hi < b.hi; });
    for (auto it = first; it != last;) {
      auto jt = it;
      while (jt != last && jt->hi == it->hi) ++jt;
      const auto count = jt - it;
      if (count > 2)
        throw InvalidMeshError(
            fmt::format("edge ({}, {}) is shared by {} elements ({}, {}, {}...): the mesh is not "
                        "manifold (an edge may border at most two elements)",
                        lo, it->hi, count, it[0].face, it[1].face, it[2].face),
            it[2].face, lo);
      if (count == 2) {
        if (it[0].face == it[1].face)
          throw InvalidMeshError(fmt::format("element {} uses edge ({}, {}) twice", it[0].face, lo, it->hi),
                                 it[0].face, lo);
        const bool same = it[0].forward == it[1].forward;
        adj.link(it[0].face, it[1].face, same);  // once per shared edge: at most 4 per face
        adj.link(it[1].face, it[0].face, same);
      } else {
        ++adj.boundary_count[sz(lo)];
        ++adj.boundary_count[sz(it->hi)];
      }
      it = jt;
    }
  }
  return adj;
}

/// Per face: whether to flip it for an orientation consistent with its neighbours, and its
/// edge-connected component.
struct Orientation {
  std::vector<signed char> flip;
  std::vector<Index> comp;
  Index n_comp = 0;
};

/// Phase 4: consistent orientation by breadth-first search; a conflict means a non-orientable mesh.
Orientation orient_consistently(Index m, const FaceAdjacency& adj) {
  Orientation o;
  o.flip.assign(sz(m), -1);
  o.comp.assign(sz(m), -1);
  std::vector<Index> queue;
  queue.reserve(sz(m));
  for (Index seed = 0; seed < m; ++seed) {
    if (o.flip[sz(seed)] >= 0) continue;
    o.flip[sz(seed)] = 0;
    o.comp[sz(seed)] = o.n_comp;
    queue.clear();
    queue.push_back(seed);
    for (std::size_t q = 0; q < queue.size(); ++q) {
      const Index f = queue[q];
      for (int k = 0; k < adj.count[sz(f)]; ++k) {
        const Index g = adj.face[sz(f) * FaceAdjacency::kSlots + static_cast<std::size_t>(k)];
        const bool same = adj.same[sz(f) * FaceAdjacency::kSlots + static_cast<std::size_t>(k)] != 0;
        const auto want = static_cast<signed char>(same ? 1 - o.flip[sz(f)] : o.flip[sz(f)]);
        if (o.flip[sz(g)] < 0) {
          o.flip[sz(g)] = want;
          o.comp[sz(g)] = o.n_comp;
          queue.push_back(g);
        } else if (o.flip[sz(g)] != want) {
          throw InvalidMeshError(
              fmt::format("elements {} and {} cannot be oriented consistently (the mesh is not "
                          "orientable, like a Möbius strip)",
                          f, g),
              g);
        }
      }
    }
    ++o.n_comp;
  }
  return o;
}

/// Phase 5: every component counter-clockwise (its total signed area positive), noted in rep.
void make_counter_clockwise(PolyMesh2& mesh, const Orientation& o, const ValidationOptions& opt,
                            ValidationReport& rep) {
  const Index m = mesh.n_faces();
  std::vector<double> comp_area(sz(o.n_comp), 0.0);
  for (Index fi = 0; fi < m; ++fi) {
    const double a = signed_area(mesh.faces[sz(fi)], mesh.points);
    comp_area[sz(o.comp[sz(fi)])] += o.flip[sz(fi)] ? -a : a;
  }
  Index inconsistent = 0, clockwise = 0;
  for (Index fi = 0; fi < m; ++fi) {
    bool f_flip = o.flip[sz(fi)] != 0;
    if (f_flip) ++inconsistent;
    if (comp_area[sz(o.comp[sz(fi)])] < 0) f_flip = !f_flip;
    if (f_flip) {
      if (!opt.fix_orientation)
        throw InvalidMeshError(
            fmt::format(
                "element {} is oriented clockwise or against its neighbours (orientation fixing is off)", fi),
            fi);
      flip_face(mesh.faces[sz(fi)]);
      ++rep.flipped_faces;
    }
  }
  for (Index c = 0; c < o.n_comp; ++c)
    if (comp_area[sz(c)] < 0) ++clockwise;
  if (inconsistent > 0)
    rep.notes.push_back(fmt::format("{} elements were oriented against their neighbours", inconsistent));
  if (clockwise > 0)
    rep.notes.push_back(fmt::format("{} of {} components were clockwise", clockwise, o.n_comp));
  if (rep.flipped_faces > 0)
    rep.notes.push_back(
        fmt::format("{} elements flipped to a consistent counter-clockwise orientation", rep.flipped_faces));
  rep.n_components = o.n_comp;
  if (o.n_comp > 1) rep.notes.push_back(fmt::format("the mesh has {} connected components", o.n_comp));
}

/// Phase 6: no degenerate element, no element folded over its neighbours, quads convex.
void check_geometry(const PolyMesh2& mesh, const ValidationOptions& opt) {
  const double diag = bbox_diagonal(mesh.points);
  const double area_tol = opt.degenerate_area_tol * diag * diag;
  for (Index fi = 0; fi < mesh.n_faces(); ++fi) {
    const Face& f = mesh.faces[sz(fi)];
    const double a = signed_area(f, mesh.points);
    if (std::abs(a) <= area_tol)
      throw InvalidMeshError(fmt::format("element {} is degenerate (area {:.3g}, vertices {})", fi, a,
                                         fmt::join(f.v.begin(), f.v.begin() + f.size(), " ")),
                             fi);
    if (a < 0)
      throw InvalidMeshError(
          fmt::format("element {} is folded over its neighbours (negative area {:.3g} after "
                      "consistent orientation)",
                      fi, a),
          fi);
    if (f.size() == 4) {
      for (int k = 0; k < 4; ++k) {
        const Vec2& v = mesh.points[sz(f[k])];
        const double c = cross2(mesh.points[sz(f.next(k))] - v, mesh.points[sz(f.prev(k))] - v);
        if (!(c > area_tol))
          throw InvalidMeshError(
              fmt::format("quad {} is not convex at vertex {} (corner {}): a valid rest quad needs "
                          "four corners turning left",
                          fi, f[k], k),
              fi, f[k]);
      }
    }
  }
}

/// Phase 7: every vertex used (unless allowed) and at most two boundary edges at each. Returns the
/// valence (faces per vertex).
std::vector<Index> check_vertex_use(const PolyMesh2& mesh, const FaceAdjacency& adj,
                                    const ValidationOptions& opt, ValidationReport& rep) {
  const Index n = mesh.n_vertices();
  std::vector<Index> valence(sz(n), 0);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < f.size(); ++k) ++valence[sz(f[k])];
  for (Index v = 0; v < n; ++v) {
    if (valence[sz(v)] == 0) {
      if (!opt.allow_isolated_vertices) {
        Index twin = -1;  // an unused copy of a used vertex is the usual cause: name it
        for (Index u = 0; u < n && twin < 0; ++u)
          if (u != v && valence[sz(u)] > 0 && mesh.points[sz(u)] == mesh.points[sz(v)]) twin = u;
        throw InvalidMeshError(
            fmt::format("vertex {} is not used by any element{}", v,
                        twin >= 0 ? fmt::format(" (it is a duplicate of vertex {})", twin) : std::string()),
            -1, v);
      }
      ++rep.isolated_vertices;
    }
    if (adj.boundary_count[sz(v)] > 2)
      throw InvalidMeshError(
          fmt::format(
              "vertex {} is non-manifold: {} boundary edges meet there (elements touching only at a vertex)",
              v, adj.boundary_count[sz(v)]),
          -1, v);
  }
  return valence;
}

/// Phase 8: coincident vertices are legal (a slit, a crack) but usually an exporter's duplicates
/// that cut the mesh apart: say so, since the pieces then deform independently.
void note_coincident_vertices(const PolyMesh2& mesh, ValidationReport& rep) {
  std::vector<Index> order(sz(mesh.n_vertices()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](Index a, Index b) {
    const Vec2 &p = mesh.points[sz(a)], &q = mesh.points[sz(b)];
    return p.x() < q.x() || (p.x() == q.x() && (p.y() < q.y() || (p.y() == q.y() && a < b)));
  });
  Index first_a = -1, first_b = -1;
  for (std::size_t k = 1; k < order.size(); ++k) {
    if (mesh.points[sz(order[k])] != mesh.points[sz(order[k - 1])]) continue;
    if (rep.coincident_pairs++ == 0) {
      first_a = std::min(order[k], order[k - 1]);
      first_b = std::max(order[k], order[k - 1]);
    }
  }
  if (rep.coincident_pairs > 0) {
    const Vec2& p = mesh.points[sz(first_a)];
    rep.notes.push_back(fmt::format(
        "vertices {} and {} coincide at ({:.10g}, {:.10g}){}: the elements on either side "
        "are not connected there (duplicate vertices?)",
        first_a, first_b, p.x(), p.y(),
        rep.coincident_pairs > 1 ? fmt::format(", and {} more such pair{}", rep.coincident_pairs - 1,
                                               rep.coincident_pairs > 2 ? "s" : "")
                                 : std::string()));
  }
}

/// Phase 9: a vertex where two closed fans meet passes the count test; walking its fan finds it.
void check_vertex_fans(const PolyMesh2& mesh, const std::vector<Index>& valence) {
  const HalfedgeIndex he(mesh);
  for (Index v = 0; v < mesh.n_vertices(); ++v) {
    if (valence[sz(v)] == 0) continue;
    Index h0 = he.start[sz(v)];
    for (Index h = he.start[sz(v)]; h < he.start[sz(v) + 1]; ++h)
      if (he.find(he.to[sz(h)], v) < 0) h0 = h;  // outgoing boundary edge: the fan starts here
    Index seen = 0, h = h0;
    do {
      ++seen;
      const Face& f = mesh.faces[sz(he.face[sz(h)])];
      const Index b = f.prev(he.corner[sz(h)]);
      h = he.find(v, b);
    } while (h >= 0 && h != h0 && seen <= valence[sz(v)]);
    if (seen != valence[sz(v)])
      throw InvalidMeshError(
          fmt::format("vertex {} is non-manifold: its {} elements form more than one fan", v, valence[sz(v)]),
          -1, v);
  }
}

}  // namespace

ValidationReport validate_mesh(PolyMesh2& mesh, const ValidationOptions& opt) {
  ValidationReport rep;
  check_points(mesh);
  check_face_indices(mesh);
  const FaceAdjacency adj = face_adjacency(mesh);
  make_counter_clockwise(mesh, orient_consistently(mesh.n_faces(), adj), opt, rep);
  check_geometry(mesh, opt);
  const std::vector<Index> valence = check_vertex_use(mesh, adj, opt, rep);
  note_coincident_vertices(mesh, rep);
  check_vertex_fans(mesh, valence);
  return rep;
}

MeshTopology build_topology(const PolyMesh2& mesh) {
  MeshTopology t;
  const Index n = mesh.n_vertices(), m = mesh.n_faces();
  const HalfedgeIndex he(mesh);

  util::DisjointSets uf(sz(n));
  for (const Face& f : mesh.faces)
    for (int k = 1; k < f.size(); ++k) uf.unite(sz(f[0]), sz(f[k]));
  t.component_of_vertex.assign(sz(n), -1);
  std::vector<Index> label(sz(n), -1);
  std::vector<bool> used(sz(n), false);
  for (const Face& f : mesh.faces)
    for (int k = 0; k < f.size(); ++k) used[sz(f[k])] = true;
  for (Index v = 0; v < n; ++v) {
    if (!used[sz(v)]) continue;
    const auto r = static_cast<Index>(uf.find(sz(v)));
    if (label[sz(r)] < 0) label[sz(r)] = t.n_components++;
    t.component_of_vertex[sz(v)] = label[sz(r)];
  }
  t.component_of_face.resize(sz(m));
  for (Index fi = 0; fi < m; ++fi)
    t.component_of_face[sz(fi)] = t.component_of_vertex[sz(mesh.faces[sz(fi)][0])];

  // Fans: counter-clockwise around v; boundary fans start at the outgoing boundary edge.
  t.is_boundary_vertex.assign(sz(n), false);
  t.vertex_faces.resize(sz(n));
  t.one_rings.resize(sz(n));
  std::vector<Index> boundary_next(sz(n), -1);  // boundary half-edge v -> w, mesh on its left
  for (Index v = 0; v < n; ++v) {
    if (he.count_from(v) == 0) continue;
    Index h0 = he.start[sz(v)];
    for (Index h = he.start[sz(v)]; h < he.start[sz(v) + 1]; ++h) {
      if (he.find(he.to[sz(h)], v) < 0) {
        h0 = h;
        t.is_boundary_vertex[sz(v)] = true;
        boundary_next[sz(v)] = he.to[sz(h)];
      }
    }
    auto& faces = t.vertex_faces[sz(v)];
    auto& ring = t.one_rings[sz(v)];
    ring.push_back(he.to[sz(h0)]);
    Index h = h0;
    do {
      const Index fi = he.face[sz(h)];
      faces.push_back(fi);
      const Index b = mesh.faces[sz(fi)].prev(he.corner[sz(h)]);
      h = he.find(v, b);
      if (h != h0) ring.push_back(b);
    } while (h >= 0 && h != h0 && faces.size() <= static_cast<std::size_t>(he.count_from(v)));
  }

  // Boundary loops: follow boundary half-edges.
  std::vector<bool> visited(sz(n), false);
  struct LoopInfo {
    std::vector<Index> verts;
    double area;
  };
  std::vector<std::vector<LoopInfo>> per_comp(sz(t.n_components));
  for (Index v = 0; v < n; ++v) {
    if (boundary_next[sz(v)] < 0 || visited[sz(v)]) continue;
    LoopInfo loop{{}, 0.0};
    Index u = v;
    while (!visited[sz(u)]) {
      visited[sz(u)] = true;
      loop.verts.push_back(u);
      u = boundary_next[sz(u)];
    }
    const std::size_t k = loop.verts.size();
    // Relative to the loop's first vertex: far from the origin the plain shoelace sum cancels
    // catastrophically (a 1e-6 loop at 1e6 would get an area of either sign).
    const Vec2 o = mesh.points[sz(loop.verts[0])];
    for (std::size_t i = 0; i < k; ++i)
      loop.area +=
          0.5 * cross2(mesh.points[sz(loop.verts[i])] - o, mesh.points[sz(loop.verts[(i + 1) % k])] - o);
    per_comp[sz(t.component_of_vertex[sz(v)])].push_back(std::move(loop));
  }
  for (Index c = 0; c < t.n_components; ++c) {
    auto& loops = per_comp[sz(c)];
    std::stable_sort(loops.begin(), loops.end(),
                     [](const LoopInfo& a, const LoopInfo& b) { return a.area > b.area; });
    for (std::size_t i = 0; i < loops.size(); ++i) {
      t.boundary_loops.push_back(std::move(loops[i].verts));
      t.loop_component.push_back(c);
      t.loop_is_outer.push_back(i == 0 && loops[i].area > 0);
    }
  }
  return t;
}

std::vector<Index> boundary_corners(const PolyMesh2& mesh, const MeshTopology& topo, double angle_deg) {
  std::vector<Index> corners;
  for (const auto& loop : topo.boundary_loops) {
    const std::size_t k = loop.size();
    for (std::size_t i = 0; i < k; ++i) {
      const Index v = loop[i];
      if (topo.vertex_faces[sz(v)].size() == 1) {
        corners.push_back(v);
        continue;
      }
      const Vec2 a = mesh.points[sz(v)] - mesh.points[sz(loop[(i + k - 1) % k])];
      const Vec2 b = mesh.points[sz(loop[(i + 1) % k])] - mesh.points[sz(v)];
      const double turn = std::abs(std::atan2(cross2(a, b), a.dot(b))) * 180.0 / std::numbers::pi;
      if (turn > angle_deg) corners.push_back(v);
    }
  }
  return corners;
}

}  // namespace rigidsweep
