#pragma once
// The sweep, stage by stage (docs/SWEEP.md): source face -> boundary correspondence ->
// projection onto the target -> layers -> hexahedra -> check. The library never prints; every
// figure is in SweepResult.
#include <functional>
#include <memory>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/hex_stream.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/quality/report.hpp>
#include <rigidsweep/sweep/correspondence.hpp>
#include <rigidsweep/sweep/layers.hpp>
#include <rigidsweep/sweep/path.hpp>
#include <rigidsweep/sweep/projection.hpp>
#include <rigidsweep/sweep/spec.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// Meshes an outline (outer loop CCW first, then holes) into quads of about `size`.
using OutlineMesher = std::function<PolyMesh2(const std::vector<Loop2>& loops, double size)>;

struct SweepOptions {
  /// Needed for SourceSpec::loops; the CLI passes mesh_outline_quads (sweep/outline_mesher.hpp)
  /// when the build has Gmsh.
  OutlineMesher outline_mesher;
  /// Compute every hex's scaled Jacobian and refuse (NoValidResultError) if one is <= 0.
  bool check_hexes = true;
  /// The streamed run asks this before each hex layer; false stops it (NoValidResultError naming
  /// the layer; the sink's end() is not called, so a writer leaves no file). Empty: never stops.
  std::function<bool()> should_continue;
};

struct SweepTimes {
  double meshing = 0.0;  ///< outline meshing and validation of the source
  double correspondence = 0.0;
  double projection = 0.0;
  double layers = 0.0;
  double assembly = 0.0;
  double check = 0.0;
  double total = 0.0;
  double write = 0.0;  ///< streamed: the time spent in the sink (not in `total`)
};

/// The 3-D check of the assembled hexes (Verdict's scaled Jacobian, 9 samples).
struct HexCheck {
  bool done = false;
  Index n_inverted = 0;  ///< scaled Jacobian <= 0
  double min_scaled_jacobian = 0.0;
  Index worst_hex = -1;
  Index worst_layer = -1;
  Vec3 worst_centroid = Vec3::Zero();
  /// Per hex layer 0 .. L-1 (the rule: docs/SWEEP.md §5 "Layer quality").
  std::vector<double> per_layer_min_sj, per_layer_mean_sj;
  /// The end faces' own (planar) minimum scaled Jacobian: the source and the projected end face.
  double source_face_min_planar_sj = 0.0, end_face_min_planar_sj = 0.0;
  /// Every interior hex layer (1 .. L-2) has min SJ >= min(layer 0, layer L-1) - 0.02.
  bool interior_layers_ok = true;
  Index worst_interior_layer = -1;  ///< the interior layer of the lowest min, -1 when L < 3
  double blend_skew = 0.0;          ///< LayerStack::skew of the layers checked
};

/// What the corners allow (docs/SHAPE.md): a target corner of angle θ taking a source node with k
/// elements gives them θ/k on average, so no placement does better than sin(θ/k) there.
struct CornerQuality {
  Index k = 0;                    ///< elements at the source node
  double theta_over_k_deg = 0.0;  ///< target angle / k
  double ceiling = 1.0;           ///< sin(θ/k), clamped to [-1, 1]
  double achieved = 0.0;          ///< min planar scaled Jacobian of those elements at the end face
};

struct QualityCeiling {
  double worst_corner_ceiling = 1.0;  ///< min over matched corners (1 without corners)
  Index worst_corner = -1;            ///< index into correspondence.corners
  double source_min_sj = 1.0;         ///< the source face's own min planar SJ (bounds its end layer)
  double end_face_min_sj = 1.0;       ///< the projected end face's min planar SJ
  double min_hex_sj = 0.0;            ///< the check's minimum (0 when not checked)
  double bound = 1.0;                 ///< min(worst_corner_ceiling, source_min_sj)
  bool within = true;                 ///< min_hex_sj >= worst_corner_ceiling - 0.05
  std::string reason;                 ///< why not, when !within
};

struct SweepResult {
  /// The hexes; empty when streamed (run(HexLayerSink&)), which gave them to the sink instead.
  HexMesh mesh;
  Index n_nodes = 0;  ///< of the mesh made (streamed or not)
  Index n_hexes = 0;
  bool streamed = false;
  /// Second-order elements (SweepSpec::element hex20 / hex27): how their mid nodes were placed.
  HighOrderReport high_order;
  PolyMesh2 source;  ///< the source face as swept (validated, CCW)
  Correspondence correspondence;
  StageReport projection;
  LayersMethod layers_method = LayersMethod::linear;
  std::vector<LayersMethod> layers_tried;
  std::vector<LayerReport> layers;
  HexCheck hexes;
  std::vector<CornerQuality> corner_quality;  ///< parallel to correspondence.corners
  QualityCeiling ceiling;
  SweepTimes times;
  std::vector<std::string> notes;
};

class Sweeper {
public:
  /// \throw InvalidInputError from check_spec()
  explicit Sweeper(SweepSpec spec, SweepOptions options = {});
  ~Sweeper();
  Sweeper(Sweeper&&) noexcept;
  Sweeper& operator=(Sweeper&&) noexcept;

  const SweepSpec& spec() const noexcept;

  /// The source face: the given mesh, or the outline meshed by the outline mesher; validated.
  /// \throw InvalidInputError "this build has no outline meshing (Gmsh)" for source loops without
  ///   a mesher; InvalidMeshError for a bad source (naming the element); InvalidInputError for a
  ///   triangle, several components, or a revolve axis that meets the section
  const PolyMesh2& source();
  const MeshTopology& topology();
  /// \throw as match_boundaries() / match_boundaries_to_mesh()
  const Correspondence& correspondence();
  /// The end face (before the twist). \throw as project_face()
  const ProjectionResult& projection();
  /// \throw as build_layers()
  const LayerStack& layers();
  /// Assembles (and, with check_hexes, checks) the hex mesh. \throw NoValidResultError naming the
  ///   hex, its layer and centroid when a hex is inverted
  SweepResult run();
  /// The streamed sweep (docs/SWEEP.md "Streaming"): the layers are made one at a time
  /// (LayerStream) and each hex layer goes to `sink` as soon as it is made and checked, so memory
  /// holds the source face and a few layers, not the mesh. The hexes, groups and cell arrays are
  /// those run() makes, and so is the result (with an empty `mesh`); `quality`, if given, gets
  /// hex_quality_report() of the mesh. An inverted hex stops the output at once (sink.end() is not
  /// called: a writer then leaves no file) and, once the rest is checked, throws as run() does.
  /// Second-order elements (hex20, hex27) get their mid nodes layer by layer, numbered and placed
  /// as run() places them, with the Gauss-point check (`quality->curved` too); an element still
  /// folded at a Gauss point stops the output as an inverted hex does, and throws what the CLI
  /// says of it in memory. The hexes are always checked (check_hexes only says whether their
  /// scaled Jacobians go to the sink as the cell field "scaled_jacobian").
  /// \throw as run(); NoValidResultError for a folded second-order element; whatever the sink throws
  SweepResult run(HexLayerSink& sink, QualityReport* quality = nullptr,
                  const QualityOptions& quality_options = {});

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One-shot: Sweeper(spec, options).run().
SweepResult sweep(const SweepSpec& spec, const SweepOptions& options = {});

}  // namespace rigidsweep
