// A rank's piece of the mesh (apps/mpi/part.hpp).
#include "part.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <rigidsweep/error.hpp>

namespace rigidsweep::mpi {

namespace {

std::int64_t corner_count(const HexMesh& m) {
  if (m.nodes_per_hex == 8) return m.n_nodes();
  std::int64_t nc = 0;
  for (const Hex& h : m.hexes)
    for (Index v : h) nc = std::max<std::int64_t>(nc, v + 1);
  return nc;
}

/// concatenate_cad_results()'s mesh (the same numbering, arrays and block names) but freeing each
/// group's mesh once it is copied, so that a rank's peak is its piece plus one group, not its piece
/// twice. A hex20's unused slots 20..26 are 0, as split_mesh() leaves them.
HexMesh concatenate_meshes(std::vector<CadSweepResult>& groups, const CadClassification& cls,
                           int nodes_per_hex) {
  HexMesh m;
  m.nodes_per_hex = nodes_per_hex;
  std::vector<std::int64_t> nc(groups.size());
  std::int64_t corners = 0, all = 0, hexes = 0;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const HexMesh& pm = groups[k].mesh;
    if (pm.nodes_per_hex != nodes_per_hex)
      throw Error("rigidsweep-mpi: the groups' meshes have different kinds of hexahedra");
    nc[k] = corner_count(pm);
    corners += nc[k];
    all += pm.n_nodes();
    hexes += pm.n_hexes();
  }
  m.nodes.resize(static_cast<std::size_t>(all));
  m.hexes.reserve(static_cast<std::size_t>(hexes));
  std::int64_t corner_at = 0, mid_at = corners;
  Index hex_at = 0;
  for (std::size_t k = 0; k < groups.size(); ++k) {
    HexMesh& pm = groups[k].mesh;
    const std::int64_t c = nc[k], ca = corner_at, ma = mid_at;
    const auto node = [&](Index v) { return static_cast<Index>(v < c ? ca + v : ma + (v - c)); };
    for (Index v = 0; v < pm.n_nodes(); ++v)
      m.nodes[static_cast<std::size_t>(node(v))] = pm.nodes[static_cast<std::size_t>(v)];
    for (Hex h : pm.hexes) {
      for (Index& v : h) v = node(v);
      m.hexes.push_back(h);
    }
    for (Hex27 h : pm.hexes2) {
      for (std::size_t i = 0; i < h.size(); ++i)
        h[i] = i < static_cast<std::size_t>(nodes_per_hex) ? node(h[i]) : 0;
      m.hexes2.push_back(h);
    }
    m.layer.insert(m.layer.end(), pm.layer.begin(), pm.layer.end());
    m.block.insert(m.block.end(), pm.block.begin(), pm.block.end());
    for (FaceGroup& g : pm.surfaces) {
      for (Quad& q : g.quads)
        for (Index& v : q) v = node(v);
      for (Index& h : g.hex) h += hex_at;
      m.surfaces.push_back(std::move(g));
    }
    for (NodeGroup& g : pm.node_sets) {
      for (Index& v : g.nodes) v = node(v);
      m.node_sets.push_back(std::move(g));
    }
    for (CellField& f : pm.cell_fields) {
      auto it = std::find_if(m.cell_fields.begin(), m.cell_fields.end(),
                             [&](const CellField& x) { return x.name == f.name; });
      if (it != m.cell_fields.end())
        it->values.insert(it->values.end(), f.values.begin(), f.values.end());
      else if (k == 0)
        m.cell_fields.push_back(std::move(f));
      else
        throw Error("rigidsweep-mpi: the groups' meshes have different cell fields");
    }
    corner_at += c;
    mid_at += pm.n_nodes() - c;
    hex_at += pm.n_hexes();
    pm = HexMesh();
  }
  for (const CellField& f : m.cell_fields)
    if (static_cast<Index>(f.values.size()) != m.n_hexes())
      throw Error(fmt::format("rigidsweep-mpi: cell field '{}' is missing in a group", f.name));
  // concatenate_cad_results()'s block names: one per volume; a single volume has no blocks.
  const std::size_t nv = cls.volumes.size();
  m.volume_name = nv == 1 ? cls.volumes[0].name : "volumes";
  for (const CadVolumeClass& v : cls.volumes) m.block_names.push_back(v.name);
  if (nv == 1) {
    m.block.clear();
    m.block_names.clear();
  }
  return m;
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
  HexMesh mesh = concatenate_meshes(groups, cls, layout.nodes_per_hex);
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
