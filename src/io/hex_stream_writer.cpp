// Streamed hex output: every byte of the file has a place known from the layout, so a layer's nodes,
// hexes, face quads and cell values are written straight to their offsets (pwrite) and nothing of
// the mesh is kept. The fixed parts (MSH's prelude, VTU's XML) come from the in-memory writers' own
// code (formats.hpp), so the file is byte for byte what write_hex_mesh() writes (tests/sweep/stream).
#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/hex_stream_writer.hpp>
#include <string>
#include <utility>
#include <vector>

#include "formats.hpp"
#include "second_order.hpp"

namespace rigidsweep {

namespace fs = std::filesystem;
using io_detail::gmsh_of_vtk;
using io_detail::msh41_binary_prelude;

namespace {

template <class T>
void put(std::string& b, T v) {
  const char* p = reinterpret_cast<const char*>(&v);
  b.append(p, sizeof(T));
}

constexpr std::uint64_t kChunk = std::uint64_t{1} << 16;  // entries per write of the fixed arrays

}  // namespace

std::string hex_stream_refusal(const fs::path& path, const MeshWriteOptions& o) {
  const MeshFormat f = format_from_path(path);
  if (f == MeshFormat::msh) {
    if (o.msh_version != 41 || !o.binary)
      return "streamed .msh output is binary MSH 4.1 (not ASCII, not MSH 2.2): its sizes are known before "
             "the first layer";
    return {};
  }
  if (f == MeshFormat::exo) {
    if (!io_detail::exodus_built())
      return fmt::format(
          "'{}': this build has no Exodus II support (install libexodusii-dev and rebuild, or "
          "stream .msh or .vtu)",
          path.string());
    return {};
  }
  if (f == MeshFormat::vtu) {
    if (o.vtu_encoding != VtuEncoding::appended || o.compress)
      return "streamed .vtu output is raw appended data, uncompressed (--vtu-encoding appended, no "
             "--compress): its offsets are known before the first layer";
    return {};
  }
  return fmt::format(
      "'{}': streamed output is .msh (binary MSH 4.1), .vtu (appended raw data) or .exo; this format is "
      "written from the whole mesh (drop --stream)",
      path.string());
}

struct HexStreamWriter::Impl {
  fs::path target;
  MeshWriteOptions opt;
  bool msh = true;
  std::unique_ptr<AtomicFile> file;
  std::unique_ptr<HexLayerSink> exo;  // .exo: libexodusii's partial writes instead of ours
  int fd = -1;
  HexStreamLayout lay;
  bool begun = false, ended = false;
  Index next_nodes = 0, next_hexes = 0;
  std::uint64_t n = 0, m = 0, L = 0, N = 0, nh = 0, nq = 0, nc = 0, size = 0;
  std::uint64_t npe = 8, npq = 4;                     // nodes per hex, per face quad
  std::vector<std::uint64_t> edge_start, face_start;  // second order: per layer, its first mid node
  std::uint64_t centre_start = 0;                     // hex27: the first centre
  std::vector<std::uint64_t> gstart, gdone;           // per group: first quad index among the quads, written
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  bool boxed = false;
  // MSH
  std::uint64_t prelude = 0, node_coords = 0, elem_hexes = 0;
  std::vector<std::uint64_t> elem_group;    // per group: its first record
  std::vector<std::uint64_t> data_records;  // per cell array: its first record
  // VTU
  std::vector<std::uint64_t> vtu_cell;  // per cell array (layer, fields..., face_group): first value
  std::uint64_t vtu_points = 0, vtu_conn = 0;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  void write_at(std::uint64_t off, std::string_view b) {
    std::size_t done = 0;
    while (done < b.size()) {
      const ssize_t w = ::pwrite(fd, b.data() + done, b.size() - done, static_cast<off_t>(off + done));
      if (w < 0) {
        if (errno == EINTR) continue;
        throw IoError(fmt::format("error while writing '{}': {}", target.string(), std::strerror(errno)));
      }
      done += static_cast<std::size_t>(w);
    }
  }

  /// `fill(b, i)` appends entry i's bytes; entries first..last, written from `off` in chunks.
  template <class Fill>
  void write_run(std::uint64_t off, std::uint64_t count, std::uint64_t entry_bytes, Fill fill) {
    std::string b;
    for (std::uint64_t i = 0; i < count;) {
      const std::uint64_t e = std::min(count, i + kChunk);
      b.clear();
      for (std::uint64_t j = i; j < e; ++j) fill(b, j);
      write_at(off + i * entry_bytes, b);
      i = e;
    }
  }

  std::vector<std::string> array_names() const {
    std::vector<std::string> a{"layer"};
    for (const std::string& f : lay.cell_fields) a.push_back(f);
    return a;
  }

  void begin_msh() {
    const std::vector<std::string> names = [&] {
      std::vector<std::string> v;
      for (const auto& g : lay.surfaces) v.push_back(g.name);
      return v;
    }();
    prelude = msh41_binary_prelude(names, lay.volume_name, Vec3::Zero(), Vec3::Zero()).size();
    std::uint64_t at = prelude;
    std::string b = "$Nodes\n";
    for (std::uint64_t v : {std::uint64_t{1}, N, std::uint64_t{1}, N}) put(b, v);
    put(b, std::int32_t{3});
    put(b, std::int32_t{1});
    put(b, std::int32_t{0});
    put(b, N);
    write_at(at, b);
    at += b.size();
    write_run(at, N, 8, [](std::string& s, std::uint64_t i) { put(s, i + 1); });
    node_coords = at + 8 * N;
    at = node_coords + 24 * N;
    b = "\n$EndNodes\n$Elements\n";
    const std::uint64_t total = nh + nq;
    for (std::uint64_t v : {1 + lay.surfaces.size(), total, std::uint64_t{total > 0 ? 1u : 0u}, total})
      put(b, v);
    put(b, std::int32_t{3});
    put(b, std::int32_t{1});
    put(b, std::int32_t{npe == 20 ? 17 : (npe == 27 ? 12 : 5)});  // hex8, hex20, hex27
    put(b, nh);
    write_at(at, b);
    at += b.size();
    elem_hexes = at;
    at += nh * 8 * (1 + npe);
    for (std::size_t g = 0; g < lay.surfaces.size(); ++g) {
      const std::uint64_t q = gcount(g);
      b.clear();
      put(b, std::int32_t{2});
      put(b, static_cast<std::int32_t>(g + 1));
      put(b, std::int32_t{npq == 8 ? 16 : (npq == 9 ? 10 : 3)});  // quad4, quad8, quad9
      put(b, q);
      write_at(at, b);
      at += b.size();
      elem_group.push_back(at);
      at += q * 8 * (1 + npq);
    }
    b = "\n$EndElements\n";
    write_at(at, b);
    at += b.size();
    for (const std::string& name : array_names()) {
      b = fmt::format("$ElementData\n1\n\"{}\"\n1\n0\n3\n0\n1\n{}\n", io_detail::msh_quoted_name(name), nc);
      write_at(at, b);
      at += b.size();
      data_records.push_back(at);
      at += nc * 12;
      b = "\n$EndElementData\n";
      write_at(at, b);
      at += b.size();
    }
    size = at;
  }

  void begin_vtu() {
    std::vector<std::string> groups;
    for (const auto& g : lay.surfaces) {
      if (g.name.find('\0') != std::string::npos)
        throw InvalidMeshError(fmt::format("face group name '{}' holds a NUL character", g.name));
      groups.push_back(g.name);
    }
    std::vector<std::pair<std::string, std::string>> arrays{{"layer", "Int32"}};
    for (const std::string& f : lay.cell_fields) arrays.emplace_back(f, "Float64");
    const std::uint64_t conn = nh * npe + nq * npq;
    const std::string head = io_detail::vtu_appended_head(N, nc, groups, arrays, conn);
    write_at(0, head);
    std::uint64_t at = head.size();
    const auto array = [&](std::uint64_t bytes) {
      std::string b;
      put(b, bytes);
      write_at(at, b);
      const std::uint64_t first = at + 8;
      at = first + bytes;
      return first;
    };
    for (const auto& [name, type] : arrays) vtu_cell.push_back(array(nc * (type == "Int32" ? 4 : 8)));
    if (!groups.empty()) {
      const std::uint64_t fg = array(nc * 4);
      write_run(fg, nc, 4, [&](std::string& s, std::uint64_t c) { put(s, group_of_cell(c)); });
    }
    vtu_points = array(N * 24);
    vtu_conn = array(conn * 8);
    const std::uint64_t offsets = array(nc * 8);
    write_run(offsets, nc, 8, [&](std::string& s, std::uint64_t c) {
      put(s, static_cast<std::int64_t>(c < nh ? (c + 1) * npe : nh * npe + (c - nh + 1) * npq));
    });
    // VTK_HEXAHEDRON 12, VTK_QUADRATIC_HEXAHEDRON 25, VTK_TRIQUADRATIC_HEXAHEDRON 29; VTK_QUAD 9,
    // VTK_QUADRATIC_QUAD 23, VTK_BIQUADRATIC_QUAD 28 (write_vtu_hex's).
    const std::uint8_t hex_type = npe == 20 ? 25 : (npe == 27 ? 29 : 12);
    const std::uint8_t quad_type = npq == 8 ? 23 : (npq == 9 ? 28 : 9);
    const std::uint64_t types = array(nc);
    write_run(types, nc, 1, [&](std::string& s, std::uint64_t c) { put(s, c < nh ? hex_type : quad_type); });
    const std::string tail = io_detail::vtu_appended_tail();
    write_at(at, tail);
    size = at + tail.size();
  }

  /// Nodes first.. (x): finite, and into the bounding box ($Entities).
  void check_and_box(std::uint64_t first, std::span<const Vec3> x) {
    for (std::size_t j = 0; j < x.size(); ++j) {
      if (!x[j].allFinite())
        throw InvalidMeshError(fmt::format("node {} has a non-finite coordinate ({}, {}, {})", first + j,
                                           x[j].x(), x[j].y(), x[j].z()),
                               -1, static_cast<std::int64_t>(first + j));
      if (!boxed) {
        lo = hi = x[j];
        boxed = true;
      }
      lo = lo.cwiseMin(x[j]);
      hi = hi.cwiseMax(x[j]);
    }
  }

  void write_coords(std::uint64_t first, std::span<const Vec3> x) {
    const std::uint64_t off = msh ? node_coords : vtu_points;
    write_run(off + first * 24, x.size(), 24, [&](std::string& b, std::uint64_t j) {
      for (int k = 0; k < 3; ++k) put(b, double{x[j][k]});
    });
  }

  std::uint64_t gcount(std::size_t g) const {
    std::uint64_t q = 0;
    for (Index c : lay.surfaces[g].quads_per_layer) q += static_cast<std::uint64_t>(c);
    return q;
  }

  std::int32_t group_of_cell(std::uint64_t c) const {
    if (c < nh) return -1;
    const std::uint64_t q = c - nh;
    for (std::size_t g = gstart.size(); g-- > 0;)
      if (q >= gstart[g]) return static_cast<std::int32_t>(g);
    return -1;
  }
};

HexStreamWriter::HexStreamWriter(fs::path path, const MeshWriteOptions& options)
    : impl_(std::make_unique<Impl>()) {
  io_detail::check_options(options);
  const std::string why = hex_stream_refusal(path, options);
  if (!why.empty()) throw InvalidInputError(why);
  impl_->msh = format_from_path(path) == MeshFormat::msh;
  impl_->target = std::move(path);
  impl_->opt = options;
  impl_->file = std::make_unique<AtomicFile>(impl_->target, true);
  if (format_from_path(impl_->target) == MeshFormat::exo) {
    impl_->exo = io_detail::open_exo_stream(impl_->file->temporary_path(), impl_->target);
    return;
  }
  impl_->fd = ::open(impl_->file->temporary_path().c_str(), O_WRONLY);
  if (impl_->fd < 0)
    throw IoError(fmt::format("cannot write '{}': {}", impl_->target.string(), std::strerror(errno)));
}

HexStreamWriter::~HexStreamWriter() = default;

std::uint64_t HexStreamWriter::size() const noexcept {
  return impl_->size;
}

void HexStreamWriter::begin(const HexStreamLayout& layout) {
  Impl& s = *impl_;
  if (s.begun) throw InvalidInputError("streamed mesh: begin() called twice");
  if (layout.nodes_per_layer <= 0 || layout.hex_layers <= 0 || layout.hexes_per_layer <= 0)
    throw InvalidInputError(fmt::format("streamed mesh: {} nodes per layer, {} layers, {} hexes per layer",
                                        layout.nodes_per_layer, layout.hex_layers, layout.hexes_per_layer));
  for (const auto& g : layout.surfaces)
    if (g.quads_per_layer.size() != static_cast<std::size_t>(layout.hex_layers))
      throw InvalidInputError(
          fmt::format("streamed mesh: face group '{}' gives {} layer counts for {} layers", g.name,
                      g.quads_per_layer.size(), layout.hex_layers));
  if (layout.nodes_per_hex != 8 && layout.nodes_per_hex != 20 && layout.nodes_per_hex != 27)
    throw InvalidInputError(
        fmt::format("streamed mesh: {} nodes per hex (expected 8, 20 or 27)", layout.nodes_per_hex));
  const std::size_t want_edges = layout.nodes_per_hex > 8 ? static_cast<std::size_t>(layout.hex_layers) : 0;
  const std::size_t want_faces = layout.nodes_per_hex == 27 ? static_cast<std::size_t>(layout.hex_layers) : 0;
  if (layout.mid_edge_nodes.size() != want_edges || layout.mid_face_nodes.size() != want_faces)
    throw InvalidInputError(fmt::format(
        "streamed mesh: {} mid-edge and {} mid-face node counts for {} layers of {}-node hexes",
        layout.mid_edge_nodes.size(), layout.mid_face_nodes.size(), layout.hex_layers, layout.nodes_per_hex));
  for (const auto& ns : layout.node_sets)
    for (const std::vector<Index>* v : {&ns.mid_edge_nodes, &ns.mid_face_nodes})
      if (!v->empty() && v->size() != want_edges)
        throw InvalidInputError(
            fmt::format("streamed mesh: node set '{}' has {} mid-node counts for {} layers", ns.name,
                        v->size(), want_edges));
  std::vector<std::string> seen{"layer"};
  for (const std::string& f : layout.cell_fields) {
    if (f.empty()) throw InvalidInputError("a cell field has an empty name");
    if (std::find(seen.begin(), seen.end(), f) != seen.end() || (f == "face_group" && !s.msh))
      throw InvalidInputError(fmt::format("two cell arrays are named '{}'", f));
    seen.push_back(f);
  }
  s.lay = layout;
  s.n = static_cast<std::uint64_t>(layout.nodes_per_layer);
  s.m = static_cast<std::uint64_t>(layout.hexes_per_layer);
  s.L = static_cast<std::uint64_t>(layout.hex_layers);
  s.N = static_cast<std::uint64_t>(layout.n_nodes());
  s.npe = static_cast<std::uint64_t>(layout.nodes_per_hex);
  s.npq = static_cast<std::uint64_t>(layout.nodes_per_quad());
  {
    std::uint64_t e = static_cast<std::uint64_t>(layout.n_corner_nodes());
    for (Index c : layout.mid_edge_nodes) {
      s.edge_start.push_back(e);
      e += static_cast<std::uint64_t>(c);
    }
    for (Index c : layout.mid_face_nodes) {
      s.face_start.push_back(e);
      e += static_cast<std::uint64_t>(c);
    }
    s.centre_start = e;
  }
  s.nh = static_cast<std::uint64_t>(layout.n_hexes());
  s.nq = static_cast<std::uint64_t>(layout.n_quads());
  s.nc = s.nh + s.nq;
  if (s.msh && s.nc > static_cast<std::uint64_t>(std::numeric_limits<std::int32_t>::max()))
    throw InvalidInputError(
        fmt::format("tag {} does not fit the 32-bit integers of binary MSH element data", s.nc));
  std::uint64_t q = 0;
  for (std::size_t g = 0; g < layout.surfaces.size(); ++g) {
    s.gstart.push_back(q);
    q += s.gcount(g);
  }
  s.gdone.assign(layout.surfaces.size(), 0);
  if (s.exo)
    s.exo->begin(layout);
  else if (s.msh)
    s.begin_msh();
  else
    s.begin_vtu();
  s.begun = true;
}

void HexStreamWriter::nodes(Index node_layer, std::span<const Vec3> x) {
  Impl& s = *impl_;
  if (!s.begun || s.ended || node_layer != s.next_nodes || node_layer > s.lay.hex_layers || x.size() != s.n)
    throw InvalidInputError(
        fmt::format("streamed mesh: node layer {} ({} nodes) out of order or size", node_layer, x.size()));
  const std::uint64_t first = static_cast<std::uint64_t>(node_layer) * s.n;
  s.check_and_box(first, x);
  if (s.exo) {
    s.exo->nodes(node_layer, x);
    ++s.next_nodes;
    return;
  }
  s.write_coords(first, x);
  ++s.next_nodes;
}

void HexStreamWriter::hexes(const HexLayerBlock& blk) {
  Impl& s = *impl_;
  const std::size_t ng = s.lay.surfaces.size(), nf = s.lay.cell_fields.size();
  if (!s.begun || s.ended || blk.layer != s.next_hexes || blk.layer >= s.lay.hex_layers ||
      s.next_nodes != blk.layer + 2 || blk.hexes.size() != s.m || blk.quads.size() != ng ||
      blk.owner.size() != ng || blk.fields.size() != nf)
    throw InvalidInputError(
        fmt::format("streamed mesh: hex layer {} out of order or of the wrong shape", blk.layer));
  const std::uint64_t k = static_cast<std::uint64_t>(blk.layer), first = k * s.m;
  for (std::size_t f = 0; f < nf; ++f)
    if (blk.fields[f].size() != s.m)
      throw InvalidInputError(fmt::format("streamed mesh: cell field '{}' has {} values for {} hexes",
                                          s.lay.cell_fields[f], blk.fields[f].size(), s.m));
  for (std::size_t g = 0; g < ng; ++g) {
    const auto want = static_cast<std::size_t>(s.lay.surfaces[g].quads_per_layer[k]);
    if (blk.quads[g].size() != want || blk.owner[g].size() != want)
      throw InvalidInputError(fmt::format("streamed mesh: face group '{}' has {} quads in layer {}, not {}",
                                          s.lay.surfaces[g].name, blk.quads[g].size(), k, want));
    for (Index o : blk.owner[g])
      if (o < static_cast<Index>(first) || o >= static_cast<Index>(first + s.m))
        throw InvalidInputError(fmt::format(
            "streamed mesh: a quad of face group '{}' in layer {} bounds hex {}, not one of this layer",
            s.lay.surfaces[g].name, k, o));
  }
  for (const Hex& h : blk.hexes)
    for (Index v : h)
      if (v < 0 || static_cast<std::uint64_t>(v) >= s.N)
        throw InvalidMeshError(
            fmt::format("hex of layer {} refers to node {}, but the mesh has {} nodes", k, v, s.N));
  const bool order2 = s.npe > 8;
  if (order2) {
    // The second-order parts: each hex's nodes (corners as `hexes`), the quads', the new nodes.
    const auto want_e = static_cast<std::size_t>(s.lay.mid_edge_nodes[k]);
    const std::size_t want_f = s.npe == 27 ? static_cast<std::size_t>(s.lay.mid_face_nodes[k]) : 0;
    const std::size_t want_c = s.npe == 27 ? s.m : 0;
    if (blk.hexes2.size() != s.m || blk.quads2.size() != ng || blk.mid_edge_x.size() != want_e ||
        blk.mid_face_x.size() != want_f || blk.centre_x.size() != want_c ||
        blk.set_mid_nodes.size() != s.lay.node_sets.size())
      throw InvalidInputError(fmt::format(
          "streamed mesh: hex layer {} lacks its second-order nodes or has the wrong number of them", k));
    for (std::size_t c = 0; c < s.m; ++c)
      for (std::size_t i = 0; i < s.npe; ++i) {
        const Index v = blk.hexes2[c][i];
        if (v < 0 || static_cast<std::uint64_t>(v) >= s.N || (i < 8 && v != blk.hexes[c][i]))
          throw InvalidMeshError(fmt::format("second-order hex {} has node {} at local node {} (the mesh has "
                                             "{} nodes)",
                                             first + c, v, i, s.N),
                                 static_cast<std::int64_t>(first + c), v);
      }
    for (std::size_t g = 0; g < ng; ++g) {
      if (blk.quads2[g].size() != blk.quads[g].size())
        throw InvalidInputError(fmt::format("streamed mesh: face group '{}' has {} second-order quads for {}",
                                            s.lay.surfaces[g].name, blk.quads2[g].size(),
                                            blk.quads[g].size()));
      for (const auto& q : blk.quads2[g])
        for (std::size_t i = 0; i < s.npq; ++i)
          if (q[i] < 0 || static_cast<std::uint64_t>(q[i]) >= s.N)
            throw InvalidMeshError(
                fmt::format("a quad of face group '{}' refers to node {}, but the mesh has {} nodes",
                            s.lay.surfaces[g].name, q[i], s.N));
    }
    for (std::size_t i = 0; i < s.lay.node_sets.size(); ++i) {
      const auto& ns = s.lay.node_sets[i];
      const std::size_t want =
          (ns.mid_edge_nodes.empty() ? 0 : static_cast<std::size_t>(ns.mid_edge_nodes[k])) +
          (ns.mid_face_nodes.empty() ? 0 : static_cast<std::size_t>(ns.mid_face_nodes[k]));
      if (blk.set_mid_nodes[i].size() != want)
        throw InvalidInputError(
            fmt::format("streamed mesh: node set '{}' gets {} mid nodes in layer {}, not {}", ns.name,
                        blk.set_mid_nodes[i].size(), k, want));
    }
    s.check_and_box(s.edge_start[k], blk.mid_edge_x);
    if (s.npe == 27) {
      s.check_and_box(s.face_start[k], blk.mid_face_x);
      s.check_and_box(s.centre_start + first, blk.centre_x);
    }
    if (!s.exo) {
      s.write_coords(s.edge_start[k], blk.mid_edge_x);
      if (s.npe == 27) {
        s.write_coords(s.face_start[k], blk.mid_face_x);
        s.write_coords(s.centre_start + first, blk.centre_x);
      }
    }
  }
  // The value of cell array a (0: layer, then the fields) at hex c of this layer.
  const auto value = [&](std::size_t a, std::size_t c) {
    return a == 0 ? static_cast<double>(k) : blk.fields[a - 1][c];
  };
  const std::size_t na = 1 + nf;
  if (s.exo) {
    s.exo->hexes(blk);
  } else if (s.msh) {
    const std::uint64_t hex_bytes = 8 * (1 + s.npe), quad_bytes = 8 * (1 + s.npq);
    s.write_run(s.elem_hexes + first * hex_bytes, s.m, hex_bytes, [&](std::string& b, std::uint64_t c) {
      put(b, first + c + 1);
      if (!order2)
        for (Index v : blk.hexes[c]) put(b, static_cast<std::uint64_t>(v) + 1);
      else
        for (std::size_t i = 0; i < s.npe; ++i)
          put(b, static_cast<std::uint64_t>(blk.hexes2[c][i]) + 1);  // Gmsh's order
    });
    for (std::size_t a = 0; a < na; ++a)
      s.write_run(s.data_records[a] + first * 12, s.m, 12, [&](std::string& b, std::uint64_t c) {
        put(b, static_cast<std::int32_t>(first + c + 1));
        put(b, value(a, c));
      });
    for (std::size_t g = 0; g < ng; ++g) {
      const std::uint64_t q0 = s.gstart[g] + s.gdone[g];
      s.write_run(s.elem_group[g] + s.gdone[g] * quad_bytes, blk.quads[g].size(), quad_bytes,
                  [&](std::string& b, std::uint64_t i) {
                    put(b, s.nh + q0 + i + 1);
                    if (!order2)
                      for (Index v : blk.quads[g][i]) put(b, static_cast<std::uint64_t>(v) + 1);
                    else
                      for (std::size_t j = 0; j < s.npq; ++j)
                        put(b, static_cast<std::uint64_t>(blk.quads2[g][i][j]) + 1);
                  });
      for (std::size_t a = 0; a < na; ++a)
        s.write_run(
            s.data_records[a] + (s.nh + q0) * 12, blk.quads[g].size(), 12,
            [&](std::string& b, std::uint64_t i) {
              put(b, static_cast<std::int32_t>(s.nh + q0 + i + 1));
              put(b, value(a, static_cast<std::size_t>(static_cast<std::uint64_t>(blk.owner[g][i]) - first)));
            });
      s.gdone[g] += blk.quads[g].size();
    }
  } else {
    const auto put_value = [&](std::string& b, std::size_t a, std::size_t c) {
      if (a == 0)
        put(b, static_cast<std::int32_t>(k));
      else
        put(b, blk.fields[a - 1][c]);
    };
    const auto bytes = [&](std::size_t a) -> std::uint64_t { return a == 0 ? 4 : 8; };
    s.write_run(s.vtu_conn + first * 8 * s.npe, s.m, 8 * s.npe, [&](std::string& b, std::uint64_t c) {
      if (!order2)
        for (Index v : blk.hexes[c]) put(b, static_cast<std::int64_t>(v));
      else
        for (std::size_t i = 0; i < s.npe; ++i)  // VTK's order
          put(b, static_cast<std::int64_t>(blk.hexes2[c][static_cast<std::size_t>(gmsh_of_vtk[i])]));
    });
    for (std::size_t a = 0; a < na; ++a)
      s.write_run(s.vtu_cell[a] + first * bytes(a), s.m, bytes(a),
                  [&](std::string& b, std::uint64_t c) { put_value(b, a, c); });
    for (std::size_t g = 0; g < ng; ++g) {
      const std::uint64_t q0 = s.gstart[g] + s.gdone[g];
      s.write_run(s.vtu_conn + s.nh * 8 * s.npe + q0 * 8 * s.npq, blk.quads[g].size(), 8 * s.npq,
                  [&](std::string& b, std::uint64_t i) {
                    if (!order2)
                      for (Index v : blk.quads[g][i]) put(b, static_cast<std::int64_t>(v));
                    else  // quad8/quad9: Gmsh's order is VTK's
                      for (std::size_t j = 0; j < s.npq; ++j)
                        put(b, static_cast<std::int64_t>(blk.quads2[g][i][j]));
                  });
      for (std::size_t a = 0; a < na; ++a)
        s.write_run(
            s.vtu_cell[a] + (s.nh + q0) * bytes(a), blk.quads[g].size(), bytes(a),
            [&](std::string& b, std::uint64_t i) {
              put_value(b, a, static_cast<std::size_t>(static_cast<std::uint64_t>(blk.owner[g][i]) - first));
            });
      s.gdone[g] += blk.quads[g].size();
    }
  }
  ++s.next_hexes;
}

void HexStreamWriter::end() {
  Impl& s = *impl_;
  if (!s.begun || s.ended || s.next_hexes != s.lay.hex_layers)
    throw InvalidInputError(
        fmt::format("streamed mesh: end() after {} of {} hex layers", s.next_hexes, s.lay.hex_layers));
  if (s.exo) {
    s.exo->end();
    s.file->commit();
    s.size = std::filesystem::file_size(s.target);
    s.ended = true;
    return;
  }
  if (s.msh) {
    std::vector<std::string> names;
    for (const auto& g : s.lay.surfaces) names.push_back(g.name);
    const std::string p = msh41_binary_prelude(names, s.lay.volume_name, s.lo, s.hi);
    if (p.size() != s.prelude) throw IoError("streamed MSH: the header changed length");  // cannot happen
    s.write_at(0, p);
  }
  if (::ftruncate(s.fd, static_cast<off_t>(s.size)) != 0 || ::close(s.fd) != 0) {
    s.fd = -1;
    throw IoError(fmt::format("error while writing '{}': {}", s.target.string(), std::strerror(errno)));
  }
  s.fd = -1;
  s.file->commit();
  s.ended = true;
}

}  // namespace rigidsweep
