// Partitioned output: splitting a mesh into parts, the part files' names, the two-phase write and
// the .pvtu master (docs/FORMATS.md "Partitioned output").
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <set>
#include <string>
#include <system_error>

#include "cursor.hpp"
#include "formats.hpp"

namespace rigidsweep {

namespace fs = std::filesystem;
using io_detail::CellArray;

namespace io_detail {

int part_block_count(const HexMesh& m, const MeshPart& part) {
  if (part.n_global_blocks > 0) return part.n_global_blocks;
  auto nb = static_cast<Index>(m.block_names.size());
  for (Index b : m.block) nb = std::max(nb, b + 1);
  return std::max(1, static_cast<int>(nb));
}

std::string part_block_name(const HexMesh& m, int n_blocks, int id) {
  if (static_cast<std::size_t>(id) < m.block_names.size()) return m.block_names[static_cast<std::size_t>(id)];
  if (n_blocks == 1 && m.block_names.empty()) return m.volume_name.empty() ? "volume" : m.volume_name;
  return fmt::format("block_{}", id);
}

}  // namespace io_detail

namespace {

enum class PartFormat { pvtu, msh, exo };

PartFormat part_format(const fs::path& out) {
  const std::string ext = io_detail::lower(out.extension().string());
  if (ext == ".pvtu") return PartFormat::pvtu;
  if (ext == ".msh") return PartFormat::msh;
  if (ext == ".exo" || ext == ".e" || ext == ".ex2") return PartFormat::exo;
  throw InvalidInputError(fmt::format(
      "'{}': partitioned output is written as .pvtu (VTU pieces), .msh (one MSH 4.1 file per part) or .exo "
      "(Exodus Nemesis), not '{}'",
      out.string(), out.extension().string()));
}

/// Hexes of a face group's quads (FaceGroup::hex, or matched) and their local faces.
std::vector<std::pair<Index, int>> group_sides(const HexMesh& m, const FaceGroup& g) {
  if (g.hex.size() == g.quads.size() && g.local_face.size() == g.quads.size()) {
    std::vector<std::pair<Index, int>> s;
    for (std::size_t i = 0; i < g.quads.size(); ++i) s.emplace_back(g.hex[i], g.local_face[i]);
    return s;
  }
  auto s = io_detail::match_hex_faces(m.hexes, g.quads);
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (i < g.hex.size()) s[i].first = g.hex[i];
    if (s[i].first < 0)
      throw InvalidMeshError(fmt::format("quad {} of face group '{}' is not a face of any hex", i, g.name));
  }
  return s;
}

}  // namespace

// ---- split_mesh ---------------------------------------------------------------------------------

MeshPart::Totals whole_mesh_totals(const HexMesh& mesh, int n_blocks) {
  MeshPart::Totals t;
  t.block_hexes.assign(static_cast<std::size_t>(std::max(n_blocks, 1)), 0);
  for (std::size_t e = 0; e < mesh.hexes.size(); ++e) {
    const Index b = mesh.block.empty() ? 0 : mesh.block[e];
    if (b < 0 || static_cast<std::size_t>(b) >= t.block_hexes.size())
      throw InvalidInputError(
          fmt::format("hex {} has block {}, outside 0..{}", e, b, t.block_hexes.size() - 1));
    ++t.block_hexes[static_cast<std::size_t>(b)];
  }
  for (const FaceGroup& g : mesh.surfaces) {
    t.surface_faces.push_back(static_cast<std::int64_t>(g.quads.size()));
    t.surface_nodes.push_back(static_cast<std::int64_t>(io_detail::group_nodes(mesh, g).size()));
  }
  for (const NodeGroup& s : mesh.node_sets) {
    std::vector<Index> v;
    for (Index i : s.nodes)
      if (i >= 0 && i < mesh.n_nodes()) v.push_back(i);
    std::sort(v.begin(), v.end());
    t.node_set_nodes.push_back(static_cast<std::int64_t>(std::unique(v.begin(), v.end()) - v.begin()));
  }
  return t;
}

std::vector<MeshPart> split_mesh(const HexMesh& mesh, std::span<const int> part_of_hex, int n_parts) {
  if (n_parts < 1) throw InvalidInputError(fmt::format("split_mesh: {} parts (at least 1)", n_parts));
  if (part_of_hex.size() != mesh.hexes.size())
    throw InvalidInputError(
        fmt::format("split_mesh: {} part ids for {} hexes", part_of_hex.size(), mesh.hexes.size()));
  for (std::size_t e = 0; e < part_of_hex.size(); ++e)
    if (part_of_hex[e] < 0 || part_of_hex[e] >= n_parts)
      throw InvalidInputError(
          fmt::format("split_mesh: hex {} has part {}, outside 0..{}", e, part_of_hex[e], n_parts - 1));
  io_detail::check_hex_mesh(mesh);
  const bool order2 = mesh.nodes_per_hex != 8 && mesh.hexes2.size() == mesh.hexes.size();
  const auto n_nodes = mesh.nodes.size();
  // The parts using each node, as sorted (node, part) pairs.
  std::vector<std::pair<Index, int>> uses;
  uses.reserve(mesh.hexes.size() * 8);
  for (std::size_t e = 0; e < mesh.hexes.size(); ++e) {
    if (order2) {
      for (int k = 0; k < mesh.nodes_per_hex; ++k)
        uses.emplace_back(mesh.hexes2[e][static_cast<std::size_t>(k)], part_of_hex[e]);
    } else {
      for (Index v : mesh.hexes[e]) uses.emplace_back(v, part_of_hex[e]);
    }
  }
  std::sort(uses.begin(), uses.end());
  uses.erase(std::unique(uses.begin(), uses.end()), uses.end());
  std::vector<std::size_t> first_use(n_nodes + 1, uses.size());
  for (std::size_t i = uses.size(); i-- > 0;) first_use[static_cast<std::size_t>(uses[i].first)] = i;

  int n_blocks = static_cast<int>(mesh.block_names.size());
  for (Index b : mesh.block) n_blocks = std::max(n_blocks, static_cast<int>(b) + 1);
  n_blocks = std::max(n_blocks, 1);
  std::vector<std::vector<std::pair<Index, int>>> sides;
  for (const FaceGroup& g : mesh.surfaces) sides.push_back(group_sides(mesh, g));

  const MeshPart::Totals totals = whole_mesh_totals(mesh, n_blocks);
  std::vector<MeshPart> parts(static_cast<std::size_t>(n_parts));
  std::vector<Index> local(n_nodes, -1);
  std::vector<Index> local_hex(mesh.hexes.size(), -1);
  for (int p = 0; p < n_parts; ++p) {
    MeshPart& part = parts[static_cast<std::size_t>(p)];
    part.part = p;
    part.n_parts = n_parts;
    part.n_global_nodes = static_cast<std::int64_t>(n_nodes);
    part.n_global_hexes = static_cast<std::int64_t>(mesh.hexes.size());
    part.n_global_blocks = n_blocks;
    part.totals = totals;
    HexMesh& m = part.mesh;
    m.nodes_per_hex = mesh.nodes_per_hex;
    m.block_names = mesh.block_names;
    m.volume_name = mesh.volume_name;
    // Local nodes: those this part uses, in increasing global order; shared ones listed with the
    // other parts that use them.
    for (std::size_t v = 0; v < n_nodes; ++v) {
      bool mine = false;
      for (std::size_t i = first_use[v]; i < uses.size() && uses[i].first == static_cast<Index>(v); ++i)
        mine = mine || uses[i].second == p;
      if (!mine) continue;
      local[v] = m.n_nodes();
      for (std::size_t i = first_use[v]; i < uses.size() && uses[i].first == static_cast<Index>(v); ++i)
        if (uses[i].second != p) part.shared_nodes.emplace_back(local[v], uses[i].second);
      m.nodes.push_back(mesh.nodes[v]);
      part.global_node.push_back(static_cast<std::int64_t>(v));
    }
    auto map_node = [&](Index v) { return local[static_cast<std::size_t>(v)]; };
    for (std::size_t e = 0; e < mesh.hexes.size(); ++e) {
      if (part_of_hex[e] != p) continue;
      local_hex[e] = m.n_hexes();
      Hex h{};
      for (std::size_t k = 0; k < 8; ++k) h[k] = map_node(mesh.hexes[e][k]);
      m.hexes.push_back(h);
      if (order2) {
        Hex27 h2{};
        for (std::size_t k = 0; k < 27; ++k)
          h2[k] = k < static_cast<std::size_t>(mesh.nodes_per_hex) ? map_node(mesh.hexes2[e][k]) : 0;
        m.hexes2.push_back(h2);
      }
      if (!mesh.layer.empty()) m.layer.push_back(mesh.layer[e]);
      if (!mesh.block.empty()) m.block.push_back(mesh.block[e]);
      part.global_hex.push_back(static_cast<std::int64_t>(e));
    }
    for (const CellField& f : mesh.cell_fields) {
      CellField lf{f.name, {}};
      for (std::int64_t e : part.global_hex) lf.values.push_back(f.values[static_cast<std::size_t>(e)]);
      m.cell_fields.push_back(std::move(lf));
    }
    for (std::size_t g = 0; g < mesh.surfaces.size(); ++g) {
      const FaceGroup& src = mesh.surfaces[g];
      FaceGroup dst{src.name, {}, {}, {}};
      for (std::size_t i = 0; i < src.quads.size(); ++i) {
        const auto [h, f] = sides[g][i];
        if (part_of_hex[static_cast<std::size_t>(h)] != p) continue;
        Quad q{};
        for (std::size_t k = 0; k < 4; ++k) q[k] = map_node(src.quads[i][k]);
        dst.quads.push_back(q);
        dst.hex.push_back(local_hex[static_cast<std::size_t>(h)]);
        dst.local_face.push_back(f);
      }
      m.surfaces.push_back(std::move(dst));
    }
    for (const NodeGroup& s : mesh.node_sets) {
      NodeGroup dst{s.name, {}};
      for (Index v : s.nodes)
        if (v >= 0 && static_cast<std::size_t>(v) < n_nodes && map_node(v) >= 0)
          dst.nodes.push_back(map_node(v));
      m.node_sets.push_back(std::move(dst));
    }
    for (std::int64_t v : part.global_node) local[static_cast<std::size_t>(v)] = -1;
  }
  return parts;
}

// ---- names ---------------------------------------------------------------------------------------

std::vector<fs::path> part_paths(const fs::path& out, int part, int n_parts) {
  const PartFormat f = part_format(out);
  if (n_parts < 1 || part < -1 || part >= n_parts)
    throw InvalidInputError(fmt::format("'{}': part {} of {} parts", out.string(), part, n_parts));
  const fs::path dir = out.parent_path();
  const std::string stem = out.stem().string();
  switch (f) {
    case PartFormat::pvtu:
      if (part < 0) return {out};
      return {dir / fmt::format("{}_{}.vtu", stem, part)};
    case PartFormat::msh:
      // Gmsh's names with Mesh.PartitionSplitMeshFiles: out_1.msh ... out_N.msh.
      if (part < 0) return {};
      return {dir / fmt::format("{}_{}.msh", stem, part + 1)};
    case PartFormat::exo: {
      // Nemesis (SEACAS) names: out.exo.N.r, r zero-padded to the digits of N.
      if (part < 0) return {};
      const int width = static_cast<int>(std::to_string(n_parts).size());
      return {fs::path(out.string() + fmt::format(".{}.{:0{}}", n_parts, part, width))};
    }
  }
  return {};
}

// ---- StagedFiles -------------------------------------------------------------------------------

StagedFiles::~StagedFiles() {
  discard();
}

StagedFiles::StagedFiles(StagedFiles&& other) noexcept : files_(std::move(other.files_)) {
  other.files_.clear();
}

StagedFiles& StagedFiles::operator=(StagedFiles&& other) noexcept {
  if (this != &other) {
    discard();
    files_ = std::move(other.files_);
    other.files_.clear();
  }
  return *this;
}

void StagedFiles::discard() noexcept {
  for (const Entry& e : files_) {
    std::error_code ec;
    fs::remove(e.staged, ec);
  }
  files_.clear();
}

fs::path StagedFiles::stage(const fs::path& target) {
  const std::string name = target.filename().string();
  if (name.empty() || name == "." || name == "..")
    throw IoError(fmt::format("cannot write '{}': not a file name", target.string()));
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw IoError(
        fmt::format("cannot write '{}': the folder '{}' does not exist", target.string(), dir.string()));
  if (fs::is_directory(target, ec))
    throw IoError(fmt::format("cannot write '{}': a folder of that name exists", target.string()));
  std::string pattern = (dir / ("." + name + ".staged.XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = ::mkstemp(buf.data());
  if (fd < 0) throw IoError(fmt::format("cannot write '{}': {}", target.string(), std::strerror(errno)));
  ::close(fd);
  files_.push_back({target, fs::path(buf.data())});
  return files_.back().staged;
}

void StagedFiles::commit() {
  for (std::size_t i = 0; i < files_.size(); ++i) {
    const Entry& e = files_[i];
    if (::rename(e.staged.c_str(), e.target.c_str()) != 0) {
      const std::string why = std::strerror(errno);
      files_.erase(files_.begin(), files_.begin() + static_cast<std::ptrdiff_t>(i));
      discard();
      throw IoError(fmt::format("cannot rename '{}' to '{}': {}", e.staged.string(), e.target.string(), why));
    }
  }
  files_.clear();
}

void StagedFiles::append(StagedFiles&& other) {
  files_.insert(files_.end(), other.files_.begin(), other.files_.end());
  other.files_.clear();
}

std::vector<fs::path> StagedFiles::targets() const {
  std::vector<fs::path> r;
  for (const Entry& e : files_) r.push_back(e.target);
  return r;
}

std::vector<fs::path> StagedFiles::temporaries() const {
  std::vector<fs::path> r;
  for (const Entry& e : files_) r.push_back(e.staged);
  return r;
}

// ---- staging -------------------------------------------------------------------------------------

namespace {

void check_part(const fs::path& out, const MeshPart& part) {
  if (part.n_parts < 1 || part.part < 0 || part.part >= part.n_parts)
    throw InvalidInputError(fmt::format("'{}': part {} of {} parts", out.string(), part.part, part.n_parts));
  if (part.global_node.size() != part.mesh.nodes.size() || part.global_hex.size() != part.mesh.hexes.size())
    throw InvalidInputError(
        fmt::format("'{}': part {} has {} global node ids for {} nodes and {} global hex ids "
                    "for {} hexes",
                    out.string(), part.part, part.global_node.size(), part.mesh.nodes.size(),
                    part.global_hex.size(), part.mesh.hexes.size()));
  for (std::int64_t g : part.global_node)
    if (g < 0 || (part.n_global_nodes > 0 && g >= part.n_global_nodes))
      throw InvalidInputError(fmt::format("'{}': part {} has the global node id {}, outside 0..{}",
                                          out.string(), part.part, g, part.n_global_nodes - 1));
  for (std::int64_t g : part.global_hex)
    if (g < 0 || (part.n_global_hexes > 0 && g >= part.n_global_hexes))
      throw InvalidInputError(fmt::format("'{}': part {} has the global hex id {}, outside 0..{}",
                                          out.string(), part.part, g, part.n_global_hexes - 1));
}

}  // namespace

StagedFiles stage_part(const fs::path& out, const MeshPart& part, const MeshWriteOptions& options) {
  const PartFormat f = part_format(out);
  io_detail::check_options(options);
  check_part(out, part);
  if (f == PartFormat::exo && !io_detail::exodus_built())
    throw InvalidInputError(fmt::format(
        "cannot write '{}': this build of rigidsweep has no Exodus II support, so no Exodus Nemesis parts "
        "(install libexodusii-dev and rebuild, or write .pvtu or .msh)",
        out.string()));
  StagedFiles staged;
  const fs::path target = part_paths(out, part.part, part.n_parts).front();
  const fs::path tmp = staged.stage(target);
  // The writers name the file they write, the temporary: messages name the target instead.
  const auto named = [&](const std::string& what) {
    std::string s = what;
    for (std::size_t at; (at = s.find(tmp.string())) != std::string::npos;)
      s.replace(at, tmp.string().size(), target.string());
    return s;
  };
  try {
    switch (f) {
      case PartFormat::pvtu:
        io_detail::write_vtu_hex(tmp, part.mesh, options, &part);
        break;
      case PartFormat::msh:
        io_detail::write_msh_hex(tmp, part.mesh, options, &part);
        break;
      case PartFormat::exo:
        io_detail::write_exo_hex(tmp, part.mesh, options, &part);
        break;
    }
  } catch (const IoError& e) {
    throw IoError(named(e.what()));
  } catch (const InvalidMeshError& e) {
    throw InvalidMeshError(named(e.what()), e.element(), e.vertex());
  } catch (const InvalidInputError& e) {
    throw InvalidInputError(named(e.what()));
  }
  return staged;
}

StagedFiles stage_master(const fs::path& out, const MeshPart& part0, const MeshWriteOptions& options) {
  const PartFormat f = part_format(out);
  io_detail::check_options(options);
  check_part(out, part0);
  StagedFiles staged;
  if (f != PartFormat::pvtu) return staged;
  const HexMesh& m = part0.mesh;
  // The arrays of every piece, in the pieces' order (vtk.cpp's write_vtu_hex with a part).
  std::vector<std::pair<std::string, std::string>> cell;  // (type, name)
  for (const CellArray& a : io_detail::cell_arrays(m))
    cell.emplace_back(a.real ? "Float64" : "Int32", a.name);
  if (!m.surfaces.empty()) cell.emplace_back("Int32", "face_group");
  cell.emplace_back("Int64", "GlobalElementId");
  const bool zlib = options.compress && options.vtu_encoding != VtuEncoding::ascii;
  const fs::path tmp = staged.stage(out);
  AtomicFile file(tmp);
  std::ostream& os = file.stream();
  os << "<?xml version=\"1.0\"?>\n"
     << fmt::format(
            "<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" "
            "header_type=\"UInt64\"{}>\n",
            io_detail::kHostLittle ? "LittleEndian" : "BigEndian",
            zlib ? " compressor=\"vtkZLibDataCompressor\"" : "")
     << "  <PUnstructuredGrid GhostLevel=\"0\">\n"
     << "    <PPointData>\n      <PDataArray type=\"Int64\" Name=\"GlobalNodeId\"/>\n    </PPointData>\n"
     << "    <PCellData>\n";
  for (const auto& [type, name] : cell)
    os << fmt::format("      <PDataArray type=\"{}\" Name=\"{}\"/>\n", type, io_detail::xml_escape(name));
  os << "    </PCellData>\n"
     << "    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n"
     << "    </PPoints>\n";
  for (int p = 0; p < part0.n_parts; ++p) {
    // Pieces sit beside the master: their Source is the bare file name.
    os << fmt::format("    <Piece Source=\"{}\"/>\n",
                      io_detail::xml_escape(part_paths(out, p, part0.n_parts).front().filename().string()));
  }
  os << "  </PUnstructuredGrid>\n</VTKFile>\n";
  file.commit();
  return staged;
}

void write_partitioned(const fs::path& out, const std::vector<MeshPart>& parts,
                       const MeshWriteOptions& options) {
  if (parts.empty()) throw InvalidInputError(fmt::format("'{}': no parts to write", out.string()));
  StagedFiles all;
  for (const MeshPart& p : parts) {
    if (p.n_parts != static_cast<int>(parts.size()))
      throw InvalidInputError(fmt::format("'{}': part {} says {} parts, {} given", out.string(), p.part,
                                          p.n_parts, parts.size()));
    all.append(stage_part(out, p, options));
  }
  all.append(stage_master(out, parts.front(), options));
  all.commit();
}

}  // namespace rigidsweep
