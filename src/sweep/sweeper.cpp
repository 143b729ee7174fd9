#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <rigidsweep/error.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/quality/planar.hpp>
#include <rigidsweep/sweep/hex_assembly.hpp>
#include <rigidsweep/sweep/outline.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <unordered_set>

#include "high_order_stream.hpp"
#include "util/index.hpp"
#include "util/stopwatch.hpp"

namespace rigidsweep {
namespace {

/// The meshed source is optimised up to this scaled Jacobian: its worst elements bound the first
/// layer, the many at 0.8–0.9 do not (measured: 0.9 cost twice the time for the same hexes).
constexpr double kSourceGood = 0.8;

using util::sz;

using util::now_seconds;

PolyMesh2 drop_tags(PolyMesh2 m) {
  // Tags of a file do not survive a sweep (the hex mesh numbers its own nodes).
  m.point_ids.clear();
  m.face_ids.clear();
  return m;
}

}  // namespace

struct Sweeper::Impl {
  SweepSpec spec;
  SweepOptions options;
  SweepTimes times;
  std::vector<std::string> notes;
  std::optional<PolyMesh2> source;
  std::optional<MeshTopology> topo;
  std::optional<Correspondence> corr;
  std::optional<ProjectionResult> proj;
  std::optional<LayerStack> layers;

  void check_axis() {
    check_revolve_axis(spec.path, source->points, "source node");
    for (std::size_t l = 0; l < spec.target.loops.size(); ++l)
      check_revolve_axis(spec.path, spec.target.loops[l], fmt::format("target.loops[{}] point", l));
    if (spec.target.mesh) check_revolve_axis(spec.path, spec.target.mesh->points, "target mesh node");
  }

  const PolyMesh2& get_source() {
    if (source) return *source;
    const double t0 = now_seconds();
    PolyMesh2 m;
    if (spec.source.mesh) {
      m = drop_tags(*spec.source.mesh);
    } else {
      if (!options.outline_mesher)
        throw InvalidInputError(
            "source.loops needs outline meshing, but this build has no outline meshing (Gmsh): give "
            "source.mesh "
            "instead, or rebuild with the Gmsh SDK (RIGIDSWEEP_WITH_GMSH)");
      m = drop_tags(options.outline_mesher(spec.source.loops, spec.source.size));
      notes.push_back(
          fmt::format("source outline meshed into {} quads ({} nodes)", m.n_faces(), m.n_vertices()));
    }
    ValidationReport vr;
    try {
      vr = validate_mesh(m);
    } catch (const InvalidMeshError& e) {
      throw InvalidMeshError(fmt::format("source face ({}): {}", spec.source.name, e.what()), e.element(),
                             e.vertex());
    }
    for (const auto& note : vr.notes) notes.push_back("source: " + note);
    for (Index f = 0; f < m.n_faces(); ++f)
      if (m.faces[sz(f)].size() != 4)
        throw InvalidInputError(fmt::format(
            "element {} of the source face ({}) is a triangle: sweeping needs an all-quad source mesh", f,
            spec.source.name));
    MeshTopology t = build_topology(m);
    if (t.n_components != 1)
      throw InvalidInputError(fmt::format(
          "the source face has {} connected parts; sweep one connected section at a time", t.n_components));
    if (!spec.source.mesh && spec.shape.source && inverted_elements(m, m.points).empty()) {
      // The mesher's quads are ours to improve (a given mesh is not): their worst bound every hex
      // of the first layer. Interior nodes only: the boundary nodes lie on the user's outline.
      std::vector<Index> fixed;
      for (Index v = 0; v < m.n_vertices(); ++v)
        if (t.is_boundary_vertex[sz(v)]) fixed.push_back(v);
      ShapeOptions o = spec.shape.options;
      o.rest_level = false;
      o.good = std::min(o.good, kSourceGood);
      std::vector<Vec2> x = m.points;
      const ShapeResult r = optimize_shape(m, x, fixed, {}, o);
      m.points = std::move(x);
      notes.push_back(fmt::format("source quads shape-optimised: min planar SJ {:.3f} -> {:.3f}",
                                  r.min_sj_before, r.min_sj_after));
    }
    source = std::move(m);
    topo = std::move(t);
    check_axis();
    times.meshing = now_seconds() - t0;
    return *source;
  }

  const Correspondence& get_corr() {
    if (corr) return *corr;
    get_source();
    const double t0 = now_seconds();
    if (spec.target.mesh) {
      PolyMesh2 tm = drop_tags(*spec.target.mesh);
      try {
        validate_mesh(tm);
      } catch (const InvalidMeshError& e) {
        throw InvalidMeshError(fmt::format("target face ({}): {}", spec.target.name, e.what()), e.element(),
                               e.vertex());
      }
      corr = match_boundaries_to_mesh(*source, *topo, tm, spec.target.hole_matching, spec.correspondence);
    } else {
      corr =
          match_boundaries(*source, *topo, spec.target.loops, spec.target.hole_matching, spec.correspondence);
    }
    times.correspondence = now_seconds() - t0;
    return *corr;
  }

  const ProjectionResult& get_proj() {
    if (proj) return *proj;
    get_corr();
    const double t0 = now_seconds();
    ShapeStage stage;
    stage.enabled = spec.shape.optimize;
    stage.options = spec.shape.options;
    // A target mesh fixes its boundary nodes; an outline lets them slide between the corners.
    if (spec.target.loops.empty()) stage.options.slide_boundary = false;
    for (const LoopCorrespondence& l : corr->loops) stage.sliding.push_back({l.nodes, l.target_outline});
    for (const CornerReport& c : corr->corners)
      if (c.target_vertex >= 0 && c.source_node >= 0) stage.fixed.push_back(c.source_node);
    proj = project_face(*source, corr->boundary_nodes, corr->boundary_targets, spec.projection, spec.deform,
                        spec.untangle, true, &stage);
    times.projection = now_seconds() - t0;
    return *proj;
  }

  void finish_result(SweepResult& r, LayersMethod method, const std::vector<LayersMethod>& tried,
                     const std::vector<LayerReport>& reports, const std::string& layer_note);

  // `deform` layers repeat the projection's energy (the plain affine projection has none: paper).
  DeformOptions layer_deform_options() const {
    DeformOptions lo = spec.deform;
    lo.method = spec.projection == ProjectionMethod::arap      ? Method::arap
                : spec.projection == ProjectionMethod::laplace ? Method::laplace
                                                               : Method::paper;
    return lo;
  }

  const LayerStack& get_layers() {
    if (layers) return *layers;
    get_proj();
    const double t0 = now_seconds();
    layers = build_layers(*source, corr->boundary_nodes, proj->boundary_positions, proj->positions, spec.path,
                          spec.layers_method, layer_deform_options(), spec.untangle);
    times.layers = now_seconds() - t0;
    return *layers;
  }
};

Sweeper::Sweeper(SweepSpec spec, SweepOptions options) : impl_(std::make_unique<Impl>()) {
  check_spec(spec);
  impl_->spec = std::move(spec);
  impl_->options = std::move(options);
}
Sweeper::~Sweeper() = default;
Sweeper::Sweeper(Sweeper&&) noexcept = default;
Sweeper& Sweeper::operator=(Sweeper&&) noexcept = default;

const SweepSpec& Sweeper::spec() const noexcept {
  return impl_->spec;
}
const PolyMesh2& Sweeper::source() {
  return impl_->get_source();
}
const MeshTopology& Sweeper::topology() {
  impl_->get_source();
  return *impl_->topo;
}
const Correspondence& Sweeper::correspondence() {
  return impl_->get_corr();
}
const ProjectionResult& Sweeper::projection() {
  return impl_->get_proj();
}
const LayerStack& Sweeper::layers() {
  return impl_->get_layers();
}

namespace {

double min_sj(const PolyMesh2& m, std::span<const Vec2> x, Index& worst) {
  double q = 1.0;
  for (Index f = 0; f < m.n_faces(); ++f) {
    const double v = planar_scaled_jacobian(m.faces[sz(f)], x);
    if (v < q) q = v, worst = f;
  }
  return q;
}

void fill_ceiling(const PolyMesh2& source, const MeshTopology& topo, const Correspondence& corr,
                  std::span<const Vec2> end, SweepResult& r) {
  QualityCeiling& c = r.ceiling;
  r.corner_quality.clear();
  for (std::size_t i = 0; i < corr.corners.size(); ++i) {
    const CornerReport& cr = corr.corners[i];
    CornerQuality q;
    q.k = cr.source_elements;
    if (cr.target_vertex >= 0 && q.k > 0) {
      q.theta_over_k_deg = cr.target_angle_deg / static_cast<double>(q.k);
      q.ceiling = std::clamp(std::sin(q.theta_over_k_deg * std::numbers::pi / 180.0), -1.0, 1.0);
      if (q.ceiling < c.worst_corner_ceiling)
        c.worst_corner_ceiling = q.ceiling, c.worst_corner = static_cast<Index>(i);
    }
    q.achieved = 1.0;
    if (cr.source_node >= 0)
      for (Index f : topo.vertex_faces[sz(cr.source_node)])
        q.achieved = std::min(q.achieved, planar_scaled_jacobian(source.faces[sz(f)], end));
    r.corner_quality.push_back(q);
  }
  Index ws = -1, we = -1;
  c.source_min_sj = min_sj(source, source.points, ws);
  c.end_face_min_sj = min_sj(source, end, we);
  c.bound = std::min(c.worst_corner_ceiling, c.source_min_sj);
  if (!r.hexes.done) {
    c.within = true;
    return;
  }
  c.min_hex_sj = r.hexes.min_scaled_jacobian;
  // The rule: the hexes within 0.05 of the worst corner's ceiling, or a reason.
  c.within = c.min_hex_sj >= c.worst_corner_ceiling - 0.05;
  if (c.within) return;
  if (c.source_min_sj < c.worst_corner_ceiling - 0.05 && c.source_min_sj - 0.05 <= c.min_hex_sj)
    c.reason = fmt::format(
        "the source face's own worst quad {} (planar scaled Jacobian {:.3f}) bounds the layers next to it",
        ws, c.source_min_sj);
  else if (c.end_face_min_sj < c.bound - 0.05)
    c.reason = fmt::format(
        "the end face's worst element {} (planar scaled Jacobian {:.3f}) is below what the corners allow "
        "({:.3f}): the projection and the shape optimisation stopped short of it there",
        we, c.end_face_min_sj, c.bound);
  else
    c.reason = fmt::format(
        "both end faces reach {:.3f} or better, but hex {} (layer {}) has {:.3f}: its side edges lean "
        "between "
        "the layers (the section changes faster than the sweep advances); a longer path or more layers "
        "near the change lowers the lean",
        std::min(c.end_face_min_sj, c.source_min_sj), r.hexes.worst_hex, r.hexes.worst_layer, c.min_hex_sj);
}

/// Second-order nodes of a swept mesh: an edge along the path (node j of layers k and k + 1) gets
/// the mean of its two section positions placed by the path's frame at the half-layer parameter
/// (on the arc of a revolve, the midpoint of an extrusion); edges within a layer stay straight.
HighOrderReport make_second_order(HexMesh& mesh, const SweepSpec& spec, const LayerStack& layers, Index n) {
  std::vector<double> t;
  const std::size_t L = layers.t.size() - 1;
  for (std::size_t k = 0; k < L; ++k) {
    t.push_back(layers.t[k]);
    t.push_back(0.5 * (layers.t[k] + layers.t[k + 1]));
  }
  t.push_back(layers.t.back());
  // One call for all: a guide's frames are propagated through every parameter asked for.
  const std::vector<SectionFrame> frames = path_frames(spec.path, t);
  HighOrderPlacement place;
  place.edge = [&](Index a, Index b) -> std::optional<Vec3> {
    if (a > b) std::swap(a, b);
    if (b - a != n || n <= 0) return std::nullopt;
    const std::size_t k = sz(a / n), j = sz(a % n);
    const Vec2 mid = 0.5 * (layers.positions[k][j] + layers.positions[k + 1][j]);
    return frames[2 * k + 1].map(mid);
  };
  return elevate_hex_order(mesh, spec.element, place);
}

[[noreturn]] void throw_inverted(const HexCheck& c, Index n_hexes) {
  throw NoValidResultError(
      fmt::format(
          "hex assembly: {} of {} hexes are inverted although every layer is valid in its plane (worst: "
          "hex {} in layer {}, centroid ({:.4g}, {:.4g}, {:.4g}), scaled Jacobian {:.3g}); the path "
          "bends "
          "or twists too much between layers: use more layers, a smaller twist, or a guide with a larger "
          "bend radius",
          c.n_inverted, n_hexes, c.worst_hex, c.worst_layer, c.worst_centroid.x(), c.worst_centroid.y(),
          c.worst_centroid.z(), c.min_scaled_jacobian),
      c.worst_hex);
}

}  // namespace

// What run() and the streamed run() report alike, once the hexes are made and checked.
void Sweeper::Impl::finish_result(SweepResult& r, LayersMethod method, const std::vector<LayersMethod>& tried,
                                  const std::vector<LayerReport>& reports, const std::string& layer_note) {
  Impl& s = *this;
  fill_ceiling(*s.source, *s.topo, *s.corr, s.proj->positions, r);
  r.source = *s.source;
  r.correspondence = *s.corr;
  r.projection = s.proj->report;
  r.layers_method = method;
  r.layers_tried = tried;
  r.layers = reports;
  r.notes.insert(r.notes.begin(), s.notes.begin(), s.notes.end());
  for (const auto& n : s.corr->notes) r.notes.push_back(n);
  if (!layer_note.empty()) r.notes.push_back(layer_note);
  if (s.spec.path.type == PathType::revolve && std::abs(s.spec.path.angle_deg) == 360.0)
    r.notes.push_back(
        "a full 360° revolution: the end face coincides with the start face but its nodes are not merged");
  s.times.total = s.times.meshing + s.times.correspondence + s.times.projection + s.times.layers +
                  s.times.assembly + s.times.check;
  r.times = s.times;
}

SweepResult Sweeper::run() {
  Impl& s = *impl_;
  s.get_layers();
  SweepResult r;
  double t0 = now_seconds();
  std::string layer_note;
  const auto frames = path_frames(s.spec.path, s.layers->t);
  r.mesh = assemble_hexes(*s.source, *s.topo, s.layers->positions, frames);
  s.times.assembly = now_seconds() - t0;
  if (s.options.check_hexes) {
    t0 = now_seconds();
    const std::vector<double> sj = hex_scaled_jacobians(r.mesh);
    HexCheck& c = r.hexes;
    c.done = true;
    c.min_scaled_jacobian = sj.empty() ? 0.0 : sj[0];
    c.worst_hex = sj.empty() ? -1 : 0;
    for (std::size_t i = 0; i < sj.size(); ++i) {
      if (!(sj[i] > 0.0)) ++c.n_inverted;
      if (sj[i] < c.min_scaled_jacobian || std::isnan(sj[i])) {
        c.min_scaled_jacobian = sj[i];
        c.worst_hex = static_cast<Index>(i);
      }
    }
    if (c.worst_hex >= 0) {
      c.worst_layer = r.mesh.layer[sz(c.worst_hex)];
      for (Index v : r.mesh.hexes[sz(c.worst_hex)]) c.worst_centroid += r.mesh.nodes[sz(v)] / 8.0;
    }
    const LayerHexQuality lq = layer_hex_quality(sj, r.mesh.layer);
    c.per_layer_min_sj = lq.min_sj;
    c.per_layer_mean_sj = lq.mean_sj;
    c.interior_layers_ok = lq.interior_ok;
    c.worst_interior_layer = lq.worst_interior_layer;
    c.blend_skew = s.layers->skew;
    const auto planar_min = [&](std::span<const Vec2> x) {
      double q = 1.0;
      for (const Face& f : s.source->faces) q = std::min(q, planar_scaled_jacobian(f, x));
      return q;
    };
    c.source_face_min_planar_sj = planar_min(s.layers->positions.front());
    c.end_face_min_planar_sj = planar_min(s.layers->positions.back());
    layer_note = layer_quality_note(lq);
    s.times.check = now_seconds() - t0;
    r.mesh.cell_fields.push_back(CellField{"scaled_jacobian", sj});
    if (c.n_inverted > 0) throw_inverted(c, r.mesh.n_hexes());
  }
  if (s.spec.element != HexElement::hex8) {
    t0 = now_seconds();
    r.high_order = make_second_order(r.mesh, s.spec, *s.layers, s.source->n_vertices());
    s.times.assembly += now_seconds() - t0;
    if (r.high_order.straightened_hexes > 0)
      r.notes.push_back(
          fmt::format("{}: {} hexes folded at a Gauss point with their curved mid nodes and were "
                      "kept straight",
                      hex_element_name(s.spec.element), r.high_order.straightened_hexes));
  }
  r.n_nodes = r.mesh.n_nodes();  // with the second-order nodes
  r.n_hexes = r.mesh.n_hexes();
  s.finish_result(r, s.layers->method, s.layers->tried, s.layers->reports, layer_note);
  return r;
}

namespace {

std::uint64_t edge_key(Index a, Index b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace

SweepResult Sweeper::run(HexLayerSink& sink, QualityReport* quality, const QualityOptions& quality_options) {
  Impl& s = *impl_;
  s.get_proj();
  SweepResult r;
  r.streamed = true;
  LayerStream ls(*s.source, s.corr->boundary_nodes, s.proj->boundary_positions, s.proj->positions,
                 s.spec.path, s.spec.layers_method, s.layer_deform_options(), s.spec.untangle);
  const PolyMesh2& src = *s.source;
  const Index n = src.n_vertices(), m = src.n_faces(), L = ls.n_layers();
  const std::vector<SectionFrame> frames = path_frames(s.spec.path, ls.t());
  double t_assembly = 0.0, t_check = 0.0, t_write = 0.0;
  double t0 = now_seconds();
  const auto clock = [&](double& into) {
    const double t1 = now_seconds();
    into += t1 - t0;
    t0 = t1;
  };
  // Node layer k in 3-D, as assemble_hexes() places it; the check's non-finite test comes first.
  const auto place = [&](const std::vector<Vec2>& x, Index k, std::vector<Vec3>& out) {
    out.resize(sz(n));
    for (Index j = 0; j < n; ++j) out[sz(j)] = frames[sz(k)].map(x[sz(j)]);
    for (Index j = 0; j < n; ++j)
      if (!out[sz(j)].allFinite())
        throw InvalidMeshError(fmt::format("Node {} has a non-finite coordinate ({}, {}, {}).", k * n + j,
                                           out[sz(j)].x(), out[sz(j)].y(), out[sz(j)].z()),
                               -1, static_cast<std::int64_t>(k * n + j));
  };
  std::vector<Vec2> x_lo = ls.next(), x_hi = ls.next();
  clock(t_assembly);
  std::vector<Vec3> lo, hi;
  place(x_lo, 0, lo);
  place(x_hi, 1, hi);
  // Orientation, once for the whole mesh (assemble_hexes()'s test).
  double sign = 0.0;
  for (const Face& f : src.faces) {
    const Vec3 &a = lo[sz(f[0])], &b = lo[sz(f[1])], &c = lo[sz(f[2])];
    sign += (b - a).cross(c - a).dot(hi[sz(f[0])] - a);
  }
  const bool flip = sign < 0.0;
  std::unordered_set<std::uint64_t> bedges;
  for (const auto& loop : s.topo->boundary_loops)
    for (std::size_t i = 0; i < loop.size(); ++i)
      bedges.insert(edge_key(loop[i], loop[(i + 1) % loop.size()]));
  constexpr std::array<std::array<int, 2>, 4> bottom_edge{{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};
  std::vector<std::array<Index, 4>> quads(sz(m));
  std::vector<std::pair<Index, int>> side_faces;  // (source quad, bottom edge) in assembly order
  for (Index fi = 0; fi < m; ++fi) {
    const Face& f = src.faces[sz(fi)];
    quads[sz(fi)] =
        flip ? std::array<Index, 4>{f[0], f[3], f[2], f[1]} : std::array<Index, 4>{f[0], f[1], f[2], f[3]};
    for (int e = 0; e < 4; ++e) {
      const auto [i, j] = bottom_edge[sz(e)];
      if (bedges.count(edge_key(quads[sz(fi)][sz(i)], quads[sz(fi)][sz(j)]))) side_faces.emplace_back(fi, e);
    }
  }
  // Second order: the mid nodes of each layer as it is made (high_order_stream.hpp), the edges
  // along the path placed as make_second_order() places them, by the frames at the half layers.
  const bool order2 = s.spec.element != HexElement::hex8;
  std::optional<detail::SweptSecondOrder> ho;
  std::vector<SectionFrame> half_frames;
  if (order2) {
    ho.emplace(s.spec.element, n, quads, L);
    const std::vector<double>& tk = ls.t();
    std::vector<double> t;
    for (std::size_t k = 0; k + 1 < tk.size(); ++k) {
      t.push_back(tk[k]);
      t.push_back(0.5 * (tk[k] + tk[k + 1]));
    }
    t.push_back(tk.back());
    const std::vector<SectionFrame> all = path_frames(s.spec.path, t);  // one call, as in memory
    for (std::size_t k = 0; k + 1 < tk.size(); ++k) half_frames.push_back(all[2 * k + 1]);
  }
  // Group g's faces in hex layer k: (quad, local face) and the quads' corners.
  const auto group_faces = [&](std::size_t g, Index k, std::vector<std::pair<Index, int>>& faces,
                               std::vector<Quad>& corners) {
    faces.clear();
    corners.clear();
    const auto add = [&](Index fi, int lf) {
      const auto& q = quads[sz(fi)];
      const Hex h{k * n + q[0],       k * n + q[1],       k * n + q[2],       k * n + q[3],
                  (k + 1) * n + q[0], (k + 1) * n + q[1], (k + 1) * n + q[2], (k + 1) * n + q[3]};
      const auto& loc = hex_local_faces[sz(lf)];
      faces.emplace_back(fi, lf);
      corners.push_back(Quad{h[sz(loc[0])], h[sz(loc[1])], h[sz(loc[2])], h[sz(loc[3])]});
    };
    if (g == 0 && k == 0)
      for (Index fi = 0; fi < m; ++fi) add(fi, 4);
    if (g == 1 && k == L - 1)
      for (Index fi = 0; fi < m; ++fi) add(fi, 5);
    if (g == 2)
      for (const auto& [fi, e] : side_faces) add(fi, e);
  };
  HexStreamLayout layout;
  layout.nodes_per_layer = n;
  layout.hex_layers = L;
  layout.hexes_per_layer = m;
  layout.surfaces = {{"source", std::vector<Index>(sz(L), 0)},
                     {"target", std::vector<Index>(sz(L), 0)},
                     {"side", std::vector<Index>(sz(L), static_cast<Index>(side_faces.size()))}};
  layout.surfaces[0].quads_per_layer.front() = m;
  layout.surfaces[1].quads_per_layer.back() = m;
  if (s.options.check_hexes) layout.cell_fields.push_back("scaled_jacobian");
  {
    // assemble_hexes()'s node sets: the end layers and the boundary nodes of every layer.
    std::vector<Index> all(sz(n)), every(sz(L) + 1), bnodes;
    for (Index j = 0; j < n; ++j) all[sz(j)] = j;
    for (Index k = 0; k <= L; ++k) every[sz(k)] = k;
    for (const auto& loop : s.topo->boundary_loops) bnodes.insert(bnodes.end(), loop.begin(), loop.end());
    std::sort(bnodes.begin(), bnodes.end());
    bnodes.erase(std::unique(bnodes.begin(), bnodes.end()), bnodes.end());
    layout.node_sets = {
        {"source", all, {0}, {}, {}}, {"target", all, {L}, {}, {}}, {"side", bnodes, every, {}, {}}};
  }
  if (ho) {
    layout.nodes_per_hex = ho->nodes_per_hex();
    for (Index k = 0; k < L; ++k) {
      layout.mid_edge_nodes.push_back(ho->edge_nodes(k));
      if (ho->nodes_per_hex() == 27) layout.mid_face_nodes.push_back(ho->face_nodes(k));
    }
    // elevate_hex_order() adds a face group's mid nodes to the node set of its name.
    std::vector<std::pair<Index, int>> faces;
    std::vector<Quad> corners;
    for (std::size_t g = 0; g < 3; ++g) {
      HexStreamLayout::NodeSet& ns = layout.node_sets[g];
      for (Index k = 0; k < L; ++k) {
        group_faces(g, k, faces, corners);
        Index n_edge = 0;
        const std::vector<Index> v = ho->set_entries(k, faces, corners, n_edge);
        ns.mid_edge_nodes.push_back(n_edge);
        ns.mid_face_nodes.push_back(static_cast<Index>(v.size()) - n_edge);
      }
    }
  }
  clock(t_assembly);

  std::optional<HexQualityStream> qs;
  if (quality) qs.emplace(sz(m) * sz(L), true, quality_options);
  HexCheck& c = r.hexes;
  c.done = true;
  LayerQualityAccumulator lacc;
  bool writing = true;
  const auto planar_min = [&](std::span<const Vec2> x) {
    double q = 1.0;
    for (const Face& f : src.faces) q = std::min(q, planar_scaled_jacobian(f, x));
    return q;
  };
  c.source_face_min_planar_sj = planar_min(x_lo);
  clock(t_check);
  sink.begin(layout);
  sink.nodes(0, lo);
  clock(t_write);

  std::vector<Hex> hexes(sz(m));
  std::vector<double> sj(sz(m));
  std::array<std::vector<Quad>, 3> gq;
  std::array<std::vector<Index>, 3> go;
  std::array<std::vector<std::array<Index, 9>>, 3> gq2;
  std::array<std::vector<Index>, 3> set_mid;
  std::array<std::vector<std::pair<Index, int>>, 3> gf;  // (quad, local face) of each group quad
  Index first_nonpositive = -1;
  for (Index k = 0; k < L; ++k) {
    if (s.options.should_continue && !s.options.should_continue())
      throw NoValidResultError(
          fmt::format("streamed sweep stopped before hex layer {} of {}: nothing was written", k, L));
    if (k > 0) {
      x_lo = std::move(x_hi);
      std::swap(lo, hi);
      x_hi = ls.next();
      place(x_hi, k + 1, hi);
    }
    if (k + 1 == L) c.end_face_min_planar_sj = planar_min(x_hi);
    const Index base = k * n, top = (k + 1) * n, first = k * m;
    for (auto& v : gq) v.clear();
    for (auto& v : go) v.clear();
    for (auto& v : gf) v.clear();
    for (Index fi = 0; fi < m; ++fi) {
      const auto& q = quads[sz(fi)];
      hexes[sz(fi)] = Hex{base + q[0], base + q[1], base + q[2], base + q[3],
                          top + q[0],  top + q[1],  top + q[2],  top + q[3]};
    }
    const auto add = [&](std::size_t g, Index fi, int lf) {
      const Hex& h = hexes[sz(fi)];
      const auto& loc = hex_local_faces[sz(lf)];
      gq[g].push_back(Quad{h[sz(loc[0])], h[sz(loc[1])], h[sz(loc[2])], h[sz(loc[3])]});
      go[g].push_back(first + fi);
      gf[g].emplace_back(fi, lf);
    };
    if (k == 0)
      for (Index fi = 0; fi < m; ++fi) add(0, fi, 4);
    if (k == L - 1)
      for (Index fi = 0; fi < m; ++fi) add(1, fi, 5);
    for (const auto& [fi, e] : side_faces) add(2, fi, e);
    clock(t_assembly);
    for (Index fi = 0; fi < m; ++fi) {
      const Hex& h = hexes[sz(fi)];
      std::array<Vec3, 8> p;
      for (std::size_t i = 0; i < 8; ++i) p[i] = h[i] < top ? lo[sz(h[i] - base)] : hi[sz(h[i] - top)];
      const double v = qs ? qs->add(p, k).scaled_jacobian : hex_scaled_jacobian(p);
      sj[sz(fi)] = v;
      const Index id = first + fi;
      if (!(v > 0.0)) ++c.n_inverted;
      if (id == 0 || v < c.min_scaled_jacobian || std::isnan(v)) {
        c.min_scaled_jacobian = v;
        c.worst_hex = id;
        c.worst_centroid = Vec3::Zero();
        for (const Vec3& x : p) c.worst_centroid += x / 8.0;
      }
      lacc.add(k, v, id);
    }
    clock(t_check);
    // The first inverted hex ends the output; the rest is only checked, for the same message.
    if (c.n_inverted > 0) writing = false;
    if (ho && c.n_inverted == 0) {
      // In memory an inverted hex ends the sweep before the mid nodes: then they are not made.
      const std::vector<Vec2>&xl = x_lo, &xh = x_hi;
      const SectionFrame& fr = half_frames[sz(k)];
      ho->make_layer(k, lo, hi, [&](Index j) {
        const Vec2 mid = 0.5 * (xl[sz(j)] + xh[sz(j)]);
        return fr.map(mid);
      });
      const std::span<const CurvedJacobian> jac = ho->jacobians();
      for (Index fi = 0; fi < m; ++fi) {
        if (qs) qs->add_curved(jac[sz(fi)], ho->nodes_per_hex());
        if (jac[sz(fi)].n_nonpositive > 0 && first_nonpositive < 0) first_nonpositive = k * m + fi;
      }
      // A hex still folded at a Gauss point: nothing is written (the in-memory CLI's refusal).
      if (first_nonpositive >= 0) writing = false;
      if (writing)
        for (std::size_t g = 0; g < 3; ++g) {
          gq2[g].clear();
          const std::span<const Hex27> h2 = ho->hexes2();
          for (std::size_t i = 0; i < gq[g].size(); ++i) {
            const auto [fi, lf] = gf[g][i];
            // The quad is the hex face's own corners in order: its quad9 is the face's (group_quad9()).
            gq2[g].push_back(hex27_face_nodes(h2[sz(fi)], lf));
          }
          Index n_edge = 0;
          set_mid[g] = ho->set_entries(k, gf[g], gq[g], n_edge);
        }
      clock(t_assembly);
    }
    if (writing) {
      HexLayerBlock blk;
      blk.layer = k;
      blk.hexes = hexes;
      for (std::size_t g = 0; g < 3; ++g) {
        blk.quads.emplace_back(gq[g]);
        blk.owner.emplace_back(go[g]);
      }
      if (s.options.check_hexes) blk.fields.emplace_back(sj);
      if (ho) {
        blk.hexes2 = ho->hexes2();
        for (std::size_t g = 0; g < 3; ++g) {
          blk.quads2.emplace_back(gq2[g]);
          blk.set_mid_nodes.emplace_back(set_mid[g]);
        }
        blk.mid_edge_x = ho->edge_x();
        blk.mid_face_x = ho->face_x();
        blk.centre_x = ho->centre_x();
      }
      sink.nodes(k + 1, hi);
      sink.hexes(blk);
      clock(t_write);
    }
  }
  r.n_nodes = layout.n_nodes();  // with the second-order nodes
  r.n_hexes = m * L;
  if (c.worst_hex >= 0) c.worst_layer = c.worst_hex / m;
  const LayerHexQuality lq = lacc.finish();
  c.per_layer_min_sj = lq.min_sj;
  c.per_layer_mean_sj = lq.mean_sj;
  c.interior_layers_ok = lq.interior_ok;
  c.worst_interior_layer = lq.worst_interior_layer;
  c.blend_skew = ls.skew();
  const std::string layer_note = layer_quality_note(lq);
  s.times.layers = ls.seconds();
  s.times.assembly = t_assembly;
  s.times.check = t_check;
  s.times.write = t_write;
  if (c.n_inverted > 0) throw_inverted(c, r.n_hexes);
  if (ho) {
    r.high_order = ho->report();
    if (r.high_order.straightened_hexes > 0)
      r.notes.push_back(
          fmt::format("{}: {} hexes folded at a Gauss point with their curved mid nodes and were "
                      "kept straight",
                      hex_element_name(s.spec.element), r.high_order.straightened_hexes));
    if (r.high_order.nonpositive_hexes > 0)
      throw NoValidResultError(
          fmt::format(
              "{} second-order hexes have det J <= 0 at a Gauss point (the first: hex {}); nothing was "
              "written",
              r.high_order.nonpositive_hexes, first_nonpositive),
          first_nonpositive);
  }
  sink.end();
  clock(t_write);
  s.times.write = t_write;
  if (quality) *quality = qs->finish();
  s.finish_result(r, ls.method(), ls.tried(), ls.reports(), layer_note);
  return r;
}

SweepResult sweep(const SweepSpec& spec, const SweepOptions& options) {
  return Sweeper(spec, options).run();
}

}  // namespace rigidsweep
