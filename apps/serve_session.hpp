#pragma once
// The state behind `rigidsweep serve` without the HTTP part (docs/SERVE.md): a deformation session
// that keeps one Deformer (so drags reuse its factorisation) and a sweep session, plus their JSON
// answers. Header-only so that bench/serve_drag.cpp times exactly what the server runs.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/deform/deformer.hpp>
#include <rigidsweep/deform/valid_result.hpp>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/mesh_io.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/path.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace rigidsweep::serve {

using Json = nlohmann::json;

/// How a drag update is solved: warm-started from the previous result, with a bounded number of
/// iterations and a time budget, so the page gets an answer at interactive rates; `settle()`
/// (sent on release) then iterates to convergence.
struct DragSettings {
  int max_iterations = 8;
  double budget_seconds = 0.020;  ///< no iteration starts that would end past this
};

/// Non-finite numbers become null (JSON has no NaN).
inline Json number(double v) {
  return std::isfinite(v) ? Json(v) : Json(nullptr);
}

class DeformSession {
public:
  DeformSession(PolyMesh2 mesh, std::string name, DeformOptions options = {})
      : name_(std::move(name)), base_(options), deformer_(prepare(std::move(mesh), notes_), options) {
    positions_ = deformer_.rest().points;
  }

  const std::string& name() const noexcept { return name_; }
  const PolyMesh2& rest() const noexcept { return deformer_.rest(); }
  const std::vector<Vec2>& positions() const noexcept { return positions_; }
  const std::vector<Index>& handles() const noexcept { return handles_; }
  const std::vector<Vec2>& targets() const noexcept { return targets_; }
  const DeformOptions& options() const noexcept { return base_; }
  const std::vector<std::string>& notes() const noexcept { return notes_; }
  const std::optional<DeformResult>& last() const noexcept { return last_; }
  int factorizations() const noexcept { return deformer_.factorizations(); }
  DragSettings& drag_settings() noexcept { return drag_; }
  /// Whether settle() untangles inverted elements with the handles held in place (docs/SERVE.md);
  /// drags never do (they are bounded), and the next drag starts from the untangled shape.
  bool untangle() const noexcept { return untangle_; }
  void set_untangle(bool on) noexcept { untangle_ = on; }
  /// What the last settle() untangled (none after a drag or with untangling off).
  const std::optional<ValidResultReport>& last_untangle() const noexcept { return last_untangle_; }

  /// Method and ω (and any other option): the next solve refactorises if the system changed.
  /// \throw InvalidInputError for bad values
  void set_options(const DeformOptions& options) {
    check_options(options);
    DeformOptions o = options;
    o.initial = InitialGuess::previous;
    try {
      deformer_.set_options(o);  // re-checks the handle count per component for a new method
    } catch (...) {
      DeformOptions back = base_;  // leave the session as it was
      back.initial = InitialGuess::previous;
      deformer_.set_options(back);
      throw;
    }
    base_ = options;
  }

  /// Replaces the handle set (the only call that factorises). Targets default to the vertices'
  /// current positions, so adding a handle does not move anything. An empty set shows the mesh
  /// as it is. \throw HandleError for an out-of-range or repeated vertex, a bad target count
  std::optional<DeformResult> set_handles(const std::vector<Index>& vertices,
                                          std::optional<std::vector<Vec2>> targets = std::nullopt) {
    std::set<Index> seen;
    for (std::size_t i = 0; i < vertices.size(); ++i) {
      const Index v = vertices[i];
      if (v < 0 || v >= rest().n_vertices())
        throw HandleError(fmt::format("handle {}: vertex {} is out of range (the mesh has {} vertices)", i, v,
                                      rest().n_vertices()));
      if (!seen.insert(v).second) throw HandleError(fmt::format("handle {}: vertex {} is given twice", i, v));
    }
    std::vector<Vec2> t;
    if (targets) {
      if (targets->size() != vertices.size())
        throw HandleError(fmt::format("{} targets for {} handle vertices", targets->size(), vertices.size()));
      t = std::move(*targets);
    } else {
      for (Index v : vertices) t.push_back(positions_[static_cast<std::size_t>(v)]);
    }
    check_targets(t);
    if (vertices.empty()) {
      handles_.clear();
      targets_.clear();
      last_.reset();
      last_untangle_.reset();
      return std::nullopt;
    }
    deformer_.set_handles(vertices);
    handles_ = vertices;
    targets_ = std::move(t);
    return settle();
  }

  /// One interactive update: warm start, at most DragSettings::max_iterations iterations.
  DeformResult drag(std::vector<Vec2> targets) { return solve(std::move(targets), true); }
  /// Iterates to convergence (the options' iteration limit) from the current shape, then
  /// untangles what is left inverted with the handles fixed (untangle()). If no valid result
  /// exists the raw one is kept and last_untangle() says why (success = false, element, message).
  DeformResult settle() { return solve(targets_, false); }
  DeformResult settle(std::vector<Vec2> targets) { return solve(std::move(targets), false); }

  /// The handle file of the current handles (config/handles.hpp format, which `rigidsweep deform
  /// --handles` reads): one vertex entry per handle plus the options.
  std::string handle_file_json() const {
    Json h = Json::array();
    for (std::size_t i = 0; i < handles_.size(); ++i)
      h.push_back({{"vertex", handles_[i]}, {"position", {targets_[i].x(), targets_[i].y()}}});
    Json doc = {{"handles", h}};
    doc["options"] = Json::parse(deform_options_json(base_));
    return doc.dump(2) + "\n";
  }

  /// Writes the deformed mesh (format by extension) and/or the handle file, each atomically.
  void save(const std::filesystem::path& mesh_path, const std::filesystem::path& handles_path) const {
    if (!mesh_path.empty()) {
      PolyMesh2 out = rest();
      out.points = positions_;
      write_poly_mesh(mesh_path, out);
    }
    if (!handles_path.empty()) {
      AtomicFile f(handles_path);
      f.stream() << handle_file_json();
      f.commit();
    }
  }

  /// The rest mesh for the page: points, faces (3 or 4 indices), bbox.
  Json mesh_json() const {
    const PolyMesh2& m = rest();
    Json faces = Json::array();
    for (const Face& f : m.faces) {
      Json face = Json::array();
      for (int k = 0; k < f.size(); ++k) face.push_back(f[k]);
      faces.push_back(std::move(face));
    }
    return {{"name", name_},        {"points", points_json(m.points)}, {"faces", std::move(faces)},
            {"notes", notes_},      {"n_vertices", m.n_vertices()},    {"n_faces", m.n_faces()},
            {"state", state_json()}};
  }

  /// state_json() as text with `extra` members added, the positions written straight into the
  /// string (the drag answer: building a Json array of 2n numbers cost as much as an iteration).
  std::string state_text(const Json& extra = Json::object()) const {
    Json j = state_json(false);
    for (const auto& [key, value] : extra.items()) j[key] = value;
    const std::string rest = j.dump(-1, ' ', false, Json::error_handler_t::replace);
    std::string out;
    out.reserve(positions_.size() * 44 + rest.size());
    out += "{\"positions\":[";
    bool first = true;
    for (const Vec2& p : positions_) {
      for (const double x : {p.x(), p.y()}) {
        if (!first) out += ',';
        first = false;
        if (std::isfinite(x))
          fmt::format_to(std::back_inserter(out), "{}", x);  // shortest text that reads back exactly
        else
          out += "null";
      }
    }
    out += "],";
    out.append(rest, 1, std::string::npos);  // rest is a non-empty object: "{...}"
    return out;
  }

  /// The current shape and the last solve's figures.
  Json state_json(bool with_positions = true) const {
    Json handles = Json::array();
    for (std::size_t i = 0; i < handles_.size(); ++i)
      handles.push_back({{"vertex", handles_[i]}, {"target", {targets_[i].x(), targets_[i].y()}}});
    Json j = {{"handles", std::move(handles)},
              {"method", to_string(base_.method)},
              {"omega", base_.omega},
              {"factorizations", deformer_.factorizations()}};
    if (with_positions) j["positions"] = points_json(positions_);
    if (last_) {
      const DeformResult& r = *last_;
      j["result"] = {{"iterations", r.iterations},
                     {"energy", number(r.energy)},
                     {"converged", r.converged},
                     {"stop_reason", to_string(r.stop_reason)},
                     {"inverted_count", r.inverted_count},
                     {"inverted_elements", r.inverted_elements},
                     {"max_handle_error", number(r.max_handle_error)},
                     {"area_ratio_min", number(r.area_ratio_min)},
                     {"area_ratio_max", number(r.area_ratio_max)},
                     {"setup_seconds", r.setup_seconds},
                     {"solve_seconds", r.solve_seconds},
                     {"factorizations", r.factorizations}};
      if (last_untangle_)
        j["result"]["untangle"] = Json::parse(valid_result_json(*last_untangle_));
      else
        j["result"]["untangle"] = untangle_ ? Json(nullptr) : Json{{"enabled", false}};
    } else {
      j["result"] = nullptr;
    }
    return j;
  }

private:
  static PolyMesh2 prepare(PolyMesh2 mesh, std::vector<std::string>& notes) {
    const ValidationReport v = validate_mesh(mesh);
    notes = v.notes;
    return mesh;
  }

  static Json points_json(const std::vector<Vec2>& p) {
    Json a = Json::array();
    for (const Vec2& x : p) a.push_back(number(x.x())), a.push_back(number(x.y()));
    return a;  // flat [x0, y0, x1, y1, ...]: half the brackets of nested pairs
  }

  static void check_targets(const std::vector<Vec2>& t) {
    for (std::size_t i = 0; i < t.size(); ++i)
      if (!t[i].allFinite()) throw HandleError(fmt::format("target {} is not finite", i));
  }

  DeformResult solve(std::vector<Vec2> targets, bool bounded) {
    if (handles_.empty()) throw HandleError("there are no handles to move: click vertices to make some");
    if (targets.size() != handles_.size())
      throw HandleError(fmt::format("{} targets for {} handles", targets.size(), handles_.size()));
    check_targets(targets);
    DeformOptions o = base_;
    o.initial = InitialGuess::previous;
    if (bounded) {
      o.max_iterations = std::max(1, drag_.max_iterations);
      const auto start = std::chrono::steady_clock::now();
      const double budget = drag_.budget_seconds;
      // Stop before an iteration that would overrun the budget (judged by the longest so far),
      // so an update stays within it instead of ending one iteration past it.
      o.on_iteration = [start, budget, last = 0.0, longest = 0.0](const IterationInfo&) mutable {
        const double now = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        longest = std::max(longest, now - last);
        last = now;
        return now + longest < budget;
      };
    }
    deformer_.set_options(o);
    // From the shape on the screen: a drag continues it, and a new handle set (whose new handles
    // sit where their vertices are) starts from a shape that already nearly solves it, with no
    // second factorisation for an initial guess.
    DeformResult r = deformer_.solve(targets, positions_);
    if (r.positions.size() != positions_.size())
      throw Error(fmt::format("the deformer returned {} positions for {} vertices", r.positions.size(),
                              positions_.size()));
    for (std::size_t v = 0; v < r.positions.size(); ++v)
      if (!r.positions[v].allFinite())
        throw NoValidResultError(
            fmt::format("the deformation produced a non-finite position at vertex {}", v));
    std::optional<ValidResultReport> valid;
    if (!bounded && untangle_) valid = make_deform_valid(rest(), r, handles_);
    last_untangle_ = std::move(valid);
    targets_ = std::move(targets);
    positions_ = r.positions;
    last_ = r;
    return r;
  }

  std::string name_;
  std::vector<std::string> notes_;
  DeformOptions base_;
  Deformer deformer_;
  DragSettings drag_;
  bool untangle_ = true;
  std::optional<ValidResultReport> last_untangle_;
  std::vector<Index> handles_;
  std::vector<Vec2> targets_;
  std::vector<Vec2> positions_;
  std::optional<DeformResult> last_;
};

/// What the sweep view shows of a hex mesh: the hexes, each one's layer and scaled Jacobian, the
/// worst elements, outlines to draw on top and the report. `quality` must keep its elements.
inline Json hex_view_json(const std::string& name, const HexMesh& m, const QualityReport& quality,
                          Json outlines, Json report) {
  Json nodes = Json::array(), hexes = Json::array(), sj = Json::array();
  for (const Vec3& p : m.nodes) nodes.push_back(p.x()), nodes.push_back(p.y()), nodes.push_back(p.z());
  for (const Hex& h : m.hexes)
    for (Index v : h) hexes.push_back(v);
  for (const ElementMetrics& e : quality.elements) sj.push_back(number(e.scaled_jacobian));
  Json worst = Json::array();
  for (const WorstElement& w : quality.worst)
    worst.push_back({{"id", w.id},
                     {"layer", w.layer},
                     {"scaled_jacobian", number(w.scaled_jacobian)},
                     {"centroid", {w.centroid.x(), w.centroid.y(), w.centroid.z()}}});
  Index n_layers = 0;
  for (Index l : m.layer) n_layers = std::max(n_layers, l + 1);
  return {{"name", name},
          {"nodes", std::move(nodes)},
          {"hexes", std::move(hexes)},
          {"layer", m.layer},
          {"n_layers", n_layers},
          {"scaled_jacobian", std::move(sj)},
          {"min_scaled_jacobian", number(quality.scaled_jacobian.min)},
          {"n_inverted", quality.n_inverted},
          {"worst", std::move(worst)},
          {"outlines", std::move(outlines)},
          {"report", std::move(report)}};
}

/// A hex mesh the sweep view shows (a planar-spec sweep, or a meshed CAD model).
class HexView {
public:
  virtual ~HexView() = default;
  virtual Json json() const = 0;
};

/// A swept hex mesh with what the sweep view shows. `worst_count` matches `rigidsweep quality`'s
/// default --worst, so the page lists the same elements.
class SweepSession : public HexView {
public:
  explicit SweepSession(const std::filesystem::path& spec_path, SweepOptions options = {},
                        int worst_count = 10)
      : name_(spec_path.string()) {
    spec_ = read_sweep_spec(spec_path);
    result_ = sweep(spec_, options);
    QualityOptions q;
    q.worst_count = worst_count;
    q.keep_elements = true;
    quality_ = hex_quality_report(result_.mesh, q);
    SweepReportContext context;
    context.spec_file = name_;
    QualityReport summary = quality_;
    summary.elements.clear();  // the page gets them once, as "scaled_jacobian"
    context.quality = &summary;
    report_ = sweep_report_json(spec_, result_, context);
  }

  const SweepResult& result() const noexcept { return result_; }
  const QualityReport& quality() const noexcept { return quality_; }

  Json json() const override {
    return hex_view_json(name_, result_.mesh, quality_, outlines(), Json::parse(report_));
  }

private:
  // Source loops at t = 0 and target loops at t = 1 (twist included), in 3-D.
  Json outlines() const {
    const std::vector<double> t{0.0, 1.0};
    const std::vector<SectionFrame> frames = path_frames(spec_.path, t);
    const Eigen::Matrix2d twist = twist_rotation(spec_.path, 1.0);
    Json source = Json::array(), target = Json::array();
    for (const LoopCorrespondence& l : result_.correspondence.loops) {
      Json s = Json::array(), g = Json::array();
      for (Index v : l.nodes) {
        const Vec3 p = frames[0].map(result_.source.points[static_cast<std::size_t>(v)]);
        s.push_back({p.x(), p.y(), p.z()});
      }
      for (const Vec2& q : l.target_outline) {
        const Vec3 p = frames[1].map(twist * q);
        g.push_back({p.x(), p.y(), p.z()});
      }
      source.push_back(std::move(s));
      target.push_back(std::move(g));
    }
    return {{"source", std::move(source)}, {"target", std::move(target)}};
  }

  std::string name_;
  SweepSpec spec_;
  SweepResult result_;
  QualityReport quality_;
  std::string report_;
};

#ifdef RIGIDSWEEP_HAVE_GMSH
/// The boundary loops of a set of quads (edges used by one quad only, chained), as 3-D points.
/// Quads listed twice (a face between two volumes) count once.
inline Json quad_set_outline(const HexMesh& m, const std::vector<Quad>& quads) {
  std::set<std::array<Index, 4>> seen;
  std::map<std::pair<Index, Index>, int> uses;
  for (const Quad& q : quads) {
    std::array<Index, 4> key = q;
    std::sort(key.begin(), key.end());
    if (!seen.insert(key).second) continue;
    for (int k = 0; k < 4; ++k) {
      const Index a = q[static_cast<std::size_t>(k)], b = q[static_cast<std::size_t>((k + 1) % 4)];
      ++uses[{std::min(a, b), std::max(a, b)}];
    }
  }
  std::map<Index, std::vector<Index>> next;
  for (const auto& [e, n] : uses)
    if (n == 1) next[e.first].push_back(e.second), next[e.second].push_back(e.first);
  Json loops = Json::array();
  std::set<Index> done;
  for (const auto& [start, around] : next) {
    if (done.count(start)) continue;
    Json loop = Json::array();
    Index at = start, from = -1;
    while (at >= 0 && done.insert(at).second) {
      const Vec3& p = m.nodes[static_cast<std::size_t>(at)];
      loop.push_back({p.x(), p.y(), p.z()});
      Index to = -1;
      for (Index n : next[at])
        if (n != from && !done.count(n)) {
          to = n;
          break;
        }
      from = at;
      at = to;
    }
    if (loop.size() >= 2) loops.push_back(std::move(loop));
  }
  return loops;
}

/// A CAD model's hex mesh (sweep_cad) for the sweep view: the outlines are each volume's source
/// (blue) and target (magenta) face boundaries, the report is `rigidsweep sweep --report`'s.
class CadMeshView : public HexView {
public:
  CadMeshView(const CadSweepSpec& spec, std::string name, int worst_count = 10) : name_(std::move(name)) {
    result_ = sweep_cad(spec);
    QualityOptions q;
    q.worst_count = worst_count;
    q.keep_elements = true;
    quality_ = hex_quality_report(result_.mesh, q);
    SweepReportContext context;
    context.spec_file = name_;
    QualityReport summary = quality_;
    summary.elements.clear();
    context.quality = &summary;
    report_ = cad_sweep_report_json(spec, result_, context);
  }

  const CadSweepResult& result() const noexcept { return result_; }
  const QualityReport& quality() const noexcept { return quality_; }

  Json json() const override {
    Json source = Json::array(), target = Json::array();
    const HexMesh& m = result_.mesh;
    const auto face_loops = [&](int face, Json& into) {
      for (std::size_t k = 0; k < m.surfaces.size() && k < result_.surface_face.size(); ++k)
        if (result_.surface_face[k] == face)
          for (auto& loop : quad_set_outline(m, m.surfaces[k].quads)) into.push_back(std::move(loop));
    };
    for (const CadVolumeReport& v : result_.volumes) {
      face_loops(v.classification.source, source);
      face_loops(v.classification.target, target);
    }
    return hex_view_json(name_, m, quality_, {{"source", std::move(source)}, {"target", std::move(target)}},
                         Json::parse(report_));
  }

private:
  std::string name_;
  CadSweepResult result_;
  QualityReport quality_;
  std::string report_;
};

/// A CAD model opened in serve: its classification (classify_cad, as `rigidsweep sweep --dry-run`)
/// and a coarse triangulation of every face (preview_cad), so the page can colour each volume's
/// source, target and linking faces before anything is meshed; mesh() then sweeps it.
class CadSession {
public:
  CadSession(CadSweepSpec spec, std::string name) : name_(std::move(name)), spec_(std::move(spec)) {
    classification_ = classify_cad(spec_);
    preview_ = preview_cad(spec_);
    // Both import the file the same way, so the tags agree; say so if they ever do not.
    std::set<int> shown;
    for (const CadFaceTriangulation& f : preview_.faces) shown.insert(f.face);
    for (const auto& [tag, face] : classification_.topology.faces)
      if (!shown.count(tag))
        throw Error(fmt::format("{}: face {} of the classification has no triangulation", spec_.file, tag));
  }

  const std::string& name() const noexcept { return name_; }
  const CadSweepSpec& spec() const noexcept { return spec_; }
  const CadClassification& classification() const noexcept { return classification_; }
  const CadPreview& preview() const noexcept { return preview_; }
  int sweepable_volumes() const {
    int n = 0;
    for (const CadVolumeClass& c : classification_.volumes) n += c.sweepable ? 1 : 0;
    return n;
  }

  /// A face's role in a volume: "source", "target", "linking", or "unsweepable" for every face of a
  /// volume that cannot be swept.
  static std::string role(const CadVolumeClass& c, int face) {
    if (!c.sweepable) return "unsweepable";
    if (face == c.source) return "source";
    if (face == c.target) return "target";
    for (const LinkingFace& l : c.linking)
      if (l.face == face) return "linking";
    return "other";  // not expected: every other face of a sweepable volume is a linking face
  }

  Json json() const {
    const CadTopology& topo = classification_.topology;
    Json volumes = Json::array();
    std::map<int, Json> roles;  // face -> [{volume, role}]
    for (std::size_t i = 0; i < classification_.volumes.size(); ++i) {
      const CadVolumeClass& c = classification_.volumes[i];
      const CadVolume& v = topo.volumes[i];
      Json link = Json::array();
      for (const LinkingFace& l : c.linking) link.push_back(l.face);
      Json j = {{"volume", c.volume},
                {"name", c.name},
                {"sweepable", c.sweepable},
                {"reason", c.reason},
                {"faces", v.faces},
                {"source", c.source},
                {"target", c.target},
                {"linking", std::move(link)},
                {"layers", i < classification_.layers.size() ? classification_.layers[i] : 0},
                {"chosen_by_user", c.chosen_by_user},
                {"candidate_pairs", c.candidates}};
      volumes.push_back(std::move(j));
      for (int f : v.faces) roles[f].push_back({{"volume", c.volume}, {"role", role(c, f)}});
    }
    Json faces = Json::array();
    for (const CadFaceTriangulation& t : preview_.faces) {
      Json points = Json::array(), triangles = Json::array();
      for (const Vec3& p : t.points)
        points.push_back(p.x()), points.push_back(p.y()), points.push_back(p.z());
      for (const auto& tri : t.triangles)
        for (Index k : tri) triangles.push_back(k);
      const auto it = topo.faces.find(t.face);
      faces.push_back({{"face", t.face},
                       {"name", it != topo.faces.end() ? it->second.name : ""},
                       {"type", it != topo.faces.end() ? it->second.type : ""},
                       {"points", std::move(points)},
                       {"triangles", std::move(triangles)},
                       {"roles", roles.count(t.face) ? roles.at(t.face) : Json::array()}});
    }
    const Vec3 &lo = preview_.bbox_min, &hi = preview_.bbox_max;
    return {{"name", name_},
            {"file", spec_.file},
            {"model_size", number(topo.model_size)},
            {"size", number(classification_.size)},
            {"bbox", {{"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}}},
            {"volumes", std::move(volumes)},
            {"sweepable_volumes", sweepable_volumes()},
            {"faces", std::move(faces)},
            {"meshed", mesh_ != nullptr},
            {"classification", Json::parse(cad_classification_json(classification_))}};
  }

  /// Sweeps the model (sweep_cad) the first time; later calls return the same mesh.
  /// \throw as sweep_cad() (InvalidInputError naming a volume that cannot be swept, ...)
  const CadMeshView& mesh() {
    if (!mesh_) mesh_ = std::make_shared<CadMeshView>(spec_, name_);
    return *mesh_;
  }
  std::shared_ptr<const CadMeshView> mesh_view() const { return mesh_; }

private:
  std::string name_;
  CadSweepSpec spec_;
  CadClassification classification_;
  CadPreview preview_;
  std::shared_ptr<CadMeshView> mesh_;
};
#endif  // RIGIDSWEEP_HAVE_GMSH

}  // namespace rigidsweep::serve
