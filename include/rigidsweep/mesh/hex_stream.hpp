#pragma once
// A hex mesh handed over layer by layer (docs/SWEEP.md "Streaming"): the producer (the streamed
// sweep) announces the counts first, then gives the nodes of each node layer and the hexes of each
// hex layer as they are made, so neither side holds the whole mesh. The writers are in io/
// (io/hex_stream_writer.hpp).
#include <numeric>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <span>
#include <string>
#include <vector>

namespace rigidsweep {

/// What a streamed mesh holds, known before its first layer: node layers 0..L of `nodes_per_layer`
/// nodes each (node j of layer k is node k·n + j), hex layers 0..L-1 of `hexes_per_layer` hexes
/// (hex c of layer k is hex k·m + c), and face groups whose quads come with the hex layers.
///
/// Second-order hexes (`nodes_per_hex` 20 or 27, HexMesh's numbering: the extra nodes after the
/// corners) bring their extra nodes with the hex layers, in blocks: first every hex layer's mid-edge
/// nodes (`mid_edge_nodes[k]` for layer k, layer after layer), then every layer's mid-face nodes
/// (`mid_face_nodes[k]`, hex27), then one centre per hex in hex order (hex27).
struct HexStreamLayout {
  Index nodes_per_layer = 0;          ///< n
  Index hex_layers = 0;               ///< L >= 1
  Index hexes_per_layer = 0;          ///< m
  int nodes_per_hex = 8;              ///< 8, 20 (hex20) or 27 (hex27)
  std::vector<Index> mid_edge_nodes;  ///< second order: L entries, the mid-edge nodes layer k brings
  std::vector<Index> mid_face_nodes;  ///< hex27: L entries, the mid-face nodes layer k brings
  std::string volume_name = "volume";
  struct Group {
    std::string name;
    std::vector<Index> quads_per_layer;  ///< L entries: the group's quads that hex layer k brings
  };
  std::vector<Group> surfaces;
  /// Node sets (HexMesh::node_sets; written by the Exodus writer only, as in memory): node k·n + j
  /// is in the set when k is one of `layers` (ascending) and j one of `local` (ascending). A second-
  /// order set also holds the extra nodes that hex layer k brings: `mid_edge_nodes[k]` of its mid-edge
  /// block and `mid_face_nodes[k]` of its mid-face block (L entries each, or empty for none), given
  /// with the layer (HexLayerBlock::set_mid_nodes).
  struct NodeSet {
    std::string name;
    std::vector<Index> local;
    std::vector<Index> layers;
    std::vector<Index> mid_edge_nodes;
    std::vector<Index> mid_face_nodes;
  };
  std::vector<NodeSet> node_sets;
  /// Per-hex real arrays whose values come with each hex layer (after the "layer" array, which the
  /// writers make themselves, as HexMesh::layer's).
  std::vector<std::string> cell_fields;

  Index n_corner_nodes() const noexcept { return nodes_per_layer * (hex_layers + 1); }
  Index n_mid_edge_nodes() const noexcept {
    return std::accumulate(mid_edge_nodes.begin(), mid_edge_nodes.end(), Index{0});
  }
  Index n_mid_face_nodes() const noexcept {
    return std::accumulate(mid_face_nodes.begin(), mid_face_nodes.end(), Index{0});
  }
  Index n_centre_nodes() const noexcept { return nodes_per_hex == 27 ? n_hexes() : 0; }
  Index n_nodes() const noexcept {
    return n_corner_nodes() + n_mid_edge_nodes() + n_mid_face_nodes() + n_centre_nodes();
  }
  Index n_hexes() const noexcept { return hexes_per_layer * hex_layers; }
  Index n_quads() const noexcept {
    Index q = 0;
    for (const Group& g : surfaces)
      for (Index c : g.quads_per_layer) q += c;
    return q;
  }
  /// Nodes of a face-group quad: 4, 8 (quad8 of hex20) or 9 (quad9 of hex27).
  int nodes_per_quad() const noexcept { return nodes_per_hex == 20 ? 8 : (nodes_per_hex == 27 ? 9 : 4); }
};

/// Hex layer k: its hexes (global node indices), each group's quads of this layer with the hex each
/// bounds (global hex index, FaceGroup::hex), and one value per hex for each cell field. Second
/// order adds each hex's nodes, the group quads' nodes, the new nodes' positions and the node sets'
/// new entries.
struct HexLayerBlock {
  Index layer = 0;
  std::span<const Hex> hexes;
  std::vector<std::span<const Quad>> quads;     ///< per group of the layout
  std::vector<std::span<const Index>> owner;    ///< per group, parallel to quads
  std::vector<std::span<const double>> fields;  ///< per cell field of the layout
  // ---- second order (HexStreamLayout::nodes_per_hex 20 or 27) ----
  std::span<const Hex27> hexes2;  ///< per hex, Gmsh's order (HexMesh::hexes2; the first 8 are `hexes`)
  /// Per group, parallel to quads: quad8/quad9 in Gmsh's order (group_quad9()).
  std::vector<std::span<const std::array<Index, 9>>> quads2;
  std::span<const Vec3> mid_edge_x;  ///< the layer's mid-edge nodes, in node order
  std::span<const Vec3> mid_face_x;  ///< hex27: the layer's mid-face nodes, in node order
  std::span<const Vec3> centre_x;    ///< hex27: the centres of the layer's hexes
  /// Per node set: its new mid-edge then mid-face nodes (global indices, ascending; the counts of
  /// HexStreamLayout::NodeSet for this layer).
  std::vector<std::span<const Index>> set_mid_nodes;
};

/// Receives a streamed hex mesh. The producer calls begin(), then nodes(0), and for k = 0..L-1
/// nodes(k + 1) followed by hexes(k), then end(). A sink destroyed before end() (an exception on the
/// way) leaves nothing behind.
class HexLayerSink {
public:
  virtual ~HexLayerSink() = default;
  virtual void begin(const HexStreamLayout& layout) = 0;
  virtual void nodes(Index node_layer, std::span<const Vec3> x) = 0;
  virtual void hexes(const HexLayerBlock& block) = 0;
  /// Completes the output (a writer renames its file into place here).
  virtual void end() = 0;
};

}  // namespace rigidsweep
