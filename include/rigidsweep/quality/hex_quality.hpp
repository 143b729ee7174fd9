#pragma once
// Hexahedral quality metrics with Verdict's definitions (Stimpson et al. 2007; docs/QUALITY.md):
// scaled Jacobian, shape, skew, condition number, edge ratio and Jacobian, for one hex or a mesh.
// Node order as VTK and Gmsh: bottom quad 0-1-2-3, top quad 4-5-6-7 above it (mesh/hex_mesh.hpp).
#include <array>
#include <memory>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/quality/report.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// For each corner c, its three neighbours (e1, e2, e3) such that det[e1 e2 e3] > 0 at every corner
/// of a positively oriented hex (Verdict's matrices A_0..A_7).
inline constexpr std::array<std::array<int, 3>, 8> hex_corner_neighbours{
    {{1, 3, 4}, {2, 0, 5}, {3, 1, 6}, {0, 2, 7}, {7, 5, 0}, {4, 6, 1}, {5, 7, 2}, {6, 4, 3}}};

/// The 12 edges of a hex (node pairs), bottom ring, top ring, then the vertical edges.
inline constexpr std::array<std::array<int, 2>, 12> hex_edges{
    {{0, 1}, {1, 2}, {2, 3}, {3, 0}, {4, 5}, {5, 6}, {6, 7}, {7, 4}, {0, 4}, {1, 5}, {2, 6}, {3, 7}}};

/// Verdict's nine samples of the scaled Jacobian, det[e1 e2 e3] / (|e1||e2||e3|): the corners 0..7
/// (edges to hex_corner_neighbours) and, at index 8, the centre (principal axes X1, X2, X3).
/// A sample with a zero-length edge or axis is 0 (degenerate).
std::array<double, 9> hex_scaled_jacobian_samples(std::span<const Vec3, 8> p) noexcept;

/// Minimum of hex_scaled_jacobian_samples(): 1 for any box, <= 0 for an inverted or degenerate hex.
double hex_scaled_jacobian(std::span<const Vec3, 8> p) noexcept;

/// All six Verdict metrics of one hex.
ElementMetrics hex_metrics(std::span<const Vec3, 8> p) noexcept;

/// The eight node positions of hex h.
/// \throw InvalidMeshError naming the hex if h or one of its node indices is out of range
std::array<Vec3, 8> hex_corners(const HexMesh& mesh, Index h);

/// Scaled Jacobian of every hex, in hex order.
/// \throw InvalidMeshError for a node index out of range or a non-finite coordinate
std::vector<double> hex_scaled_jacobians(const HexMesh& mesh);
std::vector<double> hex_scaled_jacobians(std::span<const Vec3> nodes, std::span<const Hex> hexes);

/// Every metric of every hex, in hex order. \throw InvalidMeshError as hex_scaled_jacobians()
std::vector<ElementMetrics> hex_metrics(const HexMesh& mesh);

/// The isoparametric map of a second-order hex (mesh/hex_mesh.hpp's Gmsh node order; 20 nodes:
/// serendipity shape functions, 27: triquadratic Lagrange) sampled at the 3×3×3 Gauss–Legendre
/// points (±√(3/5), 0): the smallest and largest det J and how many samples are <= 0.
struct CurvedJacobian {
  double min_det = 0.0;
  double max_det = 0.0;
  int n_nonpositive = 0;
  /// min_det / max_det: 1 for an affine hex, <= 0 when the curved element folds somewhere.
  double ratio() const noexcept { return max_det > 0.0 ? min_det / max_det : (min_det < 0.0 ? -1.0 : 0.0); }
};

/// \pre p.size() is 20 or 27
CurvedJacobian hex2_gauss_jacobian(std::span<const Vec3> p) noexcept;

/// Per hex of a second-order mesh (HexMesh::nodes_per_hex 20 or 27): hex2_gauss_jacobian().
/// Empty for a linear mesh. \throw InvalidMeshError for a node index out of range
std::vector<CurvedJacobian> hex2_gauss_jacobians(const HexMesh& mesh);

/// Quality report of a hex mesh; the worst elements carry HexMesh::layer when it is filled, and
/// QualityReport::layers summarises each layer. Second-order hexes are measured on their corners
/// (the Verdict metrics) and by their curved Jacobian at the Gauss points (QualityReport::curved).
/// \throw InvalidMeshError for a node index out of range, a non-finite coordinate or a layer
///        vector whose size differs from the hex count; InvalidInputError for bad options
QualityReport hex_quality_report(const HexMesh& mesh, const QualityOptions& options = {});

/// The same on raw arrays (e.g. one sweep stage before a HexMesh exists); `layer` may be empty.
QualityReport hex_quality_report(std::span<const Vec3> nodes, std::span<const Hex> hexes,
                                 std::span<const Index> layer, const QualityOptions& options = {});

/// hex_quality_report() one hex at a time, for a mesh that is never held whole (the streamed
/// sweep): add the hexes in mesh order, then finish(); the report is the one hex_quality_report()
/// gives for the same hexes and layers.
class HexQualityStream {
public:
  /// \throw InvalidInputError for bad options
  HexQualityStream(std::size_t n_hexes, bool layered, const QualityOptions& options = {});
  ~HexQualityStream();
  HexQualityStream(HexQualityStream&&) noexcept;
  HexQualityStream& operator=(HexQualityStream&&) noexcept;
  /// Adds the next hex (ids 0, 1, ... in call order) by its corners; returns its metrics.
  ElementMetrics add(std::span<const Vec3, 8> p, Index layer = -1);
  /// A second-order mesh (nodes_per_hex 20 or 27): the next hex's curved Jacobian (ids in call
  /// order, as add()'s), for QualityReport::curved.
  void add_curved(const CurvedJacobian& j, int nodes_per_hex);
  QualityReport finish();

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rigidsweep
