#pragma once
// The interior layers of a sweep (docs/METHOD.md §6.3): boundary nodes from the linking sides,
// interior nodes by linear blend, two-sided affine blend or deformation; each layer made valid.
#include <memory>
#include <rigidsweep/sweep/path.hpp>
#include <rigidsweep/sweep/projection.hpp>
#include <span>
#include <string>
#include <vector>

namespace rigidsweep {

struct LayerReport {
  Index layer = 0;  ///< 1 .. L-1 (the end faces are the source and the projection)
  double t = 0.0;
  StageReport stage;
};

struct LayerStack {
  std::vector<double> t;                       ///< t_0 = 0 .. t_L = 1
  std::vector<std::vector<Vec2>> positions;    ///< per t: 2-D positions in the section frame (twist included)
  LayersMethod method = LayersMethod::linear;  ///< the method used (never automatic)
  std::vector<LayersMethod> tried;             ///< the methods run, in order
  std::vector<LayerReport> reports;            ///< interior layers of `method`
  /// linear: node j of layer k blends by u = t + skew·t(1 − t) between the source and the end face
  /// (0: u = t); chosen to maximise the minimum hex scaled Jacobian (docs/SWEEP.md §5).
  double skew = 0.0;
  double seconds = 0.0;
};

/// Boundary node i at parameter t on the linking side: R(t·twist)·((1 − t)·s_i + t·p_i).
Vec2 linking_side_point(const PathSpec& path, const Vec2& source, const Vec2& target, double t);

/// Builds every layer. `projected` is the end face before the twist (ProjectionResult::positions).
/// `deform` configures the `deform` method (hard handles, Reference::affine except for laplace;
/// affine / siiv / igarashi become paper).
/// linear blends in the section's turning frame, with the skew (LayerStack::skew) that maximises
/// the minimum hex scaled Jacobian. automatic runs linear and affine_blend (both cost O(n) per
/// layer) and keeps the valid one whose hexes keep the interior-layer rule (layer_hex_quality),
/// then the higher minimum hex scaled Jacobian (linear on ties); if both leave a layer inverted it
/// runs deform, and keeps whichever of the three inverted least. Whatever is still inverted is
/// untangled (boundary fixed).
/// \throw NoValidResultError naming the layer and element if a layer cannot be made valid
LayerStack build_layers(const PolyMesh2& source, std::span<const Index> boundary,
                        std::span<const Vec2> boundary_targets, std::span<const Vec2> projected,
                        const PathSpec& path, LayersMethod method, const DeformOptions& deform = {},
                        const UntangleOptions& untangle_options = {});

/// build_layers() one layer at a time, for a sweep that keeps no stack (docs/SWEEP.md
/// "Streaming"): the constructor makes the same choice of method and skew in passes that keep no
/// layer, then next() gives layers 0, 1, .., L in order, each exactly as build_layers() would have it
/// (untangled likewise). A blend layer costs O(n) to remake; the deform layers are solved once more,
/// in order, by a fresh deformer (the method is then about twice as slow as in memory).
/// `source` must outlive the stream.
/// \throw as build_layers()
class LayerStream {
public:
  LayerStream(const PolyMesh2& source, std::span<const Index> boundary,
              std::span<const Vec2> boundary_targets, std::span<const Vec2> projected, const PathSpec& path,
              LayersMethod method, const DeformOptions& deform = {},
              const UntangleOptions& untangle_options = {});
  ~LayerStream();
  LayerStream(LayerStream&&) noexcept;
  LayerStream& operator=(LayerStream&&) noexcept;

  const std::vector<double>& t() const noexcept;  ///< t_0 = 0 .. t_L = 1
  Index n_layers() const noexcept;                ///< L (hex layers)
  LayersMethod method() const noexcept;
  const std::vector<LayersMethod>& tried() const noexcept;
  double skew() const noexcept;
  /// The interior layers given so far (all of LayerStack::reports after the last).
  const std::vector<LayerReport>& reports() const noexcept;
  double seconds() const noexcept;  ///< the choice and the layers given so far
  /// The next layer's 2-D positions (layer 0 first). \throw NoValidResultError as build_layers();
  ///   InvalidInputError past layer L
  std::vector<Vec2> next();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  friend LayerStack build_layers(const PolyMesh2&, std::span<const Index>, std::span<const Vec2>,
                                 std::span<const Vec2>, const PathSpec&, LayersMethod, const DeformOptions&,
                                 const UntangleOptions&);
};

/// Hex quality layer by layer, and the rule that the interior layers keep the end layers' quality.
struct LayerHexQuality {
  std::vector<double> min_sj;       ///< per hex layer 0 .. L-1: the minimum scaled Jacobian
  std::vector<double> mean_sj;      ///< per hex layer: the mean
  std::vector<Index> worst_hex;     ///< per hex layer: the hex of the minimum (an index into `sj`)
  double ends_min = 0.0;            ///< min(min_sj[0], min_sj[L-1])
  double interior_min = 0.0;        ///< min over layers 1 .. L-2 (ends_min when L < 3)
  Index worst_interior_layer = -1;  ///< where interior_min is reached, -1 when L < 3
  /// interior_min >= ends_min - tolerance (always true for L < 3)
  bool interior_ok = true;
};

/// The hexes' minimum and mean scaled Jacobian per layer. `layer[i]` is hex i's layer (0-based);
/// when `block` is not empty only the hexes with block[i] == which count (one volume of several).
/// A layer with no hex gets NaN. The rule: every interior layer's minimum is at least
/// min(layer 0, layer L-1) - tolerance.
/// \throw InvalidInputError if the sizes disagree or a layer is negative
LayerHexQuality layer_hex_quality(std::span<const double> sj, std::span<const Index> layer,
                                  std::span<const Index> block = {}, Index which = 0,
                                  double tolerance = 0.02);

/// layer_hex_quality() one hex at a time (for hexes that are never held together).
class LayerQualityAccumulator {
public:
  /// Hex `id` (what LayerHexQuality::worst_hex reports) of `layer` has scaled Jacobian `sj`.
  /// \throw InvalidInputError for a negative layer
  void add(Index layer, double sj, Index id);
  LayerHexQuality finish(double tolerance = 0.02) const;

private:
  std::vector<double> min_, sum_;
  std::vector<Index> worst_;
  std::vector<std::size_t> count_;
};

/// The report's words for a rule that does not hold ("interior layer k has min SJ ..."), empty if
/// it holds.
std::string layer_quality_note(const LayerHexQuality& q, double tolerance = 0.02);

}  // namespace rigidsweep
