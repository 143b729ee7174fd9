#pragma once
// The state behind `rigidsweep serve` without the HTTP part (docs/SERVE.md): a deformation session
// that keeps one Deformer (so drags reuse its factorisation) and a sweep session, plus their JSON
// answers. Header-only so that bench/serve_drag.cpp times exactly what the server runs.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <rigidsweep/config/deform_report.hpp>
#include <rigidsweep/config/sweep_spec.hpp>
#include <rigidsweep/deform/deformer.hpp>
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
      return std::nullopt;
    }
    deformer_.set_handles(vertices);
    handles_ = vertices;
    targets_ = std::move(t);
    return settle();
  }

  /// One interactive update: warm start, at most DragSettings::max_iterations iterations.
  DeformResult drag(std::vector<Vec2> targets) { return solve(std::move(targets), true); }
  /// Iterates to convergence (the options' iteration limit) from the current shape.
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
  std::vector<Index> handles_;
  std::vector<Vec2> targets_;
  std::vector<Vec2> positions_;
  std::optional<DeformResult> last_;
};

/// A swept hex mesh with what the sweep view shows. `worst_count` matches `rigidsweep quality`'s
/// default --worst, so the page lists the same elements.
class SweepSession {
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

  Json json() const {
    const HexMesh& m = result_.mesh;
    Json nodes = Json::array(), hexes = Json::array(), sj = Json::array();
    for (const Vec3& p : m.nodes) nodes.push_back(p.x()), nodes.push_back(p.y()), nodes.push_back(p.z());
    for (const Hex& h : m.hexes)
      for (Index v : h) hexes.push_back(v);
    for (const ElementMetrics& e : quality_.elements) sj.push_back(number(e.scaled_jacobian));
    Json worst = Json::array();
    for (const WorstElement& w : quality_.worst)
      worst.push_back({{"id", w.id},
                       {"layer", w.layer},
                       {"scaled_jacobian", number(w.scaled_jacobian)},
                       {"centroid", {w.centroid.x(), w.centroid.y(), w.centroid.z()}}});
    Index n_layers = 0;
    for (Index l : m.layer) n_layers = std::max(n_layers, l + 1);
    return {{"name", name_},
            {"nodes", std::move(nodes)},
            {"hexes", std::move(hexes)},
            {"layer", m.layer},
            {"n_layers", n_layers},
            {"scaled_jacobian", std::move(sj)},
            {"min_scaled_jacobian", number(quality_.scaled_jacobian.min)},
            {"n_inverted", quality_.n_inverted},
            {"worst", std::move(worst)},
            {"outlines", outlines()},
            {"report", Json::parse(report_)}};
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

}  // namespace rigidsweep::serve
