#pragma once
// Planar element validity and simple metrics, evaluated at any positions of a mesh's vertices.
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// Triangle valid ⇔ signed area > 0; quad valid ⇔ all four corner cross products > 0 (the
/// bilinear map's Jacobian is affine along each edge, so corner positivity suffices).
bool is_valid_element(const Face& f, std::span<const Vec2> x);

/// Ids of the faces that are not valid at positions x (inverted, degenerate or, for quads, not
/// strictly convex at a corner).
std::vector<Index> inverted_elements(const PolyMesh2& mesh, std::span<const Vec2> x);

struct AreaRatioRange {
  double min = 1.0;
  double max = 1.0;
};
/// Range over faces of signed area at x divided by signed area at rest.
AreaRatioRange area_ratio_range(const PolyMesh2& rest, std::span<const Vec2> x);

/// Minimum over corners of the scaled Jacobian of a planar element at x (cross / |a||b|; for
/// triangles scaled so an equilateral triangle gives 1).
double planar_scaled_jacobian(const Face& f, std::span<const Vec2> x);

/// Smallest interior angle of a triangle or quad, in degrees (negative orientation gives < 0).
double min_angle_deg(const Face& f, std::span<const Vec2> x);

}  // namespace rigidsweep
