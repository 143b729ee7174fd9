// Reading a .pvtu and its .vtu pieces as one hex mesh (docs/FORMATS.md "Partitioned output").
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <optional>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <set>
#include <string>

#include "cursor.hpp"
#include "formats.hpp"

namespace rigidsweep {

namespace fs = std::filesystem;

namespace {

struct Tag {
  std::string name;
  std::map<std::string, std::string> attrs;
  bool closing = false;
  std::int64_t line = 0;
};

std::string unescape(const std::string& v) {
  static const std::pair<std::string_view, char> ents[] = {
      {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
  std::string r;
  for (std::size_t i = 0; i < v.size(); ++i) {
    bool done = false;
    for (const auto& [e, ch] : ents) {
      if (v.compare(i, e.size(), e) == 0) {
        r += ch;
        i += e.size() - 1;
        done = true;
        break;
      }
    }
    if (!done) r += v[i];
  }
  return r;
}

/// The tags of a small XML file (a .pvtu holds no data), comments and declarations skipped.
std::vector<Tag> scan_tags(io_detail::Cursor& c) {
  const std::string& s = c.data();
  std::vector<Tag> tags;
  std::size_t i = 0;
  for (;;) {
    const std::size_t lt = s.find('<', i);
    if (lt == std::string::npos) break;
    if (s.compare(lt, 4, "<!--") == 0) {
      const std::size_t e = s.find("-->", lt);
      if (e == std::string::npos) c.fail(c.line_at(lt), "unterminated XML comment");
      i = e + 3;
      continue;
    }
    if (s.compare(lt, 2, "<?") == 0 || s.compare(lt, 2, "<!") == 0) {
      const std::size_t e = s.find('>', lt);
      if (e == std::string::npos) c.fail(c.line_at(lt), "unterminated XML declaration");
      i = e + 1;
      continue;
    }
    Tag t;
    t.line = c.line_at(lt);
    std::size_t k = lt + 1;
    if (k < s.size() && s[k] == '/') {
      t.closing = true;
      ++k;
    }
    const std::size_t nb = k;
    while (k < s.size() && (std::isalnum(static_cast<unsigned char>(s[k])) || s[k] == '_' || s[k] == ':'))
      ++k;
    t.name = s.substr(nb, k - nb);
    if (t.name.empty()) c.fail(t.line, "malformed XML tag");
    for (;;) {
      while (k < s.size() && std::isspace(static_cast<unsigned char>(s[k]))) ++k;
      if (k >= s.size()) c.fail(t.line, fmt::format("unterminated <{}> tag", t.name));
      if (s[k] == '>') {
        ++k;
        break;
      }
      if (s[k] == '/' && k + 1 < s.size() && s[k + 1] == '>') {
        k += 2;
        break;
      }
      const std::size_t kb = k;
      while (k < s.size() && s[k] != '=' && s[k] != '>' && !std::isspace(static_cast<unsigned char>(s[k])))
        ++k;
      const std::string key = s.substr(kb, k - kb);
      while (k < s.size() && std::isspace(static_cast<unsigned char>(s[k]))) ++k;
      if (k >= s.size() || s[k] != '=')
        c.fail(c.line_at(kb),
               fmt::format("attribute {} of <{}> has no value", io_detail::shown(key), t.name));
      ++k;
      while (k < s.size() && std::isspace(static_cast<unsigned char>(s[k]))) ++k;
      if (k >= s.size() || (s[k] != '"' && s[k] != '\''))
        c.fail(c.line_at(kb), fmt::format("attribute {} needs a quoted value", io_detail::shown(key)));
      const char q = s[k++];
      const std::size_t ve = s.find(q, k);
      if (ve == std::string::npos) c.fail(c.line_at(kb), "unterminated attribute value");
      t.attrs[key] = unescape(s.substr(k, ve - k));
      k = ve + 1;
    }
    tags.push_back(std::move(t));
    i = k;
  }
  return tags;
}

std::string attr(const Tag& t, const std::string& k) {
  auto it = t.attrs.find(k);
  return it == t.attrs.end() ? std::string() : it->second;
}

struct PieceRef {
  fs::path path;
  std::int64_t line;
};

/// An integral, non-negative id held as a double (the VTU reader's values).
std::optional<std::int64_t> id_of(double v) {
  if (!(v >= 0 && v < 9.0e15 && v == std::floor(v))) return std::nullopt;
  return static_cast<std::int64_t>(v);
}

}  // namespace

HexMesh read_pvtu_hex(const fs::path& path) {
  io_detail::Cursor c = io_detail::Cursor::open(path);
  const std::vector<Tag> tags = scan_tags(c);
  std::vector<std::string> point_names, cell_names;
  std::vector<PieceRef> pieces;
  std::string section;
  bool seen_file = false, seen_grid = false;
  const fs::path dir = path.parent_path();
  for (const Tag& t : tags) {
    if (t.closing) {
      if (t.name == section) section.clear();
      continue;
    }
    if (t.name == "VTKFile") {
      seen_file = true;
      if (attr(t, "type") != "PUnstructuredGrid")
        c.fail(t.line,
               fmt::format("VTKFile type {} is not supported in a .pvtu (PUnstructuredGrid is supported)",
                           io_detail::shown(attr(t, "type"))));
    } else if (t.name == "PUnstructuredGrid") {
      seen_grid = true;
    } else if (t.name == "PPointData" || t.name == "PCellData" || t.name == "PPoints") {
      section = t.name;
    } else if (t.name == "PDataArray") {
      const std::string name = attr(t, "Name");
      if (section == "PPointData" || section == "PCellData") {
        if (name.empty()) c.fail(t.line, fmt::format("a <PDataArray> in <{}> has no Name", section));
        (section == "PPointData" ? point_names : cell_names).push_back(name);
      }
    } else if (t.name == "Piece") {
      const std::string src = attr(t, "Source");
      if (src.empty()) c.fail(t.line, "<Piece> has no Source attribute");
      const fs::path p(src);
      pieces.push_back({p.is_absolute() ? p : dir / p, t.line});
    }
  }
  if (!seen_file || !seen_grid)
    c.fail(0, "not a .pvtu file: no <VTKFile type=\"PUnstructuredGrid\"> element");
  if (pieces.empty()) c.fail(0, "no <Piece Source=...> in the file");

  // Read every piece and check that its arrays are the master's.
  std::vector<io_detail::VtuPiece> read;
  for (const PieceRef& ref : pieces) {
    std::error_code ec;
    if (!fs::is_regular_file(ref.path, ec))
      throw IoError(fmt::format("{}:{}: the piece '{}' does not exist or is not a file", path.string(),
                                ref.line, ref.path.string()));
    io_detail::VtuPiece piece = io_detail::read_vtu_hex_piece(ref.path);
    if (piece.mesh.hexes.empty()) {
      // An empty part: it has no layer / block arrays to agree with (HexMesh holds none for no hex).
      read.push_back(std::move(piece));
      continue;
    }
    std::set<std::string> have_points,
        have_cells(piece.cell_array_names.begin(), piece.cell_array_names.end());
    for (const auto& a : piece.point_arrays) have_points.insert(a.first);
    const std::set<std::string> want_points(point_names.begin(), point_names.end()),
        want_cells(cell_names.begin(), cell_names.end());
    for (const auto& [want, have, kind] :
         {std::tuple{&want_points, &have_points, "point"}, std::tuple{&want_cells, &have_cells, "cell"}}) {
      for (const std::string& n : *want)
        if (!have->count(n))
          throw ParseError(ref.path.string(), 0,
                           fmt::format("the {} array '{}' that '{}' lists (line {}) is not in this piece",
                                       kind, n, path.filename().string(), ref.line));
      for (const std::string& n : *have)
        if (!want->count(n))
          throw ParseError(ref.path.string(), 0,
                           fmt::format("this piece has the {} array '{}', which '{}' does not list", kind, n,
                                       path.filename().string()));
    }
    read.push_back(std::move(piece));
  }

  const bool node_ids =
      std::find(point_names.begin(), point_names.end(), "GlobalNodeId") != point_names.end();
  const bool elem_ids =
      std::find(cell_names.begin(), cell_names.end(), "GlobalElementId") != cell_names.end();
  HexMesh out;
  // Nodes: merged by GlobalNodeId (increasing), else concatenated.
  std::vector<std::vector<Index>> node_map(read.size());
  if (node_ids) {
    std::map<std::int64_t, std::pair<std::size_t, Index>> first;  // id -> (piece, local node) first seen
    for (std::size_t p = 0; p < read.size(); ++p) {
      const HexMesh& m = read[p].mesh;
      const std::vector<double>* ids = nullptr;
      for (const auto& a : read[p].point_arrays)
        if (a.first == "GlobalNodeId") ids = &a.second;
      for (std::size_t i = 0; i < m.nodes.size(); ++i) {
        const auto id = id_of((*ids)[i]);
        if (!id)
          throw ParseError(
              pieces[p].path.string(), 0,
              fmt::format("point {} has GlobalNodeId {}, not an id (an integer >= 0)", i, (*ids)[i]));
        auto [it, fresh] = first.try_emplace(*id, p, static_cast<Index>(i));
        if (!fresh) {
          const Vec3& a = read[it->second.first].mesh.nodes[static_cast<std::size_t>(it->second.second)];
          if (a != m.nodes[i] && it->second.first != p)
            throw ParseError(
                pieces[p].path.string(), 0,
                fmt::format("point {} (GlobalNodeId {}) is at ({}, {}, {}) but at ({}, {}, {}) in '{}'", i,
                            *id, m.nodes[i].x(), m.nodes[i].y(), m.nodes[i].z(), a.x(), a.y(), a.z(),
                            pieces[it->second.first].path.string()));
          if (it->second.first == p)
            throw ParseError(
                pieces[p].path.string(), 0,
                fmt::format("GlobalNodeId {} is held by points {} and {}", *id, it->second.second, i));
        }
      }
    }
    std::map<std::int64_t, Index> merged;
    for (const auto& [id, where] : first) {
      merged[id] = out.n_nodes();
      out.nodes.push_back(read[where.first].mesh.nodes[static_cast<std::size_t>(where.second)]);
    }
    for (std::size_t p = 0; p < read.size(); ++p) {
      const std::vector<double>* ids = nullptr;
      for (const auto& a : read[p].point_arrays)
        if (a.first == "GlobalNodeId") ids = &a.second;
      for (double v : *ids) node_map[p].push_back(merged[static_cast<std::int64_t>(v)]);
    }
  } else {
    for (std::size_t p = 0; p < read.size(); ++p) {
      for (const Vec3& x : read[p].mesh.nodes) {
        node_map[p].push_back(out.n_nodes());
        out.nodes.push_back(x);
      }
    }
  }
  // Hexes: ordered by GlobalElementId, else concatenated. (piece, local hex) in output order.
  std::vector<std::pair<std::size_t, Index>> order;
  for (std::size_t p = 0; p < read.size(); ++p)
    for (Index e = 0; e < read[p].mesh.n_hexes(); ++e) order.emplace_back(p, e);
  std::vector<std::vector<std::int64_t>> elem_id(read.size());
  if (elem_ids) {
    for (std::size_t p = 0; p < read.size(); ++p) {
      auto& fields = read[p].mesh.cell_fields;
      auto it = std::find_if(fields.begin(), fields.end(),
                             [](const CellField& f) { return f.name == "GlobalElementId"; });
      if (it == fields.end()) {
        if (read[p].mesh.hexes.empty()) continue;
        throw ParseError(pieces[p].path.string(), 0,
                         "GlobalElementId is not a one-component array of every cell");
      }
      for (std::size_t e = 0; e < it->values.size(); ++e) {
        const auto id = id_of(it->values[e]);
        if (!id)
          throw ParseError(pieces[p].path.string(), 0,
                           fmt::format("hexahedron {} has GlobalElementId {}, not an id (an integer >= 0)", e,
                                       it->values[e]));
        elem_id[p].push_back(*id);
      }
      fields.erase(it);
    }
    std::stable_sort(order.begin(), order.end(), [&](const auto& a, const auto& b) {
      return elem_id[a.first][static_cast<std::size_t>(a.second)] <
             elem_id[b.first][static_cast<std::size_t>(b.second)];
    });
    for (std::size_t i = 1; i < order.size(); ++i) {
      const auto& [p, e] = order[i];
      const auto& [q, f] = order[i - 1];
      if (elem_id[p][static_cast<std::size_t>(e)] == elem_id[q][static_cast<std::size_t>(f)])
        throw ParseError(
            pieces[p].path.string(), 0,
            fmt::format("GlobalElementId {} of hexahedron {} is also held by hexahedron {} of '{}'",
                        elem_id[p][static_cast<std::size_t>(e)], e, f, pieces[q].path.string()));
    }
  }
  std::vector<std::vector<Index>> hex_map(read.size());
  for (std::size_t p = 0; p < read.size(); ++p) hex_map[p].assign(read[p].mesh.hexes.size(), -1);
  const HexMesh& m0 = read.front().mesh;
  // Whether hexes have layers / blocks: from the first piece holding hexes (a part may be empty).
  const auto full =
      std::find_if(read.begin(), read.end(), [](const auto& r) { return r.mesh.n_hexes() > 0; });
  const HexMesh& mh = full == read.end() ? m0 : full->mesh;
  const bool layers = !mh.layer.empty(), blocks = !mh.block.empty();
  for (std::size_t p = 0; p < read.size(); ++p) {
    const HexMesh& m = read[p].mesh;
    const auto bad = [&](const std::string& what) {
      throw ParseError(
          pieces[p].path.string(), 0,
          fmt::format("{} differ from those of '{}', the first piece", what, pieces[0].path.string()));
    };
    if ((m.layer.empty() != !layers && m.n_hexes() > 0) || (m.block.empty() != !blocks && m.n_hexes() > 0))
      bad("its layer / block arrays");
    if (m.block_names != m0.block_names) bad("its block_names");
    std::vector<std::string> a, b;
    for (const FaceGroup& g : m.surfaces) a.push_back(g.name);
    for (const FaceGroup& g : m0.surfaces) b.push_back(g.name);
    if (a != b) bad("its face groups");
    if (m.hexes.empty()) continue;
    a.clear();
    b.clear();
    for (const CellField& f : m.cell_fields) a.push_back(f.name);
    for (const CellField& f : m0.cell_fields) b.push_back(f.name);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    if (a != b) bad("its cell arrays");
  }
  for (const CellField& f : m0.cell_fields) out.cell_fields.push_back({f.name, {}});
  for (const auto& [p, e] : order) {
    const HexMesh& m = read[p].mesh;
    const auto ue = static_cast<std::size_t>(e);
    hex_map[p][ue] = out.n_hexes();
    Hex h{};
    for (std::size_t k = 0; k < 8; ++k) h[k] = node_map[p][static_cast<std::size_t>(m.hexes[ue][k])];
    out.hexes.push_back(h);
    if (layers) out.layer.push_back(m.layer[ue]);
    if (blocks) out.block.push_back(m.block[ue]);
    for (CellField& f : out.cell_fields) {
      const auto it = std::find_if(m.cell_fields.begin(), m.cell_fields.end(),
                                   [&](const CellField& g) { return g.name == f.name; });
      f.values.push_back(it->values[ue]);
    }
  }
  out.block_names = m0.block_names;
  for (std::size_t g = 0; g < m0.surfaces.size(); ++g) {
    FaceGroup dst{m0.surfaces[g].name, {}, {}, {}};
    for (std::size_t p = 0; p < read.size(); ++p) {
      const FaceGroup& src = read[p].mesh.surfaces[g];
      for (std::size_t i = 0; i < src.quads.size(); ++i) {
        Quad q{};
        for (std::size_t k = 0; k < 4; ++k) q[k] = node_map[p][static_cast<std::size_t>(src.quads[i][k])];
        dst.quads.push_back(q);
        dst.hex.push_back(hex_map[p][static_cast<std::size_t>(src.hex[i])]);
        dst.local_face.push_back(src.local_face[i]);
      }
    }
    out.surfaces.push_back(std::move(dst));
  }
  return out;
}

}  // namespace rigidsweep
