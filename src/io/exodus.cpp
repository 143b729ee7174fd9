// Exodus II (.exo) through Debian's libexodusii (optional at build time; docs/FORMATS.md).
#include <rigidsweep/io/atomic_file.hpp>

#include "formats.hpp"
#include "second_order.hpp"

#ifdef RIGIDSWEEP_HAVE_EXODUS
#include <exodusII.h>

#include <algorithm>
#include <set>
#endif

namespace rigidsweep::io_detail {

#ifndef RIGIDSWEEP_HAVE_EXODUS

bool exodus_built() noexcept {
  return false;
}

void write_exo_hex(const path& p, const HexMesh&, const MeshWriteOptions&) {
  throw InvalidInputError(
      fmt::format("cannot write '{}': this build of rigidsweep has no Exodus II support (install "
                  "libexodusii-dev and rebuild, "
                  "or write .msh, .vtu or .inp)",
                  p.string()));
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

}  // namespace

void write_exo_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o) {
  check_options(o);
  check_hex_mesh(m);
  const bool order2 = check_second_order(m);
  const int per_hex = order2 ? m.nodes_per_hex : 8;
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
  };
  std::vector<NSet> nsets;
  std::set<std::string> ns_names;
  for (const NodeGroup& s : m.node_sets) {
    NSet n{s.name, {}};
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
      NSet n{g.name, {}};
      for (Index i : group_nodes(m, g)) n.nodes.push_back(i + 1);
      nsets.push_back(std::move(n));
    }
  }

  AtomicFile file(p, true);
  ExoFile exo(file.temporary_path(), p);
  const int id = exo.id();
  ex_set_max_name_length(id, 80);
  exo.check(
      ex_put_init(id, "rigidsweep hex mesh", 3, m.n_nodes(), m.n_hexes(), static_cast<int64_t>(blocks.size()),
                  static_cast<int64_t>(nsets.size()), static_cast<int64_t>(ssets.size())),
      "init");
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
    const auto bid = static_cast<ex_entity_id>(b + 1);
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
  if (!identity) exo.check(ex_put_id_map(id, EX_ELEM_MAP, hex_of_number.data()), "element id map");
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
        exo.check(ex_put_var(id, 1, EX_ELEM_BLOCK, static_cast<int>(k) + 1, static_cast<ex_entity_id>(b + 1),
                             static_cast<int64_t>(v.size()), v.data()),
                  "variable values");
      }
    }
  }
  exo.close();
  file.commit();
}

#endif

}  // namespace rigidsweep::io_detail
