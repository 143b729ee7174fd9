// Abaqus input (.inp): nodes, C3D8 elements, node sets, element sets and element-based surfaces
// (docs/FORMATS.md has the face numbering).
#include <algorithm>
#include <cctype>
#include <rigidsweep/io/abaqus.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <set>

#include "formats.hpp"
#include "second_order.hpp"

namespace rigidsweep::io_detail {

namespace {

static_assert(abaqus_face_of_local_face(0) == 3 && abaqus_face_of_local_face(4) == 1 &&
                  abaqus_face_of_local_face(5) == 2,
              "hex_local_faces and the Abaqus C3D8 table no longer agree");

/// Abaqus labels: letters, digits and '_', starting with a letter, at most 80 characters; unique
/// within one kind (NSET, ELSET, SURFACE).
class Labels {
public:
  std::string make(std::string_view name) {
    std::string r;
    for (char ch : name) r += (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_') ? ch : '_';
    if (r.empty() || !std::isalpha(static_cast<unsigned char>(r[0]))) r = "set_" + r;
    if (r.size() > 76) r.resize(76);
    std::string u = r;
    for (int k = 2; used_.count(upper(u)) != 0; ++k) u = r + "_" + std::to_string(k);
    used_.insert(upper(u));
    return u;
  }
  bool taken(std::string_view name) const { return used_.count(upper(std::string(name))) != 0; }

private:
  static std::string upper(std::string s) {
    for (char& ch : s) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
    return s;  // Abaqus labels are case-insensitive
  }
  std::set<std::string> used_;
};

/// Data lines of at most 16 entries, as Abaqus requires.
template <class It>
void id_lines(Out& out, It first, It last) {
  int k = 0;
  for (It it = first; it != last; ++it) {
    if (k == 0) {
      out.print("{}", *it);
    } else {
      out.print(", {}", *it);
    }
    if (++k == 16) {
      out.text("\n");
      k = 0;
    }
  }
  if (k != 0) out.text("\n");
}

}  // namespace

void write_inp_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o) {
  check_options(o);
  check_hex_mesh(m);
  const bool order2 = check_second_order(m);
  const std::string type = order2 ? fmt::format("C3D{}", m.nodes_per_hex) : "C3D8";
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  out.print("*HEADING\nrigidsweep hex mesh: {} nodes, {} {} elements\n", m.n_nodes(), m.n_hexes(), type);
  out.text("** node and element labels are the 1-based node and hex indices\n*NODE\n");
  for (std::size_t i = 0; i < m.nodes.size(); ++i) {
    out.print("{}, ", i + 1);
    out.real(m.nodes[i].x());
    out.text(", ");
    out.real(m.nodes[i].y());
    out.text(", ");
    out.real(m.nodes[i].z());
    out.text("\n");
  }
  Labels elsets, nsets, surfaces;
  const std::string volume = elsets.make(m.volume_name.empty() ? "volume" : m.volume_name);
  if (order2) {
    // C3D20 / C3D27 in gmsh_of_abaqus order; 21 or 28 entries, so the element's line goes on after
    // a trailing comma (at most 16 entries a line).
    out.print("*ELEMENT, TYPE={}, ELSET={}\n", type, volume);
    for (std::size_t e = 0; e < m.hexes.size(); ++e) {
      out.print("{}", e + 1);
      for (std::size_t k = 0; k < static_cast<std::size_t>(m.nodes_per_hex); ++k)
        out.print("{}{}", k == 15 ? ",\n" : ", ",
                  m.hexes2[e][static_cast<std::size_t>(gmsh_of_abaqus[k])] + 1);
      out.text("\n");
    }
  } else {
    out.print("*ELEMENT, TYPE=C3D8, ELSET={}\n", volume);
    for (std::size_t e = 0; e < m.hexes.size(); ++e) {
      const Hex& h = m.hexes[e];
      out.print("{}, {}, {}, {}, {}, {}, {}, {}, {}\n", e + 1, h[0] + 1, h[1] + 1, h[2] + 1, h[3] + 1,
                h[4] + 1, h[5] + 1, h[6] + 1, h[7] + 1);
    }
  }
  // One element set per block, named by block_names (else block_<id>), when the mesh has blocks.
  if (!m.block.empty() || !m.block_names.empty()) {
    const bool single = single_unnamed_block(m);
    for (HexBlock& b : hex_blocks(m)) {
      for (Index& e : b.hexes) ++e;
      out.print("*ELSET, ELSET={}\n", elsets.make(single ? fmt::format("block_{}", b.id) : b.name));
      id_lines(out, b.hexes.begin(), b.hexes.end());
    }
  }
  for (const NodeGroup& s : m.node_sets) {
    if (s.nodes.empty()) continue;
    std::vector<Index> ids(s.nodes);
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    for (Index& v : ids) ++v;
    out.print("*NSET, NSET={}\n", nsets.make(s.name));
    id_lines(out, ids.begin(), ids.end());
  }
  for (const FaceGroup& g : m.surfaces) {
    if (g.quads.empty()) continue;
    // A node set of the face group's nodes, unless a node set of that name was given.
    if (!nsets.taken(g.name)) {
      std::vector<Index> ids = group_nodes(m, g);
      for (Index& v : ids) ++v;
      out.print("*NSET, NSET={}\n", nsets.make(g.name));
      id_lines(out, ids.begin(), ids.end());
    }
    std::vector<std::pair<Index, int>> sides;
    if (!g.hex.empty()) {
      for (std::size_t q = 0; q < g.quads.size(); ++q) sides.emplace_back(g.hex[q], g.local_face[q]);
    } else {
      sides = match_hex_faces(m.hexes, g.quads);
      for (std::size_t q = 0; q < sides.size(); ++q) {
        if (sides[q].first < 0) {
          throw InvalidMeshError(
              fmt::format("quad {} of face group '{}' is not a face of any hex", q, g.name));
        }
      }
    }
    out.print("*SURFACE, TYPE=ELEMENT, NAME={}\n", surfaces.make(g.name));
    for (const auto& [e, lf] : sides) out.print("{}, S{}\n", e + 1, abaqus_face_of_local_face(lf));
  }
  out.flush();
  file.commit();
}

}  // namespace rigidsweep::io_detail
