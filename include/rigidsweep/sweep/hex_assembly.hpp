#pragma once
// Hexahedra from stacked layers (docs/METHOD.md §6.4).
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/mesh/topology.hpp>
#include <rigidsweep/sweep/path.hpp>
#include <span>
#include <vector>

namespace rigidsweep {

/// Hex (a_k b_k c_k d_k a_{k+1} b_{k+1} c_{k+1} d_{k+1}) per source quad (a b c d) and layer k,
/// node j of layer k at index k·n + j, placed by frames[k]. Orientation is fixed once for the
/// whole mesh by the sign of Σ ((b−a)×(c−a))·(a_1−a) over the first layer (quads reversed to
/// (a d c b) when negative). Surfaces `source` (layer 0 bottoms), `target` (last layer tops),
/// `side` (over the boundary edges), outward; node sets of the same names; HexMesh::layer filled.
/// \pre layers.size() == frames.size() >= 2, each layer one position per source vertex
/// \throw InvalidInputError if the source has a triangle (naming it) or the sizes disagree
HexMesh assemble_hexes(const PolyMesh2& source, const MeshTopology& topo,
                       const std::vector<std::vector<Vec2>>& layers, std::span<const SectionFrame> frames);

}  // namespace rigidsweep
