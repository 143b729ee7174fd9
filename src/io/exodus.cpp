// Exodus II (.exo) through Debian's libexodusii (optional at build time; docs/FORMATS.md).
#include <memory>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <rigidsweep/mesh/hex_stream.hpp>

#include "formats.hpp"
#include "second_order.hpp"

#ifdef RIGIDSWEEP_HAVE_EXODUS
#include <exodusII.h>

#include <algorithm>
#include <limits>
#include <map>
#include <set>
#endif

namespace rigidsweep::io_detail {

#ifndef RIGIDSWEEP_HAVE_EXODUS

bool exodus_built() noexcept {
  return false;
}

void write_exo_hex(const path& p, const HexMesh&, const MeshWriteOptions&, const MeshPart*) {
  throw InvalidInputError(
      fmt::format("cannot write '{}': this build of rigidsweep has no Exodus II support (install "
                  "libexodusii-dev and rebuild, "
                  "or write .msh, .vtu or .inp)",
                  p.string()));
}

std::unique_ptr<HexLayerSink> open_exo_stream(const path&, const path& target) {
  throw InvalidInputError(fmt::format(
      "cannot write '{}': this build of rigidsweep has no Exodus II support (install libexodusii-dev and "
      "rebuild, or write .msh or .vtu)",
      target.string()));
}

#else

bool exodus_built() noexcept {
  return true;
}

namespace {

/// Closes the Exodus file on every path out of the writer.
class ExoFile {
public:
  ExoFile(const path& tmp, const path& target) : target_(target) {
    ex_opts(0);  // the library must neither print nor abort the process on an error
    int cpu_ws = 8, io_ws = 8;
    id_ = ex_create(tmp.c_str(), EX_CLOBBER, &cpu_ws, &io_ws);
    if (id_ < 0) throw IoError(fmt::format("cannot create the Exodus II file '{}'", target_.string()));
  }
  ~ExoFile() {
    if (id_ >= 0) ex_close(id_);
  }
  ExoFile(const ExoFile&) = delete;
  ExoFile& operator=(const ExoFile&) = delete;
  int id() const { return id_; }
  void check(int rc, const char* what) const {
    if (rc < 0)
      throw IoError(fmt::format("error writing the Exodus II file '{}' ({})", target_.string(), what));
  }
  void close() {
    const int rc = ex_close(id_);
    id_ = -1;
    check(rc, "closing");
  }

private:
  path target_;
  int id_ = -1;
};

std::vector<char*> name_ptrs(std::vector<std::string>& names) {
  std::vector<char*> p;
  for (std::string& s : names) p.push_back(s.data());
  return p;
}

/// The Nemesis metadata of one part (libexodusii's ne API): global counts, this processor's
/// internal / border nodes and elements, and one node communication map per neighbouring part
/// (map id = that part; no element communication maps: parts meet at nodes). Every id is a local
/// 1-based one; `number` gives a hex's local Exodus element number.
void put_nemesis(const ExoFile& exo, const HexMesh& m, const MeshPart& part, const std::vector<int>& number,
                 const std::vector<std::int64_t>& node_set_totals,
                 const std::vector<std::int64_t>& side_set_totals) {
  const int id = exo.id();
  const int n_blocks = part_block_count(m, part);
  exo.check(ex_put_init_global(id, part.n_global_nodes, part.n_global_hexes, n_blocks,
                               static_cast<int64_t>(node_set_totals.size()),
                               static_cast<int64_t>(side_set_totals.size())),
            "Nemesis global counts");
  // The global tables: ids are the file's own (blocks: global block + 1; sets: their order, which
  // every part shares), counts the whole mesh's (MeshPart::totals; zeros when unknown).
  auto as_int = [&](std::int64_t v) {
    if (v < 0 || v >= std::numeric_limits<int>::max())
      throw InvalidInputError(
          fmt::format("part {}: a global count of {} does not fit this Exodus writer", part.part, v));
    return static_cast<int>(v);
  };
  const bool known = part.totals.block_hexes.size() == static_cast<std::size_t>(n_blocks);
  std::vector<int> table_ids, counts, df;
  for (int b = 0; b < n_blocks; ++b) {
    table_ids.push_back(b + 1);
    counts.push_back(known ? as_int(part.totals.block_hexes[static_cast<std::size_t>(b)]) : 0);
  }
  exo.check(ex_put_eb_info_global(id, table_ids.data(), counts.data()), "Nemesis global block table");
  for (const std::vector<std::int64_t>* totals : {&node_set_totals, &side_set_totals}) {
    if (totals->empty()) continue;
    table_ids.clear();
    counts.clear();
    for (std::size_t k = 0; k < totals->size(); ++k) {
      table_ids.push_back(static_cast<int>(k) + 1);
      counts.push_back(as_int((*totals)[k]));
    }
    df.assign(table_ids.size(), 0);
    if (totals == &node_set_totals)
      exo.check(ex_put_ns_param_global(id, table_ids.data(), counts.data(), df.data()),
                "Nemesis global node sets");
    else
      exo.check(ex_put_ss_param_global(id, table_ids.data(), counts.data(), df.data()),
                "Nemesis global side sets");
  }
  std::vector<char> border(m.nodes.size(), 0);
  std::map<int, std::vector<int> > cmaps;  // other part -> its shared nodes (1-based, sorted)
  for (const auto& [v, other] : part.shared_nodes) {
    if (v < 0 || v >= m.n_nodes() || other < 0 || other >= part.n_parts || other == part.part)
      throw InvalidInputError(
          fmt::format("part {}: shared node ({}, part {}) is out of range", part.part, v, other));
    border[static_cast<std::size_t>(v)] = 1;
    cmaps[other].push_back(static_cast<int>(v) + 1);
  }
  std::vector<int> node_int, node_bor, elem_int, elem_bor;
  for (std::size_t i = 0; i < m.nodes.size(); ++i)
    (border[i] ? node_bor : node_int).push_back(static_cast<int>(i) + 1);
  for (std::size_t e = 0; e < m.hexes.size(); ++e) {
    const bool b = std::any_of(m.hexes[e].begin(), m.hexes[e].end(),
                               [&](Index v) { return border[static_cast<std::size_t>(v)] != 0; });
    (b ? elem_bor : elem_int).push_back(number[e]);
  }
  std::sort(elem_int.begin(), elem_int.end());
  std::sort(elem_bor.begin(), elem_bor.end());
  exo.check(
      ex_put_loadbal_param(id, static_cast<int64_t>(node_int.size()), static_cast<int64_t>(node_bor.size()),
                           0, static_cast<int64_t>(elem_int.size()), static_cast<int64_t>(elem_bor.size()),
                           static_cast<int64_t>(cmaps.size()), 0, part.part),
      "Nemesis load balance parameters");
  std::vector<int> map_ids, map_counts;
  for (auto& [other, nodes] : cmaps) {
    std::sort(nodes.begin(), nodes.end());
    nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
    map_ids.push_back(other);
    map_counts.push_back(static_cast<int>(nodes.size()));
  }
  exo.check(ex_put_cmap_params(id, map_ids.data(), map_counts.data(), nullptr, nullptr, part.part),
            "Nemesis communication map parameters");
  exo.check(ex_put_processor_node_maps(id, node_int.data(), node_bor.data(), nullptr, part.part),
            "Nemesis node maps");
  exo.check(ex_put_processor_elem_maps(id, elem_int.data(), elem_bor.data(), part.part),
            "Nemesis element maps");
  for (const auto& [other, nodes] : cmaps) {
    std::vector<int> procs(nodes.size(), other);
    std::vector<int> ids(nodes);
    exo.check(ex_put_node_cmap(id, other, ids.data(), procs.data(), part.part),
              "Nemesis node communication map");
  }
}

}  // namespace

void write_exo_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o, const MeshPart* part) {
  check_options(o);
  check_hex_mesh(m);
  const bool order2 = check_second_order(m);
  const int per_hex = order2 ? m.nodes_per_hex : 8;
  if (part && (part->global_node.size() != m.nodes.size() || part->global_hex.size() != m.hexes.size()))
    throw InvalidInputError(
        fmt::format("part {}: {} global node ids for {} nodes, {} global hex ids for {} hexes", part->part,
                    part->global_node.size(), m.nodes.size(), part->global_hex.size(), m.hexes.size()));
  const std::vector<CellArray> arrays = cell_arrays(m);
  // One element block per block id (Exodus ids 1..B by increasing block id). Exodus numbers the
  // elements 1..n through the blocks in order, so the file's element order is the blocks' one:
  // `number[e]` is the 1-based Exodus number of hex e, which the side sets use.
  const std::vector<HexBlock> blocks = hex_blocks(m);
  std::vector<int> number(m.hexes.size(), 0);
  std::vector<int> hex_of_number;  // the element id map: Exodus number - 1 -> hex index + 1
  hex_of_number.reserve(m.hexes.size());
  for (const HexBlock& b : blocks) {
    for (Index e : b.hexes) {
      hex_of_number.push_back(e + 1);
      number[static_cast<std::size_t>(e)] = static_cast<int>(hex_of_number.size());
    }
  }
  // Face groups become side sets; node sets are the given ones plus each face group's nodes
  // (unless a node set of that name exists), as in the Abaqus writer.
  struct NSet {
    std::string name;
    std::vector<int> nodes;
    std::int64_t total = 0;  // nodes in the whole mesh's set (a part's Nemesis table)
  };
  std::vector<NSet> nsets;
  std::set<std::string> ns_names;
  const MeshPart::Totals* totals = part && part->totals.node_set_nodes.size() == m.node_sets.size() &&
                                           part->totals.surface_faces.size() == m.surfaces.size() &&
                                           part->totals.surface_nodes.size() == m.surfaces.size()
                                       ? &part->totals
                                       : nullptr;
  for (const NodeGroup& s : m.node_sets) {
    NSet n{s.name, {}, totals ? totals->node_set_nodes[nsets.size()] : 0};
    std::vector<Index> v(s.nodes);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    for (Index i : v) n.nodes.push_back(i + 1);
    ns_names.insert(s.name);
    nsets.push_back(std::move(n));
  }
  struct SSet {
    std::string name;
    std::vector<int> elems, sides;
  };
  std::vector<SSet> ssets;
  for (const FaceGroup& g : m.surfaces) {
    SSet s{g.name, {}, {}};
    std::vector<std::pair<Index, int> > sides;
    if (!g.hex.empty()) {
      for (std::size_t q = 0; q < g.quads.size(); ++q) sides.emplace_back(g.hex[q], g.local_face[q]);
    } else {
      sides = match_hex_faces(m.hexes, g.quads);
    }
    for (std::size_t q = 0; q < sides.size(); ++q) {
      if (sides[q].first < 0)
        throw InvalidMeshError(fmt::format("quad {} of face group '{}' is not a face of any hex", q, g.name));
      s.elems.push_back(number[static_cast<std::size_t>(sides[q].first)]);
      s.sides.push_back(sides[q].second + 1);  // Exodus sides are hex_local_faces + 1
    }
    ssets.push_back(std::move(s));
    if (!ns_names.count(g.name)) {
      NSet n{g.name, {}, totals ? totals->surface_nodes[ssets.size() - 1] : 0};
      for (Index i : group_nodes(m, g)) n.nodes.push_back(i + 1);
      nsets.push_back(std::move(n));
    }
  }

  // A part keeps the global block ids (block + 1), so that every part's blocks agree.
  auto block_id = [&](std::size_t b) {
    return static_cast<ex_entity_id>(part ? blocks[b].id + 1 : static_cast<Index>(b) + 1);
  };
  AtomicFile file(p, true);
  ExoFile exo(file.temporary_path(), p);
  const int id = exo.id();
  ex_set_max_name_length(id, 80);
  if (part) {
    std::string ftype = "p";  // parallel: one processor's file
    exo.check(ex_put_init_info(id, part->n_parts, 1, ftype.data()), "Nemesis init info");
  }
  exo.check(
      ex_put_init(id, "rigidsweep hex mesh", 3, m.n_nodes(), m.n_hexes(), static_cast<int64_t>(blocks.size()),
                  static_cast<int64_t>(nsets.size()), static_cast<int64_t>(ssets.size())),
      "init");
  if (part) {
    std::vector<std::int64_t> ns_totals, ss_totals;
    for (const NSet& n : nsets) ns_totals.push_back(n.total);
    for (std::size_t g = 0; g < ssets.size(); ++g) ss_totals.push_back(totals ? totals->surface_faces[g] : 0);
    put_nemesis(exo, m, *part, number, ns_totals, ss_totals);
  }
  std::vector<double> x(m.nodes.size()), y(m.nodes.size()), z(m.nodes.size());
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    x[i] = m.nodes[i].x();
    y[i] = m.nodes[i].y();
    z[i] = m.nodes[i].z();
  }
  exo.check(ex_put_coord(id, x.data(), y.data(), z.data()), "coordinates");
  std::vector<std::string> coord_names{"x", "y", "z"};
  auto cn = name_ptrs(coord_names);
  exo.check(ex_put_coord_names(id, cn.data()), "coordinate names");
  for (std::size_t b = 0; b < blocks.size(); ++b) {
    const ex_entity_id bid = block_id(b);
    const HexBlock& blk = blocks[b];
    const std::string type = fmt::format("HEX{}", per_hex);
    exo.check(ex_put_elem_block(id, bid, type.c_str(), static_cast<int64_t>(blk.hexes.size()), per_hex, 0),
              "element block");
    std::vector<int> conn;
    conn.reserve(blk.hexes.size() * static_cast<std::size_t>(per_hex));
    for (Index e : blk.hexes) {
      const auto h = static_cast<std::size_t>(e);
      if (!order2) {
        for (Index v : m.hexes[h]) conn.push_back(v + 1);  // HEX8 order is VTK's
        continue;
      }
      for (std::size_t k = 0; k < static_cast<std::size_t>(per_hex); ++k)
        conn.push_back(m.hexes2[h][static_cast<std::size_t>(gmsh_of_exodus[k])] + 1);
    }
    exo.check(ex_put_elem_conn(id, bid, conn.data()), "connectivity");
    exo.check(ex_put_name(id, EX_ELEM_BLOCK, bid, blk.name.c_str()), "block name");
  }
  // Element ids = hex index + 1 (the file's element order is by block; no map when that is 1..n).
  bool identity = true;
  for (std::size_t i = 0; i < hex_of_number.size() && identity; ++i)
    identity = hex_of_number[i] == static_cast<int>(i) + 1;
  if (part) {
    // Nemesis: the number maps hold the global ids + 1.
    // (32-bit ids: the file is written with the library's int API.)
    if (part->n_global_nodes >= std::numeric_limits<int>::max() ||
        part->n_global_hexes >= std::numeric_limits<int>::max())
      throw InvalidInputError(fmt::format(
          "cannot write '{}': global ids above 2^31 - 1 do not fit this Exodus writer", p.string()));
    std::vector<int> nmap, emap;
    for (std::int64_t g : part->global_node) nmap.push_back(static_cast<int>(g) + 1);
    for (int h : hex_of_number)
      emap.push_back(static_cast<int>(part->global_hex[static_cast<std::size_t>(h - 1)]) + 1);
    exo.check(ex_put_id_map(id, EX_NODE_MAP, nmap.data()), "node id map");
    exo.check(ex_put_id_map(id, EX_ELEM_MAP, emap.data()), "element id map");
  } else if (!identity) {
    exo.check(ex_put_id_map(id, EX_ELEM_MAP, hex_of_number.data()), "element id map");
  }
  std::vector<std::string> names;
  for (std::size_t k = 0; k < nsets.size(); ++k) {
    const auto sid = static_cast<ex_entity_id>(k + 1);
    exo.check(ex_put_node_set_param(id, sid, static_cast<int64_t>(nsets[k].nodes.size()), 0), "node set");
    if (!nsets[k].nodes.empty()) exo.check(ex_put_node_set(id, sid, nsets[k].nodes.data()), "node set");
    names.push_back(nsets[k].name);
  }
  if (!nsets.empty()) {
    auto np = name_ptrs(names);
    exo.check(ex_put_names(id, EX_NODE_SET, np.data()), "node set names");
  }
  names.clear();
  for (std::size_t k = 0; k < ssets.size(); ++k) {
    const auto sid = static_cast<ex_entity_id>(k + 1);
    exo.check(ex_put_side_set_param(id, sid, static_cast<int64_t>(ssets[k].elems.size()), 0), "side set");
    if (!ssets[k].elems.empty())
      exo.check(ex_put_side_set(id, sid, ssets[k].elems.data(), ssets[k].sides.data()), "side set");
    names.push_back(ssets[k].name);
  }
  if (!ssets.empty()) {
    auto sp = name_ptrs(names);
    exo.check(ex_put_names(id, EX_SIDE_SET, sp.data()), "side set names");
  }
  if (!arrays.empty() && m.n_hexes() > 0) {
    std::vector<std::string> var_names;
    for (const CellArray& a : arrays) var_names.push_back(a.name);
    auto vp = name_ptrs(var_names);
    exo.check(ex_put_variable_param(id, EX_ELEM_BLOCK, static_cast<int>(arrays.size())), "variables");
    exo.check(ex_put_variable_names(id, EX_ELEM_BLOCK, static_cast<int>(arrays.size()), vp.data()),
              "variable names");
    const double t = 0.0;
    exo.check(ex_put_time(id, 1, &t), "time");
    std::vector<double> v;
    for (std::size_t k = 0; k < arrays.size(); ++k) {
      for (std::size_t b = 0; b < blocks.size(); ++b) {
        v.clear();
        for (Index e : blocks[b].hexes) {
          const auto i = static_cast<std::size_t>(e);
          v.push_back(arrays[k].real ? (*arrays[k].real)[i] : static_cast<double>((*arrays[k].integer)[i]));
        }
        exo.check(ex_put_var(id, 1, EX_ELEM_BLOCK, static_cast<int>(k) + 1, block_id(b),
                             static_cast<int64_t>(v.size()), v.data()),
                  "variable values");
      }
    }
  }
  exo.close();
  file.commit();
}

namespace {

/// write_exo_hex() for a streamed sweep's mesh (one block): every definition first, from the
/// layout, then each layer's coordinates, connectivity, set entries and variable values by partial
/// writes at their places (ex_put_n_coord, ex_put_n_elem_conn, ex_put_partial_set/var).
class ExoStream final : public HexLayerSink {
public:
  ExoStream(const path& tmp, const path& target) : exo_(tmp, target) {}

  void begin(const HexStreamLayout& l) override {
    lay_ = l;
    const int id = exo_.id();
    ex_set_max_name_length(id, 80);
    // Node sets: the layout's, then each face group's nodes unless a set has its name (as in memory;
    // a sweep's sets share the groups' names, so none is added: refused if one would be).
    std::set<std::string> ns_names;
    for (const auto& ns : l.node_sets) ns_names.insert(ns.name);
    for (const auto& g : l.surfaces)
      if (!ns_names.count(g.name))
        throw InvalidInputError(fmt::format(
            "streamed Exodus output: face group '{}' has no node set of its name (its nodes would be "
            "gathered over the whole mesh)",
            g.name));
    const auto nodes = static_cast<int64_t>(l.n_nodes()), hexes = static_cast<int64_t>(l.n_hexes());
    if (nodes > std::numeric_limits<int>::max() - 1 || hexes > std::numeric_limits<int>::max() - 1)
      throw InvalidInputError("streamed Exodus output: more nodes or hexes than 32-bit ids hold");
    exo_.check(ex_put_init(id, "rigidsweep hex mesh", 3, nodes, hexes, 1,
                           static_cast<int64_t>(l.node_sets.size()), static_cast<int64_t>(l.surfaces.size())),
               "init");
    std::vector<std::string> coord_names{"x", "y", "z"};
    auto cn = name_ptrs(coord_names);
    exo_.check(ex_put_coord_names(id, cn.data()), "coordinate names");
    npe_ = l.nodes_per_hex;
    next_edge_ = l.n_corner_nodes();
    next_face_ = l.n_corner_nodes() + l.n_mid_edge_nodes();
    const std::string type = fmt::format("HEX{}", npe_);
    exo_.check(ex_put_elem_block(id, 1, type.c_str(), hexes, npe_, 0), "element block");
    exo_.check(ex_put_name(id, EX_ELEM_BLOCK, 1, l.volume_name.empty() ? "volume" : l.volume_name.c_str()),
               "block name");
    std::vector<std::string> names;
    // A set's entries ascend: its corners layer by layer, then its mid-edge nodes layer by layer,
    // then its mid-face nodes (the order of the node blocks, HexStreamLayout).
    edge_at_.clear();
    face_at_.clear();
    for (std::size_t k = 0; k < l.node_sets.size(); ++k) {
      const auto& ns = l.node_sets[k];
      int64_t count = static_cast<int64_t>(ns.local.size() * ns.layers.size());
      edge_at_.push_back(count);
      for (Index c : ns.mid_edge_nodes) count += c;
      face_at_.push_back(count);
      for (Index c : ns.mid_face_nodes) count += c;
      exo_.check(ex_put_node_set_param(id, static_cast<ex_entity_id>(k + 1), count, 0), "node set");
      names.push_back(ns.name);
    }
    if (!names.empty()) {
      auto np = name_ptrs(names);
      exo_.check(ex_put_names(id, EX_NODE_SET, np.data()), "node set names");
    }
    names.clear();
    for (std::size_t g = 0; g < l.surfaces.size(); ++g) {
      int64_t count = 0;
      for (Index c : l.surfaces[g].quads_per_layer) count += c;
      exo_.check(ex_put_side_set_param(id, static_cast<ex_entity_id>(g + 1), count, 0), "side set");
      names.push_back(l.surfaces[g].name);
    }
    if (!names.empty()) {
      auto sp = name_ptrs(names);
      exo_.check(ex_put_names(id, EX_SIDE_SET, sp.data()), "side set names");
    }
    std::vector<std::string> vars{"layer"};
    for (const std::string& f : l.cell_fields) vars.push_back(f);
    auto vp = name_ptrs(vars);
    exo_.check(ex_put_variable_param(id, EX_ELEM_BLOCK, static_cast<int>(vars.size())), "variables");
    exo_.check(ex_put_variable_names(id, EX_ELEM_BLOCK, static_cast<int>(vars.size()), vp.data()),
               "variable names");
    const double t = 0.0;
    exo_.check(ex_put_time(id, 1, &t), "time");
    set_done_.assign(l.node_sets.size(), 0);
    side_done_.assign(l.surfaces.size(), 0);
  }

  /// Nodes first .. first + x.size() - 1 (0-based).
  void coords(int64_t first, std::span<const Vec3> x) {
    if (x.empty()) return;
    std::vector<double> cx(x.size()), cy(x.size()), cz(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) {
      cx[i] = x[i].x();
      cy[i] = x[i].y();
      cz[i] = x[i].z();
    }
    exo_.check(
        ex_put_n_coord(exo_.id(), first + 1, static_cast<int64_t>(x.size()), cx.data(), cy.data(), cz.data()),
        "coordinates");
  }

  void nodes(Index k, std::span<const Vec3> x) override {
    const int id = exo_.id();
    const int64_t n = lay_.nodes_per_layer, first = static_cast<int64_t>(k) * n;
    coords(first, x);
    for (std::size_t s = 0; s < lay_.node_sets.size(); ++s) {
      const auto& ns = lay_.node_sets[s];
      if (std::find(ns.layers.begin(), ns.layers.end(), k) == ns.layers.end() || ns.local.empty()) continue;
      std::vector<int> v;
      for (Index j : ns.local) v.push_back(static_cast<int>(first + j + 1));
      exo_.check(ex_put_partial_set(id, EX_NODE_SET, static_cast<ex_entity_id>(s + 1), set_done_[s] + 1,
                                    static_cast<int64_t>(v.size()), v.data(), nullptr),
                 "node set");
      set_done_[s] += static_cast<int64_t>(v.size());
    }
  }

  void hexes(const HexLayerBlock& b) override {
    const int id = exo_.id();
    const int64_t m = lay_.hexes_per_layer, first = static_cast<int64_t>(b.layer) * m;
    std::vector<int> conn;
    conn.reserve(b.hexes.size() * static_cast<std::size_t>(npe_));
    if (npe_ == 8) {
      for (const Hex& h : b.hexes)
        for (Index v : h) conn.push_back(v + 1);  // HEX8 order is VTK's
    } else {
      for (const Hex27& h : b.hexes2)
        for (std::size_t k = 0; k < static_cast<std::size_t>(npe_); ++k)
          conn.push_back(h[static_cast<std::size_t>(gmsh_of_exodus[k])] + 1);
      // The layer's new nodes at their places, and the node sets' entries among them.
      coords(next_edge_, b.mid_edge_x);
      next_edge_ += static_cast<int64_t>(b.mid_edge_x.size());
      if (npe_ == 27) {
        coords(next_face_, b.mid_face_x);
        next_face_ += static_cast<int64_t>(b.mid_face_x.size());
        coords(lay_.n_corner_nodes() + lay_.n_mid_edge_nodes() + lay_.n_mid_face_nodes() + first, b.centre_x);
      }
      for (std::size_t s = 0; s < lay_.node_sets.size(); ++s) {
        const auto& ns = lay_.node_sets[s];
        const auto kk = static_cast<std::size_t>(b.layer);
        const int64_t ne = ns.mid_edge_nodes.empty() ? 0 : ns.mid_edge_nodes[kk];
        const int64_t nf = ns.mid_face_nodes.empty() ? 0 : ns.mid_face_nodes[kk];
        std::vector<int> v;
        for (Index i : b.set_mid_nodes[s]) v.push_back(static_cast<int>(i) + 1);
        if (ne > 0)
          exo_.check(ex_put_partial_set(id, EX_NODE_SET, static_cast<ex_entity_id>(s + 1), edge_at_[s] + 1,
                                        ne, v.data(), nullptr),
                     "node set");
        if (nf > 0)
          exo_.check(ex_put_partial_set(id, EX_NODE_SET, static_cast<ex_entity_id>(s + 1), face_at_[s] + 1,
                                        nf, v.data() + ne, nullptr),
                     "node set");
        edge_at_[s] += ne;
        face_at_[s] += nf;
      }
    }
    exo_.check(ex_put_n_elem_conn(id, 1, first + 1, m, conn.data()), "connectivity");
    for (std::size_t g = 0; g < b.quads.size(); ++g) {
      if (b.quads[g].empty()) continue;
      std::vector<int> elems, sides;
      for (std::size_t q = 0; q < b.quads[g].size(); ++q) {
        const Index owner = b.owner[g][q];
        const Hex& h = b.hexes[static_cast<std::size_t>(owner - first)];
        int side = -1;
        for (int lf = 0; lf < 6 && side < 0; ++lf) {
          int same = 0;
          for (int c : hex_local_faces[static_cast<std::size_t>(lf)])
            for (Index v : b.quads[g][q]) same += h[static_cast<std::size_t>(c)] == v;
          if (same == 4) side = lf;
        }
        if (side < 0)
          throw InvalidMeshError(fmt::format("quad {} of face group '{}' is not a face of hex {}",
                                             side_done_[g] + static_cast<int64_t>(q), lay_.surfaces[g].name,
                                             owner));
        elems.push_back(static_cast<int>(owner + 1));
        sides.push_back(side + 1);  // Exodus sides are hex_local_faces + 1
      }
      exo_.check(ex_put_partial_set(id, EX_SIDE_SET, static_cast<ex_entity_id>(g + 1), side_done_[g] + 1,
                                    static_cast<int64_t>(elems.size()), elems.data(), sides.data()),
                 "side set");
      side_done_[g] += static_cast<int64_t>(elems.size());
    }
    std::vector<double> v(static_cast<std::size_t>(m), static_cast<double>(b.layer));
    exo_.check(ex_put_partial_var(id, 1, EX_ELEM_BLOCK, 1, 1, first + 1, m, v.data()), "variable values");
    for (std::size_t f = 0; f < b.fields.size(); ++f)
      exo_.check(ex_put_partial_var(id, 1, EX_ELEM_BLOCK, static_cast<int>(f) + 2, 1, first + 1, m,
                                    b.fields[f].data()),
                 "variable values");
  }

  void end() override { exo_.close(); }

private:
  ExoFile exo_;
  HexStreamLayout lay_;
  int npe_ = 8;
  std::vector<int64_t> set_done_, side_done_;
  std::vector<int64_t> edge_at_, face_at_;  // per node set: where its next mid-edge / mid-face entries go
  int64_t next_edge_ = 0, next_face_ = 0;   // the next layer's first mid-edge / mid-face node
};

}  // namespace

std::unique_ptr<HexLayerSink> open_exo_stream(const path& tmp, const path& target) {
  return std::make_unique<ExoStream>(tmp, target);
}

#endif

}  // namespace rigidsweep::io_detail
