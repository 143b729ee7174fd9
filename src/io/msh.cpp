// Gmsh MSH 2.2 and 4.1, ASCII and binary (docs/FORMATS.md).
//
// The reader keeps only what a planar or a hex mesh needs (triangles/quads, or hexes plus the
// quads of physical surfaces), converts node tags to 0-based indices in file order as it goes, and
// checks every count against the data actually present.
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <set>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "cursor.hpp"
#include "formats.hpp"
#include "second_order.hpp"

namespace rigidsweep::io_detail {

namespace {

constexpr std::int64_t kMaxIndex = std::numeric_limits<Index>::max();
constexpr int kMaxNodesPerElement = 64;

struct ElemType {
  int nodes;
  int dim;
  const char* name;
};

std::optional<ElemType> elem_type(std::int64_t t) {
  static constexpr std::array<ElemType, 32> table{{{0, -1, ""},
                                                   {2, 1, "2-node line"},
                                                   {3, 2, "3-node triangle"},
                                                   {4, 2, "4-node quadrangle"},
                                                   {4, 3, "4-node tetrahedron"},
                                                   {8, 3, "8-node hexahedron"},
                                                   {6, 3, "6-node prism"},
                                                   {5, 3, "5-node pyramid"},
                                                   {3, 1, "3-node line"},
                                                   {6, 2, "6-node triangle"},
                                                   {9, 2, "9-node quadrangle"},
                                                   {10, 3, "10-node tetrahedron"},
                                                   {27, 3, "27-node hexahedron"},
                                                   {18, 3, "18-node prism"},
                                                   {14, 3, "14-node pyramid"},
                                                   {1, 0, "1-node point"},
                                                   {8, 2, "8-node quadrangle"},
                                                   {20, 3, "20-node hexahedron"},
                                                   {15, 3, "15-node prism"},
                                                   {13, 3, "13-node pyramid"},
                                                   {9, 2, "9-node triangle"},
                                                   {10, 2, "10-node triangle"},
                                                   {12, 2, "12-node triangle"},
                                                   {15, 2, "15-node triangle"},
                                                   {15, 2, "15-node triangle"},
                                                   {21, 2, "21-node triangle"},
                                                   {4, 1, "4-node line"},
                                                   {5, 1, "5-node line"},
                                                   {6, 1, "6-node line"},
                                                   {20, 3, "20-node tetrahedron"},
                                                   {35, 3, "35-node tetrahedron"},
                                                   {56, 3, "56-node tetrahedron"}}};
  if (t < 1 || t >= static_cast<std::int64_t>(table.size())) return std::nullopt;
  return table[static_cast<std::size_t>(t)];
}

enum class Want { poly, hex };

struct Entity {
  int dim = 0;
  std::int64_t tag = 0;
  std::vector<std::int64_t> phys;
};

struct DataField {
  std::string name;
  std::int64_t line = 0;
  std::vector<std::pair<std::int64_t, double>> values;  // element tag, value
};

/// Node tags -> 0-based index: a table when the tags are dense, a hash map otherwise.
class TagIndex {
public:
  void build(const std::vector<std::int64_t>& tags, const std::vector<std::int64_t>& lines, Cursor& c,
             const char* what) {
    std::int64_t max_tag = 0;
    for (std::int64_t t : tags) max_tag = std::max(max_tag, t);
    dense_ = max_tag <= 4 * static_cast<std::int64_t>(tags.size()) + 1024;
    if (dense_) {
      table_.assign(static_cast<std::size_t>(max_tag) + 1, -1);
    } else {
      map_.reserve(tags.size());
    }
    for (std::size_t i = 0; i < tags.size(); ++i) {
      const std::int64_t t = tags[i];
      Index& slot = dense_ ? table_[static_cast<std::size_t>(t)] : map_.emplace(t, -1).first->second;
      if (slot >= 0)
        c.fail(lines[i], fmt::format("{} tag {} appears twice ({} {} and {})", what, t, what, slot, i));
      slot = static_cast<Index>(i);
    }
  }
  Index find(std::int64_t t) const {
    if (dense_)
      return (t >= 0 && t < static_cast<std::int64_t>(table_.size())) ? table_[static_cast<std::size_t>(t)]
                                                                      : -1;
    auto it = map_.find(t);
    return it == map_.end() ? -1 : it->second;
  }

private:
  bool dense_ = true;
  std::vector<Index> table_;
  std::unordered_map<std::int64_t, Index> map_;
};

class MshReader {
public:
  MshReader(Cursor c, Want want) : c_(std::move(c)), want_(want) {}

  void parse() {
    bool seen_format = false;
    while (auto t = c_.try_token()) {
      const std::string name(*t);
      const std::int64_t line = c_.token_line();
      if (name == "$MeshFormat") {
        if (seen_format) c_.fail(line, "a second $MeshFormat section");
        mesh_format();
        seen_format = true;
      } else if (!seen_format) {
        if (name == "$NOD" || name == "$NOE")
          c_.fail(line, "MSH version 1 is not supported (2.2, 4.0 and 4.1 are supported)");
        c_.fail(line, fmt::format("not a Gmsh MSH file: expected $MeshFormat, found {}", shown(name)));
      } else if (name == "$PhysicalNames") {
        physical_names();
      } else if (name == "$Entities" && version_ != 22) {
        entities();
      } else if (name == "$Nodes") {
        if (have_nodes_) c_.fail(line, "a second $Nodes section");
        section_line_ = line;
        version_ == 41 ? nodes41() : version_ == 40 ? nodes40() : nodes22();
        c_.expect_token("$EndNodes");
        have_nodes_ = true;
        node_index_.build(node_tags_, node_lines_, c_, "node");
      } else if (name == "$Elements") {
        if (!have_nodes_) c_.fail(line, "$Elements comes before $Nodes");
        if (have_elements_) c_.fail(line, "a second $Elements section");
        section_line_ = line;
        version_ == 41 ? elements41() : version_ == 40 ? elements40() : elements22();
        c_.expect_token("$EndElements");
        have_elements_ = true;
      } else if (name == "$ElementData") {
        section_line_ = line;
        element_data();
      } else if (name.size() > 1 && name[0] == '$' && name.rfind("$End", 0) != 0) {
        skip_section(name.substr(1), line);
      } else {
        c_.fail(line, fmt::format("expected a section name such as $Nodes, found {}", shown(name)));
      }
    }
    if (!seen_format) c_.fail(0, "the file holds only blanks");
    if (!have_nodes_) c_.fail(0, "no $Nodes section");
    if (!have_elements_) c_.fail(0, "no $Elements section");
  }

  PolyMesh2 to_poly() {
    PolyMesh2 m;
    m.points = planar_points(x_, node_lines_, node_tags_, c_.label());
    m.point_ids = node_tags_;
    m.faces.reserve(etype_.size());
    m.face_ids.reserve(etype_.size());
    for (std::size_t e = 0; e < etype_.size(); ++e) {
      const Index* v = &enodes_[eoffset_[e]];
      m.faces.push_back(etype_[e] == 2 ? Face::tri(v[0], v[1], v[2]) : Face::quad(v[0], v[1], v[2], v[3]));
      m.face_ids.push_back(etag_[e]);
    }
    if (m.faces.empty()) c_.fail(0, "no triangles or quadrangles in the file");
    check_unique_element_tags();
    normalize_ids(m.point_ids);
    normalize_ids(m.face_ids);
    return m;
  }

  HexMesh to_hex() {
    HexMesh m;
    m.nodes = std::move(x_);
    std::vector<std::size_t> hex_elem;  // kept-element index of each hex
    std::map<std::int64_t, std::vector<std::size_t>> quads_of_phys;
    std::vector<std::int64_t> hex_entity;
    std::map<std::int64_t, std::int64_t> volume_phys;  // volume entity tag -> its first physical tag
    std::string first_volume_name;
    for (std::size_t e = 0; e < etype_.size(); ++e) {
      const Index* v = &enodes_[eoffset_[e]];
      const Entity& ent = entities_[static_cast<std::size_t>(eentity_[e])];
      if (etype_[e] == 5 || etype_[e] == 17 || etype_[e] == 12) {
        const int n = etype_[e] == 5 ? 8 : etype_[e] == 17 ? 20 : 27;
        if (m.hexes.empty()) {
          m.nodes_per_hex = n;
        } else if (n != m.nodes_per_hex) {
          c_.fail(eline_[e],
                  fmt::format("element {} is a {}-node hexahedron after {}-node ones: one mesh holds "
                              "one kind of hexahedron",
                              etag_[e], n, m.nodes_per_hex));
        }
        Hex h;
        std::copy(v, v + 8, h.begin());
        m.hexes.push_back(h);
        if (n > 8) {
          Hex27 h2{};
          std::copy(v, v + n, h2.begin());
          m.hexes2.push_back(h2);
        }
        hex_elem.push_back(e);
        hex_entity.push_back(ent.tag);
        volume_phys.try_emplace(ent.tag, ent.phys.empty() ? 0 : ent.phys.front());
        if (first_volume_name.empty() && !ent.phys.empty())
          first_volume_name = physical_name(3, ent.phys.front(), "volume");
      } else if (etype_[e] == 3 || etype_[e] == 16 || etype_[e] == 10) {
        for (std::int64_t p : ent.phys) quads_of_phys[p].push_back(e);
      }
    }
    if (m.hexes.empty()) c_.fail(0, "no hexahedra (element type 5, 17 or 12) in the file");
    if (m.nodes_per_hex > 8) corners_first(m);
    check_unique_element_tags();
    // Named dim-2 physical groups without quads still become (empty) face groups.
    for (const auto& [key, name] : names_) {
      if (key.first == 2) quads_of_phys.try_emplace(key.second);
    }
    for (const auto& [phys, elems] : quads_of_phys) {
      FaceGroup g;
      g.name = physical_name(2, phys, "surface");
      for (std::size_t e : elems) {
        const Index* v = &enodes_[eoffset_[e]];
        g.quads.push_back({v[0], v[1], v[2], v[3]});
      }
      const auto sides = match_hex_faces(m.hexes, g.quads);
      for (std::size_t q = 0; q < sides.size(); ++q) {
        if (sides[q].first < 0) {
          c_.fail(eline_[elems[q]],
                  fmt::format("quadrangle {} of physical surface '{}' is not a face of any hexahedron",
                              etag_[elems[q]], g.name));
        }
        g.hex.push_back(sides[q].first);
        g.local_face.push_back(sides[q].second);
      }
      m.surfaces.push_back(std::move(g));
    }
    // Several elementary volumes (a Gmsh multi-volume mesh, or our MSH 2.2 output) become blocks,
    // numbered by the rank of their entity tag.
    std::map<std::int64_t, Index> rank;
    for (std::int64_t t : hex_entity) rank.emplace(t, 0);
    bool per_block_names = false;
    if (rank.size() > 1) {
      Index r = 0;
      for (auto& [t, v] : rank) v = r++;
      m.block.reserve(hex_entity.size());
      for (std::int64_t t : hex_entity) m.block.push_back(rank[t]);
      // Each volume in a physical volume of its own (our output, a CAD multi-volume mesh): those
      // are the block names; `block_<b>` throughout means unnamed blocks.
      std::set<std::int64_t> phys_seen;
      std::set<std::string> names_seen;
      std::vector<std::string> names;
      bool defaults = true;
      per_block_names = true;
      for (const auto& [t, b] : rank) {
        const std::int64_t ph = volume_phys[t];
        std::string name = physical_name(3, ph, "volume");
        defaults = defaults && name == fmt::format("block_{}", b);
        if (ph == 0 || !phys_seen.insert(ph).second || !names_seen.insert(name).second) {
          per_block_names = false;
          break;
        }
        names.push_back(std::move(name));
      }
      if (per_block_names && !defaults) m.block_names = std::move(names);
    }
    // One physical volume over the whole mesh (or over several volumes) names the mesh; block
    // names do not.
    if (!per_block_names && !first_volume_name.empty()) m.volume_name = first_volume_name;
    attach_element_data(m, hex_elem);
    return m;
  }

private:
  void corners_first(HexMesh& m) {
    const std::vector<Index> to = io_detail::corners_first(m);
    for (Index& v : enodes_) v = to[static_cast<std::size_t>(v)];
  }

  // ---- low-level reading in the current encoding ----
  std::int64_t read_count(std::string_view what, std::int64_t hi = std::numeric_limits<std::int64_t>::max()) {
    std::int64_t v;
    if (binary_) {
      if (size_bytes_ == 8) {
        const auto u = c_.binary<std::uint64_t>(swap_, what);
        if (u > static_cast<std::uint64_t>(hi))
          c_.fail(section_line_, fmt::format("{} is {}, out of range", what, u));
        v = static_cast<std::int64_t>(u);
      } else {
        v = c_.binary<std::uint32_t>(swap_, what);
      }
    } else {
      v = c_.int_token(what);
      if (v < 0) c_.fail_token(fmt::format("{} is negative ({})", what, v));
    }
    if (v > hi) fail_here(fmt::format("{} is {}, out of range", what, v));
    return v;
  }
  std::int64_t read_int(std::string_view what) {
    if (binary_) return c_.binary<std::int32_t>(swap_, what);
    return c_.int_token(what);
  }
  /// A tag written as size_t in binary 4.1, as int in binary 2.2.
  std::int64_t read_tag(std::string_view what) {
    std::int64_t t;
    if (binary_) {
      t = version_ == 41 ? read_count(what) : c_.binary<std::int32_t>(swap_, what);
    } else {
      t = c_.int_token(what);
    }
    if (t <= 0) fail_here(fmt::format("{} is {}: tags must be positive", what, t));
    return t;
  }
  /// Coordinate k of the node with this tag (messages are built only on failure: this runs 3n times).
  double read_coord(int k, std::int64_t tag) {
    if (!binary_) {
      auto t = c_.try_token();
      if (!t) c_.fail_eof(fmt::format("coordinate {} of node {}", "xyz"[k], tag));
      auto v = parse_real(*t);
      if (!v)
        c_.fail_token(
            fmt::format("expected a number (coordinate {} of node {}), found {}", "xyz"[k], tag, shown(*t)));
      if (!std::isfinite(*v))
        c_.fail_token(fmt::format("coordinate {} of node {} is not finite ({})", "xyz"[k], tag, shown(*t)));
      return *v;
    }
    const double v = c_.binary<double>(swap_, "node coordinates");
    if (!std::isfinite(v)) fail_here(fmt::format("coordinate {} of node {} is not finite", "xyz"[k], tag));
    return v;
  }
  /// A value that is only stored (bounding boxes, data): any number.
  double read_value(std::string_view what) {
    if (binary_) return c_.binary<double>(swap_, what);
    const std::string_view t = c_.token(what);
    auto v = parse_real(t);
    if (!v) c_.fail_token(fmt::format("expected a number ({}), found {}", what, shown(t)));
    return *v;
  }
  /// Line for a message: the token's in ASCII, the section's in binary (lines mean little there).
  std::int64_t here() { return binary_ ? section_line_ : c_.token_line(); }
  [[noreturn]] void fail_here(const std::string& what) {
    if (binary_) c_.fail(section_line_, fmt::format("{} (binary data at byte {})", what, c_.pos()));
    c_.fail_token(what);
  }
  /// After an ASCII header line in a binary file, the binary data starts on the next line.
  void start_binary() {
    if (!binary_) return;
    c_.skip_line();
    c_.set_binary_line(section_line_);
  }

  void mesh_format() {
    const std::string_view vtok = c_.token("the MSH version");
    auto v = parse_real(vtok);
    if (!v) c_.fail_token(fmt::format("the MSH version is not a number: {}", shown(vtok)));
    if (*v >= 2.0 && *v < 3.0) {
      version_ = 22;
    } else if (std::abs(*v - 4.1) < 1e-9) {
      version_ = 41;
    } else if (*v == 4.0) {  // Gmsh 4.0 writes "4", meshio "4.0"
      version_ = 40;
    } else {
      c_.fail_token(fmt::format("MSH version {} is not supported (2.2, 4.0 and 4.1 are supported)", vtok));
    }
    const std::int64_t type = c_.int_token("the file type (0 ASCII, 1 binary)", 0, 1);
    binary_ = type == 1;
    size_bytes_ = static_cast<int>(c_.int_token("the data size", 1, 64));
    if (binary_) {
      if (version_ == 22 && size_bytes_ != 8) c_.fail_token("binary MSH 2.2 needs data size 8 (doubles)");
      if (version_ == 41 && size_bytes_ != 8 && size_bytes_ != 4)
        c_.fail_token("binary MSH 4.1 needs data size 4 or 8");
      if (version_ == 40 && size_bytes_ != 8)
        c_.fail_token("binary MSH 4.0 needs data size 8 (unsigned long and double)");
      c_.skip_line();
      section_line_ = c_.line();
      c_.set_binary_line(section_line_);
      const auto one = c_.binary<std::int32_t>(false, "the endianness marker");
      if (one == 1) {
        swap_ = false;
      } else if (one == Cursor::byte_swapped<std::int32_t>(1)) {
        swap_ = true;
      } else {
        c_.fail(section_line_, "bad endianness marker in binary $MeshFormat (expected the integer 1)");
      }
    }
    c_.expect_token("$EndMeshFormat");
  }

  void physical_names() {
    const std::int64_t n = c_.int_token("the number of physical names", 0, kMaxIndex);
    for (std::int64_t i = 0; i < n; ++i) {
      if (!c_.skip_space()) c_.fail_eof("a physical name");
      const std::int64_t ln = c_.line();
      std::string_view line;
      c_.next_line(line);
      Cursor lc(c_.label(), std::string(line));
      auto dim = lc.try_token();
      auto tag = lc.try_token();
      auto d = dim ? parse_int(*dim) : std::nullopt;
      auto t = tag ? parse_int(*tag) : std::nullopt;
      const std::int64_t dim_v = d.value_or(-1), tag_v = t.value_or(0);
      if (!t || dim_v < 0 || dim_v > 3) c_.fail(ln, "a physical name needs 'dimension tag \"name\"'");
      std::string_view rest = trim(std::string_view(lc.data()).substr(lc.pos()));
      if (rest.size() >= 2 && rest.front() == '"') {
        const std::size_t close = rest.find('"', 1);
        if (close == std::string_view::npos) c_.fail(ln, "unterminated \"name\"");
        rest = rest.substr(1, close - 1);
      }
      names_[{static_cast<int>(dim_v), tag_v}] = std::string(rest);
    }
    c_.expect_token("$EndPhysicalNames");
  }

  void entities() {
    section_line_ = c_.token_line();
    start_binary();
    std::array<std::int64_t, 4> count{};
    for (int d = 0; d < 4; ++d) count[static_cast<std::size_t>(d)] = read_count("an entity count");
    for (int d = 0; d < 4; ++d) {
      for (std::int64_t i = 0; i < count[static_cast<std::size_t>(d)]; ++i) {
        Entity e;
        e.dim = d;
        e.tag = read_int("an entity tag");
        for (int k = 0; k < (d == 0 && version_ == 41 ? 3 : 6); ++k) read_value("an entity bounding box");
        const std::int64_t np = read_count("the number of physical tags");
        for (std::int64_t k = 0; k < np; ++k) e.phys.push_back(read_int("a physical tag"));
        if (d > 0) {
          const std::int64_t nb = read_count("the number of bounding entities");
          for (std::int64_t k = 0; k < nb; ++k) read_int("a bounding entity");
        }
        for (std::int64_t& p : e.phys) p = std::abs(p);
        entity_index_[{d, e.tag}] = static_cast<std::int32_t>(entities_.size());
        entities_.push_back(std::move(e));
      }
    }
    c_.expect_token("$EndEntities");
  }

  void add_node(std::int64_t tag, const Vec3& p, std::int64_t line) {
    if (x_.size() >= static_cast<std::size_t>(kMaxIndex)) c_.fail(line, "too many nodes");
    node_tags_.push_back(tag);
    x_.push_back(p);
    node_lines_.push_back(line);
  }

  void nodes22() {
    const std::int64_t n = c_.int_token("the number of nodes", 0, kMaxIndex);
    start_binary();
    const std::size_t hint = c_.reserve_hint(n, binary_ ? 28 : 8);
    x_.reserve(hint);
    node_tags_.reserve(hint);
    node_lines_.reserve(hint);
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t tag = read_tag("a node tag");
      const std::int64_t ln = here();
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = read_coord(k, tag);
      add_node(tag, p, ln);
    }
  }

  void nodes41() {
    start_binary();
    const std::int64_t blocks = read_count("the number of node blocks");
    const std::int64_t n = read_count("the number of nodes", kMaxIndex);
    read_count("the minimum node tag");
    read_count("the maximum node tag");
    const std::size_t hint = c_.reserve_hint(n, binary_ ? 32 : 8);
    x_.reserve(hint);
    node_tags_.reserve(hint);
    node_lines_.reserve(hint);
    std::vector<std::int64_t> tags;
    for (std::int64_t b = 0; b < blocks; ++b) {
      const std::int64_t dim = read_int("a node block dimension");
      read_int("a node block entity tag");
      const std::int64_t parametric = read_int("the parametric flag");
      const std::int64_t count = read_count("the number of nodes in a block", kMaxIndex);
      if (dim < 0 || dim > 3) fail_here(fmt::format("node block dimension {} is not 0..3", dim));
      if (parametric != 0 && parametric != 1) fail_here("the parametric flag must be 0 or 1");
      if (static_cast<std::int64_t>(x_.size()) + count > n) {
        fail_here(fmt::format("node blocks hold more nodes than the {} announced", n));
      }
      tags.clear();
      tags.reserve(c_.reserve_hint(count, binary_ ? 8 : 2));
      for (std::int64_t i = 0; i < count; ++i) tags.push_back(read_tag("a node tag"));
      const int params = parametric ? static_cast<int>(std::min<std::int64_t>(dim, 2)) : 0;
      for (std::int64_t i = 0; i < count; ++i) {
        Vec3 p;
        const std::int64_t tag = tags[static_cast<std::size_t>(i)];
        for (int k = 0; k < 3; ++k) p[k] = read_coord(k, tag);
        const std::int64_t ln = here();
        for (int k = 0; k < params; ++k) read_value("a parametric coordinate");
        add_node(tag, p, ln);
      }
    }
    if (static_cast<std::int64_t>(x_.size()) != n) {
      fail_here(fmt::format("$Nodes announces {} nodes but its blocks hold {}", n, x_.size()));
    }
  }

  /// MSH 4.0 (Gmsh 4.0's format page): "numBlocks numNodes", then per block "entityTag entityDim
  /// parametric numNodes" and each node "tag x y z [u v w]" on one line. Binary: counts as
  /// unsigned long (8 bytes), tags and the block's ints as int (4 bytes), coordinates as doubles.
  void nodes40() {
    start_binary();
    const std::int64_t blocks = read_count("the number of node blocks");
    const std::int64_t n = read_count("the number of nodes", kMaxIndex);
    const std::size_t hint = c_.reserve_hint(n, binary_ ? 28 : 8);
    x_.reserve(hint);
    node_tags_.reserve(hint);
    node_lines_.reserve(hint);
    for (std::int64_t b = 0; b < blocks; ++b) {
      read_int("a node block entity tag");
      const std::int64_t dim = read_int("a node block dimension");
      const std::int64_t parametric = read_int("the parametric flag");
      const std::int64_t count = read_count("the number of nodes in a block", kMaxIndex);
      if (dim < 0 || dim > 3) fail_here(fmt::format("node block {} has dimension {}, not 0..3", b + 1, dim));
      if (parametric != 0 && parametric != 1)
        fail_here(fmt::format("node block {} has the parametric flag {}, not 0 or 1", b + 1, parametric));
      if (count > n - static_cast<std::int64_t>(x_.size())) {
        fail_here(
            fmt::format("node block {} holds {} nodes, more than the {} $Nodes announces", b + 1, count, n));
      }
      const int params = parametric ? static_cast<int>(dim) : 0;
      for (std::int64_t i = 0; i < count; ++i) {
        const std::int64_t tag = read_tag("a node tag");
        const std::int64_t ln = here();
        Vec3 p;
        for (int k = 0; k < 3; ++k) p[k] = read_coord(k, tag);
        for (int k = 0; k < params; ++k) read_value("a parametric coordinate");
        add_node(tag, p, ln);
      }
    }
    if (static_cast<std::int64_t>(x_.size()) != n) {
      fail_here(fmt::format("$Nodes announces {} nodes but its blocks hold {}", n, x_.size()));
    }
  }

  /// MSH 4.0: "numBlocks numElements", per block "entityTag entityDim type numElements", each
  /// element "tag node ..." (ints in binary).
  void elements40() {
    start_binary();
    const std::int64_t blocks = read_count("the number of element blocks");
    const std::int64_t n = read_count("the number of elements");
    std::array<std::int64_t, kMaxNodesPerElement> nodes{};
    std::int64_t done = 0;
    for (std::int64_t b = 0; b < blocks; ++b) {
      const std::int64_t etag = read_int("an element block entity tag");
      const std::int64_t dim = read_int("an element block dimension");
      const std::int64_t type = read_int("an element type");
      const std::int64_t count = read_count("the number of elements in a block");
      const auto t = elem_type(type);
      if (!t) fail_here(fmt::format("element block {} has the unknown element type {}", b + 1, type));
      if (dim != t->dim)
        fail_here(fmt::format("element block {} of dimension {} holds {} elements", b + 1, dim, t->name));
      if (count > n - done)
        fail_here(fmt::format("element block {} holds {} elements, more than the {} $Elements announces",
                              b + 1, count, n));
      const std::int32_t entity = entity_of(t->dim, etag, 0);
      for (std::int64_t i = 0; i < count; ++i) {
        std::int64_t tag, line;
        if (binary_) {
          tag = read_tag("an element tag");
          line = here();
          for (int k = 0; k < t->nodes; ++k) nodes[static_cast<std::size_t>(k)] = read_int("an element node");
        } else {
          line = element_line(1 + static_cast<std::size_t>(t->nodes), *t, "tag and nodes");
          tag = line_int(0, line, "an element tag", true);
          for (int k = 0; k < t->nodes; ++k)
            nodes[static_cast<std::size_t>(k)] =
                line_int(static_cast<std::size_t>(k + 1), line, "an element node");
        }
        element(type, tag, entity, nodes.data(), line);
      }
      done += count;
    }
    if (done != n) fail_here(fmt::format("$Elements announces {} elements but its blocks hold {}", n, done));
  }

  // ---- line-oriented ASCII element lines: a fault is reported on its own line ----
  /// Reads the next non-blank line into line_toks_ and returns its number; `want` tokens are
  /// expected (0: any). The caller names the element.
  std::int64_t element_line(std::size_t want, const ElemType& t, std::string_view layout) {
    if (!c_.skip_space()) c_.fail_eof("an element line");
    const std::int64_t ln = c_.line();
    std::string_view line;
    c_.next_line(line);
    line_toks_.clear();
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const std::size_t b = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > b) line_toks_.push_back(line.substr(b, i - b));
    }
    if (want != 0 && line_toks_.size() != want) {
      c_.fail(ln, fmt::format("element {} ({}) has {} numbers on its line, expected {} ({})",
                              line_toks_.empty() ? std::string_view("?") : line_toks_[0], t.name,
                              line_toks_.size(), want, layout));
    }
    return ln;
  }
  std::int64_t line_int(std::size_t k, std::int64_t ln, std::string_view what, bool tag = false) {
    if (k >= line_toks_.size()) c_.fail(ln, fmt::format("the element line ends before {}", what));
    const auto v = parse_int(line_toks_[k]);
    if (!v) c_.fail(ln, fmt::format("expected an integer ({}), found {}", what, shown(line_toks_[k])));
    if (tag && *v <= 0) c_.fail(ln, fmt::format("{} is {}: tags must be positive", what, *v));
    return *v;
  }

  /// Keeps, skips or rejects one element.
  void element(std::int64_t type, std::int64_t tag, std::int32_t entity, const std::int64_t* nodes,
               std::int64_t line) {
    const ElemType t = *elem_type(type);
    const Entity& ent = entities_[static_cast<std::size_t>(entity)];
    bool keep = false;
    if (want_ == Want::poly) {
      if (type == 2 || type == 3) {
        keep = true;
      } else if (t.dim == 3) {
        c_.fail(
            line,
            fmt::format("element {} is a volume element ({}): a planar mesh takes triangles and quadrangles",
                        tag, t.name));
      } else if (t.dim == 2) {
        c_.fail(line,
                fmt::format("element {} is a {}: only 3-node triangles and 4-node quadrangles are supported",
                            tag, t.name));
      }
    } else {
      // Second-order hexes (20 and 27 nodes) and their faces (8 and 9 nodes) read as well: the
      // sweep writes them (docs/FORMATS.md "Second-order hexes").
      if (type == 5 || type == 17 || type == 12 || type == 3 || type == 16 || type == 10) {
        keep = true;
      } else if (t.dim == 3) {
        c_.fail(line, fmt::format("element {} is a {}: a hex mesh takes 8-, 20- or 27-node hexahedra only",
                                  tag, t.name));
      } else if (t.dim == 2 && !ent.phys.empty()) {
        c_.fail(line,
                fmt::format("element {} is a {} in a physical surface: hex face groups take 4-, 8- or 9-node "
                            "quadrangles only",
                            tag, t.name));
      }
    }
    if (!keep) return;
    if (etype_.size() >= static_cast<std::size_t>(kMaxIndex)) c_.fail(line, "too many elements");
    etype_.push_back(static_cast<int>(type));
    etag_.push_back(tag);
    eline_.push_back(line);
    eentity_.push_back(entity);
    eoffset_.push_back(enodes_.size());
    for (int k = 0; k < t.nodes; ++k) {
      const Index v = node_index_.find(nodes[k]);
      if (v < 0)
        c_.fail(line, fmt::format("element {} refers to node {}, which is not defined", tag, nodes[k]));
      enodes_.push_back(v);
    }
  }

  std::int32_t entity_of(int dim, std::int64_t tag, std::int64_t phys) {
    // 2.2 keeps physical tags per element; an "entity" here is the (dim, elementary, physical) triple.
    auto key = std::make_pair(dim, tag);
    if (version_ == 22) {
      auto [it, fresh] =
          entity22_.try_emplace(std::make_tuple(dim, tag, phys), static_cast<std::int32_t>(entities_.size()));
      if (fresh) {
        Entity e;
        e.dim = dim;
        e.tag = tag;
        if (phys != 0) e.phys.push_back(std::abs(phys));
        entities_.push_back(std::move(e));
      }
      return it->second;
    }
    auto it = entity_index_.find(key);
    if (it != entity_index_.end() && entities_[static_cast<std::size_t>(it->second)].dim == dim)
      return it->second;
    Entity e;  // no $Entities section: no physical groups
    e.dim = dim;
    e.tag = tag;
    entity_index_[key] = static_cast<std::int32_t>(entities_.size());
    entities_.push_back(std::move(e));
    return entity_index_[key];
  }

  void elements22() {
    const std::int64_t n =
        c_.int_token("the number of elements", 0, std::numeric_limits<std::int64_t>::max() / 2);
    start_binary();
    std::array<std::int64_t, kMaxNodesPerElement> nodes{};
    std::int64_t done = 0;
    while (done < n) {
      std::int64_t type, follow, ntags;
      if (binary_) {
        type = read_int("an element type");
        follow = read_int("the number of elements in a block");
        ntags = read_int("the number of element tags");
        if (follow < 1 || follow > n - done)
          fail_here(fmt::format("a block of {} elements, but {} remain", follow, n - done));
      } else {
        follow = 1;
        type = ntags = 0;
      }
      for (std::int64_t i = 0; i < follow; ++i) {
        if (!binary_) {
          element22_ascii(nodes);
          continue;
        }
        const std::int64_t tag = read_tag("an element tag");
        const std::int64_t line = here();
        const auto t = elem_type(type);
        if (!t) fail_here(fmt::format("element {} has the unknown type {}", tag, type));
        if (ntags < 0 || ntags > 64) fail_here(fmt::format("element {} has {} tags", tag, ntags));
        std::int64_t phys = 0, elementary = 0;
        for (std::int64_t k = 0; k < ntags; ++k) {
          const std::int64_t v = read_int("an element tag");
          if (k == 0) phys = v;
          if (k == 1) elementary = v;
        }
        for (int k = 0; k < t->nodes; ++k) nodes[static_cast<std::size_t>(k)] = read_int("an element node");
        element(type, tag, entity_of(t->dim, elementary, phys), nodes.data(), line);
      }
      done += follow;
    }
  }

  /// One ASCII MSH 2.2 element line: "tag type ntags tag.. node..", its length checked before use.
  void element22_ascii(std::array<std::int64_t, kMaxNodesPerElement>& nodes) {
    static const ElemType unknown{0, 0, "element"};
    const std::int64_t ln = element_line(0, unknown, "");
    const std::int64_t tag = line_int(0, ln, "an element tag", true);
    const std::int64_t type = line_int(1, ln, "an element type");
    const std::int64_t ntags = line_int(2, ln, "the number of element tags");
    const auto t = elem_type(type);
    if (!t) c_.fail(ln, fmt::format("element {} has the unknown type {}", tag, type));
    if (ntags < 0 || ntags > 64) c_.fail(ln, fmt::format("element {} has {} tags", tag, ntags));
    const std::size_t want = 3 + static_cast<std::size_t>(ntags) + static_cast<std::size_t>(t->nodes);
    if (line_toks_.size() != want) {
      c_.fail(ln, fmt::format("element {} ({}) has {} numbers on its line, expected {} (tag, type, {} "
                              "tags after the tag count, {} nodes)",
                              tag, t->name, line_toks_.size(), want, ntags, t->nodes));
    }
    std::int64_t phys = 0, elementary = 0;
    for (std::int64_t k = 0; k < ntags; ++k) {
      const std::int64_t v = line_int(static_cast<std::size_t>(3 + k), ln, "an element tag");
      if (k == 0) phys = v;
      if (k == 1) elementary = v;
    }
    for (int k = 0; k < t->nodes; ++k)
      nodes[static_cast<std::size_t>(k)] =
          line_int(static_cast<std::size_t>(3 + ntags + k), ln, "an element node");
    element(type, tag, entity_of(t->dim, elementary, phys), nodes.data(), ln);
  }

  void elements41() {
    start_binary();
    const std::int64_t blocks = read_count("the number of element blocks");
    const std::int64_t n = read_count("the number of elements");
    read_count("the minimum element tag");
    read_count("the maximum element tag");
    std::array<std::int64_t, kMaxNodesPerElement> nodes{};
    std::int64_t done = 0;
    for (std::int64_t b = 0; b < blocks; ++b) {
      const std::int64_t dim = read_int("an element block dimension");
      const std::int64_t etag = read_int("an element block entity tag");
      const std::int64_t type = read_int("an element type");
      const std::int64_t count = read_count("the number of elements in a block");
      const auto t = elem_type(type);
      if (!t) fail_here(fmt::format("element block {} has the unknown element type {}", b, type));
      if (dim != t->dim)
        fail_here(fmt::format("element block {} of dimension {} holds {} elements", b, dim, t->name));
      if (count > n - done)
        fail_here(fmt::format("element blocks hold more elements than the {} announced", n));
      const std::int32_t entity = entity_of(t->dim, etag, 0);
      for (std::int64_t i = 0; i < count; ++i) {
        std::int64_t tag, line;
        if (binary_) {
          tag = read_tag("an element tag");
          line = here();
          for (int k = 0; k < t->nodes; ++k)
            nodes[static_cast<std::size_t>(k)] = read_count("an element node");
        } else {
          line = element_line(1 + static_cast<std::size_t>(t->nodes), *t, "tag and nodes");
          tag = line_int(0, line, "an element tag", true);
          for (int k = 0; k < t->nodes; ++k)
            nodes[static_cast<std::size_t>(k)] =
                line_int(static_cast<std::size_t>(k + 1), line, "an element node");
        }
        element(type, tag, entity, nodes.data(), line);
      }
      done += count;
    }
    if (done != n) fail_here(fmt::format("$Elements announces {} elements but its blocks hold {}", n, done));
  }

  /// The rest of a line as a string tag: "quoted" or bare.
  std::string string_tag() {
    if (!c_.skip_space()) c_.fail_eof("a string tag");
    std::string_view line;
    c_.next_line(line);
    line = trim(line);
    if (line.size() >= 2 && line.front() == '"' && line.back() == '"') line = line.substr(1, line.size() - 2);
    return std::string(line);
  }

  void element_data() {
    DataField f;
    f.line = section_line_;
    const std::int64_t ns = c_.int_token("the number of string tags", 0, 1000);
    for (std::int64_t i = 0; i < ns; ++i) {
      std::string s = string_tag();
      if (i == 0) f.name = std::move(s);
    }
    const std::int64_t nr = c_.int_token("the number of real tags", 0, 1000);
    for (std::int64_t i = 0; i < nr; ++i) c_.real_token("a real tag");
    const std::int64_t ni = c_.int_token("the number of integer tags", 0, 1000);
    std::array<std::int64_t, 3> it{0, 1, 0};
    for (std::int64_t i = 0; i < ni; ++i) {
      const std::int64_t v = c_.int_token("an integer tag");
      if (i < 3) it[static_cast<std::size_t>(i)] = v;
    }
    if (ni < 3) c_.fail_token("$ElementData needs at least 3 integer tags (time step, components, entries)");
    const std::int64_t comps = it[1];
    const std::int64_t entries = it[2];
    if (comps < 1 || comps > 9)
      c_.fail_token(fmt::format("$ElementData has {} components, expected 1..9", comps));
    if (entries < 0) c_.fail_token("$ElementData has a negative number of entries");
    start_binary();
    const bool keep = want_ == Want::hex && comps == 1;
    if (keep) f.values.reserve(c_.reserve_hint(entries, binary_ ? 12 : 4));
    for (std::int64_t i = 0; i < entries; ++i) {
      const std::int64_t tag =
          binary_ ? c_.binary<std::int32_t>(swap_, "an element tag") : c_.int_token("an element tag");
      double v = 0.0;
      for (std::int64_t k = 0; k < comps; ++k) v = read_value("an element value");
      if (keep) f.values.emplace_back(tag, v);
    }
    c_.expect_token("$EndElementData");
    if (keep && !f.name.empty()) data_.push_back(std::move(f));
  }

  void skip_section(const std::string& name, std::int64_t line) {
    const std::string end = "$End" + name;
    std::size_t p = c_.pos();
    for (;;) {
      p = c_.data().find(end, p);
      if (p == std::string::npos) c_.fail(line, fmt::format("section ${} has no {}", name, end));
      const std::size_t after = p + end.size();
      const bool starts =
          p == 0 || c_.data()[p - 1] == '\n' || c_.data()[p - 1] == '\r' || c_.data()[p - 1] == ' ';
      const bool ends = after == c_.size() || std::isspace(static_cast<unsigned char>(c_.data()[after]));
      if (starts && ends) {
        c_.seek(after);
        return;
      }
      p = after;
    }
  }

  std::string physical_name(int dim, std::int64_t tag, const char* prefix) const {
    auto it = names_.find({dim, tag});
    if (it != names_.end() && !it->second.empty()) return it->second;
    return fmt::format("{}_{}", prefix, tag);
  }

  void check_unique_element_tags() {
    std::vector<std::pair<std::int64_t, std::size_t>> s;
    s.reserve(etag_.size());
    for (std::size_t e = 0; e < etag_.size(); ++e) s.emplace_back(etag_[e], e);
    std::sort(s.begin(), s.end());
    for (std::size_t i = 1; i < s.size(); ++i) {
      if (s[i].first == s[i - 1].first) {
        c_.fail(eline_[s[i].second], fmt::format("element tag {} appears twice", s[i].first));
      }
    }
  }

  void attach_element_data(HexMesh& m, const std::vector<std::size_t>& hex_elem) {
    if (data_.empty()) return;
    std::unordered_map<std::int64_t, Index> hex_of_tag;
    hex_of_tag.reserve(hex_elem.size());
    for (std::size_t h = 0; h < hex_elem.size(); ++h)
      hex_of_tag.emplace(etag_[hex_elem[h]], static_cast<Index>(h));
    const std::size_t nh = m.hexes.size();
    std::vector<std::string> seen;
    for (DataField& f : data_) {
      if (std::find(seen.begin(), seen.end(), f.name) != seen.end()) continue;  // later time steps
      std::vector<double> v(nh, std::numeric_limits<double>::quiet_NaN());
      std::vector<char> set(nh, 0);
      std::size_t covered = 0;
      for (const auto& [tag, value] : f.values) {
        auto it = hex_of_tag.find(tag);
        if (it == hex_of_tag.end()) continue;
        const auto h = static_cast<std::size_t>(it->second);
        if (!set[h]) ++covered;
        set[h] = 1;
        v[h] = value;
      }
      if (covered != nh) continue;  // a field on part of the mesh cannot be a per-hex array
      seen.push_back(f.name);
      const bool integral = std::all_of(v.begin(), v.end(), [](double a) {
        return std::isfinite(a) && a >= 0 && a <= static_cast<double>(kMaxIndex) && a == std::floor(a);
      });
      if ((f.name == "layer" || f.name == "block") && integral) {
        std::vector<Index>& dst = f.name == "layer" ? m.layer : m.block;
        dst.resize(nh);
        for (std::size_t h = 0; h < nh; ++h) dst[h] = static_cast<Index>(v[h]);
      } else {
        m.cell_fields.push_back({f.name, std::move(v)});
      }
    }
  }

  Cursor c_;
  Want want_;
  int version_ = 0;
  bool binary_ = false;
  bool swap_ = false;
  int size_bytes_ = 8;
  std::int64_t section_line_ = 0;
  bool have_nodes_ = false;
  bool have_elements_ = false;

  std::vector<Vec3> x_;
  std::vector<std::int64_t> node_tags_;
  std::vector<std::int64_t> node_lines_;
  TagIndex node_index_;

  std::vector<int> etype_;
  std::vector<std::int64_t> etag_;
  std::vector<std::int64_t> eline_;
  std::vector<std::int32_t> eentity_;
  std::vector<std::size_t> eoffset_;
  std::vector<Index> enodes_;

  std::vector<Entity> entities_;
  std::map<std::pair<int, std::int64_t>, std::int32_t> entity_index_;
  std::map<std::tuple<int, std::int64_t, std::int64_t>, std::int32_t> entity22_;
  std::map<std::pair<int, std::int64_t>, std::string> names_;
  std::vector<DataField> data_;
  std::vector<std::string_view> line_toks_;  // tokens of the current ASCII element line
};

// ---- writing -------------------------------------------------------------------------------------

std::string msh_name(std::string_view s) {
  std::string r(s);
  for (char& ch : r) {
    if (ch == '"' || ch == '\n' || ch == '\r') ch = '_';
  }
  return r;
}

/// MSH output in one of the four encodings; binary values go out in host byte order, as Gmsh does.
class MshWriter {
public:
  MshWriter(std::ostream& os, const MeshWriteOptions& o)
      : out_(os, o.precision), v41_(o.msh_version == 41), bin_(o.binary) {}

  void header() {
    out_.print("$MeshFormat\n{} {} 8\n", v41_ ? "4.1" : "2.2", bin_ ? 1 : 0);
    if (bin_) {
      out_.binary(std::int32_t{1});
      out_.text("\n");
    }
    out_.text("$EndMeshFormat\n");
  }
  void physical_names(const std::vector<std::tuple<int, int, std::string>>& names) {
    if (names.empty()) return;
    out_.print("$PhysicalNames\n{}\n", names.size());
    for (const auto& [dim, tag, name] : names) out_.print("{} {} \"{}\"\n", dim, tag, msh_name(name));
    out_.text("$EndPhysicalNames\n");
  }
  /// An entity's bounding box: 6 doubles, or (ASCII) 6 numbers each followed by a space.
  void box(const Vec3& lo, const Vec3& hi) {
    for (const Vec3* v : {&lo, &hi})
      for (int k = 0; k < 3; ++k) {
        if (bin_) {
          out_.binary((*v)[k]);
        } else {
          out_.real((*v)[k]);
          out_.text(" ");
        }
      }
  }
  /// 4.1 only: surfaces and volumes, each with at most one physical tag (0 = none).
  void entities(const std::vector<std::pair<int, int>>& surfaces,
                const std::vector<std::pair<int, int>>& volumes, const Vec3& lo, const Vec3& hi) {
    out_.text("$Entities\n");
    count_line({0, 0, static_cast<std::int64_t>(surfaces.size()), static_cast<std::int64_t>(volumes.size())});
    for (const auto* list : {&surfaces, &volumes}) {
      for (const auto& [tag, phys] : *list) {
        if (bin_) {
          out_.binary(std::int32_t{tag});
          box(lo, hi);
          out_.binary(std::uint64_t{phys != 0 ? 1u : 0u});
          if (phys != 0) out_.binary(std::int32_t{phys});
          out_.binary(std::uint64_t{0});
        } else {
          out_.print("{} ", tag);
          box(lo, hi);
          if (phys != 0) {
            out_.print("1 {} 0\n", phys);
          } else {
            out_.text("0 0\n");
          }
        }
      }
    }
    end_binary();
    out_.text("$EndEntities\n");
  }

  /// All nodes in one block on entity (dim, tag).
  template <class TagFn, class PosFn>
  void nodes(std::size_t n, int dim, int entity, TagFn tag, PosFn pos) {
    out_.text("$Nodes\n");
    if (v41_) {
      std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = 0;
      for (std::size_t i = 0; i < n; ++i) {
        lo = std::min(lo, tag(i));
        hi = std::max(hi, tag(i));
      }
      if (n == 0) lo = 0;
      count_line({n > 0 ? 1 : 0, static_cast<std::int64_t>(n), lo, hi});
      if (n > 0) {
        if (bin_) {
          out_.binary(std::int32_t{dim});
          out_.binary(std::int32_t{entity});
          out_.binary(std::int32_t{0});
          out_.binary(static_cast<std::uint64_t>(n));
          for (std::size_t i = 0; i < n; ++i) out_.binary(static_cast<std::uint64_t>(tag(i)));
          for (std::size_t i = 0; i < n; ++i) {
            const Vec3 p = pos(i);
            for (int k = 0; k < 3; ++k) out_.binary(p[k]);
          }
        } else {
          out_.print("{} {} 0 {}\n", dim, entity, n);
          for (std::size_t i = 0; i < n; ++i) out_.print("{}\n", tag(i));
          for (std::size_t i = 0; i < n; ++i) {
            const Vec3 p = pos(i);
            out_.real(p[0]);
            out_.text(" ");
            out_.real(p[1]);
            out_.text(" ");
            out_.real(p[2]);
            out_.text("\n");
          }
        }
      }
    } else {
      out_.print("{}\n", n);
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3 p = pos(i);
        if (bin_) {
          out_.binary(int32_tag(tag(i)));
          for (int k = 0; k < 3; ++k) out_.binary(p[k]);
        } else {
          out_.print("{} ", tag(i));
          out_.real(p[0]);
          out_.text(" ");
          out_.real(p[1]);
          out_.text(" ");
          out_.real(p[2]);
          out_.text("\n");
        }
      }
    }
    end_binary();
    out_.text("$EndNodes\n");
  }

  /// A run of elements of one type on one entity (2.2: physical tag `phys`, elementary `entity`).
  struct Block {
    int dim, entity, phys, type, nodes;
    std::size_t count;
    std::function<std::int64_t(std::size_t)> tag;
    std::function<std::int64_t(std::size_t, int)> node;  // node tag of corner k
  };

  void elements(const std::vector<Block>& blocks) {
    out_.text("$Elements\n");
    std::size_t total = 0;
    std::int64_t lo = std::numeric_limits<std::int64_t>::max(), hi = 0;
    for (const Block& b : blocks) {
      total += b.count;
      for (std::size_t i = 0; i < b.count; ++i) {
        lo = std::min(lo, b.tag(i));
        hi = std::max(hi, b.tag(i));
      }
    }
    if (total == 0) lo = 0;
    if (v41_) {
      count_line({static_cast<std::int64_t>(blocks.size()), static_cast<std::int64_t>(total), lo, hi});
      for (const Block& b : blocks) {
        if (bin_) {
          out_.binary(std::int32_t{b.dim});
          out_.binary(std::int32_t{b.entity});
          out_.binary(std::int32_t{b.type});
          out_.binary(static_cast<std::uint64_t>(b.count));
          for (std::size_t i = 0; i < b.count; ++i) {
            out_.binary(static_cast<std::uint64_t>(b.tag(i)));
            for (int k = 0; k < b.nodes; ++k) out_.binary(static_cast<std::uint64_t>(b.node(i, k)));
          }
        } else {
          out_.print("{} {} {} {}\n", b.dim, b.entity, b.type, b.count);
          for (std::size_t i = 0; i < b.count; ++i) {
            out_.print("{}", b.tag(i));
            for (int k = 0; k < b.nodes; ++k) out_.print(" {}", b.node(i, k));
            out_.text("\n");
          }
        }
      }
    } else {
      out_.print("{}\n", total);
      for (const Block& b : blocks) {
        if (bin_ && b.count > 0) {
          out_.binary(std::int32_t{b.type});
          out_.binary(int32_tag(static_cast<std::int64_t>(b.count)));
          out_.binary(std::int32_t{2});
        }
        for (std::size_t i = 0; i < b.count; ++i) {
          if (bin_) {
            out_.binary(int32_tag(b.tag(i)));
            out_.binary(std::int32_t{b.phys});
            out_.binary(std::int32_t{b.entity});
            for (int k = 0; k < b.nodes; ++k) out_.binary(int32_tag(b.node(i, k)));
          } else {
            out_.print("{} {} 2 {} {}", b.tag(i), b.type, b.phys, b.entity);
            for (int k = 0; k < b.nodes; ++k) out_.print(" {}", b.node(i, k));
            out_.text("\n");
          }
        }
      }
    }
    end_binary();
    out_.text("$EndElements\n");
  }

  /// One scalar per element; element i has tag i + 1.
  template <class ValueFn>
  void element_data(const std::string& name, std::size_t n, ValueFn value) {
    element_data(name, n, value, [](std::size_t i) { return static_cast<std::int64_t>(i) + 1; });
  }
  /// One scalar per element; element i has tag tag(i).
  template <class ValueFn, class TagFn>
  void element_data(const std::string& name, std::size_t n, ValueFn value, TagFn tag) {
    out_.print("$ElementData\n1\n\"{}\"\n1\n0\n3\n0\n1\n{}\n", msh_name(name), n);
    for (std::size_t i = 0; i < n; ++i) {
      if (bin_) {
        out_.binary(int32_tag(tag(i)));
        out_.binary(value(i));
      } else {
        out_.print("{} ", tag(i));
        out_.real(value(i));
        out_.text("\n");
      }
    }
    end_binary();
    out_.text("$EndElementData\n");
  }

  /// 4.1 $PartitionedEntities (Gmsh manual, "MSH file format"): no ghosts, no points or curves;
  /// each entity (tag, parent tag) belongs to the one partition `partition` (1-based), without
  /// physical tags or bounding entities (the physical tags follow in a second $Entities).
  void partitioned_entities(int n_parts, int partition, const std::vector<std::pair<int, int>>& surfaces,
                            const std::vector<std::pair<int, int>>& volumes, const Vec3& lo, const Vec3& hi) {
    out_.text("$PartitionedEntities\n");
    if (bin_) {
      out_.binary(static_cast<std::uint64_t>(n_parts));
      out_.binary(std::uint64_t{0});
    } else {
      out_.print("{}\n0\n", n_parts);
    }
    count_line({0, 0, static_cast<std::int64_t>(surfaces.size()), static_cast<std::int64_t>(volumes.size())});
    for (int dim : {2, 3}) {
      for (const auto& [tag, parent] : dim == 2 ? surfaces : volumes) {
        if (bin_) {
          out_.binary(std::int32_t{tag});
          out_.binary(std::int32_t{dim});
          out_.binary(std::int32_t{parent});
          out_.binary(std::uint64_t{1});
          out_.binary(std::int32_t{partition});
          box(lo, hi);
          out_.binary(std::uint64_t{0});
          out_.binary(std::uint64_t{0});
        } else {
          out_.print("{} {} {} 1 {} ", tag, dim, parent, partition);
          box(lo, hi);
          out_.text("0 0\n");
        }
      }
    }
    end_binary();
    out_.text("$EndPartitionedEntities\n");
  }

  void flush() { out_.flush(); }

private:
  void count_line(std::array<std::int64_t, 4> v) {
    if (bin_) {
      for (std::int64_t x : v) out_.binary(static_cast<std::uint64_t>(x));
    } else {
      out_.print("{} {} {} {}\n", v[0], v[1], v[2], v[3]);
    }
  }
  void end_binary() {
    if (bin_) out_.text("\n");
  }
  static std::int32_t int32_tag(std::int64_t t) {
    if (t > std::numeric_limits<std::int32_t>::max()) {
      throw InvalidInputError(fmt::format("tag {} does not fit the 32-bit integers of binary MSH", t));
    }
    return static_cast<std::int32_t>(t);
  }

  Out out_;
  bool v41_;
  bool bin_;
};

}  // namespace

PolyMesh2 read_msh_poly(const path& p) {
  return read_msh_poly(Cursor::open(p));
}

PolyMesh2 read_msh_poly(Cursor c) {
  MshReader r(std::move(c), Want::poly);
  r.parse();
  return r.to_poly();
}

HexMesh read_msh_hex(const path& p) {
  return read_msh_hex(Cursor::open(p));
}

HexMesh read_msh_hex(Cursor c) {
  MshReader r(std::move(c), Want::hex);
  r.parse();
  return r.to_hex();
}

void write_msh_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o) {
  check_options(o);
  check_poly_mesh(m);
  AtomicFile file(p, o.binary);
  MshWriter w(file.stream(), o);
  w.header();
  if (o.msh_version == 41) {
    Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
    if (!m.points.empty()) {
      lo << m.points[0].x(), m.points[0].y(), 0.0;
      hi = lo;
      for (const Vec2& q : m.points) {
        lo.head<2>() = lo.head<2>().cwiseMin(q);
        hi.head<2>() = hi.head<2>().cwiseMax(q);
      }
    }
    w.entities({{1, 0}}, {}, lo, hi);
  }
  w.nodes(
      m.points.size(), 2, 1, [&](std::size_t i) { return point_tag(m, static_cast<Index>(i)); },
      [&](std::size_t i) { return Vec3(m.points[i].x(), m.points[i].y(), 0.0); });
  // One block per run of equal face sizes keeps the file order of mixed meshes.
  std::vector<MshWriter::Block> blocks;
  for (std::size_t f = 0; f < m.faces.size();) {
    std::size_t e = f;
    const int size = m.faces[f].size();
    while (e < m.faces.size() && m.faces[e].size() == size) ++e;
    const std::size_t first = f;
    blocks.push_back({2, 1, 0, size == 3 ? 2 : 3, size, e - f,
                      [&m, first](std::size_t i) { return face_tag(m, static_cast<Index>(first + i)); },
                      [&m, first](std::size_t i, int k) { return point_tag(m, m.faces[first + i][k]); }});
    f = e;
  }
  w.elements(blocks);
  w.flush();
  file.commit();
}

namespace {

/// A piece of a partitioned mesh as Gmsh writes it with Mesh.PartitionSplitMeshFiles = 1
/// (docs/FORMATS.md "Partitioned output"): the model entities in $Entities, this partition's
/// entities in $PartitionedEntities, nodes and elements on those with their global tags.
void write_msh_part(const path& p, const HexMesh& m, const MeshWriteOptions& o, const MeshPart& part) {
  if (o.msh_version != 41)
    throw InvalidInputError(
        fmt::format("cannot write '{}': partitioned MSH is written as version 4.1 only", p.string()));
  const std::size_t nh = m.hexes.size();
  if (part.global_node.size() != m.nodes.size() || part.global_hex.size() != nh)
    throw InvalidInputError(
        fmt::format("part {}: {} global node ids for {} nodes, {} global hex ids for {} hexes", part.part,
                    part.global_node.size(), m.nodes.size(), part.global_hex.size(), nh));
  const std::vector<CellArray> arrays = cell_arrays(m);
  const int nb = part_block_count(m, part);
  const auto k64 = static_cast<std::int64_t>(m.surfaces.size());
  const std::int64_t pi = part.part;
  // Tags: physical surface g+1, physical volume k+1+b; model entities g+1 / b+1; partition
  // entities after them, distinct in every part so that the pieces merge into one model.
  const std::int64_t last = std::max(k64 + (pi + 1) * k64, std::int64_t{nb} + (pi + 1) * nb) + k64 + nb;
  if (last > std::numeric_limits<std::int32_t>::max())
    throw InvalidInputError(fmt::format(
        "cannot write '{}': too many parts, groups or blocks for Gmsh's entity tags", p.string()));
  const int k = static_cast<int>(k64);
  auto psurf = [&](int g) { return static_cast<int>(k64 + pi * k64 + g + 1); };
  auto pvol = [&](Index b) { return static_cast<int>(std::int64_t{nb} + pi * nb + b + 1); };
  auto block_of = [&m](std::size_t e) { return m.block.empty() ? Index{0} : m.block[e]; };
  for (std::size_t e = 0; e < nh; ++e)
    if (block_of(e) >= nb)
      throw InvalidInputError(
          fmt::format("part {}: hex {} is in block {} of {}", part.part, e, block_of(e), nb));
  AtomicFile file(p, o.binary);
  MshWriter w(file.stream(), o);
  w.header();
  std::vector<std::tuple<int, int, std::string>> names;
  for (int g = 0; g < k; ++g) names.emplace_back(2, g + 1, m.surfaces[static_cast<std::size_t>(g)].name);
  for (int b = 0; b < nb; ++b) names.emplace_back(3, k + 1 + b, part_block_name(m, nb, b));
  w.physical_names(names);
  const auto [lo, hi] = node_box(m.nodes);
  std::vector<std::pair<int, int>> surfaces, volumes, psurfaces, pvolumes, psurf_phys, pvol_phys;
  for (int g = 0; g < k; ++g) {
    surfaces.emplace_back(g + 1, g + 1);
    psurfaces.emplace_back(psurf(g), g + 1);
    psurf_phys.emplace_back(psurf(g), g + 1);
  }
  for (int b = 0; b < nb; ++b) {
    volumes.emplace_back(b + 1, k + 1 + b);
    pvolumes.emplace_back(pvol(b), b + 1);
    pvol_phys.emplace_back(pvol(b), k + 1 + b);
  }
  w.entities(surfaces, volumes, lo, hi);
  w.partitioned_entities(part.n_parts, part.part + 1, psurfaces, pvolumes, lo, hi);
  // meshio (5.0) ignores $PartitionedEntities and looks the elements' entities up in $Entities:
  // a second $Entities gives the partition entities their physical tags (Gmsh adds them to the
  // partition entities it just made; listed before $PartitionedEntities they would become plain
  // entities).
  w.entities(psurf_phys, pvol_phys, lo, hi);
  w.nodes(
      m.nodes.size(), 3, pvol(nh > 0 ? block_of(0) : 0),
      [&](std::size_t i) { return part.global_node[i] + 1; }, [&](std::size_t i) { return m.nodes[i]; });
  std::vector<MshWriter::Block> blocks;
  const bool order2 = check_second_order(m);
  for (std::size_t e = 0; e < nh;) {
    const Index id = block_of(e);
    std::size_t end = e;
    while (end < nh && block_of(end) == id) ++end;
    const std::size_t first = e;
    auto tag = [&part, first](std::size_t i) { return part.global_hex[first + i] + 1; };
    if (order2) {
      blocks.push_back({3, pvol(id), k + 1 + static_cast<int>(id), m.nodes_per_hex == 20 ? 17 : 12,
                        m.nodes_per_hex, end - e, tag, [&m, &part, first](std::size_t i, int c) {
                          const Index v = m.hexes2[first + i][static_cast<std::size_t>(c)];
                          return part.global_node[static_cast<std::size_t>(v)] + 1;
                        }});
    } else {
      blocks.push_back({3, pvol(id), k + 1 + static_cast<int>(id), 5, 8, end - e, tag,
                        [&m, &part, first](std::size_t i, int c) {
                          const Index v = m.hexes[first + i][static_cast<std::size_t>(c)];
                          return part.global_node[static_cast<std::size_t>(v)] + 1;
                        }});
    }
    e = end;
  }
  // A quad's tag comes from its group, hex and face, so it is the same whichever part writes it:
  // H + g·6H + 6·(global hex) + local face + 1 (H = global hex count), past every hex tag.
  const std::vector<Index> owner = face_group_owners(m);
  std::vector<std::int64_t> quad_tags;
  std::deque<std::vector<std::array<Index, 9>>> quad9s;
  const std::int64_t ng = std::max<std::int64_t>(part.n_global_hexes, 1);
  std::size_t qi = 0;
  for (int g = 0; g < k; ++g) {
    const FaceGroup& grp = m.surfaces[static_cast<std::size_t>(g)];
    std::vector<int> lf = grp.local_face;
    if (lf.size() != grp.quads.size()) {
      lf.clear();
      for (const auto& hf : match_hex_faces(m.hexes, grp.quads)) lf.push_back(hf.second);
    }
    const std::size_t first = quad_tags.size();
    for (std::size_t i = 0; i < grp.quads.size(); ++i, ++qi) {
      const std::int64_t gh = part.global_hex[static_cast<std::size_t>(owner[qi])];
      quad_tags.push_back(ng + g * 6 * ng + 6 * gh + lf[i] + 1);
    }
    auto tag = [&quad_tags, first](std::size_t i) { return quad_tags[first + i]; };
    if (order2) {
      const std::size_t gi = quad9s.size();
      quad9s.emplace_back();
      for (std::size_t i = 0; i < grp.quads.size(); ++i) {
        const auto q = group_quad9(m, grp, i);
        if (!q)
          throw InvalidMeshError(fmt::format(
              "face group '{}': quad {} is not a face of its hex, so its second-order nodes are unknown",
              grp.name, i));
        quad9s.back().push_back(*q);
      }
      blocks.push_back({2, psurf(g), g + 1, m.nodes_per_hex == 20 ? 16 : 10, m.nodes_per_hex == 20 ? 8 : 9,
                        grp.quads.size(), tag, [&quad9s, &part, gi](std::size_t i, int c) {
                          const Index v = quad9s[gi][i][static_cast<std::size_t>(c)];
                          return part.global_node[static_cast<std::size_t>(v)] + 1;
                        }});
    } else {
      blocks.push_back({2, psurf(g), g + 1, 3, 4, grp.quads.size(), tag, [&grp, &part](std::size_t i, int c) {
                          const Index v = grp.quads[i][static_cast<std::size_t>(c)];
                          return part.global_node[static_cast<std::size_t>(v)] + 1;
                        }});
    }
  }
  // meshio (5.0) cannot read an element block of no elements: a group without quads in this part
  // keeps its entity but has no block.
  blocks.erase(
      std::remove_if(blocks.begin(), blocks.end(), [](const MshWriter::Block& b) { return b.count == 0; }),
      blocks.end());
  w.elements(blocks);
  for (const CellArray& a : arrays) {
    w.element_data(
        a.name, nh + owner.size(),
        [&a, &owner, nh](std::size_t i) {
          const std::size_t e = i < nh ? i : static_cast<std::size_t>(owner[i - nh]);
          return a.real ? (*a.real)[e] : static_cast<double>((*a.integer)[e]);
        },
        [&](std::size_t i) { return i < nh ? part.global_hex[i] + 1 : quad_tags[i - nh]; });
  }
  w.flush();
  file.commit();
}

}  // namespace

void write_msh_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o, const MeshPart* part) {
  check_options(o);
  check_hex_mesh(m);
  if (part) return write_msh_part(p, m, o, *part);
  const std::vector<CellArray> arrays = cell_arrays(m);
  // One elementary volume and one physical volume per block; a mesh of one unnamed block keeps the
  // one volume named volume_name (entity 1 in 4.1, elementary block + 1 in 2.2) of old.
  const std::vector<HexBlock> vblocks = hex_blocks(m);
  const bool single = single_unnamed_block(m);
  const int k = static_cast<int>(m.surfaces.size());
  struct VolumeTags {
    int entity, phys;
  };
  std::map<Index, VolumeTags> vtags;
  for (std::size_t b = 0; b < vblocks.size(); ++b) {
    const std::int64_t entity = (single && o.msh_version == 41) ? 1 : std::int64_t{vblocks[b].id} + 1;
    const std::int64_t phys = std::int64_t{k} + 1 + static_cast<std::int64_t>(b);
    if (entity > std::numeric_limits<std::int32_t>::max() || phys > std::numeric_limits<std::int32_t>::max())
      throw InvalidInputError(fmt::format("block id {} is too large for a Gmsh entity tag", vblocks[b].id));
    vtags[vblocks[b].id] = {static_cast<int>(entity), static_cast<int>(phys)};
  }
  AtomicFile file(p, o.binary);
  MshWriter w(file.stream(), o);
  w.header();
  std::vector<std::tuple<int, int, std::string>> names;
  for (int g = 0; g < k; ++g) names.emplace_back(2, g + 1, m.surfaces[static_cast<std::size_t>(g)].name);
  for (const HexBlock& b : vblocks) names.emplace_back(3, vtags[b.id].phys, b.name);
  if (vblocks.empty()) names.emplace_back(3, k + 1, m.volume_name.empty() ? "volume" : m.volume_name);
  w.physical_names(names);
  if (o.msh_version == 41) {
    const auto [lo, hi] = node_box(m.nodes);
    std::vector<std::pair<int, int>> surfaces, volumes;
    for (int g = 0; g < k; ++g) surfaces.emplace_back(g + 1, g + 1);
    for (const HexBlock& b : vblocks) volumes.emplace_back(vtags[b.id].entity, vtags[b.id].phys);
    if (volumes.empty()) volumes.emplace_back(1, k + 1);  // no hexes: the nodes still need an entity
    w.entities(surfaces, volumes, lo, hi);
  }
  const int node_entity = vblocks.empty() ? 1 : vtags[vblocks.front().id].entity;
  w.nodes(
      m.nodes.size(), 3, node_entity, [](std::size_t i) { return static_cast<std::int64_t>(i) + 1; },
      [&](std::size_t i) { return m.nodes[i]; });
  // Hexes in mesh order, one element block per run of equal block id on that block's volume, so
  // that element tag = hex index + 1 and the element data (tags 1..n in file order, as meshio
  // requires) line up; a mesh sorted by block has one element block per block.
  std::vector<MshWriter::Block> blocks;
  const std::size_t nh = m.hexes.size();
  const bool order2 = check_second_order(m);
  std::deque<std::vector<std::array<Index, 9>>> quad9s;  // per face group; stable while blocks refer to it
  auto block_of = [&m](std::size_t e) { return m.block.empty() ? Index{0} : m.block[e]; };
  for (std::size_t e = 0; e < nh;) {
    const Index id = block_of(e);
    std::size_t end = e;
    while (end < nh && block_of(end) == id) ++end;
    const VolumeTags t = vtags[id];
    const std::size_t first = e;
    if (order2) {
      // Gmsh's own order (HexMesh::hexes2): type 17 = hex20, 12 = hex27.
      blocks.push_back({3, t.entity, t.phys, m.nodes_per_hex == 20 ? 17 : 12, m.nodes_per_hex, end - e,
                        [first](std::size_t i) { return static_cast<std::int64_t>(first + i) + 1; },
                        [&m, first](std::size_t i, int c) {
                          return std::int64_t{m.hexes2[first + i][static_cast<std::size_t>(c)]} + 1;
                        }});
    } else {
      blocks.push_back({3, t.entity, t.phys, 5, 8, end - e,
                        [first](std::size_t i) { return static_cast<std::int64_t>(first + i) + 1; },
                        [&m, first](std::size_t i, int c) {
                          return std::int64_t{m.hexes[first + i][static_cast<std::size_t>(c)]} + 1;
                        }});
    }
    e = end;
  }
  std::int64_t next_tag = static_cast<std::int64_t>(nh) + 1;
  for (int g = 0; g < k; ++g) {
    const FaceGroup& grp = m.surfaces[static_cast<std::size_t>(g)];
    const std::int64_t first = next_tag;
    if (order2) {
      // quad8 (type 16) / quad9 (type 10) with the mid nodes of the hex face.
      const std::size_t gi = quad9s.size();
      quad9s.emplace_back();
      for (std::size_t i = 0; i < grp.quads.size(); ++i) {
        const auto q = group_quad9(m, grp, i);
        if (!q)
          throw InvalidMeshError(
              fmt::format("face group '{}': quad {} is not a face of its hex, so its "
                          "second-order nodes are unknown",
                          grp.name, i));
        quad9s.back().push_back(*q);
      }
      blocks.push_back({2, g + 1, g + 1, m.nodes_per_hex == 20 ? 16 : 10, m.nodes_per_hex == 20 ? 8 : 9,
                        grp.quads.size(),
                        [first](std::size_t i) { return first + static_cast<std::int64_t>(i); },
                        [&quad9s, gi](std::size_t i, int c) {
                          return std::int64_t{quad9s[gi][i][static_cast<std::size_t>(c)]} + 1;
                        }});
    } else {
      blocks.push_back({2, g + 1, g + 1, 3, 4, grp.quads.size(),
                        [first](std::size_t i) { return first + static_cast<std::int64_t>(i); },
                        [&grp](std::size_t i, int c) {
                          return std::int64_t{grp.quads[i][static_cast<std::size_t>(c)]} + 1;
                        }});
    }
    next_tag += static_cast<std::int64_t>(grp.quads.size());
  }
  w.elements(blocks);
  // Element data covers every element with tags 1..n in file order (meshio insists on it): the
  // quads of the face groups carry the value of the hex they bound.
  const std::vector<Index> owner =
      !arrays.empty() && o.msh_version == 41 ? face_group_owners(m) : std::vector<Index>{};
  // meshio 5.0 cannot read MSH 2.2 files with $ElementData (its 2.2 reader splits the data by a
  // wrong length), so 2.2 output carries none: use 4.1 for cell data (docs/FORMATS.md).
  for (const CellArray& a : o.msh_version == 22 ? std::vector<CellArray>{} : arrays) {
    w.element_data(a.name, nh + owner.size(), [&a, &owner, nh](std::size_t i) {
      const std::size_t e = i < nh ? i : static_cast<std::size_t>(owner[i - nh]);
      return a.real ? (*a.real)[e] : static_cast<double>((*a.integer)[e]);
    });
  }
  w.flush();
  file.commit();
}

std::string msh41_binary_prelude(const std::vector<std::string>& surfaces, const std::string& volume_name,
                                 const Vec3& lo, const Vec3& hi) {
  // write_msh_hex's first three sections for one unnamed block: surface g is entity and physical
  // g + 1, the volume entity 1 with physical k + 1.
  std::ostringstream os(std::ios::binary);
  MeshWriteOptions o;
  o.binary = true;
  {
    MshWriter w(os, o);
    w.header();
    const int k = static_cast<int>(surfaces.size());
    std::vector<std::tuple<int, int, std::string>> names;
    for (int g = 0; g < k; ++g) names.emplace_back(2, g + 1, surfaces[static_cast<std::size_t>(g)]);
    names.emplace_back(3, k + 1, volume_name.empty() ? "volume" : volume_name);
    w.physical_names(names);
    std::vector<std::pair<int, int>> surf, vol{{1, k + 1}};
    for (int g = 0; g < k; ++g) surf.emplace_back(g + 1, g + 1);
    w.entities(surf, vol, lo, hi);
    w.flush();
  }
  return os.str();
}

std::string msh_quoted_name(std::string_view s) {
  return msh_name(s);
}

}  // namespace rigidsweep::io_detail
