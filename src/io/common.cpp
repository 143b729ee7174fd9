#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <rigidsweep/error.hpp>
#include <set>
#include <unordered_map>

#include "formats.hpp"

namespace rigidsweep::io_detail {

void Out::real(double v) {
  if (precision_ >= 17) {
    fmt::format_to(std::back_inserter(buf_), "{}", v);
  } else {
    fmt::format_to(std::back_inserter(buf_), "{:.{}g}", v, precision_);
  }
  if (buf_.size() > kFlushAt) flush();
}

void Out::flush() {
  os_.write(buf_.data(), static_cast<std::streamsize>(buf_.size()));
  buf_.clear();
}

void check_options(const MeshWriteOptions& o) {
  if (o.msh_version != 41 && o.msh_version != 22) {
    throw InvalidInputError(fmt::format("msh_version must be 41 or 22, not {}", o.msh_version));
  }
  if (o.precision < 1 || o.precision > 17) {
    throw InvalidInputError(fmt::format("precision must be between 1 and 17 digits, not {}", o.precision));
  }
  if (o.vtu_encoding != VtuEncoding::ascii && o.vtu_encoding != VtuEncoding::binary &&
      o.vtu_encoding != VtuEncoding::appended) {
    throw InvalidInputError(
        fmt::format("vtu_encoding {} is not ascii, binary or appended", static_cast<int>(o.vtu_encoding)));
  }
}

namespace {

void check_ids(const std::vector<std::int64_t>& ids, std::size_t n, const char* what, bool vertex) {
  if (ids.empty()) return;
  if (ids.size() != n) {
    throw InvalidMeshError(
        fmt::format("{} has {} entries for {} {}", what, ids.size(), n, vertex ? "vertices" : "faces"));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (ids[i] <= 0) {
      throw InvalidMeshError(fmt::format("{}[{}] is {}: tags must be positive", what, i, ids[i]),
                             vertex ? -1 : static_cast<std::int64_t>(i),
                             vertex ? static_cast<std::int64_t>(i) : -1);
    }
  }
  std::vector<std::int64_t> s(ids);
  std::sort(s.begin(), s.end());
  auto d = std::adjacent_find(s.begin(), s.end());
  if (d != s.end()) throw InvalidMeshError(fmt::format("{} repeats the tag {}", what, *d));
}

}  // namespace

void check_poly_mesh(const PolyMesh2& m) {
  const Index n = m.n_vertices();
  for (Index i = 0; i < n; ++i) {
    const Vec2& p = m.points[static_cast<std::size_t>(i)];
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
      throw InvalidMeshError(fmt::format("vertex {} has a non-finite coordinate", i), -1, i);
    }
  }
  for (Index f = 0; f < m.n_faces(); ++f) {
    const Face& face = m.faces[static_cast<std::size_t>(f)];
    for (int k = 0; k < 4; ++k) {
      const Index v = face[k];
      if (k == 3 && v == -1) break;
      if (v < 0 || v >= n) {
        throw InvalidMeshError(fmt::format("face {} uses vertex {}, outside 0..{}", f, v, n - 1), f);
      }
    }
  }
  check_ids(m.point_ids, m.points.size(), "point_ids", true);
  check_ids(m.face_ids, m.faces.size(), "face_ids", false);
}

void check_hex_mesh(const HexMesh& m) {
  const Index n = m.n_nodes();
  const Index h = m.n_hexes();
  for (Index i = 0; i < n; ++i) {
    if (!m.nodes[static_cast<std::size_t>(i)].allFinite()) {
      throw InvalidMeshError(fmt::format("node {} has a non-finite coordinate", i), -1, i);
    }
  }
  for (Index e = 0; e < h; ++e) {
    for (Index v : m.hexes[static_cast<std::size_t>(e)]) {
      if (v < 0 || v >= n)
        throw InvalidMeshError(fmt::format("hex {} uses node {}, outside 0..{}", e, v, n - 1), e);
    }
  }
  auto per_hex = [&](const std::vector<Index>& a, const char* what) {
    if (!a.empty() && a.size() != static_cast<std::size_t>(h)) {
      throw InvalidMeshError(fmt::format("{} has {} entries for {} hexes", what, a.size(), h));
    }
    for (std::size_t e = 0; e < a.size(); ++e) {
      if (a[e] < 0)
        throw InvalidMeshError(fmt::format("{} of hex {} is negative", what, e),
                               static_cast<std::int64_t>(e));
    }
  };
  per_hex(m.layer, "layer");
  per_hex(m.block, "block");
  if (!m.block_names.empty()) {
    const Index max_block = m.block.empty() ? 0 : *std::max_element(m.block.begin(), m.block.end());
    if (static_cast<std::size_t>(max_block) >= m.block_names.size()) {
      throw InvalidMeshError(
          fmt::format("block_names has {} names but the block ids go up to {}: give one name per block id "
                      "(0..{}) or none",
                      m.block_names.size(), max_block, max_block));
    }
    std::map<std::string, std::size_t> seen;
    for (std::size_t b = 0; b < m.block_names.size(); ++b) {
      const std::string& name = m.block_names[b];
      if (name.empty()) throw InvalidMeshError(fmt::format("block_names[{}] is empty: blocks need names", b));
      if (name.find('\0') != std::string::npos)
        throw InvalidMeshError(fmt::format("block_names[{}] holds a NUL character", b));
      auto [it, fresh] = seen.emplace(name, b);
      if (!fresh) {
        throw InvalidMeshError(fmt::format("blocks {} and {} are both named '{}': block names must be unique",
                                           it->second, b, name));
      }
    }
  }
  for (const CellField& f : m.cell_fields) {
    if (f.values.size() != static_cast<std::size_t>(h)) {
      throw InvalidMeshError(
          fmt::format("cell field '{}' has {} values for {} hexes", f.name, f.values.size(), h));
    }
  }
  std::set<std::string> names;
  for (const FaceGroup& g : m.surfaces) {
    if (g.name.empty()) throw InvalidMeshError("a face group has an empty name");
    if (!names.insert(g.name).second)
      throw InvalidMeshError(fmt::format("two face groups are named '{}'", g.name));
    const bool sided = !g.hex.empty() || !g.local_face.empty();
    if (sided && (g.hex.size() != g.quads.size() || g.local_face.size() != g.quads.size())) {
      throw InvalidMeshError(fmt::format("face group '{}' has {} quads but {} hex and {} local_face entries",
                                         g.name, g.quads.size(), g.hex.size(), g.local_face.size()));
    }
    for (std::size_t q = 0; q < g.quads.size(); ++q) {
      for (Index v : g.quads[q]) {
        if (v < 0 || v >= n) {
          throw InvalidMeshError(
              fmt::format("quad {} of face group '{}' uses node {}, outside 0..{}", q, g.name, v, n - 1));
        }
      }
      if (!sided) continue;
      const Index e = g.hex[q];
      const int lf = g.local_face[q];
      if (e < 0 || e >= h || lf < 0 || lf > 5) {
        throw InvalidMeshError(
            fmt::format("quad {} of face group '{}' names hex {} face {}, which does not exist", q, g.name, e,
                        lf),
            e);
      }
      std::array<Index, 4> a = g.quads[q];
      std::array<Index, 4> b{};
      for (int k = 0; k < 4; ++k) {
        b[static_cast<std::size_t>(k)] = m.hexes[static_cast<std::size_t>(e)][static_cast<std::size_t>(
            hex_local_faces[static_cast<std::size_t>(lf)][static_cast<std::size_t>(k)])];
      }
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a != b) {
        throw InvalidMeshError(
            fmt::format("quad {} of face group '{}' is not face {} of hex {}", q, g.name, lf, e), e);
      }
    }
  }
  for (const NodeGroup& s : m.node_sets) {
    if (s.name.empty()) throw InvalidMeshError("a node set has an empty name");
    for (Index v : s.nodes) {
      if (v < 0 || v >= n) {
        throw InvalidMeshError(fmt::format("node set '{}' holds node {}, outside 0..{}", s.name, v, n - 1),
                               -1, v);
      }
    }
  }
}

std::int64_t point_tag(const PolyMesh2& m, Index i) {
  return m.point_ids.empty() ? std::int64_t{i} + 1 : m.point_ids[static_cast<std::size_t>(i)];
}

std::int64_t face_tag(const PolyMesh2& m, Index f) {
  return m.face_ids.empty() ? std::int64_t{f} + 1 : m.face_ids[static_cast<std::size_t>(f)];
}

void normalize_ids(std::vector<std::int64_t>& ids) {
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] != static_cast<std::int64_t>(i) + 1) return;
  }
  ids.clear();
}

std::vector<Vec2> planar_points(const std::vector<Vec3>& x, const std::vector<std::int64_t>& lines,
                                const std::vector<std::int64_t>& tags, const std::string& file) {
  std::vector<Vec2> out;
  out.reserve(x.size());
  if (x.empty()) return out;
  Vec3 lo = x[0], hi = x[0];
  for (const Vec3& p : x) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double tol = 1e-9 * (hi - lo).norm();
  const double z0 = x[0].z();
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::abs(x[i].z() - z0) > tol) {
      const std::string tag = tags.empty() ? std::string() : fmt::format(" (tag {})", tags[i]);
      throw ParseError(
          file, lines.empty() ? 0 : lines[i],
          fmt::format("vertex {}{} has z = {} but vertex 0 has z = {}: a planar mesh needs constant z "
                      "(to 1e-9 of its size)",
                      i, tag, x[i].z(), z0));
    }
    out.emplace_back(x[i].x(), x[i].y());
  }
  return out;
}

namespace {

struct KeyHash {
  std::size_t operator()(const std::array<Index, 4>& k) const noexcept {
    std::uint64_t h = 1469598103934665603ull;
    for (Index v : k) {
      h ^= static_cast<std::uint64_t>(static_cast<std::uint32_t>(v));
      h *= 1099511628211ull;
    }
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

std::array<Index, 4> sorted_key(const std::array<Index, 4>& q) {
  std::array<Index, 4> k = q;
  std::sort(k.begin(), k.end());
  return k;
}

bool same_cycle(const std::array<Index, 4>& a, const std::array<Index, 4>& b) {
  for (int s = 0; s < 4; ++s) {
    bool eq = true;
    for (int k = 0; k < 4 && eq; ++k)
      eq = a[static_cast<std::size_t>(k)] == b[static_cast<std::size_t>((k + s) % 4)];
    if (eq) return true;
  }
  return false;
}

}  // namespace

std::vector<std::pair<Index, int>> match_hex_faces(const std::vector<Hex>& hexes,
                                                   const std::vector<Quad>& quads) {
  std::vector<std::pair<Index, int>> result(quads.size(), {-1, -1});
  if (quads.empty()) return result;
  // Up to two candidate (hex, face) per key: a face is shared by at most two hexes in a valid mesh.
  struct Candidates {
    std::array<std::pair<Index, int>, 2> c{{{-1, -1}, {-1, -1}}};
  };
  std::unordered_map<std::array<Index, 4>, Candidates, KeyHash> map;
  map.reserve(quads.size());
  // Most hex faces touch no quad node at all: a flag per node skips them before any hashing.
  Index max_node = -1;
  for (const Quad& q : quads) {
    map.emplace(sorted_key(q), Candidates{});
    for (Index v : q) max_node = std::max(max_node, v);
  }
  std::vector<char> on_quad(static_cast<std::size_t>(max_node) + 1, 0);
  for (const Quad& q : quads) {
    for (Index v : q) {
      if (v >= 0) on_quad[static_cast<std::size_t>(v)] = 1;
    }
  }
  auto flagged = [&](Index v) { return v >= 0 && v <= max_node && on_quad[static_cast<std::size_t>(v)]; };
  for (std::size_t e = 0; e < hexes.size(); ++e) {
    for (int lf = 0; lf < 6; ++lf) {
      std::array<Index, 4> f{};
      bool all = true;
      for (int k = 0; k < 4 && all; ++k) {
        f[static_cast<std::size_t>(k)] = hexes[e][static_cast<std::size_t>(
            hex_local_faces[static_cast<std::size_t>(lf)][static_cast<std::size_t>(k)])];
        all = flagged(f[static_cast<std::size_t>(k)]);
      }
      if (!all) continue;
      auto it = map.find(sorted_key(f));
      if (it == map.end()) continue;
      auto& c = it->second.c;
      if (c[0].first < 0) {
        c[0] = {static_cast<Index>(e), lf};
      } else if (c[1].first < 0) {
        c[1] = {static_cast<Index>(e), lf};
      }
    }
  }
  for (std::size_t q = 0; q < quads.size(); ++q) {
    const auto& c = map.at(sorted_key(quads[q])).c;
    result[q] = c[0];
    // An interior face has two hexes: take the one that sees the quad's orientation as outward.
    for (const auto& cand : c) {
      if (cand.first < 0) continue;
      std::array<Index, 4> f{};
      for (int k = 0; k < 4; ++k) {
        f[static_cast<std::size_t>(k)] = hexes[static_cast<std::size_t>(cand.first)][static_cast<std::size_t>(
            hex_local_faces[static_cast<std::size_t>(cand.second)][static_cast<std::size_t>(k)])];
      }
      if (same_cycle(f, quads[q])) {
        result[q] = cand;
        break;
      }
    }
  }
  return result;
}

std::vector<Index> face_group_owners(const HexMesh& m) {
  std::vector<Index> owner;
  for (const FaceGroup& grp : m.surfaces) {
    if (!grp.hex.empty()) {
      owner.insert(owner.end(), grp.hex.begin(), grp.hex.end());
      continue;
    }
    for (const auto& [e, lf] : match_hex_faces(m.hexes, grp.quads)) {
      if (e < 0)
        throw InvalidMeshError(fmt::format("a quad of face group '{}' is not a face of any hex", grp.name));
      owner.push_back(e);
    }
  }
  return owner;
}

std::pair<Vec3, Vec3> node_box(const std::vector<Vec3>& nodes) {
  if (nodes.empty()) return {Vec3::Zero(), Vec3::Zero()};
  Vec3 lo = nodes[0], hi = nodes[0];
  for (const Vec3& q : nodes) {
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  return {lo, hi};
}

std::vector<Index> group_nodes(const FaceGroup& g) {
  std::vector<Index> v;
  v.reserve(g.quads.size() * 4);
  for (const Quad& q : g.quads) v.insert(v.end(), q.begin(), q.end());
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::vector<Index> group_nodes(const HexMesh& m, const FaceGroup& g) {
  std::vector<Index> v = group_nodes(g);
  if (m.nodes_per_hex == 8) return v;
  const std::size_t mid_end = m.nodes_per_hex == 27 ? 9 : 8;  // quad9's centre exists on hex27 only
  for (std::size_t q = 0; q < g.quads.size(); ++q)
    if (const auto f = group_quad9(m, g, q)) v.insert(v.end(), f->begin() + 4, f->begin() + mid_end);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::string xml_escape(std::string_view s) {
  std::string r;
  for (char ch : s) {
    switch (ch) {
      case '&':
        r += "&amp;";
        break;
      case '<':
        r += "&lt;";
        break;
      case '>':
        r += "&gt;";
        break;
      case '"':
        r += "&quot;";
        break;
      default:
        r += ch;
    }
  }
  return r;
}

std::string token_name(std::string_view name, std::string_view fallback) {
  std::string r;
  for (char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    r += (u <= 0x20 || u == 0x7f || c == '"' || c == ',') ? '_' : c;
  }
  return r.empty() ? std::string(fallback) : r;
}

std::vector<CellArray> cell_arrays(const HexMesh& m) {
  std::vector<CellArray> a;
  if (!m.layer.empty()) a.push_back({"layer", nullptr, &m.layer});
  if (!m.block.empty()) a.push_back({"block", nullptr, &m.block});
  for (const CellField& f : m.cell_fields) a.push_back({f.name, &f.values, nullptr});
  std::set<std::string> seen;
  for (const CellArray& c : a) {
    if (c.name.empty()) throw InvalidInputError("a cell field has an empty name");
    if (!seen.insert(c.name).second) {
      throw InvalidInputError(
          fmt::format("two cell arrays are named '{}' (layer and block are written as cell "
                      "arrays of those names)",
                      c.name));
    }
  }
  return a;
}

std::vector<HexBlock> hex_blocks(const HexMesh& m) {
  std::map<Index, std::vector<Index>> by_id;
  for (Index e = 0; e < m.n_hexes(); ++e) {
    by_id[m.block.empty() ? 0 : m.block[static_cast<std::size_t>(e)]].push_back(e);
  }
  const bool single = single_unnamed_block(m);
  std::vector<HexBlock> blocks;
  for (auto& [id, hexes] : by_id) {
    HexBlock b;
    b.id = id;
    if (single) {
      b.name = m.volume_name.empty() ? std::string("volume") : m.volume_name;
    } else if (static_cast<std::size_t>(id) < m.block_names.size()) {
      b.name = m.block_names[static_cast<std::size_t>(id)];
    } else {
      b.name = fmt::format("block_{}", id);
    }
    b.hexes = std::move(hexes);
    blocks.push_back(std::move(b));
  }
  return blocks;
}

bool single_unnamed_block(const HexMesh& m) {
  if (!m.block_names.empty()) return false;
  return std::all_of(m.block.begin(), m.block.end(), [&](Index b) { return b == m.block.front(); });
}

}  // namespace rigidsweep::io_detail
