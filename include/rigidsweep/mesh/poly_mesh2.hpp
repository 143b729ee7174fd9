#pragma once
// A planar triangle, quad or mixed tri/quad mesh.
#include <array>
#include <rigidsweep/mesh/types.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// A triangle (v[3] == -1) or a quad, vertices counter-clockwise once validated.
struct Face {
  std::array<Index, 4> v{-1, -1, -1, -1};

  static Face tri(Index a, Index b, Index c) { return Face{{a, b, c, -1}}; }
  static Face quad(Index a, Index b, Index c, Index d) { return Face{{a, b, c, d}}; }
  int size() const noexcept { return v[3] < 0 ? 3 : 4; }
  Index operator[](int i) const noexcept { return v[static_cast<std::size_t>(i)]; }
  Index& operator[](int i) noexcept { return v[static_cast<std::size_t>(i)]; }
  /// Vertex i steps after corner k (cyclic).
  Index next(int k, int i = 1) const noexcept { return v[static_cast<std::size_t>((k + i) % size())]; }
  Index prev(int k) const noexcept { return v[static_cast<std::size_t>((k + size() - 1) % size())]; }
  bool operator==(const Face&) const = default;
};

/// Planar mesh: 2-D points and tri/quad faces.
///
/// `point_ids` / `face_ids` keep the tags a file gave (Gmsh node and element tags); empty means
/// 1..n. Readers fill them only where the format has tags, writers write them back.
struct PolyMesh2 {
  std::vector<Vec2> points;
  std::vector<Face> faces;
  std::vector<std::int64_t> point_ids;
  std::vector<std::int64_t> face_ids;

  Index n_vertices() const noexcept { return static_cast<Index>(points.size()); }
  Index n_faces() const noexcept { return static_cast<Index>(faces.size()); }
  bool all_triangles() const noexcept;
  bool all_quads() const noexcept;
  bool operator==(const PolyMesh2&) const = default;
};

/// Signed area of face f with the given vertex positions (positive when counter-clockwise).
double signed_area(const Face& f, std::span<const Vec2> x);

/// Axis-aligned bounding-box diagonal of the points (0 for fewer than two points).
double bbox_diagonal(std::span<const Vec2> x);

}  // namespace rigidsweep
