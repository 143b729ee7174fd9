#pragma once
// A hex mesh handed over layer by layer (docs/SWEEP.md "Streaming"): the producer (the streamed
// sweep) announces the counts first, then gives the nodes of each node layer and the hexes of each
// hex layer as they are made, so neither side holds the whole mesh. The writers are in io/
// (io/hex_stream_writer.hpp).
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <span>
#include <string>
#include <vector>

namespace rigidsweep {

/// What a streamed mesh holds, known before its first layer: node layers 0..L of `nodes_per_layer`
/// nodes each (node j of layer k is node k·n + j), hex layers 0..L-1 of `hexes_per_layer` hexes
/// (hex c of layer k is hex k·m + c), and face groups whose quads come with the hex layers.
struct HexStreamLayout {
  Index nodes_per_layer = 0;  ///< n
  Index hex_layers = 0;       ///< L >= 1
  Index hexes_per_layer = 0;  ///< m
  std::string volume_name = "volume";
  struct Group {
    std::string name;
    std::vector<Index> quads_per_layer;  ///< L entries: the group's quads that hex layer k brings
  };
  std::vector<Group> surfaces;
  /// Node sets (HexMesh::node_sets; written by the Exodus writer only, as in memory): node k·n + j
  /// is in the set when k is one of `layers` (ascending) and j one of `local` (ascending).
  struct NodeSet {
    std::string name;
    std::vector<Index> local;
    std::vector<Index> layers;
  };
  std::vector<NodeSet> node_sets;
  /// Per-hex real arrays whose values come with each hex layer (after the "layer" array, which the
  /// writers make themselves, as HexMesh::layer's).
  std::vector<std::string> cell_fields;

  Index n_nodes() const noexcept { return nodes_per_layer * (hex_layers + 1); }
  Index n_hexes() const noexcept { return hexes_per_layer * hex_layers; }
  Index n_quads() const noexcept {
    Index q = 0;
    for (const Group& g : surfaces)
      for (Index c : g.quads_per_layer) q += c;
    return q;
  }
};

/// Hex layer k: its hexes (global node indices), each group's quads of this layer with the hex each
/// bounds (global hex index, FaceGroup::hex), and one value per hex for each cell field.
struct HexLayerBlock {
  Index layer = 0;
  std::span<const Hex> hexes;
  std::vector<std::span<const Quad>> quads;     ///< per group of the layout
  std::vector<std::span<const Index>> owner;    ///< per group, parallel to quads
  std::vector<std::span<const double>> fields;  ///< per cell field of the layout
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
