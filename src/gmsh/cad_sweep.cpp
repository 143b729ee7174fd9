// The CAD sweep (docs/CAD_SWEEP.md): read, classify, make the layer counts agree, mesh the source
// faces (Gmsh), place the curves' nodes and the linking faces' structured grids on the CAD, project
// each source mesh onto its target face (the seed's method, in a common plane), fill the interior
// layers, assemble the hexes and their groups, check them.
#include <fmt/format.h>
#include <gmsh.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <rigidsweep/deform/shape_optimize.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/cad_groups.hpp>
#include <rigidsweep/sweep/cad_session.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <rigidsweep/sweep/layers.hpp>
#include <set>
#include <unordered_map>

#include "cad_model.hpp"
#include "gmsh_session.hpp"
#include "util/disjoint_sets.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {

using gmsh_detail::GmshClock;
using util::sz;

namespace {

/// Nodes of the whole mesh, with the CAD entity each lies on (dim, tag).
struct NodeStore {
  std::vector<Vec3> x;
  Index add(const Vec3& p) {
    x.push_back(p);
    return static_cast<Index>(x.size() - 1);
  }
};

/// Arc length of a CAD curve, sampled, to place nodes at length fractions.
struct ArcLength {
  double t0 = 0.0, t1 = 1.0;
  std::vector<double> t, s;  // s normalised to [0, 1]
  double length = 0.0;
  double param_at(double frac) const {
    frac = std::clamp(frac, 0.0, 1.0);
    auto it = std::lower_bound(s.begin(), s.end(), frac);
    if (it == s.begin()) return t.front();
    if (it == s.end()) return t.back();
    const std::size_t k = static_cast<std::size_t>(it - s.begin());
    const double w = s[k] > s[k - 1] ? (frac - s[k - 1]) / (s[k] - s[k - 1]) : 0.0;
    return t[k - 1] + w * (t[k] - t[k - 1]);
  }
};

/// A cap (source or target face) mesh: global node ids and quads over them.
struct CapMesh {
  std::vector<Index> nodes;  // local -> global
  std::vector<Quad> quads;   // local indices
  std::string from;
};

struct Frame {
  Vec3 o, e1, e2, n;
  Vec2 to2(const Vec3& p) const { return Vec2((p - o).dot(e1), (p - o).dot(e2)); }
  Vec3 to3(const Vec2& q) const { return o + q.x() * e1 + q.y() * e2; }
};

/// Best-fit plane of the points, its normal along `dir`.
Frame plane_frame(const std::vector<Vec3>& pts, const Vec3& dir) {
  Frame f;
  f.o = Vec3::Zero();
  for (const Vec3& p : pts) f.o += p;
  f.o /= static_cast<double>(pts.size());
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  for (const Vec3& p : pts) c += (p - f.o) * (p - f.o).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(c, Eigen::ComputeFullU);
  f.n = svd.matrixU().col(2);
  if (f.n.dot(dir) < 0.0) f.n = -f.n;
  f.e1 = svd.matrixU().col(0);
  f.e1 = (f.e1 - f.e1.dot(f.n) * f.n).normalized();
  f.e2 = f.n.cross(f.e1);
  return f;
}

/// The rotation and shift that put the points y onto x in the least-squares sense (no reflection,
/// no scale: the projection's energy is the judge of the shape).
struct Fit {
  Eigen::Matrix2d R = Eigen::Matrix2d::Identity();
  Vec2 cx = Vec2::Zero(), cy = Vec2::Zero();
  Vec2 to_source(const Vec2& q) const { return R * (q - cy) + cx; }
  Vec2 to_target(const Vec2& p) const { return R.transpose() * (p - cx) + cy; }
};

Fit fit_rotation(const std::vector<Vec2>& x, const std::vector<Vec2>& y) {
  Fit f;
  for (std::size_t b = 0; b < x.size(); ++b) {
    f.cx += x[b];
    f.cy += y[b];
  }
  f.cx /= static_cast<double>(x.size());
  f.cy /= static_cast<double>(x.size());
  double sdot = 0.0, scross = 0.0;
  for (std::size_t b = 0; b < x.size(); ++b) {
    const Vec2 a = y[b] - f.cy, p = x[b] - f.cx;
    sdot += a.dot(p);
    scross += cross2(a, p);
  }
  const double th = std::atan2(scross, sdot);
  f.R << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
  return f;
}

/// Room for n more elements, growing geometrically (an exact reserve per volume would copy the
/// whole array once per volume of an assembly).
template <class T>
void reserve_more(std::vector<T>& v, std::size_t n) {
  if (v.size() + n > v.capacity()) v.reserve(std::max(v.size() + n, 2 * v.capacity()));
}

/// Mean length of the side runs of each band of linking faces.
std::vector<double> band_lengths(const CadTopology& topo, const CadVolumeClass& c) {
  std::vector<double> total, count;
  for (const LinkingFace& l : c.linking) {
    if (static_cast<std::size_t>(l.band) >= total.size()) {
      total.resize(sz(l.band + 1), 0.0);
      count.resize(sz(l.band + 1), 0.0);
    }
    for (const CadLoop* run : {&l.right, &l.left}) {
      for (const CadLoopCurve& k : *run) total[sz(l.band)] += topo.curves.at(k.curve).length;
      count[sz(l.band)] += 1.0;
    }
  }
  for (std::size_t b = 0; b < total.size(); ++b) total[b] /= std::max(1.0, count[b]);
  return total;
}

/// L layers split over the bands by their length, at least one each.
std::vector<Index> split_layers(const CadTopology& topo, const CadVolumeClass& c, Index L) {
  const std::vector<double> len = band_lengths(topo, c);
  if (len.size() <= 1) return {L};
  double sum = 0.0;
  for (double x : len) sum += x;
  std::vector<Index> out;
  Index used = 0;
  for (std::size_t b = 0; b < len.size(); ++b) {
    const Index left = static_cast<Index>(len.size() - b - 1);
    Index n = b + 1 == len.size() ? L - used
                                  : std::clamp<Index>(static_cast<Index>(std::lround(L * len[b] / sum)), 1,
                                                      std::max<Index>(1, L - used - left));
    out.push_back(std::max<Index>(1, n));
    used += out.back();
  }
  return out;
}

class CadSweeper {
public:
  CadSweeper(const CadSweepSpec& spec, CadClassification& cls, CadGroupSurface& out, GmshClock& clock)
      : spec_(spec), cls_(cls), out_(out), clock_(clock), topo_(cls.topology) {}

  /// The surface stage of the volumes `vols` (indices into the classification: one group, or
  /// several that share no CAD entity with the others), from a fresh node store: every surface
  /// mesh, and per volume what its volume stage (sweep_volume_interior) reads.
  void run(const std::vector<std::size_t>& vols);
  /// Second-order nodes (after run(), on the group's assembled mesh): mid nodes of edges along a
  /// CAD curve, and of edges and faces of the caps' and linking faces' quads, projected onto that
  /// curve or surface.
  HighOrderReport second_order(HexMesh& mesh, HexElement element);

private:
  const CadSweepSpec& spec_;
  CadClassification& cls_;
  CadGroupSurface& out_;
  GmshClock& clock_;
  const CadTopology& topo_;
  NodeStore nodes_;
  std::map<int, Index> vertex_node_;
  std::map<int, std::vector<Index>> curve_nodes_;  // in the curve's own direction, ends included
  std::map<int, ArcLength> arcs_;
  std::map<int, CapMesh> caps_;
  struct Grid {
    Index m = 0, L = 0;
    std::vector<Index> ids;  // (L + 1) rows of (m + 1)
  };
  std::map<int, Grid> grids_;
  std::unordered_map<std::size_t, std::size_t> gmsh_node_;  // Gmsh tag -> our index + 1

  Index vertex_node(int v) {
    auto it = vertex_node_.find(v);
    if (it != vertex_node_.end()) return it->second;
    std::vector<double> x;
    gmsh::model::getValue(0, v, {}, x);
    const Index id = nodes_.add(Vec3(x[0], x[1], x[2]));
    vertex_node_[v] = id;
    return id;
  }

  const ArcLength& arc(int c) {
    auto it = arcs_.find(c);
    if (it != arcs_.end()) return it->second;
    ArcLength a;
    std::vector<double> lo, hi;
    gmsh::model::getParametrizationBounds(1, c, lo, hi);
    a.t0 = lo[0];
    a.t1 = hi[0];
    const int n = 256;
    std::vector<double> ts(n + 1), xs;
    for (int k = 0; k <= n; ++k) ts[sz(k)] = a.t0 + (a.t1 - a.t0) * k / n;
    clock_.time([&] { gmsh::model::getValue(1, c, ts, xs); });
    a.t = ts;
    a.s.assign(sz(n + 1), 0.0);
    for (int k = 1; k <= n; ++k) {
      const Vec3 p(xs[sz(3 * k)], xs[sz(3 * k + 1)], xs[sz(3 * k + 2)]);
      const Vec3 q(xs[sz(3 * k - 3)], xs[sz(3 * k - 2)], xs[sz(3 * k - 1)]);
      a.s[sz(k)] = a.s[sz(k - 1)] + (p - q).norm();
    }
    a.length = a.s.back();
    for (double& s : a.s) s = a.length > 0.0 ? s / a.length : 0.0;
    return arcs_[c] = a;
  }

  /// Nodes along a run of curves in the run's direction (joints once).
  std::vector<Index> chain(const CadLoop& run) const {
    std::vector<Index> out;
    for (const CadLoopCurve& c : run) {
      const std::vector<Index>& n = curve_nodes_.at(c.curve);
      std::vector<Index> seg(n);
      if (c.reversed) std::reverse(seg.begin(), seg.end());
      out.insert(out.end(), out.empty() ? seg.begin() : seg.begin() + 1, seg.end());
    }
    return out;
  }

  bool has_nodes(const CadLoop& run) const {
    for (const CadLoopCurve& c : run)
      if (!curve_nodes_.count(c.curve)) return false;
    return true;
  }

  /// Places nodes on curve c (own direction) at the given fractions of its arc length
  /// (first 0, last 1: the end vertices).
  void place_on_curve(int c, const std::vector<double>& fracs) {
    const CadCurve& cc = topo_.curves.at(c);
    const ArcLength& a = arc(c);
    std::vector<double> ts;
    for (std::size_t k = 1; k + 1 < fracs.size(); ++k) ts.push_back(a.param_at(fracs[k]));
    std::vector<double> xs;
    if (!ts.empty()) clock_.time([&] { gmsh::model::getValue(1, c, ts, xs); });
    std::vector<Index> ids{vertex_node(cc.start_vertex)};
    for (std::size_t k = 0; k < ts.size(); ++k)
      ids.push_back(nodes_.add(Vec3(xs[3 * k], xs[3 * k + 1], xs[3 * k + 2])));
    ids.push_back(vertex_node(cc.end_vertex));
    curve_nodes_[c] = std::move(ids);
  }

  /// Nodes on a run (in run direction) at the given fractions of its total length; interior joints
  /// of the run take the nearest fraction (moved onto them).
  void place_on_run(const CadLoop& run, std::vector<double> fracs, const std::string& what) {
    std::vector<double> joint{0.0};
    double total = 0.0;
    for (const CadLoopCurve& c : run) total += arc(c.curve).length;
    for (const CadLoopCurve& c : run) joint.push_back(joint.back() + arc(c.curve).length / total);
    joint.back() = 1.0;
    const std::size_t m = fracs.size() - 1;
    if (m < run.size())
      throw NoValidResultError(fmt::format(
          "{}: {} curves but only {} element edges along them; use a smaller size", what, run.size(), m));
    // Snap: piecewise-linear map with each interior joint at the nearest free node.
    std::vector<std::pair<double, double>> bp{{0.0, 0.0}};
    std::size_t last = 0;
    for (std::size_t j = 1; j + 1 < joint.size(); ++j) {
      std::size_t best = last + 1;
      for (std::size_t k = last + 1; k + (joint.size() - 1 - j) <= m; ++k)
        if (std::abs(fracs[k] - joint[j]) < std::abs(fracs[best] - joint[j])) best = k;
      bp.push_back({fracs[best], joint[j]});
      last = best;
    }
    bp.push_back({1.0, 1.0});
    for (double& f : fracs) {
      std::size_t k = 1;
      while (k + 1 < bp.size() && f > bp[k].first) ++k;
      const auto [a0, b0] = bp[k - 1];
      const auto [a1, b1] = bp[k];
      f = a1 > a0 ? b0 + (f - a0) / (a1 - a0) * (b1 - b0) : b0;
    }
    for (std::size_t j = 0; j < run.size(); ++j) {
      std::vector<double> local;
      for (double f : fracs)
        if (f >= joint[j] - 1e-12 && f <= joint[j + 1] + 1e-12)
          local.push_back(std::clamp((f - joint[j]) / (joint[j + 1] - joint[j]), 0.0, 1.0));
      if (run[j].reversed) {
        std::reverse(local.begin(), local.end());
        for (double& f : local) f = 1.0 - f;
      }
      local.front() = 0.0;
      local.back() = 1.0;
      if (curve_nodes_.count(run[j].curve)) {
        if (curve_nodes_[run[j].curve].size() != local.size())
          throw NoValidResultError(fmt::format(
              "{}: curve {} already has {} nodes from another face, this face needs {}; the meshes of the "
              "faces around it cannot agree",
              what, run[j].curve, curve_nodes_[run[j].curve].size(), local.size()));
        continue;
      }
      place_on_curve(run[j].curve, local);
    }
  }

  std::vector<double> fractions(const std::vector<Index>& ids) const {
    std::vector<double> f{0.0};
    for (std::size_t k = 1; k < ids.size(); ++k)
      f.push_back(f.back() + (nodes_.x[sz(ids[k])] - nodes_.x[sz(ids[k - 1])]).norm());
    for (double& v : f) v /= f.back() > 0.0 ? f.back() : 1.0;
    return f;
  }

  void mesh_sources(const std::vector<int>& faces, double size);
  void optimise_cap(int face, const CapMesh& cap);
  void side_runs(const CadVolumeClass& c, const std::vector<Index>& band_layers);
  void linking_grid(const LinkingFace& l, Index L, const std::string& vol);
  void surface_volume(std::size_t vi);
  std::vector<std::vector<Index>> surface_ids_;  // per volume: its local surface nodes in the store
  std::vector<std::size_t> ends_;                // per volume: the store's size after its surface
  std::vector<Index> gid_;                       // store -> the group's numbering
};

void CadSweeper::mesh_sources(const std::vector<int>& faces, double size) {
  if (faces.empty()) return;
  gmsh::vectorpair all;
  gmsh::model::getEntities(all);
  gmsh::model::setVisibility(all, 0);
  gmsh::vectorpair shown;
  for (int f : faces) shown.push_back({2, f});
  gmsh::model::setVisibility(shown, 1, /*recursive=*/true);
  gmsh::option::setNumber("Mesh.MeshOnlyVisible", 1);
  gmsh::option::setNumber("Mesh.Algorithm", 6);
  gmsh::option::setNumber("Mesh.RecombineAll", 1);
  gmsh::option::setNumber("Mesh.RecombinationAlgorithm", 1);
  gmsh::option::setNumber("Mesh.SubdivisionAlgorithm", 1);
  // The subdivision halves every element: ask Gmsh for twice the size.
  gmsh::option::setNumber("Mesh.MeshSizeMax", 2.0 * size);
  gmsh::option::setNumber("Mesh.MeshSizeFromCurvature", 12);
  {
    gmsh_detail::CapturedStdout quiet;  // Blossom prints warnings
    try {
      clock_.time([&] { gmsh::model::mesh::generate(2); });
    } catch (const std::string& e) {
      const std::string said = quiet.error_line();
      throw NoValidResultError(fmt::format("{}: meshing the source faces (Gmsh) failed: {}{}", topo_.file, e,
                                           said.empty() ? "" : " (" + said + ")"));
    }
  }
  for (int f : faces) {
    std::vector<std::size_t> tags;
    std::vector<double> coord, param;
    gmsh::model::mesh::getNodes(tags, coord, param, 2, f, /*includeBoundary=*/true, false);
    // With includeBoundary, Gmsh lists the boundary's nodes in an order that changes from run to
    // run (its entities by address): number ours by Gmsh's node tags, so the output is repeatable.
    std::vector<std::size_t> by_tag(tags.size());
    for (std::size_t k = 0; k < by_tag.size(); ++k) by_tag[k] = k;
    std::sort(by_tag.begin(), by_tag.end(), [&](std::size_t a, std::size_t b) { return tags[a] < tags[b]; });
    for (std::size_t k : by_tag)
      if (!gmsh_node_.count(tags[k]))
        gmsh_node_[tags[k]] = sz(nodes_.add(Vec3(coord[3 * k], coord[3 * k + 1], coord[3 * k + 2]))) + 1;
  }
  const auto ours = [&](std::size_t t) { return static_cast<Index>(gmsh_node_.at(t) - 1); };
  // Vertex nodes, then each curve's nodes sorted along it.
  std::set<int> curves;
  for (int f : faces)
    for (const CadLoop& l : topo_.faces.at(f).loops)
      for (const CadLoopCurve& c : l) curves.insert(c.curve);
  for (int c : curves) {
    const CadCurve& cc = topo_.curves.at(c);
    for (int v : {cc.start_vertex, cc.end_vertex}) {
      if (vertex_node_.count(v)) continue;
      std::vector<std::size_t> vt;
      std::vector<double> vx, vp;
      gmsh::model::mesh::getNodes(vt, vx, vp, 0, v, false, false);
      if (vt.empty())
        throw NoValidResultError(fmt::format("{}: Gmsh left CAD vertex {} without a node", topo_.file, v));
      vertex_node_[v] = ours(vt[0]);
    }
    std::vector<std::size_t> ct;
    std::vector<double> cx, cp;
    gmsh::model::mesh::getNodes(ct, cx, cp, 1, c, false, false);
    std::vector<double> t;
    if (!ct.empty()) clock_.time([&] { gmsh::model::getParametrization(1, c, cx, t); });
    std::vector<std::size_t> order(ct.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return t[a] < t[b]; });
    std::vector<Index> ids{vertex_node_.at(cc.start_vertex)};
    for (std::size_t k : order) ids.push_back(ours(ct[k]));
    ids.push_back(vertex_node_.at(cc.end_vertex));
    curve_nodes_[c] = std::move(ids);
  }
  for (int f : faces) {
    std::vector<std::size_t> et, en;
    gmsh::model::mesh::getElementsByType(2, et, en, f);
    if (!et.empty())
      throw NoValidResultError(
          fmt::format("{}: Gmsh left {} triangles on source face {}; the sweep needs quads only", topo_.file,
                      et.size(), f));
    gmsh::model::mesh::getElementsByType(3, et, en, f);
    if (et.empty())
      throw NoValidResultError(fmt::format("{}: Gmsh made no quads on source face {}", topo_.file, f));
    CapMesh cap;
    cap.from = "meshed";
    std::unordered_map<Index, Index> local;
    for (std::size_t e = 0; e < et.size(); ++e) {
      Quad q;
      for (int k = 0; k < 4; ++k) {
        const Index g = ours(en[4 * e + sz(k)]);
        auto [it, fresh] = local.try_emplace(g, static_cast<Index>(cap.nodes.size()));
        if (fresh) cap.nodes.push_back(g);
        q[sz(k)] = it->second;
      }
      cap.quads.push_back(q);
    }
    if (spec_.shape.source) optimise_cap(f, cap);
    caps_[f] = std::move(cap);
  }
}

void CadSweeper::optimise_cap(int face, const CapMesh& cap) {
  // Gmsh's quads are the source of every volume that sweeps from this face, and its worst ones
  // bound the hexes: raise them (interior nodes only: the boundary is shared with the curves and
  // linking faces) where the face is planar, before any volume uses it.
  std::vector<Vec3> p3;
  for (Index g : cap.nodes) p3.push_back(nodes_.x[sz(g)]);
  const Frame fr = plane_frame(p3, Vec3::UnitZ());
  double off = 0.0, extent = 0.0;
  for (const Vec3& p : p3) {
    off = std::max(off, std::abs((p - fr.o).dot(fr.n)));
    extent = std::max(extent, (p - fr.o).norm());
  }
  if (!(off <= 1e-9 * extent)) return;
  PolyMesh2 flat;
  for (const Vec3& p : p3) flat.points.push_back(fr.to2(p));
  Index negative = 0;
  for (const Quad& q : cap.quads) {
    const Face f = Face::quad(q[0], q[1], q[2], q[3]);
    flat.faces.push_back(f);
    if (signed_area(f, flat.points) < 0.0) ++negative;
  }
  if (negative == static_cast<Index>(cap.quads.size()))
    for (Face& f : flat.faces) f = Face::quad(f[0], f[3], f[2], f[1]);
  else if (negative > 0)
    return;
  for (const Face& f : flat.faces)
    if (!is_valid_element(f, flat.points)) return;
  const MeshTopology topo = build_topology(flat);
  std::vector<Index> fixed;
  for (Index v = 0; v < flat.n_vertices(); ++v)
    if (topo.is_boundary_vertex[sz(v)]) fixed.push_back(v);
  ShapeOptions o = spec_.shape.options;
  o.rest_level = false;  // the mesh is its own rest shape: judge it absolutely
  std::vector<Vec2> x = flat.points;
  const ShapeResult r = optimize_shape(flat, x, fixed, {}, o);
  if (r.moves == 0) return;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k] != flat.points[k]) nodes_.x[sz(cap.nodes[k])] = fr.to3(x[k]);
  out_.notes.push_back(
      fmt::format("source face {}: Gmsh's quads shape-optimised, min planar SJ {:.3f} -> {:.3f}", face,
                  r.min_sj_before, r.min_sj_after));
}

void CadSweeper::side_runs(const CadVolumeClass& c, const std::vector<Index>& band_layers) {
  for (const LinkingFace& l : c.linking)
    for (const CadLoop* run : {&l.right, &l.left}) {
      const Index L = band_layers[sz(l.band)];
      // Split L segments over the run's curves by length, at least one each.
      double total = 0.0;
      for (const CadLoopCurve& k : *run) total += arc(k.curve).length;
      std::vector<Index> segs;
      Index used = 0;
      for (std::size_t j = 0; j < run->size(); ++j) {
        Index s = j + 1 == run->size()
                      ? L - used
                      : std::max<Index>(
                            1, static_cast<Index>(std::lround(L * arc((*run)[j].curve).length / total)));
        segs.push_back(s);
        used += s;
      }
      if (L < static_cast<Index>(run->size()) || segs.back() < 1)
        throw NoValidResultError(
            fmt::format("volume '{}': {} layers cannot cover the {} curves of a side of face {}", c.name, L,
                        run->size(), l.face));
      for (std::size_t j = 0; j < run->size(); ++j) {
        const int cv = (*run)[j].curve;
        if (curve_nodes_.count(cv)) {
          if (static_cast<Index>(curve_nodes_[cv].size()) != segs[j] + 1)
            throw InvalidInputError(
                fmt::format("volume '{}': curve {} (a side of face {}) has {} segments from a neighbouring "
                            "volume but needs "
                            "{}: the layer counts of the volumes meeting there disagree",
                            c.name, cv, l.face, curve_nodes_[cv].size() - 1, segs[j]));
          continue;
        }
        std::vector<double> f;
        for (Index k = 0; k <= segs[j]; ++k) f.push_back(static_cast<double>(k) / segs[j]);
        place_on_curve(cv, f);
      }
    }
}

void CadSweeper::linking_grid(const LinkingFace& l, Index L, const std::string& vol) {
  if (grids_.count(l.face)) return;
  const std::string what = fmt::format("volume '{}', linking face {}", vol, l.face);
  const std::vector<Index> bottom = chain(l.bottom);
  const Index m = static_cast<Index>(bottom.size()) - 1;
  CadLoop top_rev;
  for (auto it = l.top.rbegin(); it != l.top.rend(); ++it) top_rev.push_back({it->curve, !it->reversed});
  // A closed curve's direction in a loop cannot be read from its end points, and Gmsh's signs are
  // not reliable for them on periodic faces: run it the way that follows the bottom (nearer).
  if (top_rev.size() == 1 &&
      topo_.curves.at(top_rev[0].curve).start_vertex == topo_.curves.at(top_rev[0].curve).end_vertex) {
    const int c = top_rev[0].curve;
    const ArcLength& a = arc(c);
    const std::vector<double> fb = fractions(bottom);
    double d[2] = {0.0, 0.0};
    for (int k = 1; k < 8; ++k) {
      const double f = k / 8.0;
      const std::size_t i = static_cast<std::size_t>(std::lower_bound(fb.begin(), fb.end(), f) - fb.begin());
      const Vec3 b = nodes_.x[sz(bottom[std::min(i, bottom.size() - 1)])];
      for (int dir = 0; dir < 2; ++dir)
        d[dir] += (clock_.curve_point(c, a.param_at(dir ? 1.0 - f : f)) - b).norm();
    }
    top_rev[0].reversed = d[1] < d[0];
  }
  if (!has_nodes(top_rev)) place_on_run(top_rev, fractions(bottom), what);
  const std::vector<Index> top = chain(top_rev);
  const std::vector<Index> right = chain(l.right);
  std::vector<Index> left = chain(l.left);
  std::reverse(left.begin(), left.end());
  if (static_cast<Index>(top.size()) != m + 1)
    throw NoValidResultError(fmt::format("{}: {} nodes along the source side but {} along the target side",
                                         what, m + 1, top.size()));
  if (static_cast<Index>(right.size()) != L + 1 || static_cast<Index>(left.size()) != L + 1)
    throw NoValidResultError(fmt::format("{}: its sides have {} and {} nodes, the volume {} layers", what,
                                         left.size(), right.size(), L));
  Grid g;
  g.m = m;
  g.L = L;
  g.ids.assign(sz((m + 1) * (L + 1)), -1);
  const auto at = [&](Index i, Index j) -> Index& { return g.ids[sz(j * (m + 1) + i)]; };
  for (Index i = 0; i <= m; ++i) {
    at(i, 0) = bottom[sz(i)];
    at(i, L) = top[sz(i)];
  }
  for (Index j = 0; j <= L; ++j) {
    at(0, j) = left[sz(j)];
    at(m, j) = right[sz(j)];
  }
  if (m >= 2 && L >= 2) {
    // Transfinite interpolation in the face's (u, v), unwrapped across a periodic seam.
    std::vector<Index> ring;  // boundary in loop order: bottom, right, top reversed, left reversed
    for (Index i = 0; i <= m; ++i) ring.push_back(at(i, 0));
    for (Index j = 1; j <= L; ++j) ring.push_back(at(m, j));
    for (Index i = m - 1; i >= 0; --i) ring.push_back(at(i, L));
    for (Index j = L - 1; j >= 1; --j) ring.push_back(at(0, j));
    std::vector<double> xyz, uv;
    for (Index id : ring)
      for (int k = 0; k < 3; ++k) xyz.push_back(nodes_.x[sz(id)][k]);
    clock_.time([&] { gmsh::model::getParametrization(2, l.face, xyz, uv); });
    std::vector<double> lo, hi;
    gmsh::model::getParametrizationBounds(2, l.face, lo, hi);
    double period[2] = {0.0, 0.0};
    for (int d = 0; d < 2; ++d) {
      // Periodic in this direction if the two ends of the parameter range meet.
      std::vector<double> a{lo[0], lo[1]}, b{lo[0], lo[1]}, pa, pb;
      a[sz(1 - d)] = b[sz(1 - d)] = 0.5 * (lo[sz(1 - d)] + hi[sz(1 - d)]);
      a[sz(d)] = lo[sz(d)];
      b[sz(d)] = hi[sz(d)];
      gmsh::model::getValue(2, l.face, a, pa);
      gmsh::model::getValue(2, l.face, b, pb);
      if (std::hypot(pa[0] - pb[0], pa[1] - pb[1], pa[2] - pb[2]) < 1e-9 * topo_.model_size)
        period[d] = hi[sz(d)] - lo[sz(d)];
    }
    std::vector<Vec2> p(ring.size());
    for (std::size_t k = 0; k < ring.size(); ++k) {
      p[k] = Vec2(uv[2 * k], uv[2 * k + 1]);
      if (k == 0) continue;
      for (int d = 0; d < 2; ++d)
        if (period[d] > 0.0) p[k][d] -= period[d] * std::round((p[k][d] - p[k - 1][d]) / period[d]);
    }
    std::map<Index, Vec2> uv_of;  // seam nodes appear twice: key by ring position instead
    std::vector<Vec2> B(sz(m + 1)), T(sz(m + 1)), Lf(sz(L + 1)), R(sz(L + 1));
    std::size_t k = 0;
    for (Index i = 0; i <= m; ++i) B[sz(i)] = p[k++];
    for (Index j = 1; j <= L; ++j) R[sz(j)] = p[k++];
    R[0] = B[sz(m)];
    T[sz(m)] = R[sz(L)];
    for (Index i = m - 1; i >= 0; --i) T[sz(i)] = p[k++];
    for (Index j = L - 1; j >= 1; --j) Lf[sz(j)] = p[k++];
    Lf[0] = B[0];
    Lf[sz(L)] = T[0];
    std::vector<double> xi(sz(m + 1));
    const std::vector<double> fb = fractions(bottom), ft = fractions(top);
    std::vector<double> q;
    for (Index j = 1; j < L; ++j)
      for (Index i = 1; i < m; ++i) {
        const double eta = static_cast<double>(j) / L;
        const double s = (1.0 - eta) * fb[sz(i)] + eta * ft[sz(i)];
        const Vec2 c = (1.0 - eta) * B[sz(i)] + eta * T[sz(i)] + (1.0 - s) * Lf[sz(j)] + s * R[sz(j)] -
                       ((1.0 - s) * (1.0 - eta) * B[0] + s * (1.0 - eta) * B[sz(m)] + (1.0 - s) * eta * T[0] +
                        s * eta * T[sz(m)]);
        q.push_back(c.x());
        q.push_back(c.y());
      }
    std::vector<double> x;
    clock_.time([&] { gmsh::model::getValue(2, l.face, q, x); });
    std::size_t n = 0;
    for (Index j = 1; j < L; ++j)
      for (Index i = 1; i < m; ++i, ++n) at(i, j) = nodes_.add(Vec3(x[3 * n], x[3 * n + 1], x[3 * n + 2]));
  } else {
    for (Index j = 1; j < L; ++j)
      for (Index i = 1; i < m; ++i) at(i, j) = nodes_.add(Vec3::Zero());  // unreachable: m < 2 or L < 2
  }
  grids_[l.face] = std::move(g);
}

void CadSweeper::surface_volume(std::size_t vi) {
  const CadVolumeClass& c = cls_.volumes[vi];
  const std::vector<Index> band_layers = split_layers(topo_, c, cls_.layers[vi]);
  std::vector<Index> band_start{0};
  for (Index b : band_layers) band_start.push_back(band_start.back() + b);
  const Index L = band_start.back();
  CadVolumeReport rep;
  rep.classification = c;
  rep.layers = L;
  if (band_layers.size() > 1) {
    std::string split;
    for (Index b : band_layers) split += fmt::format("{}{}", split.empty() ? "" : " + ", b);
    rep.notes.push_back(
        fmt::format("{} bands of side faces along the sweep: {} layers", band_layers.size(), split));
  }
  util::Stopwatch w;
  std::vector<const LinkingFace*> by_band;
  for (const LinkingFace& l : c.linking) by_band.push_back(&l);
  std::stable_sort(by_band.begin(), by_band.end(),
                   [](const LinkingFace* a, const LinkingFace* b) { return a->band < b->band; });
  side_runs(c, band_layers);
  for (const LinkingFace* l : by_band) linking_grid(*l, band_layers[sz(l->band)], c.name);
  const CapMesh& src = caps_.at(c.source);
  rep.source_mesh = src.from;
  const Index nl = static_cast<Index>(src.nodes.size());
  std::unordered_map<Index, Index> local_of;
  for (Index k = 0; k < nl; ++k) local_of[src.nodes[sz(k)]] = k;
  // Per band, each bottom node's column in a linking face grid; per band, bottom edge -> face.
  const std::size_t n_bands = band_layers.size();
  std::vector<std::unordered_map<Index, std::pair<int, Index>>> column(n_bands);
  std::vector<std::map<std::pair<Index, Index>, int>> edge_face(n_bands);
  for (const LinkingFace& l : c.linking) {
    const Grid& g = grids_.at(l.face);
    for (Index i = 0; i <= g.m; ++i) {
      column[sz(l.band)][g.ids[sz(i)]] = {l.face, i};
      if (i > 0) {
        const Index a = g.ids[sz(i - 1)], b = g.ids[sz(i)];
        edge_face[sz(l.band)][{std::min(a, b), std::max(a, b)}] = l.face;
      }
    }
  }
  // Rings: each source boundary node's column of nodes, band after band, source to target.
  std::vector<std::vector<Index>> ring(sz(nl));
  std::vector<Index> boundary;
  for (const auto& [id, col] : column[0]) {
    auto it = local_of.find(id);
    if (it == local_of.end())
      throw NoValidResultError(fmt::format(
          "volume '{}': node {} of linking face {} is not a node of the source mesh", c.name, id, col.first));
    std::vector<Index>& r = ring[sz(it->second)];
    r.push_back(id);
    for (std::size_t b = 0; b < n_bands; ++b) {
      auto at = column[b].find(r.back());
      if (at == column[b].end())
        throw NoValidResultError(
            fmt::format("volume '{}': node {} at the top of band {} starts no face of band {}", c.name,
                        r.back(), b - 1, b));
      const Grid& g = grids_.at(at->second.first);
      for (Index j = 1; j <= g.L; ++j) r.push_back(g.ids[sz(j * (g.m + 1) + at->second.second)]);
    }
    boundary.push_back(it->second);
  }
  std::sort(boundary.begin(), boundary.end());
  const auto ring_node = [&](Index k, Index j) { return ring[sz(k)][sz(j)]; };
  out_.times.linking += w.seconds();
  w.restart();

  // ---- the source mesh flattened, and the target boundary in the same plane ----
  Vec3 d_src = Vec3::Zero(), d_tgt = Vec3::Zero();
  std::vector<Vec3> src3(sz(nl)), tgt_b3;
  for (Index k = 0; k < nl; ++k) src3[sz(k)] = nodes_.x[sz(src.nodes[sz(k)])];
  for (Index k : boundary) {
    d_src += nodes_.x[sz(ring_node(k, 1))] - nodes_.x[sz(ring_node(k, 0))];
    d_tgt += nodes_.x[sz(ring_node(k, L))] - nodes_.x[sz(ring_node(k, L - 1))];
    tgt_b3.push_back(nodes_.x[sz(ring_node(k, L))]);
  }
  const Frame fs = plane_frame(src3, d_src), ft = plane_frame(tgt_b3, d_tgt);
  PolyMesh2 flat;
  for (const Vec3& p : src3) flat.points.push_back(fs.to2(p));
  std::vector<Quad> quads = src.quads;
  Index negative = 0;
  for (const Quad& q : quads) {
    const Face f = Face::quad(q[0], q[1], q[2], q[3]);
    if (signed_area(f, flat.points) < 0.0) ++negative;
  }
  if (negative == static_cast<Index>(quads.size()))
    for (Quad& q : quads) std::swap(q[1], q[3]);
  else if (negative > 0)
    throw NoValidResultError(
        fmt::format("volume '{}': the source face {} folds over when flattened onto its plane ({} of {} "
                    "quads turn over); "
                    "curved sources that are not a graph over a plane are not supported yet",
                    c.name, c.source, std::min<Index>(negative, static_cast<Index>(quads.size()) - negative),
                    quads.size()));
  for (const Quad& q : quads) flat.faces.push_back(Face::quad(q[0], q[1], q[2], q[3]));
  std::vector<Vec2> y;
  for (Index k : boundary) y.push_back(ft.to2(nodes_.x[sz(ring_node(k, L))]));
  const std::vector<Vec2> flat_boundary = [&] {
    std::vector<Vec2> v;
    for (Index k : boundary) v.push_back(flat.points[sz(k)]);
    return v;
  }();
  const Fit fit = fit_rotation(flat_boundary, y);
  std::vector<Vec2> handles;
  for (const Vec2& v : y) handles.push_back(fit.to_source(v));
  ProjectionResult proj;
  try {
    ShapeStage stage;
    stage.enabled = spec_.shape.optimize;
    stage.options = spec_.shape.options;
    stage.options.slide_boundary = false;
    proj =
        project_face(flat, boundary, handles, spec_.projection, spec_.deform, spec_.untangle, true, &stage);
  } catch (const NoValidResultError& e) {
    throw NoValidResultError(
        fmt::format("volume '{}': projecting the source face {} onto the target face {}: {}", c.name,
                    c.source, c.target, e.what()),
        e.element());
  }
  rep.projection = proj.report;

  // ---- the target mesh: boundary from the rings, interior placed on the CAD face ----
  CapMesh tgt;
  tgt.from = fmt::format("target of {}", c.name);
  tgt.quads = quads;
  tgt.nodes.assign(sz(nl), -1);
  for (Index k : boundary) tgt.nodes[sz(k)] = ring_node(k, L);
  std::vector<Index> inner;
  std::vector<double> xyz;
  for (Index k = 0; k < nl; ++k)
    if (tgt.nodes[sz(k)] < 0) {
      inner.push_back(k);
      const Vec3 p = ft.to3(fit.to_target(proj.positions[sz(k)]));
      for (int d = 0; d < 3; ++d) xyz.push_back(p[d]);
    }
  if (!inner.empty()) {
    std::vector<double> on, uv;
    clock_.time([&] { gmsh::model::getClosestPoint(2, c.target, xyz, on, uv); });
    std::string type;
    gmsh::model::getType(2, c.target, type);
    if (type != "Plane") {
      // Keep each node above its place in the plane: move the query along the normal, re-project.
      for (int it = 0; it < 4; ++it) {
        std::vector<double> q(xyz);
        for (std::size_t k = 0; k < inner.size(); ++k) {
          const Vec3 s(on[3 * k], on[3 * k + 1], on[3 * k + 2]);
          const double h = (s - ft.o).dot(ft.n);
          for (int d = 0; d < 3; ++d) q[3 * k + sz(d)] += h * ft.n[d];
        }
        clock_.time([&] { gmsh::model::getClosestPoint(2, c.target, q, on, uv); });
      }
    }
    for (std::size_t k = 0; k < inner.size(); ++k)
      tgt.nodes[sz(inner[k])] = nodes_.add(Vec3(on[3 * k], on[3 * k + 1], on[3 * k + 2]));
  }
  {
    // The caps' own quality, each in its best-fit plane (the target's orientation by its area sign).
    const auto planar_min = [&](const std::vector<Vec2>& x) {
      double area = 0.0;
      for (const Face& f : flat.faces) area += signed_area(f, x);
      double q = 1.0;
      for (const Face& f : flat.faces) {
        const Face g = area < 0.0 ? Face::quad(f[0], f[3], f[2], f[1]) : f;
        q = std::min(q, planar_scaled_jacobian(g, x));
      }
      return q;
    };
    std::vector<Vec2> end2;
    for (Index k = 0; k < nl; ++k) end2.push_back(ft.to2(nodes_.x[sz(tgt.nodes[sz(k)])]));
    rep.source_face_min_planar_sj = planar_min(flat.points);
    rep.end_face_min_planar_sj = planar_min(end2);
  }
  out_.times.projection += w.seconds();

  // What the volume stage reads, in a numbering of its own (ids in the group's mesh: run()).
  const std::size_t nq = quads.size();
  CadVolumeSurface v;
  v.volume = vi;
  v.layers = L;
  v.band_start = band_start;
  v.quads = quads;
  v.boundary = boundary;
  v.inner = inner;
  v.flat = flat.points;
  // Rim edges of the source quads, and per band the CAD face each one's side quads lie on, found
  // once rather than per layer.
  std::map<std::pair<Index, Index>, int> edge_count;
  for (const Quad& q : quads)
    for (int e = 0; e < 4; ++e) {
      const Index a = src.nodes[sz(q[sz(e)])], b = src.nodes[sz(q[sz((e + 1) % 4)])];
      ++edge_count[{std::min(a, b), std::max(a, b)}];
    }
  v.side_face.assign(n_bands * nq * 4, -1);
  for (std::size_t qi = 0; qi < nq; ++qi) {
    const Quad& q = quads[qi];
    for (int e = 0; e < 4; ++e) {
      const Index ka = q[sz(e)], kb = q[sz((e + 1) % 4)];
      const Index a = src.nodes[sz(ka)], b = src.nodes[sz(kb)];
      if (edge_count[{std::min(a, b), std::max(a, b)}] != 1) continue;
      for (std::size_t band = 0; band < n_bands; ++band) {
        const Index ra = ring_node(ka, band_start[band]), rb = ring_node(kb, band_start[band]);
        auto it = edge_face[band].find({std::min(ra, rb), std::max(ra, rb)});
        v.side_face[(band * nq + qi) * 4 + sz(e)] = it != edge_face[band].end() ? it->second : 0;
      }
    }
  }
  std::vector<Index>& store = surface_ids_.emplace_back();  // local node -> surface store
  std::unordered_map<Index, Index> local;
  const auto loc = [&](Index s) {
    auto [it, fresh] = local.try_emplace(s, static_cast<Index>(store.size()));
    if (fresh) store.push_back(s);
    return it->second;
  };
  for (Index k = 0; k < nl; ++k) v.source.push_back(loc(src.nodes[sz(k)]));
  for (Index k = 0; k < nl; ++k) v.target.push_back(loc(tgt.nodes[sz(k)]));
  for (Index k : boundary)
    for (Index j = 0; j <= L; ++j) v.rings.push_back(loc(ring_node(k, j)));
  rep.source_quads = static_cast<Index>(nq);
  rep.hexes = static_cast<Index>(nq) * L;
  v.report = std::move(rep);
  caps_[c.target] = std::move(tgt);
  out_.volumes.push_back(std::move(v));
  ends_.push_back(nodes_.x.size());
}

void CadSweeper::run(const std::vector<std::size_t>& vols) {
  const std::size_t nv = cls_.volumes.size();
  for (std::size_t i : vols) {
    const CadVolumeClass& c = cls_.volumes[i];
    if (!c.sweepable)
      throw InvalidInputError(
          fmt::format("{}: volume {} ('{}') cannot be swept: {}", topo_.file, c.volume, c.name, c.reason));
  }
  // A shared cap is meshed once: by Gmsh when it is a source only, else it is the target of the
  // volume before in the stack. Order: a volume after the one whose target is its source.
  std::map<int, std::size_t> target_of;
  for (std::size_t i : vols) {
    const int t = cls_.volumes[i].target;
    if (target_of.count(t))
      throw InvalidInputError(fmt::format(
          "{}: face {} is the target of both volume '{}' and volume '{}': sweep one of them the other way "
          "(choose its source)",
          topo_.file, t, cls_.volumes[target_of[t]].name, cls_.volumes[i].name));
    target_of[t] = i;
  }
  std::vector<int> meshed;
  std::vector<std::size_t> order;
  std::vector<bool> placed(nv, false);
  for (std::size_t i : vols)
    if (!target_of.count(cls_.volumes[i].source)) {
      meshed.push_back(cls_.volumes[i].source);
      order.push_back(i);
      placed[i] = true;
    }
  for (std::size_t k = 0; k < order.size(); ++k) {
    auto it = std::find_if(vols.begin(), vols.end(), [&](std::size_t j) {
      return cls_.volumes[j].source == cls_.volumes[order[k]].target;
    });
    if (it != vols.end() && !placed[*it]) {
      placed[*it] = true;
      order.push_back(*it);
    }
  }
  for (std::size_t i : vols)
    if (!placed[i])
      throw InvalidInputError(fmt::format(
          "{}: volume '{}' is part of a closed ring of stacked volumes; choose a source to break it",
          topo_.file, cls_.volumes[i].name));
  util::Stopwatch w;
  mesh_sources(meshed, cls_.size);
  out_.times.surface_meshing = w.seconds();
  const std::size_t sources_end = nodes_.x.size();
  for (std::size_t i : order) surface_volume(i);
  // The group's numbering is the one the volumes swept one after the other make: the source
  // faces' nodes, then per volume its surface nodes and then its interior nodes.
  gid_.assign(nodes_.x.size(), 0);
  for (std::size_t s = 0; s < sources_end; ++s) gid_[s] = static_cast<Index>(s);
  Index shift = 0, hex_at = 0;
  std::size_t start = sources_end;
  for (std::size_t i = 0; i < out_.volumes.size(); ++i) {
    CadVolumeSurface& v = out_.volumes[i];
    for (std::size_t s = start; s < ends_[i]; ++s) gid_[s] = static_cast<Index>(s) + shift;
    v.interior_first = static_cast<Index>(ends_[i]) + shift;
    if (v.layers >= 2) shift += static_cast<Index>(v.inner.size()) * (v.layers - 1);
    start = ends_[i];
    v.hex_first = hex_at;
    hex_at += static_cast<Index>(v.quads.size()) * v.layers;
    for (Index s : surface_ids_[i]) {
      v.x.push_back(nodes_.x[sz(s)]);
      v.id.push_back(gid_[sz(s)]);
    }
  }
  out_.n_nodes = static_cast<Index>(nodes_.x.size()) + shift;
  out_.n_hexes = hex_at;
  out_.x = std::move(nodes_.x);
  out_.id = gid_;
}

}  // namespace

CadVolumeInterior sweep_volume_interior(const CadSweepSpec& spec, const CadClassification& cls,
                                        const CadVolumeSurface& s) {
  if (s.volume >= cls.volumes.size() || s.layers < 1 || s.band_start.size() < 2 ||
      s.source.size() != s.flat.size() || s.target.size() != s.flat.size() ||
      s.rings.size() != s.boundary.size() * sz(s.layers + 1) || s.id.size() != s.x.size() ||
      s.side_face.size() != (s.band_start.size() - 1) * s.quads.size() * 4)
    throw Error(fmt::format("CAD sweep: the surface data of volume {} do not fit together", s.volume));
  {
    // Every index in range (the data may come from another process).
    const Index ns0 = static_cast<Index>(s.x.size()), nl0 = static_cast<Index>(s.source.size());
    const auto in = [](const std::vector<Index>& v, Index n) {
      return std::all_of(v.begin(), v.end(), [n](Index i) { return i >= 0 && i < n; });
    };
    bool ok = in(s.source, ns0) && in(s.target, ns0) && in(s.rings, ns0) && in(s.boundary, nl0) &&
              in(s.inner, nl0) && s.boundary.size() + s.inner.size() == s.source.size();
    for (const Quad& q : s.quads)
      for (Index i : q) ok = ok && i >= 0 && i < nl0;
    if (!ok)
      throw Error(fmt::format("CAD sweep: the surface data of volume {} index out of range", s.volume));
  }
  const CadVolumeClass& c = cls.volumes[s.volume];
  const Index L = s.layers;
  const Index nl = static_cast<Index>(s.source.size());
  const std::size_t n_bands = s.band_start.size() - 1;
  const std::vector<Index>& boundary = s.boundary;
  const std::vector<Index>& inner = s.inner;
  const std::vector<Quad>& quads = s.quads;
  CadVolumeInterior out;
  out.volume = s.volume;
  out.interior_first = s.interior_first;
  out.hex_first = s.hex_first;
  CadVolumeReport rep = s.report;
  rep.classification = c;
  // Local nodes: the surface's, then the interior ones as they are made.
  std::vector<Vec3> x = s.x;
  const Index ns = static_cast<Index>(x.size());
  const auto ring_at = [&](std::size_t b, Index j) { return s.rings[b * sz(L + 1) + sz(j)]; };
  const auto gid = [&](Index local) {
    return local < ns ? s.id[sz(local)] : s.interior_first + (local - ns);
  };
  PolyMesh2 flat;
  flat.points = s.flat;
  for (const Quad& q : quads) flat.faces.push_back(Face::quad(q[0], q[1], q[2], q[3]));
  std::vector<Vec2> flat_boundary;
  for (Index k : boundary) flat_boundary.push_back(flat.points[sz(k)]);
  util::Stopwatch w;

  // ---- interior layers: the linear blend, corrected by the rings' offset (affine part exact,
  // the rest spread by a Laplace solve over the source mesh) ----
  std::vector<std::vector<Index>> layer_ids(sz(L + 1), std::vector<Index>(sz(nl), -1));
  if (L >= 2) x.reserve(x.size() + inner.size() * sz(L - 1));
  for (Index k = 0; k < nl; ++k) {
    layer_ids[0][sz(k)] = s.source[sz(k)];
    layer_ids[sz(L)][sz(k)] = s.target[sz(k)];
  }
  for (Index j = 1; j < L; ++j)
    for (std::size_t b = 0; b < boundary.size(); ++b) layer_ids[sz(j)][sz(boundary[b])] = ring_at(b, j);
  const auto add = [&](const Vec3& p) {
    x.push_back(p);
    return static_cast<Index>(x.size() - 1);
  };
  const auto at_src = [&](Index k) -> Vec3 { return x[sz(s.source[sz(k)])]; };
  const auto at_tgt = [&](Index k) -> Vec3 { return x[sz(s.target[sz(k)])]; };
  if (L >= 2 && !inner.empty()) {
    std::vector<Index> slot(sz(nl), -1);
    for (std::size_t k = 0; k < inner.size(); ++k) slot[sz(inner[k])] = static_cast<Index>(k);
    std::vector<Eigen::Triplet<double>> trip;
    std::vector<std::vector<std::pair<Index, double>>> to_boundary(inner.size());
    std::set<std::pair<Index, Index>> edges;
    for (const Quad& q : quads)
      for (int e = 0; e < 4; ++e) {
        const Index a = q[sz(e)], b = q[sz((e + 1) % 4)];
        edges.insert({std::min(a, b), std::max(a, b)});
      }
    for (const auto& [a, b] : edges)
      for (auto [u, v] : {std::pair{a, b}, std::pair{b, a}}) {
        if (slot[sz(u)] < 0) continue;
        trip.emplace_back(slot[sz(u)], slot[sz(u)], 1.0);
        if (slot[sz(v)] >= 0)
          trip.emplace_back(slot[sz(u)], slot[sz(v)], -1.0);
        else
          to_boundary[sz(slot[sz(u)])].push_back({v, 1.0});
      }
    Eigen::SparseMatrix<double> A(static_cast<Index>(inner.size()), static_cast<Index>(inner.size()));
    A.setFromTriplets(trip.begin(), trip.end());
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
    if (ldlt.info() != Eigen::Success)
      throw NoValidResultError(
          fmt::format("volume '{}': the layer blend's Laplace system is singular", c.name));
    // Affine fit of the boundary offset over the flat source coordinates, by the 3 x 3 normal
    // equations in fixed-size types. (A dynamic-size Eigen decomposition here would be the same
    // template instance that libgmsh uses internally, and the dynamic linker lets Gmsh call ours:
    // under AddressSanitizer that mixes two builds' allocators.)
    Eigen::Matrix3d PtP = Eigen::Matrix3d::Zero();
    for (Index k : boundary) {
      const Eigen::Vector3d p(flat.points[sz(k)].x(), flat.points[sz(k)].y(), 1.0);
      PtP += p * p.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix3d> Pfit(PtP);
    for (Index j = 1; j < L; ++j) {
      const double t = static_cast<double>(j) / L;
      std::vector<Eigen::RowVector3d> D(boundary.size());
      Eigen::Matrix3d PtD = Eigen::Matrix3d::Zero();
      for (std::size_t b = 0; b < boundary.size(); ++b) {
        const Index k = boundary[b];
        const Vec3 blend = (1.0 - t) * at_src(k) + t * at_tgt(k);
        D[b] = (x[sz(ring_at(b, j))] - blend).transpose();
        const Eigen::Vector3d p(flat.points[sz(k)].x(), flat.points[sz(k)].y(), 1.0);
        PtD += p * D[b];
      }
      const Eigen::Matrix3d C = Pfit.solve(PtD);  // offset ≈ [x y 1]·C
      std::vector<double> resid_b(sz(nl) * 3, 0.0);
      for (std::size_t b = 0; b < boundary.size(); ++b) {
        const Index k = boundary[b];
        const Eigen::RowVector3d r =
            D[b] - Eigen::RowVector3d(flat.points[sz(k)].x(), flat.points[sz(k)].y(), 1.0) * C;
        for (int d = 0; d < 3; ++d) resid_b[sz(k) * 3 + sz(d)] = r[d];
      }
      Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(static_cast<Index>(inner.size()), 3);
      for (std::size_t si = 0; si < inner.size(); ++si)
        for (const auto& [v, wgt] : to_boundary[si])
          for (int d = 0; d < 3; ++d) rhs(static_cast<Index>(si), d) += wgt * resid_b[sz(v) * 3 + sz(d)];
      const Eigen::MatrixXd r = ldlt.solve(rhs);
      for (std::size_t si = 0; si < inner.size(); ++si) {
        const Index k = inner[si];
        const Vec3 blend = (1.0 - t) * at_src(k) + t * at_tgt(k);
        const Eigen::RowVector3d aff =
            Eigen::RowVector3d(flat.points[sz(k)].x(), flat.points[sz(k)].y(), 1.0) * C;
        layer_ids[sz(j)][sz(k)] = add(blend + aff.transpose() + r.row(static_cast<Index>(si)).transpose());
      }
    }
  }
  // A blend can fold where the rings turn or bend much between the ends: then each interior layer
  // is a projection of its own, with its ring as the hard handles (in the ring's plane; the
  // blend's height above that plane is kept).
  if (L >= 2 && !inner.empty()) {
    const auto inverted_in_volume = [&]() {
      std::vector<Hex> hs;
      for (Index j = 0; j < L; ++j)
        for (const Quad& q : quads) {
          Hex h;
          for (int k = 0; k < 4; ++k) {
            h[sz(k)] = layer_ids[sz(j)][sz(q[sz(k)])];
            h[sz(k + 4)] = layer_ids[sz(j + 1)][sz(q[sz(k)])];
          }
          hs.push_back(h);
        }
      Index n = 0;
      for (double v : hex_scaled_jacobians(x, hs))
        if (!(v > 0.0)) ++n;
      return n;
    };
    const bool always = spec.layers_method == LayersMethod::deform;
    if (const Index bad = always ? 0 : inverted_in_volume(); always || bad > 0) {
      if (!always)
        rep.notes.push_back(
            fmt::format("the layer blend left {} inverted hexes: every interior layer was "
                        "projected from its ring instead",
                        bad));
      for (Index j = 1; j < L; ++j) {
        std::vector<Vec3> ring3;
        Vec3 d = Vec3::Zero();
        for (std::size_t b = 0; b < boundary.size(); ++b) {
          ring3.push_back(x[sz(ring_at(b, j))]);
          d += x[sz(ring_at(b, j + 1))] - x[sz(ring_at(b, j - 1))];
        }
        const Frame fj = plane_frame(ring3, d);
        std::vector<Vec2> yj;
        for (const Vec3& p : ring3) yj.push_back(fj.to2(p));
        const Fit fj_fit = fit_rotation(flat_boundary, yj);
        std::vector<Vec2> hj;
        for (const Vec2& v : yj) hj.push_back(fj_fit.to_source(v));
        ProjectionResult pj;
        try {
          pj = project_face(flat, boundary, hj, spec.projection, spec.deform, spec.untangle, true);
        } catch (const NoValidResultError& e) {
          throw NoValidResultError(
              fmt::format("volume '{}': interior layer {} of {}: {}", c.name, j, L, e.what()), e.element());
        }
        for (Index k : inner) {
          Vec3& p = x[sz(layer_ids[sz(j)][sz(k)])];
          const double h = (p - fj.o).dot(fj.n);
          p = fj.to3(fj_fit.to_target(pj.positions[sz(k)])) + h * fj.n;
        }
      }
    }
  }
  out.times.layers = w.seconds();
  w.restart();

  // ---- hexes and groups, in the group's numbering ----
  const std::size_t nq = quads.size();
  const Index block = static_cast<Index>(s.volume);
  FaceGroup g_src{c.name + "_source", {}, {}, {}}, g_tgt{c.name + "_target", {}, {}, {}},
      g_side{c.name + "_side", {}, {}, {}};
  std::map<int, FaceGroup> by_face;
  const auto add_quad = [&](FaceGroup& g, const Hex& h, Index hex, int lf) {
    Quad q;
    for (int k = 0; k < 4; ++k) q[sz(k)] = h[sz(hex_local_faces[sz(lf)][sz(k)])];
    g.quads.push_back(q);
    g.hex.push_back(hex);
    g.local_face.push_back(lf);
  };
  std::vector<Hex> local_hexes;  // for the check, over x
  local_hexes.reserve(nq * sz(L));
  out.hexes.reserve(nq * sz(L));
  out.layer.reserve(nq * sz(L));
  std::size_t band = 0;
  for (Index j = 0; j < L; ++j) {
    while (band + 1 < n_bands && s.band_start[band + 1] <= j) ++band;
    for (std::size_t qi = 0; qi < nq; ++qi) {
      const Quad& q = quads[qi];
      Hex hl, h;
      for (int k = 0; k < 4; ++k) {
        hl[sz(k)] = layer_ids[sz(j)][sz(q[sz(k)])];
        hl[sz(k + 4)] = layer_ids[sz(j + 1)][sz(q[sz(k)])];
      }
      for (int k = 0; k < 8; ++k) h[sz(k)] = gid(hl[sz(k)]);
      const Index hex = s.hex_first + static_cast<Index>(out.hexes.size());
      local_hexes.push_back(hl);
      out.hexes.push_back(h);
      out.layer.push_back(j);
      if (j == 0) {
        add_quad(g_src, h, hex, 4);
        add_quad(by_face[c.source], h, hex, 4);
      }
      if (j == L - 1) {
        add_quad(g_tgt, h, hex, 5);
        add_quad(by_face[c.target], h, hex, 5);
      }
      for (int e = 0; e < 4; ++e) {
        const int f = s.side_face[(band * nq + qi) * 4 + sz(e)];
        if (f < 0) continue;
        add_quad(g_side, h, hex, e);
        if (f != 0) add_quad(by_face[f], h, hex, e);
      }
    }
  }
  for (auto& [f, g] : by_face) {
    out.face_tags.push_back(f);
    out.faces.push_back(std::move(g));
  }
  for (FaceGroup* g : {&g_src, &g_tgt, &g_side}) out.faces.push_back(std::move(*g));
  out.x.assign(x.begin() + ns, x.end());
  out.times.assembly = w.seconds();
  w.restart();

  // ---- the check: every hex's scaled Jacobian, the volume's worst and its layers ----
  out.scaled_jacobian = hex_scaled_jacobians(x, local_hexes);
  const std::vector<double>& sj = out.scaled_jacobian;
  Index inverted = 0, worst = -1;
  for (std::size_t k = 0; k < sj.size(); ++k) {
    if (!(sj[k] > 0.0)) ++inverted;
    if (worst < 0 || sj[k] < sj[sz(worst)]) worst = static_cast<Index>(k);
  }
  rep.min_scaled_jacobian = 2.0;
  rep.worst_hex = -1;
  for (std::size_t k = 0; k < sj.size(); ++k)
    if (sj[k] < rep.min_scaled_jacobian) {
      rep.min_scaled_jacobian = sj[k];
      rep.worst_hex = s.hex_first + static_cast<Index>(k);
    }
  const std::vector<Index> blocks(sj.size(), block);
  const LayerHexQuality lq = layer_hex_quality(sj, out.layer, blocks, block);
  rep.per_layer_min_sj = lq.min_sj;
  rep.per_layer_mean_sj = lq.mean_sj;
  rep.interior_layers_ok = lq.interior_ok;
  rep.worst_interior_layer = lq.worst_interior_layer;
  if (!lq.interior_ok) rep.notes.push_back(layer_quality_note(lq));
  out.times.check = w.seconds();
  if (inverted > 0)
    // Named within its volume: the same in a serial run and on any rank (docs/MPI.md).
    throw NoValidResultError(
        fmt::format(
            "{}: {} of {} hexes of volume '{}' are inverted (worst: its hex {}, layer {}, scaled Jacobian "
            "{:.3g}); try more layers or a smaller size",
            spec.file, inverted, sj.size(), c.name, worst, out.layer[sz(worst)], sj[sz(worst)]),
        worst);
  out.report = std::move(rep);
  return out;
}

CadSweepResult assemble_cad_group(CadGroupSurface&& s, std::vector<CadVolumeInterior>&& vols,
                                  const CadClassification& cls) {
  const auto broken = [](const std::string& what) {
    return Error(fmt::format("CAD sweep: a group's parts do not fit together: {}", what));
  };
  if (vols.size() != s.volumes.size())
    throw broken(fmt::format("{} volume interiors for {} volumes", vols.size(), s.volumes.size()));
  if (s.id.size() != s.x.size()) throw broken("surface nodes without ids");
  std::sort(vols.begin(), vols.end(),
            [](const CadVolumeInterior& a, const CadVolumeInterior& b) { return a.hex_first < b.hex_first; });
  CadSweepResult res;
  HexMesh& mesh = res.mesh;
  mesh.nodes.assign(sz(s.n_nodes), Vec3::Zero());
  for (std::size_t k = 0; k < s.x.size(); ++k) {
    if (s.id[k] < 0 || s.id[k] >= s.n_nodes) throw broken(fmt::format("surface node id {}", s.id[k]));
    mesh.nodes[sz(s.id[k])] = s.x[k];
  }
  std::vector<double> sj;
  sj.reserve(sz(s.n_hexes));
  for (std::size_t i = 0; i < vols.size(); ++i) {
    CadVolumeInterior& v = vols[i];
    if (v.volume != s.volumes[i].volume || v.hex_first != mesh.n_hexes() ||
        v.interior_first != s.volumes[i].interior_first || v.interior_first < 0 ||
        v.interior_first + static_cast<Index>(v.x.size()) > s.n_nodes ||
        v.scaled_jacobian.size() != v.hexes.size() || v.layer.size() != v.hexes.size() ||
        v.faces.size() != v.face_tags.size() + 3)
      throw broken(fmt::format("volume {}", v.volume));
    std::copy(v.x.begin(), v.x.end(), mesh.nodes.begin() + v.interior_first);
    for (const Hex& h : v.hexes)
      for (Index n : h)
        if (n < 0 || n >= s.n_nodes) throw broken(fmt::format("volume {}: node {}", v.volume, n));
    mesh.hexes.insert(mesh.hexes.end(), v.hexes.begin(), v.hexes.end());
    mesh.layer.insert(mesh.layer.end(), v.layer.begin(), v.layer.end());
    mesh.block.insert(mesh.block.end(), v.hexes.size(), static_cast<Index>(v.volume));
    for (std::size_t k = 0; k < v.face_tags.size(); ++k) {
      const int f = v.face_tags[k];
      // An interface is grouped by its first volume.
      if (std::find(res.surface_face.begin(), res.surface_face.end(), f) != res.surface_face.end()) continue;
      FaceGroup& g = v.faces[k];
      g.name = cls.topology.faces.at(f).name;
      mesh.surfaces.push_back(std::move(g));
      res.surface_face.push_back(f);
    }
    for (std::size_t k = v.face_tags.size(); k < v.faces.size(); ++k) {
      mesh.surfaces.push_back(std::move(v.faces[k]));
      res.surface_face.push_back(0);
    }
    sj.insert(sj.end(), v.scaled_jacobian.begin(), v.scaled_jacobian.end());
    res.volumes.push_back(std::move(v.report));
    res.times.layers += v.times.layers;
    res.times.assembly += v.times.assembly;
    res.times.check += v.times.check;
    v = CadVolumeInterior();  // freed as it is copied
  }
  if (mesh.n_hexes() != s.n_hexes) throw broken(fmt::format("{} hexes, not {}", mesh.n_hexes(), s.n_hexes));
  std::sort(res.volumes.begin(), res.volumes.end(), [](const CadVolumeReport& a, const CadVolumeReport& b) {
    return a.classification.volume < b.classification.volume;
  });
  // Nodes no hex uses would be dropped by nothing else: fail loudly (a bug, not a user error).
  std::vector<char> used(mesh.nodes.size(), 0);
  for (const Hex& h : mesh.hexes)
    for (Index v : h) used[sz(v)] = 1;
  for (std::size_t k = 0; k < used.size(); ++k)
    if (!used[k]) throw Error(fmt::format("CAD sweep: node {} is used by no hex", k));
  mesh.cell_fields.push_back(CellField{"scaled_jacobian", std::move(sj)});
  res.notes = std::move(s.notes);
  res.times.surface_meshing = s.times.surface_meshing;
  res.times.linking = s.times.linking;
  res.times.projection = s.times.projection;
  res.times.in_gmsh = s.times.in_gmsh;
  // The work in it (sweep_cad() times the whole pass instead; a split group's parts ran apart).
  res.times.total = res.times.surface_meshing + res.times.linking + res.times.projection + res.times.layers +
                    res.times.assembly + res.times.check;
  return res;
}

namespace {

/// Blocks are the classification's volumes, named; one volume is one unnamed block.
void name_blocks(HexMesh& mesh, const CadClassification& cls) {
  const std::size_t nv = cls.volumes.size();
  mesh.volume_name = nv == 1 ? cls.volumes[0].name : "volumes";
  mesh.block_names.clear();
  for (const CadVolumeClass& c : cls.volumes) mesh.block_names.push_back(c.name);
  if (nv == 1) {
    mesh.block.clear();
    mesh.block_names.clear();
  }
}

Index auto_layers(const CadTopology& topo, const CadVolumeClass& c, double size) {
  double length = 0.0;
  for (double x : band_lengths(topo, c)) length += x;
  const Index bands = static_cast<Index>(band_lengths(topo, c).size());
  return std::max<Index>(std::max<Index>(1, bands), static_cast<Index>(std::lround(length / size)));
}

/// One layer count per group of volumes that share side curves; the users' counts must agree.
void assign_layers(const CadSweepSpec& spec, CadClassification& cls) {
  const std::size_t nv = cls.volumes.size();
  util::DisjointSets sets(static_cast<Index>(nv));
  std::map<int, std::pair<std::size_t, int>> side_owner;  // side curve -> (volume, its linking face)
  std::vector<std::string> joins;                         // how the volumes are joined, for messages
  for (std::size_t i = 0; i < nv; ++i)
    for (const LinkingFace& l : cls.volumes[i].linking)
      for (const CadLoop* run : {&l.right, &l.left})
        for (const CadLoopCurve& k : *run) {
          auto [it, fresh] = side_owner.try_emplace(k.curve, std::pair{i, l.face});
          if (!fresh && it->second.first != i &&
              sets.find(static_cast<Index>(it->second.first)) != sets.find(static_cast<Index>(i))) {
            sets.unite(static_cast<Index>(it->second.first), static_cast<Index>(i));
            joins.push_back(fmt::format("'{}' (face {}) and '{}' (face {}) share side curve {}",
                                        cls.volumes[it->second.first].name, it->second.second,
                                        cls.volumes[i].name, l.face, k.curve));
          }
        }
  std::vector<Index> wanted(nv, 0);
  for (std::size_t i = 0; i < nv; ++i) {
    const CadVolumeClass& c = cls.volumes[i];
    Index given = spec.layers;
    for (const auto& [key, ch] : spec.volumes)
      if ((key == std::to_string(c.volume) || key == c.name) && ch.layers > 0) given = ch.layers;
    wanted[i] = given;
  }
  std::map<Index, Index> group_layers;
  std::map<Index, std::size_t> group_setter;
  for (std::size_t i = 0; i < nv; ++i) {
    if (!cls.volumes[i].sweepable) continue;
    const Index r = sets.find(static_cast<Index>(i));
    if (wanted[i] > 0) {
      auto it = group_layers.find(r);
      if (it != group_layers.end() && group_setter.count(r) && it->second != wanted[i]) {
        // Name a side curve the two share (when they meet directly, not through a chain of volumes).
        const std::size_t j = group_setter[r];
        const auto side_curves = [&](std::size_t v) {
          std::map<int, int> out;  // curve -> linking face
          for (const LinkingFace& l : cls.volumes[v].linking)
            for (const CadLoop* run : {&l.right, &l.left})
              for (const CadLoopCurve& k : *run) out.emplace(k.curve, l.face);
          return out;
        };
        const std::map<int, int> sj = side_curves(j), si = side_curves(i);
        std::string where;
        for (const auto& [curve, face] : si)
          if (auto m = sj.find(curve); m != sj.end()) {
            where = face == m->second
                        ? fmt::format(" (curve {}, a side of face {} in both)", curve, face)
                        : fmt::format(" (curve {}, a side of face {} in '{}' and of face {} in '{}')", curve,
                                      m->second, cls.volumes[j].name, face, cls.volumes[i].name);
            break;
          }
        throw InvalidInputError(fmt::format(
            "{}: layer counts conflict: volume '{}' asks for {} layers and volume '{}' for {}, but their "
            "sides are joined through shared linking faces{} (the volumes meeting along a shared edge must "
            "have the same number of layers)",
            cls.topology.file, cls.volumes[j].name, it->second, cls.volumes[i].name, wanted[i],
            where.empty() && !joins.empty() ? " (" + joins.front() + ")" : where));
      }
      group_layers[r] = wanted[i];
      group_setter[r] = i;
    }
  }
  for (std::size_t i = 0; i < nv; ++i) {
    if (!cls.volumes[i].sweepable) continue;
    const Index r = sets.find(static_cast<Index>(i));
    if (group_setter.count(r)) continue;
    group_layers[r] = std::max(group_layers[r], auto_layers(cls.topology, cls.volumes[i], cls.size));
  }
  cls.layers.assign(nv, 0);
  for (std::size_t i = 0; i < nv; ++i)
    if (cls.volumes[i].sweepable) cls.layers[i] = group_layers[sets.find(static_cast<Index>(i))];
}

/// The model's diagonal / 30, or smaller where a cap has a small loop (a pin, a hole): at least
/// 12 elements around every loop of every source and target.
double automatic_size(const CadClassification& cls) {
  double size = cls.topology.model_size / 30.0;
  for (const CadVolumeClass& c : cls.volumes) {
    if (!c.sweepable) continue;
    for (int f : {c.source, c.target})
      for (const CadLoop& loop : cls.topology.faces.at(f).loops) {
        double length = 0.0;
        for (const CadLoopCurve& k : loop) length += cls.topology.curves.at(k.curve).length;
        if (length > 0.0) size = std::min(size, length / 12.0);
      }
  }
  return size;
}

CadClassification classify_in_session(const CadSweepSpec& spec, GmshClock& clock) {
  check_cad_spec(spec);
  CadClassification cls;
  util::Stopwatch w;
  cls.notes.push_back(gmsh_detail::names_note(gmsh_detail::import_model(spec, clock)));
  cls.topology = gmsh_detail::read_topology(spec.file, clock);
  cls.import_seconds = w.seconds();
  w.restart();
  cls.volumes = classify_volumes(cls.topology, spec.volumes);
  cls.size = spec.size > 0.0 ? spec.size : automatic_size(cls);
  assign_layers(spec, cls);
  cls.classify_seconds = w.seconds();
  return cls;
}

template <class F>
auto in_gmsh(const std::string& file, F&& f) {
  std::lock_guard<std::mutex> lock(gmsh_detail::gmsh_mutex());
  gmsh_detail::GmshSession session;
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::string& e) {
    throw NoValidResultError(fmt::format("{}: the CAD kernel (Gmsh) failed: {}", file, e));
  }
}

}  // namespace

CadClassification classify_cad(const CadSweepSpec& spec) {
  return in_gmsh(spec.file, [&] {
    GmshClock clock;
    return classify_in_session(spec, clock);
  });
}

HighOrderReport CadSweeper::second_order(HexMesh& mesh, HexElement element) {
  auto key = [](Index a, Index b) {
    if (a > b) std::swap(a, b);
    return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
  };
  std::unordered_map<std::uint64_t, std::pair<int, int>> on;  // edge -> (dim, tag); curves win
  std::map<std::array<Index, 4>, int> face_on;                // sorted corners -> CAD surface
  auto surface_quad = [&](const std::array<Index, 4>& q, int tag) {
    for (int k = 0; k < 4; ++k) on.emplace(key(q[sz(k)], q[sz((k + 1) % 4)]), std::make_pair(2, tag));
    std::array<Index, 4> s = q;
    std::sort(s.begin(), s.end());
    face_on.emplace(s, tag);
  };
  const auto g = [&](Index s) { return gid_[sz(s)]; };  // the store's ids in the group's mesh
  for (const auto& [curve, ids] : curve_nodes_)
    for (std::size_t k = 1; k < ids.size(); ++k) on[key(g(ids[k - 1]), g(ids[k]))] = {1, curve};
  for (const auto& [face, cap] : caps_)
    for (const Quad& q : cap.quads)
      surface_quad(
          {g(cap.nodes[sz(q[0])]), g(cap.nodes[sz(q[1])]), g(cap.nodes[sz(q[2])]), g(cap.nodes[sz(q[3])])},
          face);
  for (const auto& [face, grid] : grids_)
    for (Index j = 0; j < grid.L; ++j)
      for (Index i = 0; i < grid.m; ++i) {
        auto at = [&](Index ii, Index jj) { return g(grid.ids[sz(jj * (grid.m + 1) + ii)]); };
        surface_quad({at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}, face);
      }
  auto project = [&](int dim, int tag, const Vec3& p) {
    std::vector<double> xyz{p.x(), p.y(), p.z()}, out, uv;
    clock_.time([&] { gmsh::model::getClosestPoint(dim, tag, xyz, out, uv); });
    return out.size() == 3 ? Vec3(out[0], out[1], out[2]) : p;
  };
  HighOrderPlacement place;
  const std::vector<Vec3>& x = mesh.nodes;
  place.edge = [&](Index a, Index b) -> std::optional<Vec3> {
    const auto it = on.find(key(a, b));
    if (it == on.end()) return std::nullopt;
    return project(it->second.first, it->second.second, 0.5 * (x[sz(a)] + x[sz(b)]));
  };
  place.face = [&](const std::array<Index, 4>& c, const Vec3& coons) -> std::optional<Vec3> {
    std::array<Index, 4> s = c;
    std::sort(s.begin(), s.end());
    const auto it = face_on.find(s);
    if (it == face_on.end()) return std::nullopt;
    return project(2, it->second, coons);
  };
  return elevate_hex_order(mesh, element, place);
}

namespace {

/// One group's pass: a fresh sweeper (fresh node store) over a cleared Gmsh mesh, so the group's
/// mesh does not depend on what else ran in this process; then its hexes are checked and, for
/// hex20 / hex27, given their mid nodes. Blocks are the classification's volume indices.
CadSweepResult sweep_one_group(const CadSweepSpec& spec, CadClassification& cls,
                               const std::vector<std::size_t>& vols, GmshClock& clock) {
  util::Stopwatch total;
  const double in_gmsh_before = clock.seconds;
  gmsh::model::mesh::clear();
  CadGroupSurface surface;
  CadSweeper sweeper(spec, cls, surface, clock);
  sweeper.run(vols);
  // The volume stages, in stack order (the first failing volume is the one reported).
  std::vector<CadVolumeInterior> interiors;
  for (const CadVolumeSurface& v : surface.volumes) interiors.push_back(sweep_volume_interior(spec, cls, v));
  CadSweepResult res = assemble_cad_group(std::move(surface), std::move(interiors), cls);
  if (spec.element != HexElement::hex8) {
    util::Stopwatch h;
    res.high_order = sweeper.second_order(res.mesh, spec.element);
    res.times.assembly += h.seconds();
  }
  res.times.in_gmsh = clock.seconds - in_gmsh_before;
  res.times.total = total.seconds();
  return res;
}

/// The surface stage alone (CadSweepSession::sweep_group_surfaces).
CadGroupSurface group_surfaces(const CadSweepSpec& spec, CadClassification& cls,
                               const std::vector<std::size_t>& vols, GmshClock& clock) {
  const double in_gmsh_before = clock.seconds;
  gmsh::model::mesh::clear();
  CadGroupSurface surface;
  CadSweeper sweeper(spec, cls, surface, clock);
  sweeper.run(vols);
  surface.times.in_gmsh = clock.seconds - in_gmsh_before;
  return surface;
}

/// Adds the figures of one group's pass to the whole run's.
void add_times(CadSweepTimes& t, const CadSweepTimes& g) {
  t.surface_meshing += g.surface_meshing;
  t.linking += g.linking;
  t.projection += g.projection;
  t.layers += g.layers;
  t.assembly += g.assembly;
  t.check += g.check;
  t.in_gmsh += g.in_gmsh;
  t.total += g.total;
}

}  // namespace

CadSweepResult concatenate_cad_results(std::vector<CadSweepResult>&& parts, const CadClassification& cls) {
  CadSweepResult out;
  out.classification = cls;
  out.notes = cls.notes;  // the import's first
  out.times.import = cls.import_seconds;
  out.times.classify = cls.classify_seconds;
  out.times.total = cls.import_seconds + cls.classify_seconds;
  HexMesh& m = out.mesh;
  if (!parts.empty()) {
    m.nodes_per_hex = parts.front().mesh.nodes_per_hex;
    out.high_order.element = parts.front().high_order.element;
  }
  // Second-order meshes keep their corner nodes first (HexMesh): every part's corners, then every
  // part's mid nodes. A part's corners are the nodes its linear hexes use: 0 .. nc - 1.
  std::vector<Index> n_corner(parts.size()), corner_at(parts.size()), mid_at(parts.size());
  Index corners = 0, mids = 0;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    const HexMesh& pm = parts[p].mesh;
    if (pm.nodes_per_hex != m.nodes_per_hex)
      throw InvalidInputError("CAD sweep: the groups' meshes have different kinds of hexahedra");
    Index nc = 0;
    if (pm.nodes_per_hex == 8)
      nc = pm.n_nodes();
    else
      for (const Hex& h : pm.hexes)
        for (Index v : h) nc = std::max(nc, v + 1);
    n_corner[p] = nc;
    corner_at[p] = corners;
    mid_at[p] = mids;
    corners += nc;
    mids += pm.n_nodes() - nc;
  }
  m.nodes.resize(sz(corners + mids));
  Index hex_at = 0;
  for (std::size_t p = 0; p < parts.size(); ++p) {
    CadSweepResult& r = parts[p];
    HexMesh& pm = r.mesh;
    const Index nc = n_corner[p], ca = corner_at[p], ma = corners + mid_at[p];
    const auto node = [&](Index v) { return v < nc ? ca + v : ma + (v - nc); };
    for (Index v = 0; v < pm.n_nodes(); ++v) m.nodes[sz(node(v))] = pm.nodes[sz(v)];
    for (Hex h : pm.hexes) {
      for (Index& v : h) v = node(v);
      m.hexes.push_back(h);
    }
    for (Hex27 h : pm.hexes2) {
      for (Index& v : h) v = node(v);
      m.hexes2.push_back(h);
    }
    m.layer.insert(m.layer.end(), pm.layer.begin(), pm.layer.end());
    m.block.insert(m.block.end(), pm.block.begin(), pm.block.end());
    for (FaceGroup& g : pm.surfaces) {
      for (Quad& q : g.quads)
        for (Index& v : q) v = node(v);
      for (Index& h : g.hex) h += hex_at;
      m.surfaces.push_back(std::move(g));
    }
    out.surface_face.insert(out.surface_face.end(), r.surface_face.begin(), r.surface_face.end());
    for (NodeGroup& g : pm.node_sets) {
      for (Index& v : g.nodes) v = node(v);
      m.node_sets.push_back(std::move(g));
    }
    for (CellField& f : pm.cell_fields) {
      auto it = std::find_if(m.cell_fields.begin(), m.cell_fields.end(),
                             [&](const CellField& x) { return x.name == f.name; });
      if (it == m.cell_fields.end()) {
        if (p != 0) throw InvalidInputError("CAD sweep: the groups' meshes have different cell fields");
        m.cell_fields.push_back(std::move(f));
      } else {
        it->values.insert(it->values.end(), f.values.begin(), f.values.end());
      }
    }
    for (CadVolumeReport& v : r.volumes) {
      if (v.worst_hex >= 0) v.worst_hex += hex_at;
      out.volumes.push_back(std::move(v));
    }
    add_times(out.times, r.times);
    out.notes.insert(out.notes.end(), r.notes.begin(), r.notes.end());
    HighOrderReport& ho = out.high_order;
    ho.mid_edge_nodes += r.high_order.mid_edge_nodes;
    ho.curved_edges += r.high_order.curved_edges;
    ho.curved_faces += r.high_order.curved_faces;
    ho.straightened_hexes += r.high_order.straightened_hexes;
    ho.nonpositive_hexes += r.high_order.nonpositive_hexes;
    ho.min_jacobian_ratio = std::min(ho.min_jacobian_ratio, r.high_order.min_jacobian_ratio);
    hex_at += pm.n_hexes();
  }
  for (const CellField& f : m.cell_fields)
    if (static_cast<Index>(f.values.size()) != m.n_hexes())
      throw InvalidInputError(fmt::format("CAD sweep: cell field '{}' is missing in a group", f.name));
  std::sort(out.volumes.begin(), out.volumes.end(), [](const CadVolumeReport& a, const CadVolumeReport& b) {
    return a.classification.volume < b.classification.volume;
  });
  name_blocks(m, cls);
  if (out.high_order.element != HexElement::hex8 && out.high_order.straightened_hexes > 0)
    out.notes.push_back(
        fmt::format("{}: {} hexes folded at a Gauss point with their curved mid nodes and "
                    "were kept straight",
                    hex_element_name(out.high_order.element), out.high_order.straightened_hexes));
  return out;
}

struct CadSweepSession::Impl {
  std::unique_lock<std::mutex> lock{gmsh_detail::gmsh_mutex()};
  gmsh_detail::GmshSession session;
  CadSweepSpec spec;
  CadClassification cls;
  std::vector<CadSweepGroup> groups;
  GmshClock clock;
};

template <class F>
auto CadSweepSession::guarded(F&& f) const {
  try {
    return f();
  } catch (const Error&) {
    throw;
  } catch (const std::string& e) {
    throw NoValidResultError(fmt::format("{}: the CAD kernel (Gmsh) failed: {}", impl_->spec.file, e));
  }
}

CadSweepSession::CadSweepSession(const CadSweepSpec& spec) : impl_(std::make_unique<Impl>()) {
  impl_->spec = spec;
  guarded([&] {
    impl_->cls = classify_in_session(impl_->spec, impl_->clock);
    impl_->groups = cad_sweep_groups(impl_->cls);
    return 0;
  });
}

CadSweepSession::~CadSweepSession() = default;

const CadClassification& CadSweepSession::classification() const {
  return impl_->cls;
}

const std::vector<CadSweepGroup>& CadSweepSession::groups() const {
  return impl_->groups;
}

void CadSweepSession::check_sweepable() const {
  for (const CadVolumeClass& c : impl_->cls.volumes)
    if (!c.sweepable)
      throw InvalidInputError(fmt::format("{}: volume {} ('{}') cannot be swept: {}",
                                          impl_->cls.topology.file, c.volume, c.name, c.reason));
}

const std::vector<std::size_t>& CadSweepSession::group_volumes(std::size_t group) const {
  if (group >= impl_->groups.size())
    throw InvalidInputError(
        fmt::format("{}: no group {} (the model has {})", impl_->spec.file, group, impl_->groups.size()));
  return impl_->groups[group].volumes;
}

CadSweepResult CadSweepSession::sweep_group(std::size_t group) {
  const std::vector<std::size_t>& vols = group_volumes(group);
  return guarded([&] { return sweep_one_group(impl_->spec, impl_->cls, vols, impl_->clock); });
}

CadGroupSurface CadSweepSession::sweep_group_surfaces(std::size_t group) {
  const std::vector<std::size_t>& vols = group_volumes(group);
  return guarded([&] { return group_surfaces(impl_->spec, impl_->cls, vols, impl_->clock); });
}

const CadSweepSpec& CadSweepSession::spec() const {
  return impl_->spec;
}

CadSweepResult CadSweepSession::sweep_groups(std::span<const std::size_t> groups) {
  std::vector<CadSweepResult> parts;
  for (std::size_t g : groups) parts.push_back(sweep_group(g));
  CadSweepResult res = concatenate_cad_results(std::move(parts), impl_->cls);
  res.times.in_gmsh = impl_->clock.seconds;  // with the import's share
  return res;
}

CadSweepResult sweep_cad(const CadSweepSpec& spec) {
  util::Stopwatch total;
  CadSweepSession session(spec);
  session.check_sweepable();
  std::vector<std::size_t> all(session.groups().size());
  for (std::size_t g = 0; g < all.size(); ++g) all[g] = g;
  CadSweepResult res = session.sweep_groups(all);
  res.times.total = total.seconds();
  return res;
}

}  // namespace rigidsweep
