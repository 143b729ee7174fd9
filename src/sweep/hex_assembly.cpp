#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/hex_assembly.hpp>
#include <unordered_set>

#include "util/index.hpp"

namespace rigidsweep {
namespace {

using util::sz;

std::uint64_t edge_key(Index a, Index b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

}  // namespace

HexMesh assemble_hexes(const PolyMesh2& source, const MeshTopology& topo,
                       const std::vector<std::vector<Vec2>>& layers, std::span<const SectionFrame> frames) {
  if (layers.size() < 2 || layers.size() != frames.size())
    throw InvalidInputError(
        fmt::format("hex assembly: {} layers of positions but {} frames (need >= 2 of each)", layers.size(),
                    frames.size()));
  const Index n = source.n_vertices();
  for (std::size_t k = 0; k < layers.size(); ++k)
    if (layers[k].size() != sz(n))
      throw InvalidInputError(fmt::format("hex assembly: layer {} has {} positions, the source {} vertices",
                                          k, layers[k].size(), n));
  for (Index f = 0; f < source.n_faces(); ++f)
    if (source.faces[sz(f)].size() != 4)
      throw InvalidInputError(
          fmt::format("element {} of the source face is a triangle: sweeping needs an all-quad source mesh "
                      "(recombine it, or "
                      "split every triangle into three quads)",
                      f));
  const Index L = static_cast<Index>(layers.size()) - 1;
  HexMesh h;
  h.nodes.resize(sz(n) * layers.size());
  for (std::size_t k = 0; k < layers.size(); ++k)
    for (Index j = 0; j < n; ++j) h.nodes[k * sz(n) + sz(j)] = frames[k].map(layers[k][sz(j)]);

  // Orientation, once for the whole mesh.
  double sign = 0.0;
  for (const Face& f : source.faces) {
    const Vec3 &a = h.nodes[sz(f[0])], &b = h.nodes[sz(f[1])], &c = h.nodes[sz(f[2])];
    const Vec3& a1 = h.nodes[sz(n + f[0])];
    sign += (b - a).cross(c - a).dot(a1 - a);
  }
  const bool flip = sign < 0.0;

  std::unordered_set<std::uint64_t> bedges;
  for (const auto& loop : topo.boundary_loops)
    for (std::size_t i = 0; i < loop.size(); ++i)
      bedges.insert(edge_key(loop[i], loop[(i + 1) % loop.size()]));

  FaceGroup src{"source", {}, {}, {}}, tgt{"target", {}, {}, {}}, side{"side", {}, {}, {}};
  const Index m = source.n_faces();
  h.hexes.reserve(sz(m) * sz(L));
  h.layer.reserve(sz(m) * sz(L));
  constexpr std::array<std::array<int, 2>, 4> bottom_edge{{{0, 1}, {1, 2}, {2, 3}, {3, 0}}};
  for (Index k = 0; k < L; ++k) {
    const Index lo = k * n, hi = (k + 1) * n;
    for (Index fi = 0; fi < m; ++fi) {
      const Face& f = source.faces[sz(fi)];
      const std::array<Index, 4> q =
          flip ? std::array<Index, 4>{f[0], f[3], f[2], f[1]} : std::array<Index, 4>{f[0], f[1], f[2], f[3]};
      const Hex hex{lo + q[0], lo + q[1], lo + q[2], lo + q[3], hi + q[0], hi + q[1], hi + q[2], hi + q[3]};
      const Index id = static_cast<Index>(h.hexes.size());
      h.hexes.push_back(hex);
      h.layer.push_back(k);
      auto add = [&](FaceGroup& g, int lf) {
        const auto& loc = hex_local_faces[static_cast<std::size_t>(lf)];
        g.quads.push_back(Quad{hex[sz(loc[0])], hex[sz(loc[1])], hex[sz(loc[2])], hex[sz(loc[3])]});
        g.hex.push_back(id);
        g.local_face.push_back(lf);
      };
      if (k == 0) add(src, 4);
      if (k == L - 1) add(tgt, 5);
      for (int e = 0; e < 4; ++e) {
        const auto [i, j] = bottom_edge[static_cast<std::size_t>(e)];
        if (bedges.count(edge_key(q[sz(i)], q[sz(j)]))) add(side, e);
      }
    }
  }
  h.surfaces = {std::move(src), std::move(tgt), std::move(side)};

  NodeGroup ns{"source", {}}, nt{"target", {}}, nside{"side", {}};
  for (Index j = 0; j < n; ++j) {
    ns.nodes.push_back(j);
    nt.nodes.push_back(L * n + j);
  }
  std::vector<Index> bnodes;
  for (const auto& loop : topo.boundary_loops) bnodes.insert(bnodes.end(), loop.begin(), loop.end());
  std::sort(bnodes.begin(), bnodes.end());
  for (Index k = 0; k <= L; ++k)
    for (Index b : bnodes) nside.nodes.push_back(k * n + b);
  h.node_sets = {std::move(ns), std::move(nt), std::move(nside)};
  return h;
}

}  // namespace rigidsweep
