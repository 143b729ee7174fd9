#pragma once
// The interior layers of a sweep (docs/METHOD.md §6.3): boundary nodes from the linking sides,
// interior nodes by linear blend, two-sided affine blend or deformation; each layer made valid.
#include <rigidsweep/sweep/projection.hpp>
#include <span>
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
  double seconds = 0.0;
};

/// Boundary node i at parameter t on the linking side: R(t·twist)·((1 − t)·s_i + t·p_i).
Vec2 linking_side_point(const PathSpec& path, const Vec2& source, const Vec2& target, double t);

/// Builds every layer. `projected` is the end face before the twist (ProjectionResult::positions).
/// `deform` configures the `deform` method (hard handles, Reference::affine except for laplace;
/// affine / siiv / igarashi become paper).
/// automatic runs linear and affine_blend (both cost O(n) per layer) and keeps the valid one with
/// the higher minimum planar scaled Jacobian (linear on ties); if both leave a layer inverted it
/// runs deform, and keeps whichever of the three inverted least. Whatever is still inverted is
/// untangled (boundary fixed).
/// \throw NoValidResultError naming the layer and element if a layer cannot be made valid
LayerStack build_layers(const PolyMesh2& source, std::span<const Index> boundary,
                        std::span<const Vec2> boundary_targets, std::span<const Vec2> projected,
                        const PathSpec& path, LayersMethod method, const DeformOptions& deform = {},
                        const UntangleOptions& untangle_options = {});

}  // namespace rigidsweep
