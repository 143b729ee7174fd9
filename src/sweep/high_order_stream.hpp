#pragma once
// Private to rigidsweep_sweep: elevate_hex_order() for a swept mesh, one hex layer at a time
// (docs/SWEEP.md "Streaming"). A swept mesh's hexes are its source quads over each layer, so the
// order in which elevate_hex_order() meets the mid nodes (hex by hex, edge by edge) repeats from
// layer to layer: layer 0 brings its bottom plane's edges and faces, its vertical edges and side
// faces and its top plane's; every later layer the same but the bottom plane (the layer below's
// top). Each layer's new nodes are one run of indices, and their order within it is the same for
// every layer after the first. The positions are elevate_hex_order()'s expressions in its order,
// so the two give the same bits (tests/sweep/stream).
#include <array>
#include <cstdint>
#include <functional>
#include <rigidsweep/mesh/hex_mesh.hpp>
#include <rigidsweep/quality/hex_quality.hpp>
#include <rigidsweep/sweep/high_order.hpp>
#include <span>
#include <utility>
#include <vector>

namespace rigidsweep::detail {

class SweptSecondOrder {
public:
  /// `quads`: each hex's bottom quad (source node indices, in the hexes' orientation), hex c of
  /// layer k being quads[c] between node layers k and k + 1; n source nodes, L hex layers.
  SweptSecondOrder(HexElement element, Index n, std::vector<Quad> quads, Index L);

  int nodes_per_hex() const noexcept { return npe_; }
  /// Mid-edge / mid-face nodes that hex layer k brings (HexStreamLayout::mid_edge_nodes).
  Index edge_nodes(Index k) const noexcept { return static_cast<Index>(edge_order_[k == 0 ? 0 : 1].size()); }
  Index face_nodes(Index k) const noexcept {
    return full_ ? static_cast<Index>(face_order_[k == 0 ? 0 : 1].size()) : 0;
  }

  /// Hex c of layer k's node indices (Gmsh's order), as elevate_hex_order() numbers them.
  Hex27 hex27(Index k, Index c) const noexcept;

  /// The nodes that the group faces (hex c of layer k, local face lf; `quads` their corners, as
  /// hex_local_faces orders them) bring to a node set named like their group: their quad8/quad9's
  /// mid nodes that layer k brings, ascending; `n_edge` of them are mid-edge nodes, the rest
  /// mid-face nodes. \throw InvalidMeshError if a quad is not the face it names
  std::vector<Index> set_entries(Index k, std::span<const std::pair<Index, int>> faces,
                                 std::span<const Quad> quads, Index& n_edge) const;

  /// Places hex layer k's new nodes: node layers k (`lo`) and k + 1 (`hi`) in 3-D; `vertical(j)`
  /// the placed mid node of source node j's edge between them. Then the Gauss-point check,
  /// straightening what folds as elevate_hex_order() does.
  void make_layer(Index k, std::span<const Vec3> lo, std::span<const Vec3> hi,
                  const std::function<Vec3(Index)>& vertical);

  // Layer k's results, valid until the next make_layer().
  std::span<const Hex27> hexes2() const noexcept { return hexes2_; }
  std::span<const Vec3> edge_x() const noexcept { return out_edge_; }
  std::span<const Vec3> face_x() const noexcept { return out_face_; }
  std::span<const Vec3> centre_x() const noexcept {
    return full_ ? std::span<const Vec3>(xc_) : std::span<const Vec3>();
  }
  /// Each hex's final curved Jacobian.
  std::span<const CurvedJacobian> jacobians() const noexcept { return jac_; }

  /// elevate_hex_order()'s report over the layers made so far (all of them: the mesh's).
  HighOrderReport report() const;

private:
  enum : std::uint8_t { kBottom, kVertical, kTop };  // an edge's (or face's) place in its layer
  struct Item {
    std::uint8_t kind;
    Index id;  // source edge (bottom/top edges, side faces), source node (vertical edges), quad
  };
  Vec3 node_x(Index c, int i) const noexcept;
  void gather(Index c, std::array<Vec3, 27>& p) const noexcept;
  Vec3 coons(Index c, int f) const noexcept;
  Vec3 centre(Index c) const noexcept;
  void place_faces_and_centres();

  HexElement element_;
  int npe_;
  bool full_;
  Index n_, m_, L_, n_edges_ = 0;
  std::vector<Quad> quads_;
  std::vector<std::array<Index, 4>> qedge_;        // per quad: source edge of bottom edges 0-1, 1-2, 2-3, 3-0
  std::vector<std::array<Index, 2>> edge_ends_;    // per source edge
  std::vector<std::pair<Index, int>> side_owner_;  // per source edge: the (quad, face) meeting it first
  std::array<std::vector<Item>, 2> edge_order_, face_order_;  // new nodes in order: layer 0, layers >= 1
  // Position of an item in its layer's run, per pattern (-1: not new there): bottom, vertical, top.
  std::array<std::array<std::vector<Index>, 3>, 2> edge_pos_, face_pos_;
  Index first_face_ = 0, first_centre_ = 0;

  // The layer being made.
  Index k_ = -1;
  std::span<const Vec3> lo_, hi_;
  std::vector<Vec3> xb_, xv_, xt_;     // mid-edge nodes: bottom plane, vertical, top plane
  std::vector<char> curved_;           // per vertical edge
  std::vector<Vec3> xfb_, xfs_, xft_;  // mid-face nodes: bottom, side, top
  std::vector<Vec3> xc_;               // centres
  std::vector<Hex27> hexes2_;
  std::vector<Vec3> out_edge_, out_face_;
  std::vector<CurvedJacobian> jac_;

  // Over the layers.
  std::size_t curved_edges_ = 0, straightened_ = 0, nonpositive_ = 0;
  double min_ratio_ = 2.0;
};

}  // namespace rigidsweep::detail
