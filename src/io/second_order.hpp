#pragma once
// Private to rigidsweep_io: what the hex writers need of second-order meshes (HexMesh::hexes2,
// docs/FORMATS.md "Second-order hexes").
#include <fmt/format.h>

#include <array>
#include <rigidsweep/error.hpp>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <vector>

namespace rigidsweep::io_detail {

/// True for a hex20/hex27 mesh, after checking hexes2 (one per hex, indices in range, corners as
/// `hexes`); false for a linear one. \throw InvalidMeshError naming the hex
inline bool check_second_order(const HexMesh& m) {
  if (m.nodes_per_hex == 8) return false;
  if (m.nodes_per_hex != 20 && m.nodes_per_hex != 27)
    throw InvalidMeshError(fmt::format("nodes_per_hex is {}; expected 8, 20 or 27", m.nodes_per_hex));
  if (m.hexes2.size() != m.hexes.size())
    throw InvalidMeshError(
        fmt::format("{} second-order node lists for {} hexes", m.hexes2.size(), m.hexes.size()));
  for (std::size_t h = 0; h < m.hexes2.size(); ++h)
    for (std::size_t i = 0; i < static_cast<std::size_t>(m.nodes_per_hex); ++i) {
      const Index v = m.hexes2[h][i];
      if (v < 0 || static_cast<std::size_t>(v) >= m.nodes.size() || (i < 8 && v != m.hexes[h][i]))
        throw InvalidMeshError(
            fmt::format("second-order hex {} has node {} at local node {} (the mesh has {} nodes)", h, v, i,
                        m.nodes.size()),
            static_cast<std::int64_t>(h), v);
    }
  return true;
}

/// VTK's order (VTK_QUADRATIC_HEXAHEDRON 25, VTK_TRIQUADRATIC_HEXAHEDRON 29; Abaqus C3D20 shares
/// the first 20) as positions in Gmsh's order: VTK node k is Gmsh node gmsh_of_vtk[k]. VTK's edges
/// run bottom ring, top ring, verticals; its faces -x, +x, -y, +y, -z, +z.
inline constexpr std::array<int, 27> gmsh_of_vtk{0,  1,  2,  3,  4,  5,  6,  7,  8,  11, 13, 9,  16, 18,
                                                 19, 17, 10, 12, 14, 15, 22, 23, 21, 24, 20, 25, 26};

/// Exodus II's HEX20 / HEX27 order as positions in Gmsh's (docs/FORMATS.md "Second-order hexes"):
/// edges bottom ring, verticals, top ring; then (HEX27) the centre, the faces -z, +z, -x, +x, -y, +y.
inline constexpr std::array<int, 27> gmsh_of_exodus{0,  1,  2,  3,  4,  5,  6,  7,  8,  11, 13, 9,  10, 12,
                                                    14, 15, 16, 18, 19, 17, 26, 20, 25, 22, 23, 21, 24};

/// Abaqus C3D20 / C3D27 order as positions in Gmsh's: C3D20 is VTK's first 20; C3D27 adds the centre,
/// the faces 1-2-3-4 and 5-8-7-6, then the side faces in Abaqus's face order (S3 1-5-6-2, S4 2-6-7-3,
/// S5 3-7-8-4, S6 4-8-5-1), as Gmsh's own Abaqus writer numbers them.
inline constexpr std::array<int, 27> gmsh_of_abaqus{0,  1,  2,  3,  4,  5,  6,  7,  8,  11, 13, 9,  16, 18,
                                                    19, 17, 10, 12, 14, 15, 26, 20, 25, 21, 23, 24, 22};

/// HexMesh keeps a second-order mesh's corner nodes before its other nodes (hex_mesh.hpp): renumbers
/// the nodes stably (corners in file order, then the rest) and every hex's node lists with them.
/// Returns the map old index -> new index, for whatever else refers to nodes.
inline std::vector<Index> corners_first(HexMesh& m) {
  const std::size_t n = m.nodes.size();
  std::vector<char> corner(n, 0);
  for (const Hex& h : m.hexes)
    for (Index v : h) corner[static_cast<std::size_t>(v)] = 1;
  std::vector<Index> to(n);
  Index next = 0;
  for (std::size_t v = 0; v < n; ++v)
    if (corner[v]) to[v] = next++;
  for (std::size_t v = 0; v < n; ++v)
    if (!corner[v]) to[v] = next++;
  std::vector<Vec3> x(n);
  for (std::size_t v = 0; v < n; ++v) x[static_cast<std::size_t>(to[v])] = m.nodes[v];
  m.nodes = std::move(x);
  for (Hex& h : m.hexes)
    for (Index& v : h) v = to[static_cast<std::size_t>(v)];
  for (Hex27& h : m.hexes2)
    for (int k = 0; k < m.nodes_per_hex; ++k)
      h[static_cast<std::size_t>(k)] = to[static_cast<std::size_t>(h[static_cast<std::size_t>(k)])];
  for (FaceGroup& g : m.surfaces)
    for (Quad& q : g.quads)
      for (Index& v : q) v = to[static_cast<std::size_t>(v)];
  for (NodeGroup& g : m.node_sets)
    for (Index& v : g.nodes) v = to[static_cast<std::size_t>(v)];
  return to;
}

}  // namespace rigidsweep::io_detail
