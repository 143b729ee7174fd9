// A rank's part of the gathered mesh (apps/mpi/part.hpp).
#include "part.hpp"

#include <rigidsweep/sweep/cad_session.hpp>

namespace rigidsweep::mpi {

GlobalLayout global_layout(std::span<const GroupSize> groups) {
  GlobalLayout l;
  std::int64_t corners = 0, mids = 0, hexes = 0;
  for (const GroupSize& g : groups) {
    l.corner_at.push_back(corners);
    l.mid_at.push_back(mids);
    l.hex_at.push_back(hexes);
    corners += g.corner_nodes;
    mids += g.nodes - g.corner_nodes;
    hexes += g.hexes;
  }
  for (std::int64_t& m : l.mid_at) m += corners;
  l.n_nodes = corners + mids;
  l.n_hexes = hexes;
  return l;
}

RankPart build_part(std::vector<CadSweepResult>&& groups, std::span<const std::size_t> group_ids,
                    const GlobalLayout& layout, const CadClassification& cls, int part, int n_parts) {
  RankPart p;
  p.part = part;
  p.n_parts = n_parts;
  p.n_global_nodes = layout.n_nodes;
  p.n_global_hexes = layout.n_hexes;
  // Local numbering is the concatenation of this rank's groups (the same rule as the global one,
  // over fewer groups): corners of each group, then the mid nodes of each group.
  std::vector<std::int64_t> corner_ids, mid_ids;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const HexMesh& m = groups[k].mesh;
    std::int64_t nc = 0;
    if (m.nodes_per_hex == 8)
      nc = m.n_nodes();
    else
      for (const Hex& h : m.hexes)
        for (Index v : h) nc = std::max<std::int64_t>(nc, v + 1);
    const std::size_t g = group_ids[k];
    for (std::int64_t v = 0; v < nc; ++v) corner_ids.push_back(layout.corner_at[g] + v);
    for (std::int64_t v = nc; v < m.n_nodes(); ++v) mid_ids.push_back(layout.mid_at[g] + (v - nc));
    for (std::int64_t h = 0; h < m.n_hexes(); ++h) p.global_hex.push_back(layout.hex_at[g] + h);
  }
  p.global_node = std::move(corner_ids);
  p.global_node.insert(p.global_node.end(), mid_ids.begin(), mid_ids.end());
  p.mesh = concatenate_cad_results(std::move(groups), cls).mesh;
  return p;
}

}  // namespace rigidsweep::mpi
