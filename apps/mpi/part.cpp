// A rank's piece of the mesh (apps/mpi/part.hpp).
#include "part.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <rigidsweep/error.hpp>
#include <rigidsweep/sweep/cad_session.hpp>

namespace rigidsweep::mpi {

namespace {

std::int64_t corner_count(const HexMesh& m) {
  if (m.nodes_per_hex == 8) return m.n_nodes();
  std::int64_t nc = 0;
  for (const Hex& h : m.hexes)
    for (Index v : h) nc = std::max<std::int64_t>(nc, v + 1);
  return nc;
}

}  // namespace

GroupSize group_size(const HexMesh& mesh) {
  GroupSize s{corner_count(mesh), mesh.n_nodes(), mesh.n_hexes(), 0, mesh.nodes_per_hex};
  for (Index b : mesh.block) s.blocks = std::max<std::int64_t>(s.blocks, b + 1);
  return s;
}

GlobalLayout global_layout(std::span<const GroupSize> groups, const CadClassification& cls) {
  GlobalLayout l;
  std::int64_t corners = 0, mids = 0, hexes = 0, blocks = 0;
  for (const GroupSize& g : groups) {
    l.corner_at.push_back(corners);
    l.mid_at.push_back(mids);
    l.hex_at.push_back(hexes);
    corners += g.corner_nodes;
    mids += g.nodes - g.corner_nodes;
    hexes += g.hexes;
    blocks = std::max(blocks, g.blocks);
    l.nodes_per_hex = static_cast<int>(g.nodes_per_hex);
  }
  for (std::int64_t& m : l.mid_at) m += corners;
  l.n_nodes = corners + mids;
  l.n_hexes = hexes;
  // name_blocks(): one name per volume, none for a single volume.
  const std::int64_t names = cls.volumes.size() == 1 ? 0 : static_cast<std::int64_t>(cls.volumes.size());
  l.n_blocks = static_cast<int>(std::max<std::int64_t>({names, blocks, 1}));
  return l;
}

MeshPart build_part(std::vector<CadSweepResult>&& groups, std::span<const std::size_t> group_ids,
                    const GlobalLayout& layout, std::span<const GroupNames> names,
                    const CadClassification& cls, int part, int n_parts) {
  MeshPart p;
  p.part = part;
  p.n_parts = n_parts;
  p.n_global_nodes = layout.n_nodes;
  p.n_global_hexes = layout.n_hexes;
  p.n_global_blocks = layout.n_blocks;
  // Local numbering is the concatenation of this rank's groups (the global rule over fewer groups):
  // the corners of each group, then the mid nodes of each group. Groups are in increasing order, so
  // local nodes and hexes are in increasing global order, as split_mesh() orders them.
  std::vector<std::int64_t> corner_ids, mid_ids;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const HexMesh& m = groups[k].mesh;
    const std::int64_t nc = corner_count(m);
    const std::size_t g = group_ids[k];
    if (k > 0 && g <= group_ids[k - 1])
      throw Error(fmt::format("rigidsweep-mpi: part {}: groups out of order ({} after {})", part, g,
                              group_ids[k - 1]));
    for (std::int64_t v = 0; v < nc; ++v) corner_ids.push_back(layout.corner_at[g] + v);
    for (std::int64_t v = nc; v < m.n_nodes(); ++v) mid_ids.push_back(layout.mid_at[g] + (v - nc));
    for (std::int64_t h = 0; h < m.n_hexes(); ++h) p.global_hex.push_back(layout.hex_at[g] + h);
  }
  p.global_node = std::move(corner_ids);
  p.global_node.insert(p.global_node.end(), mid_ids.begin(), mid_ids.end());
  HexMesh mesh = concatenate_cad_results(std::move(groups), cls).mesh;
  mesh.nodes_per_hex = layout.nodes_per_hex;  // a part without groups too
  // split_mesh() leaves a hex20's unused slots 20..26 at 0.
  for (Hex27& h : mesh.hexes2)
    for (std::size_t k = static_cast<std::size_t>(mesh.nodes_per_hex); k < h.size(); ++k) h[k] = 0;
  // Every group's face groups and node sets, in group order; this rank's hold their elements.
  std::vector<FaceGroup> surfaces = std::move(mesh.surfaces);
  std::vector<NodeGroup> node_sets = std::move(mesh.node_sets);
  mesh.surfaces.clear();
  mesh.node_sets.clear();
  std::size_t next_surface = 0, next_set = 0, k = 0;
  for (std::size_t g = 0; g < names.size(); ++g) {
    const bool mine = k < group_ids.size() && group_ids[k] == g;
    if (mine) ++k;
    for (const std::string& name : names[g].surfaces) {
      if (!mine) {
        mesh.surfaces.push_back(FaceGroup{name, {}, {}, {}});
        continue;
      }
      if (next_surface >= surfaces.size() || surfaces[next_surface].name != name)
        throw Error(
            fmt::format("rigidsweep-mpi: part {}: group {}'s face group '{}' is missing", part, g, name));
      mesh.surfaces.push_back(std::move(surfaces[next_surface++]));
    }
    for (const std::string& name : names[g].node_sets) {
      if (!mine) {
        mesh.node_sets.push_back(NodeGroup{name, {}});
        continue;
      }
      if (next_set >= node_sets.size() || node_sets[next_set].name != name)
        throw Error(
            fmt::format("rigidsweep-mpi: part {}: group {}'s node set '{}' is missing", part, g, name));
      mesh.node_sets.push_back(std::move(node_sets[next_set++]));
    }
  }
  if (next_surface != surfaces.size() || next_set != node_sets.size() || k != group_ids.size())
    throw Error(fmt::format("rigidsweep-mpi: part {}: its groups' names do not match the layout", part));
  // The cell fields of the gathered mesh (its first group's), empty ones in a part without hexes.
  if (!names.empty()) {
    std::vector<CellField> fields;
    std::size_t found = 0;
    for (const std::string& name : names.front().cell_fields) {
      auto it = std::find_if(mesh.cell_fields.begin(), mesh.cell_fields.end(),
                             [&](const CellField& f) { return f.name == name; });
      if (it != mesh.cell_fields.end()) {
        fields.push_back(std::move(*it));
        ++found;
      } else if (mesh.hexes.empty())
        fields.push_back(CellField{name, {}});
      else
        throw Error(fmt::format("rigidsweep-mpi: part {} has no cell field '{}'", part, name));
    }
    if (found != mesh.cell_fields.size())
      throw Error(fmt::format("rigidsweep-mpi: part {}'s cell fields are not the first group's", part));
    mesh.cell_fields = std::move(fields);
  }
  p.mesh = std::move(mesh);
  return p;
}

}  // namespace rigidsweep::mpi
