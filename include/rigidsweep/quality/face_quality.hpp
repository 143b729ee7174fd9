#pragma once
// Quadrilateral and triangle quality metrics with Verdict's definitions (Stimpson et al. 2007;
// docs/QUALITY.md), for planar tri/quad meshes (PolyMesh2) and for quad surfaces in 3-D.
//
// Orientation: planar elements are measured against +z, so a clockwise element is inverted
// (scaled Jacobian < 0), as in quality/planar.hpp. A 3-D surface quad is measured against its
// own centre normal X1 x X2 (Verdict), which flips with the quad: only folds show as inverted.
#include <array>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <rigidsweep/quality/report.hpp>
#include <span>

namespace rigidsweep {

/// Verdict's quad metrics of a planar quad (normal +z). Corners counter-clockwise for SJ > 0.
ElementMetrics quad_metrics(std::span<const Vec2, 4> p) noexcept;

/// Verdict's quad metrics of a quad in 3-D (normal from the principal axes X1 x X2).
ElementMetrics quad_metrics(std::span<const Vec3, 4> p) noexcept;

/// Verdict's triangle metrics of a planar triangle (normal +z); skew is NaN (Verdict has none).
ElementMetrics triangle_metrics(std::span<const Vec2, 3> p) noexcept;

/// Scaled Jacobian at each corner of a planar quad (index k = corner k).
std::array<double, 4> quad_scaled_jacobian_samples(std::span<const Vec2, 4> p) noexcept;

/// Metrics of face f (triangle or quad) with vertex positions x.
/// \pre the face's vertex indices are valid indices into x
ElementMetrics face_metrics(const Face& f, std::span<const Vec2> x) noexcept;

/// Quality report of a planar tri/quad mesh at its own points.
/// \throw InvalidMeshError naming the face for an index out of range, or the vertex for a
///        non-finite coordinate; InvalidInputError for bad options
QualityReport planar_quality_report(const PolyMesh2& mesh, const QualityOptions& options = {});

/// The same at other positions x of the mesh's vertices (e.g. a deformed state).
/// \throw InvalidInputError if x.size() != mesh.points.size(), else as above
QualityReport planar_quality_report(const PolyMesh2& mesh, std::span<const Vec2> x,
                                    const QualityOptions& options = {});

/// Quality report of a quad surface in 3-D (e.g. the side or end faces of a hex mesh).
/// \throw InvalidMeshError / InvalidInputError as planar_quality_report()
QualityReport quad_surface_quality_report(std::span<const Vec3> nodes, std::span<const Quad> quads,
                                          const QualityOptions& options = {});

}  // namespace rigidsweep
