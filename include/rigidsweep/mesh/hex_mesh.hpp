#pragma once
// An all-hexahedral (or, for quality checks, all-quad surface) mesh with named groups.
#include <array>
#include <rigidsweep/mesh/types.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// Node order of a linear hex as in VTK and Gmsh: bottom quad 0-1-2-3, top quad 4-5-6-7 above it.
using Hex = std::array<Index, 8>;
using Quad = std::array<Index, 4>;

/// A boundary surface of a hex mesh: its quads (node indices, outward-facing) and, for each quad,
/// the hex and the local face (0..5, Exodus side numbering minus one) it belongs to.
struct FaceGroup {
  std::string name;
  std::vector<Quad> quads;
  std::vector<Index> hex;
  std::vector<int> local_face;
};

struct NodeGroup {
  std::string name;
  std::vector<Index> nodes;
};

/// Per-hex values written as cell data (VTU) or element data (MSH).
struct CellField {
  std::string name;
  std::vector<double> values;
};

struct HexMesh {
  std::vector<Vec3> nodes;
  std::vector<Hex> hexes;
  std::vector<Index> layer;  ///< per hex: sweep layer (0-based), empty if unknown
  std::vector<Index> block;  ///< per hex: block id (0-based), empty means one block
  /// Name of each block (a CAD volume's name); empty, or one per block id. The writers make one
  /// volume group per block with these names (msh physical volumes, inp ELSETs, exo element blocks).
  std::vector<std::string> block_names;
  std::vector<FaceGroup> surfaces;
  std::vector<NodeGroup> node_sets;
  std::string volume_name = "volume";
  std::vector<CellField> cell_fields;

  Index n_nodes() const noexcept { return static_cast<Index>(nodes.size()); }
  Index n_hexes() const noexcept { return static_cast<Index>(hexes.size()); }
};

/// Local faces of a hex in Exodus side order (outward normals for a positively oriented hex).
inline constexpr std::array<std::array<int, 4>, 6> hex_local_faces{
    {{0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}, {0, 4, 7, 3}, {0, 3, 2, 1}, {4, 5, 6, 7}}};

}  // namespace rigidsweep
