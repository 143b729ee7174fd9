// VTK legacy (.vtk: read ASCII and binary, versions 2-5.1; write ASCII) and VTK XML unstructured
// grids (.vtu: write ASCII, read ASCII data arrays; hex face groups as quad cells). docs/FORMATS.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <optional>
#include <rigidsweep/io/atomic_file.hpp>
#include <rigidsweep/io/partitioned.hpp>
#include <set>
#include <sstream>

#include "cursor.hpp"
#include "formats.hpp"
#include "second_order.hpp"
#include "vtu_data.hpp"

namespace rigidsweep::io_detail {

namespace {

constexpr std::int64_t kMaxIndex = std::numeric_limits<Index>::max();

// VTK cell types used here (vtkCellType.h numbering).
constexpr int kVertex = 1, kPolyVertex = 2, kLine = 3, kPolyLine = 4, kTriangleStrip = 6, kTriangle = 5,
              kPolygon = 7, kPixel = 8, kQuad = 9, kVoxel = 11, kHexahedron = 12, kQuadraticQuad = 23,
              kQuadraticHexahedron = 25, kBiquadraticQuad = 28, kTriquadraticHexahedron = 29;

bool is_volume_cell(int t) {
  return (t >= 10 && t <= 16) || t == 24 || t == 25 || t == 26 || t == 27 || t == 29 || t == 32 || t == 33 ||
         t == 42 || (t >= 71 && t <= 75) || t == 78 || t == 79 || t == 81 || t == 82;
}

/// A mesh as VTK files describe it, before conversion to a PolyMesh2 or a HexMesh.
struct VtkArray {
  std::string name;
  int components = 1;
  std::vector<double> values;
};

struct VtkData {
  std::vector<Vec3> x;
  std::vector<std::int64_t> point_lines;
  std::vector<std::int64_t> offsets{0};  // cell i: conn[offsets[i] .. offsets[i+1])
  std::vector<std::int64_t> conn;
  std::vector<int> types;
  std::vector<std::int64_t> cell_lines;
  std::vector<VtkArray> point_arrays;
  std::vector<VtkArray> cell_arrays;
  std::vector<std::string> block_names;  // VTU FieldData `block_names`
  std::int64_t block_names_line = 0;
  std::optional<std::vector<std::string>> face_group_names;  // VTU FieldData `face_group_names`
  std::int64_t face_group_names_line = 0;
  std::size_t n_cells() const { return offsets.size() - 1; }
};

bool integral_ids(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(),
                     [](double a) { return std::isfinite(a) && a >= 1 && a < 9.0e15 && a == std::floor(a); });
}

const VtkArray* find_array(const std::vector<VtkArray>& arrays, std::string_view name, std::size_t size) {
  for (const VtkArray& a : arrays) {
    if (a.name == name && a.components == 1 && a.values.size() == size) return &a;
  }
  return nullptr;
}

void check_cell_nodes(Cursor& c, const VtkData& d, std::size_t i) {
  const auto n = static_cast<std::int64_t>(d.x.size());
  for (std::int64_t k = d.offsets[i]; k < d.offsets[i + 1]; ++k) {
    const std::int64_t v = d.conn[static_cast<std::size_t>(k)];
    if (v < 0 || v >= n)
      c.fail(d.cell_lines[i], fmt::format("cell {} uses point {}, outside 0..{}", i, v, n - 1));
  }
}

PolyMesh2 poly_from_vtk(Cursor& c, VtkData& d) {
  PolyMesh2 m;
  std::vector<std::size_t> kept;
  for (std::size_t i = 0; i < d.n_cells(); ++i) {
    const int t = d.types[i];
    const std::int64_t n = d.offsets[i + 1] - d.offsets[i];
    const std::int64_t* v = d.conn.data() + d.offsets[i];
    const std::int64_t ln = d.cell_lines[i];
    if (t == kVertex || t == kPolyVertex || t == kLine || t == kPolyLine) continue;
    if (is_volume_cell(t))
      c.fail(ln,
             fmt::format("cell {} is a volume cell (VTK type {}): a planar mesh takes triangles and quads", i,
                         t));
    if (t == kTriangleStrip)
      c.fail(ln, fmt::format("cell {} is a triangle strip, which is not supported", i));
    if (t != kTriangle && t != kQuad && t != kPolygon && t != kPixel) {
      c.fail(ln,
             fmt::format("cell {} has the unsupported VTK type {}: only triangles, quads and 3- or 4-gons", i,
                         t));
    }
    const std::int64_t want = t == kTriangle ? 3 : (t == kPolygon ? n : 4);
    if (n != want || n < 3 || n > 4) {
      c.fail(ln, t == kPolygon
                     ? fmt::format("cell {} is a polygon with {} points: only 3 or 4 are supported", i, n)
                     : fmt::format("cell {} of VTK type {} has {} points instead of {}", i, t, n, want));
    }
    check_cell_nodes(c, d, i);
    if (n == 3) {
      m.faces.push_back(
          Face::tri(static_cast<Index>(v[0]), static_cast<Index>(v[1]), static_cast<Index>(v[2])));
    } else if (t == kPixel) {  // pixel corners run 0 1 3 2 around
      m.faces.push_back(Face::quad(static_cast<Index>(v[0]), static_cast<Index>(v[1]),
                                   static_cast<Index>(v[3]), static_cast<Index>(v[2])));
    } else {
      m.faces.push_back(Face::quad(static_cast<Index>(v[0]), static_cast<Index>(v[1]),
                                   static_cast<Index>(v[2]), static_cast<Index>(v[3])));
    }
    kept.push_back(i);
  }
  if (m.faces.empty()) c.fail(0, "no triangles or quads in the file");
  m.points = planar_points(d.x, d.point_lines, {}, c.label());
  if (const VtkArray* a = find_array(d.point_arrays, "point_id", d.x.size()); a && integral_ids(a->values)) {
    m.point_ids.assign(a->values.begin(), a->values.end());
  }
  if (const VtkArray* a = find_array(d.cell_arrays, "face_id", d.n_cells()); a) {
    // Checked as doubles first: converting an out-of-range double (1e300, NaN) is undefined.
    std::vector<double> ids;
    for (std::size_t i : kept) ids.push_back(a->values[i]);
    if (integral_ids(ids)) m.face_ids.assign(ids.begin(), ids.end());
  }
  normalize_ids(m.point_ids);
  normalize_ids(m.face_ids);
  return m;
}

HexMesh hex_from_vtk(Cursor& c, VtkData& d) {
  HexMesh m;
  std::vector<std::size_t> kept;
  std::size_t first_hex = 0;
  for (std::size_t i = 0; i < d.n_cells(); ++i) {
    const int t = d.types[i];
    const std::int64_t n = d.offsets[i + 1] - d.offsets[i];
    const std::int64_t* v = d.conn.data() + d.offsets[i];
    const std::int64_t ln = d.cell_lines[i];
    const int per = t == kQuadraticHexahedron ? 20 : (t == kTriquadraticHexahedron ? 27 : 8);
    if (t == kHexahedron || t == kVoxel || per > 8) {
      if (n != per)
        c.fail(ln, fmt::format("cell {} of VTK type {} has {} points instead of {}", i, t, n, per));
      if (kept.empty()) {
        m.nodes_per_hex = per;
        first_hex = i;
      } else if (per != m.nodes_per_hex) {
        c.fail(ln, fmt::format(
                       "cell {} is a {}-node hexahedron but cell {} has {} nodes (a mesh holds one kind of "
                       "hexahedron)",
                       i, per, first_hex, m.nodes_per_hex));
      }
      check_cell_nodes(c, d, i);
      Hex h;
      static constexpr std::array<int, 8> voxel{0, 1, 3, 2, 4, 5, 7, 6};
      for (int k = 0; k < 8; ++k)
        h[static_cast<std::size_t>(k)] =
            static_cast<Index>(v[t == kVoxel ? voxel[static_cast<std::size_t>(k)] : k]);
      m.hexes.push_back(h);
      if (per > 8) {
        Hex27 h2{};
        for (std::size_t k = 0; k < static_cast<std::size_t>(per); ++k)
          h2[static_cast<std::size_t>(gmsh_of_vtk[k])] = static_cast<Index>(v[k]);
        m.hexes2.push_back(h2);
      }
      kept.push_back(i);
    } else if (is_volume_cell(t)) {
      c.fail(ln, fmt::format("cell {} has VTK type {}: a hex mesh takes hexahedra (types 12, 25 and 29) only",
                             i, t));
    }
  }
  if (m.hexes.empty()) c.fail(0, "no hexahedra (VTK type 12, 25 or 29) in the file");
  // Face groups (VTU as rigidsweep writes them): quads whose `face_group` cell value indexes the
  // FieldData `face_group_names`; without those names, quads are skipped and `face_group` is a field.
  const VtkArray* groups = nullptr;
  if (d.face_group_names) {
    groups = find_array(d.cell_arrays, "face_group", d.n_cells());
    if (!groups) {
      c.fail(d.face_group_names_line,
             fmt::format("face_group_names without a face_group cell array of {} values", d.n_cells()));
    }
    std::set<std::string> seen;
    for (const std::string& n : *d.face_group_names) {
      if (n.empty() || !seen.insert(n).second) {
        c.fail(d.face_group_names_line,
               fmt::format("face_group_names holds an empty or repeated name '{}'", n));
      }
      m.surfaces.push_back({n, {}, {}, {}});
    }
    std::vector<std::vector<std::size_t>> cells(m.surfaces.size());
    for (std::size_t i = 0; i < d.n_cells(); ++i) {
      const double g = groups->values[i];
      if (g == -1) continue;
      if (!(g >= 0 && g < static_cast<double>(m.surfaces.size()) && g == std::floor(g))) {
        c.fail(d.cell_lines[i], fmt::format("cell {} has face_group {}, not -1 or a group 0..{}", i, g,
                                            static_cast<std::int64_t>(m.surfaces.size()) - 1));
      }
      // A second-order mesh's groups are its faces' quad8 / quad9 (their first 4 points the corners).
      const int qt =
          m.nodes_per_hex == 20 ? kQuadraticQuad : (m.nodes_per_hex == 27 ? kBiquadraticQuad : kQuad);
      const std::int64_t qn = m.nodes_per_hex == 20 ? 8 : (m.nodes_per_hex == 27 ? 9 : 4);
      if (d.types[i] != qt || d.offsets[i + 1] - d.offsets[i] != qn) {
        c.fail(d.cell_lines[i],
               fmt::format("cell {} has face_group {} but is not a {} (VTK type {} with {} points)", i, g,
                           qn == 4 ? "quad" : fmt::format("quad{}", qn), qt, qn));
      }
      check_cell_nodes(c, d, i);
      const std::int64_t* v = d.conn.data() + d.offsets[i];
      FaceGroup& fg = m.surfaces[static_cast<std::size_t>(g)];
      fg.quads.push_back({static_cast<Index>(v[0]), static_cast<Index>(v[1]), static_cast<Index>(v[2]),
                          static_cast<Index>(v[3])});
      cells[static_cast<std::size_t>(g)].push_back(i);
    }
    for (std::size_t k = 0; k < m.surfaces.size(); ++k) {
      FaceGroup& fg = m.surfaces[k];
      const auto sides = match_hex_faces(m.hexes, fg.quads);
      for (std::size_t q = 0; q < sides.size(); ++q) {
        if (sides[q].first < 0) {
          c.fail(d.cell_lines[cells[k][q]],
                 fmt::format("quad cell {} of face group '{}' is not a face of any hexahedron", cells[k][q],
                             fg.name));
        }
        fg.hex.push_back(sides[q].first);
        fg.local_face.push_back(sides[q].second);
        if (m.nodes_per_hex == 8) continue;
        // The corners matched a face; its mid nodes must be that face's too.
        const std::size_t cell = cells[k][q];
        const std::int64_t* v = d.conn.data() + d.offsets[cell];
        const std::int64_t qn = d.offsets[cell + 1] - d.offsets[cell];
        const auto f = group_quad9(m, fg, q);
        for (std::int64_t j = 4; f && j < qn; ++j) {
          if ((*f)[static_cast<std::size_t>(j)] != v[j])
            c.fail(d.cell_lines[cell],
                   fmt::format("quad cell {} of face group '{}' has point {} as its node {}, but its "
                               "hexahedron's face has point {} there",
                               cell, fg.name, v[j], j, (*f)[static_cast<std::size_t>(j)]));
        }
      }
    }
  }
  for (const VtkArray& a : d.cell_arrays) {
    if (a.components != 1 || a.values.size() != d.n_cells() || &a == groups) continue;
    std::vector<double> v;
    v.reserve(kept.size());
    for (std::size_t i : kept) v.push_back(a.values[i]);
    const bool integral = std::all_of(v.begin(), v.end(), [](double x) {
      return std::isfinite(x) && x >= 0 && x <= static_cast<double>(kMaxIndex) && x == std::floor(x);
    });
    if ((a.name == "layer" || a.name == "block") && integral) {
      std::vector<Index>& dst = a.name == "layer" ? m.layer : m.block;
      if (!dst.empty()) continue;
      dst.assign(v.begin(), v.end());
    } else if (std::none_of(m.cell_fields.begin(), m.cell_fields.end(),
                            [&](const CellField& f) { return f.name == a.name; })) {
      m.cell_fields.push_back({a.name, std::move(v)});
    }
  }
  if (!d.block_names.empty()) {
    const Index max_block = m.block.empty() ? 0 : *std::max_element(m.block.begin(), m.block.end());
    if (static_cast<std::size_t>(max_block) >= d.block_names.size()) {
      c.fail(d.block_names_line, fmt::format("block_names holds {} names but the block ids go up to {}",
                                             d.block_names.size(), max_block));
    }
    std::set<std::string> seen;
    for (const std::string& n : d.block_names) {
      if (n.empty() || !seen.insert(n).second)
        c.fail(d.block_names_line, fmt::format("block_names holds an empty or repeated name '{}'", n));
    }
    m.block_names = std::move(d.block_names);
  }
  m.nodes = std::move(d.x);
  if (m.nodes_per_hex > 8) corners_first(m);
  return m;
}

// ---- legacy reader -------------------------------------------------------------------------------

enum class VType { u8, i8, u16, i16, u32, i32, u64, i64, f32, f64 };

std::optional<VType> vtk_type(std::string_view s) {
  const std::string t = lower(s);
  if (t == "unsigned_char") return VType::u8;
  if (t == "char") return VType::i8;
  if (t == "unsigned_short") return VType::u16;
  if (t == "short") return VType::i16;
  if (t == "unsigned_int" || t == "vtktypeuint32") return VType::u32;
  if (t == "int" || t == "vtkidtype" || t == "vtktypeint32") return VType::i32;
  if (t == "unsigned_long" || t == "vtktypeuint64") return VType::u64;
  if (t == "long" || t == "vtktypeint64") return VType::i64;
  if (t == "float") return VType::f32;
  if (t == "double") return VType::f64;
  return std::nullopt;
}

bool is_float(VType t) {
  return t == VType::f32 || t == VType::f64;
}

std::size_t type_size(VType t) {
  switch (t) {
    case VType::u8:
    case VType::i8:
      return 1;
    case VType::u16:
    case VType::i16:
      return 2;
    case VType::u32:
    case VType::i32:
    case VType::f32:
      return 4;
    default:
      return 8;
  }
}

class LegacyReader {
public:
  explicit LegacyReader(Cursor c) : c_(std::move(c)) {}
  Cursor& cursor() { return c_; }

  VtkData parse() {
    std::string_view line;
    c_.next_line(line);
    const std::string head = lower(trim(line));
    const std::string magic = "# vtk datafile version";
    if (head.rfind(magic, 0) != 0)
      c_.fail(1, "not a legacy VTK file: the first line must be '# vtk DataFile Version x.y'");
    auto version = parse_real(trim(std::string_view(head).substr(magic.size())));
    if (!version) c_.fail(1, "the VTK version is not a number");
    v5_ = *version >= 5.0;
    if (!c_.next_line(line)) c_.fail_eof("the title line");
    if (!c_.next_line(line)) c_.fail_eof("the ASCII/BINARY line");
    const std::string enc = lower(trim(line));
    if (enc == "binary") {
      binary_ = true;
    } else if (enc != "ascii") {
      c_.fail(3, fmt::format("the third line must be ASCII or BINARY, not {}", shown(trim(line))));
    }
    bool dataset = false;
    while (auto t = c_.try_token()) {
      const std::string kw = lower(*t);
      line_ = c_.token_line();
      if (kw == "dataset") {
        const std::string type = lower(c_.token("the dataset type"));
        if (type == "polydata") {
          polydata_ = true;
        } else if (type != "unstructured_grid") {
          c_.fail(line_, fmt::format("dataset {} is not supported (UNSTRUCTURED_GRID and POLYDATA are)",
                                     shown(type)));
        }
        dataset = true;
      } else if (kw == "field") {
        field(active_count_);
      } else if (kw == "metadata") {
        metadata();
      } else if (!dataset) {
        c_.fail(line_, fmt::format("expected DATASET, found {}", shown(*t)));
      } else if (kw == "points") {
        points();
      } else if (kw == "cells" && !polydata_) {
        append_cells(cell_list("CELLS"));
        if (!d_.types.empty() && d_.types.size() != d_.n_cells())
          c_.fail(line_, "CELLS and CELL_TYPES disagree");
      } else if (kw == "cell_types" && !polydata_) {
        cell_types();
      } else if (polydata_ &&
                 (kw == "vertices" || kw == "lines" || kw == "polygons" || kw == "triangle_strips")) {
        poly_sections_[kw] = cell_list(std::string(*t));
      } else if (kw == "point_data" || kw == "cell_data") {
        active_ = kw == "point_data" ? &d_.point_arrays : &d_.cell_arrays;
        active_count_ =
            c_.int_token("the number of data entries", 0, std::numeric_limits<std::int64_t>::max() / 16);
      } else if (active_ &&
                 (kw == "scalars" || kw == "color_scalars" || kw == "lookup_table" || kw == "vectors" ||
                  kw == "normals" || kw == "texture_coordinates" || kw == "tensors" || kw == "tensors6" ||
                  kw == "global_ids" || kw == "pedigree_ids")) {
        attribute(kw);
      } else {
        c_.fail(line_, fmt::format("unexpected keyword {} in a legacy VTK file", shown(*t)));
      }
    }
    if (!dataset) c_.fail(0, "no DATASET in the file");
    if (polydata_) {
      d_.types.clear();
      for (const char* kw : {"vertices", "lines", "polygons", "triangle_strips"}) {
        auto it = poly_sections_.find(kw);
        if (it == poly_sections_.end()) continue;
        append_cells(it->second);
        const int t = std::string_view(kw) == "vertices"   ? kPolyVertex
                      : std::string_view(kw) == "lines"    ? kPolyLine
                      : std::string_view(kw) == "polygons" ? kPolygon
                                                           : kTriangleStrip;
        d_.types.resize(d_.n_cells(), t);
      }
    }
    if (d_.types.size() != d_.n_cells()) {
      c_.fail(0, fmt::format("the file has {} cells but {} cell types", d_.n_cells(), d_.types.size()));
    }
    if (d_.x.empty()) c_.fail(0, "no POINTS in the file");
    return std::move(d_);
  }

private:
  struct CellList {
    std::vector<std::int64_t> offsets, conn, lines;
  };

  /// Binary data starts after the line break that ends its keyword line.
  void start_binary() {
    if (!binary_) return;
    c_.skip_line();
    c_.set_binary_line(line_);
  }
  std::int64_t here() { return binary_ ? line_ : c_.token_line(); }

  double real_value(VType t, std::string_view what, bool finite) {
    if (!binary_) {
      const std::string_view s = c_.token(what);
      auto v = parse_real(s);
      if (!v) c_.fail_token(fmt::format("expected a number ({}), found {}", what, shown(s)));
      if (finite && !std::isfinite(*v)) c_.fail_token(fmt::format("{} is not finite ({})", what, shown(s)));
      return *v;
    }
    double v;
    switch (t) {
      case VType::u8:
        v = c_.binary<std::uint8_t>(false, what);
        break;
      case VType::i8:
        v = c_.binary<std::int8_t>(false, what);
        break;
      case VType::u16:
        v = c_.binary<std::uint16_t>(kHostLittle, what);
        break;
      case VType::i16:
        v = c_.binary<std::int16_t>(kHostLittle, what);
        break;
      case VType::u32:
        v = c_.binary<std::uint32_t>(kHostLittle, what);
        break;
      case VType::i32:
        v = c_.binary<std::int32_t>(kHostLittle, what);
        break;
      case VType::u64:
        v = static_cast<double>(c_.binary<std::uint64_t>(kHostLittle, what));
        break;
      case VType::i64:
        v = static_cast<double>(c_.binary<std::int64_t>(kHostLittle, what));
        break;
      case VType::f32:
        v = c_.binary<float>(kHostLittle, what);
        break;
      default:
        v = c_.binary<double>(kHostLittle, what);
        break;
    }
    if (finite && !std::isfinite(v))
      c_.fail(line_, fmt::format("{} is not finite (binary data at byte {})", what, c_.pos()));
    return v;
  }

  std::int64_t int_value(VType t, std::string_view what) {
    if (!binary_) return c_.int_token(what);
    if (is_float(t)) c_.fail(line_, fmt::format("{} must be stored as integers", what));
    switch (t) {
      case VType::u8:
        return c_.binary<std::uint8_t>(false, what);
      case VType::i8:
        return c_.binary<std::int8_t>(false, what);
      case VType::u16:
        return c_.binary<std::uint16_t>(kHostLittle, what);
      case VType::i16:
        return c_.binary<std::int16_t>(kHostLittle, what);
      case VType::u32:
        return c_.binary<std::uint32_t>(kHostLittle, what);
      case VType::i32:
        return c_.binary<std::int32_t>(kHostLittle, what);
      case VType::u64: {
        const auto u = c_.binary<std::uint64_t>(kHostLittle, what);
        if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
          c_.fail(line_, fmt::format("{} is too large", what));
        return static_cast<std::int64_t>(u);
      }
      default:
        return c_.binary<std::int64_t>(kHostLittle, what);
    }
  }

  VType type_token(std::string_view what) {
    const std::string_view s = c_.token(what);
    auto t = vtk_type(s);
    if (!t) c_.fail_token(fmt::format("unsupported VTK data type {}", shown(s)));
    return *t;
  }

  /// Reads (or skips, when out is null) n values of type t.
  void values(std::int64_t n, VType t, std::vector<double>* out, std::string_view what) {
    if (binary_) {
      const std::size_t sz = type_size(t);
      if (static_cast<std::uint64_t>(n) > c_.remaining() / sz) {
        c_.fail(line_, fmt::format("the file ends inside binary data ({}: {} values announced)", what, n));
      }
    }
    if (out) out->reserve(out->size() + c_.reserve_hint(n, binary_ ? type_size(t) : 2));
    for (std::int64_t i = 0; i < n; ++i) {
      const double v = real_value(t, what, false);
      if (out) out->push_back(v);
    }
  }

  void points() {
    const std::int64_t n = c_.int_token("the number of points", 0, kMaxIndex);
    const VType t = type_token("the point data type");
    start_binary();
    d_.x.reserve(c_.reserve_hint(n, binary_ ? 3 * type_size(t) : 6));
    for (std::int64_t i = 0; i < n; ++i) {
      Vec3 p;
      for (int k = 0; k < 3; ++k) p[k] = real_value(t, "a point coordinate", true);
      d_.x.push_back(p);
      d_.point_lines.push_back(here());
    }
  }

  /// CELLS / POLYGONS / ...: legacy "n size" + [k v0 .. vk-1]*, or 5.x "noffsets nconn" + OFFSETS +
  /// CONNECTIVITY.
  CellList cell_list(const std::string& kw) {
    const std::int64_t a = c_.int_token("a cell count", 0, std::numeric_limits<std::int64_t>::max() / 16);
    const std::int64_t b = c_.int_token("a cell list size", 0, std::numeric_limits<std::int64_t>::max() / 16);
    std::vector<std::int64_t> off{0}, conn;
    if (v5_) {
      c_.expect_token("OFFSETS");
      const VType to = type_token("the offsets type");
      start_binary();
      if (a < 1 && b > 0) c_.fail(line_, fmt::format("{} has connectivity but no offsets", kw));
      off.clear();
      off.reserve(c_.reserve_hint(a, binary_ ? type_size(to) : 2));
      for (std::int64_t i = 0; i < a; ++i) {
        const std::int64_t o = int_value(to, "a cell offset");
        if (i == 0 && o != 0) c_.fail(here(), "the first cell offset must be 0");
        if (i > 0 && (o < off.back() || o > b)) {
          c_.fail(here(),
                  fmt::format("cell offset {} is out of order or beyond the {} connectivity entries", o, b));
        }
        off.push_back(o);
        lines_.push_back(here());
      }
      if (off.empty()) off.push_back(0);
      if (off.back() != b)
        c_.fail(here(), fmt::format("the last cell offset is {} but there are {} connectivity entries",
                                    off.back(), b));
      lines_.resize(off.size() - 1);
      c_.expect_token("CONNECTIVITY");
      const VType tc = type_token("the connectivity type");
      start_binary();
      conn.reserve(c_.reserve_hint(b, binary_ ? type_size(tc) : 2));
      for (std::int64_t i = 0; i < b; ++i) conn.push_back(int_value(tc, "a cell point index"));
    } else if (!binary_ && first_cell_fills_its_line()) {
      // ASCII, whole cells on each line (VTK writes one a line): each line's length is checked on
      // the line itself, so a malformed cell is reported on its own line and not on the next one. Files
      // that spread a cell over several lines (meshio writes one number a line) are read as a
      // stream of numbers below.
      conn.reserve(c_.reserve_hint(b, 2));
      std::int64_t used = 0;
      std::vector<std::string_view> toks;
      for (std::int64_t i = 0; i < a;) {
        if (!c_.skip_space()) c_.fail_eof(fmt::format("{} cell {}", kw, i));
        const std::int64_t ln = c_.line();
        std::string_view line;
        c_.next_line(line);
        toks.clear();
        for (std::size_t p = 0; p < line.size();) {
          while (p < line.size() && std::isspace(static_cast<unsigned char>(line[p]))) ++p;
          const std::size_t q = p;
          while (p < line.size() && !std::isspace(static_cast<unsigned char>(line[p]))) ++p;
          if (p > q) toks.push_back(line.substr(q, p - q));
        }
        const auto k = parse_int(toks[0]);
        if (!k) c_.fail(ln, fmt::format("{}: expected the size of cell {}, found {}", kw, i, shown(toks[0])));
        if (*k < 0 || *k > b - used - 1) {
          c_.fail(ln, fmt::format("{}: cell {} with {} points runs past the announced list size {}", kw, i,
                                  *k, b));
        }
        // A line holds one cell (VTK's layout) or several whole ones (legal, and written by hand);
        // a line that ends inside a cell is the fault of that line's first cell.
        std::vector<std::int64_t> sizes;
        for (std::size_t p = 0; p < toks.size() && i + static_cast<std::int64_t>(sizes.size()) < a;) {
          const auto kk = parse_int(toks[p]);
          if (!kk || *kk < 0 || p + 1 + static_cast<std::size_t>(*kk) > toks.size()) {
            sizes.clear();
            break;
          }
          sizes.push_back(*kk);
          p += 1 + static_cast<std::size_t>(*kk);
          if (p == toks.size()) break;
        }
        std::size_t n_used = 0;
        for (const std::int64_t kk : sizes) n_used += 1 + static_cast<std::size_t>(kk);
        if (sizes.empty() || n_used != toks.size()) {
          c_.fail(ln,
                  fmt::format("{}: cell {} has {} numbers on its line, expected {} (its size {} and {} point "
                              "indices)",
                              kw, i, toks.size(), *k + 1, *k, *k));
        }
        std::size_t p = 0;
        for (const std::int64_t kk : sizes) {
          if (kk > b - used - 1) {
            c_.fail(ln, fmt::format("{}: cell {} with {} points runs past the announced list size {}", kw, i,
                                    kk, b));
          }
          for (std::int64_t j = 1; j <= kk; ++j) {
            const auto v = parse_int(toks[p + static_cast<std::size_t>(j)]);
            if (!v) {
              c_.fail(ln, fmt::format("{}: expected a point index in cell {}, found {}", kw, i,
                                      shown(toks[p + static_cast<std::size_t>(j)])));
            }
            conn.push_back(*v);
          }
          p += 1 + static_cast<std::size_t>(kk);
          used += 1 + kk;
          off.push_back(static_cast<std::int64_t>(conn.size()));
          lines_.push_back(ln);
          ++i;
        }
      }
      if (used != b)
        c_.fail(line_, fmt::format("{}: the cells hold {} numbers but the list size is {}", kw, used, b));
    } else {
      start_binary();
      conn.reserve(c_.reserve_hint(b, binary_ ? 4 : 2));
      std::int64_t used = 0;
      for (std::int64_t i = 0; i < a; ++i) {
        const std::int64_t k = int_value(VType::i32, "a cell size");
        const std::int64_t ln = here();
        if (k < 0 || k > b - used - 1) {
          c_.fail(ln, fmt::format("{}: cell {} with {} points runs past the announced list size {}", kw, i, k,
                                  b));
        }
        for (std::int64_t j = 0; j < k; ++j) conn.push_back(int_value(VType::i32, "a cell point index"));
        used += 1 + k;
        off.push_back(static_cast<std::int64_t>(conn.size()));
        lines_.push_back(ln);
      }
      if (used != b)
        c_.fail(here(), fmt::format("{}: the cells hold {} numbers but the list size is {}", kw, used, b));
    }
    CellList r{std::move(off), std::move(conn), std::move(lines_)};
    lines_.clear();
    return r;
  }

  /// Whether the first line of a legacy cell list holds at least its cell (size and indices).
  bool first_cell_fills_its_line() {
    const std::size_t save = c_.pos();
    bool fills = false;
    if (c_.skip_space()) {
      std::string_view line;
      c_.next_line(line);
      Cursor lc(c_.label(), std::string(line));
      std::size_t n = 0;
      std::optional<std::int64_t> k;
      while (auto t = lc.try_token()) {
        if (n++ == 0) k = parse_int(*t);
      }
      fills = k && *k >= 0 && static_cast<std::int64_t>(n) >= *k + 1;
    }
    c_.seek(save);
    return fills;
  }

  void append_cells(const CellList& l) {
    const std::int64_t base = static_cast<std::int64_t>(d_.conn.size());
    d_.conn.insert(d_.conn.end(), l.conn.begin(), l.conn.end());
    for (std::size_t i = 1; i < l.offsets.size(); ++i) d_.offsets.push_back(base + l.offsets[i]);
    d_.cell_lines.insert(d_.cell_lines.end(), l.lines.begin(), l.lines.end());
  }

  void cell_types() {
    const std::int64_t n =
        c_.int_token("the number of cell types", 0, std::numeric_limits<std::int64_t>::max() / 16);
    start_binary();
    if (d_.n_cells() != static_cast<std::size_t>(n)) {
      c_.fail(line_, fmt::format("CELL_TYPES lists {} types for {} cells", n, d_.n_cells()));
    }
    d_.types.reserve(static_cast<std::size_t>(n));
    for (std::int64_t i = 0; i < n; ++i) {
      const std::int64_t t = int_value(VType::i32, "a cell type");
      if (t < 0 || t > 255) c_.fail(here(), fmt::format("cell type {} is not a VTK cell type", t));
      d_.types.push_back(static_cast<int>(t));
    }
  }

  /// An optional integer on the same line as the previous token.
  std::optional<std::int64_t> same_line_int() {
    const std::size_t save = c_.pos();
    const std::int64_t ln = c_.token_line();
    auto t = c_.try_token();
    if (t && c_.token_line() == ln) {
      if (auto v = parse_int(*t)) return v;
    }
    c_.seek(save);
    return std::nullopt;
  }

  void attribute(const std::string& kw) {
    const std::string name(c_.token("an array name"));
    const std::int64_t n = active_count_;
    if (kw == "scalars") {
      const VType t = type_token("the scalars type");
      const std::int64_t comps = same_line_int().value_or(1);
      if (comps < 1 || comps > 4)
        c_.fail(line_, fmt::format("SCALARS {} has {} components, expected 1..4", name, comps));
      const std::size_t save = c_.pos();
      auto lt = c_.try_token();
      if (lt && lower(*lt) == "lookup_table") {
        c_.token("the lookup table name");
      } else {
        c_.seek(save);
      }
      start_binary();
      VtkArray a{name, static_cast<int>(comps), {}};
      values(n * comps, t, &a.values, fmt::format("SCALARS {}", name));
      active_->push_back(std::move(a));
    } else if (kw == "color_scalars") {
      const std::int64_t nv = c_.int_token("the number of color components", 1, 4);
      start_binary();
      values(n * nv, binary_ ? VType::u8 : VType::f64, nullptr, "COLOR_SCALARS");
    } else if (kw == "lookup_table") {
      const std::int64_t size =
          c_.int_token("the lookup table size", 0, std::numeric_limits<std::int64_t>::max() / 16);
      start_binary();
      values(4 * size, binary_ ? VType::u8 : VType::f64, nullptr, "LOOKUP_TABLE");
    } else if (kw == "texture_coordinates") {
      const std::int64_t dim = c_.int_token("the texture dimension", 1, 3);
      const VType t = type_token("the texture coordinate type");
      start_binary();
      values(n * dim, t, nullptr, "TEXTURE_COORDINATES");
    } else {
      const VType t = type_token("the array type");
      start_binary();
      const std::int64_t per = kw == "tensors"                        ? 9
                               : kw == "tensors6"                     ? 6
                               : (kw == "vectors" || kw == "normals") ? 3
                                                                      : 1;
      values(n * per, t, nullptr, kw);
    }
  }

  void field(std::int64_t /*active count*/) {
    c_.token("the field name");
    const std::int64_t arrays = c_.int_token("the number of field arrays", 0, 100000);
    for (std::int64_t i = 0; i < arrays; ++i) {
      auto t = c_.try_token();
      if (!t) c_.fail_eof("a field array");
      if (lower(*t) == "metadata") {
        metadata();
        --i;
        continue;
      }
      VtkArray a{std::string(*t), 1, {}};
      const std::int64_t comps = c_.int_token("the number of components", 1, 1 << 20);
      const std::int64_t tuples =
          c_.int_token("the number of tuples", 0, std::numeric_limits<std::int64_t>::max() / (1 << 21));
      const VType type = type_token("the array type");
      start_binary();
      a.components = static_cast<int>(comps);
      const bool keep = active_ != nullptr && comps == 1;
      values(comps * tuples, type, keep ? &a.values : nullptr, fmt::format("field array {}", a.name));
      if (keep) active_->push_back(std::move(a));
    }
  }

  /// METADATA blocks (VTK 5) run to the next blank line.
  void metadata() {
    c_.skip_line();
    std::string_view line;
    while (c_.next_line(line)) {
      if (trim(line).empty()) return;
    }
  }

  Cursor c_;
  VtkData d_;
  bool binary_ = false;
  bool v5_ = false;
  bool polydata_ = false;
  std::int64_t line_ = 0;
  std::vector<std::int64_t> lines_;
  std::vector<VtkArray>* active_ = nullptr;
  std::int64_t active_count_ = 0;
  std::map<std::string, CellList> poly_sections_;
};

// ---- VTU (XML) reader ------------------------------------------------------------------------------

struct XmlTag {
  std::string name;
  std::map<std::string, std::string> attrs;
  bool closing = false;
  bool empty = false;              // <x/>
  std::size_t begin = 0, end = 0;  // byte range of the tag itself
};

class VtuReader {
public:
  explicit VtuReader(Cursor c) : c_(std::move(c)) {}
  Cursor& cursor() { return c_; }

  VtkData parse() {
    find_appended();
    bool in_piece = false, seen_piece = false, seen_file = false;
    std::string section;  // Points, Cells, PointData, CellData
    std::int64_t n_points = -1, n_cells = -1;
    std::vector<std::int64_t> offsets, conn, types;
    std::int64_t cells_line = 0;
    while (auto t = next_tag()) {
      const XmlTag& tag = *t;
      if (tag.closing) {
        if (tag.name == "Piece") in_piece = false;
        if (tag.name == section) section.clear();
        continue;
      }
      if (tag.name == "VTKFile") {
        seen_file = true;
        if (attr(tag, "type") != "UnstructuredGrid")
          refuse(tag, fmt::format("VTKFile type {}", shown(attr(tag, "type"))), "UnstructuredGrid is");
        file_layout(tag);
      } else if (tag.name == "Piece") {
        if (seen_piece) refuse(tag, "a second <Piece>", "files of one Piece are");
        seen_piece = in_piece = true;
        n_points = int_attr(tag, "NumberOfPoints");
        n_cells = int_attr(tag, "NumberOfCells");
        if (n_points < 0 || n_points > kMaxIndex || n_cells < 0 || n_cells > kMaxIndex)
          fail(tag, fmt::format("NumberOfPoints {} or NumberOfCells {} is out of range [0, {}]", n_points,
                                n_cells, kMaxIndex));
      } else if (in_piece && (tag.name == "Points" || tag.name == "Cells" || tag.name == "PointData" ||
                              tag.name == "CellData")) {
        if (!tag.empty) section = tag.name;
      } else if (tag.name == "FieldData" && !in_piece) {
        if (!tag.empty) section = tag.name;
      } else if (tag.name == "DataArray" && !section.empty() && (in_piece || section == "FieldData")) {
        const std::string format = attr(tag, "format").empty() ? std::string("ascii") : attr(tag, "format");
        if (format != "ascii" && format != "binary" && format != "appended")
          refuse(tag, fmt::format("DataArray format {}", shown(format)), "ascii, binary and appended are");
        if (tag.empty && format != "appended") continue;
        const std::string name = attr(tag, "Name");
        const std::string comps_s = attr(tag, "NumberOfComponents");
        const std::int64_t comps = comps_s.empty() ? 1 : int_attr(tag, "NumberOfComponents");
        if (comps < 1 || comps > 64) fail(tag, "bad NumberOfComponents");
        std::size_t close = tag.end;
        if (!tag.empty) {
          close = c_.data().find("</DataArray", tag.end);
          if (close == std::string::npos) fail(tag, "DataArray is not closed");
        }
        if (section == "FieldData") {
          if (name == "block_names") {
            d_.block_names = field_names(tag, close, name);
            d_.block_names_line = c_.line_at(tag.begin);
          } else if (name == "face_group_names") {
            d_.face_group_names = field_names(tag, close, name);
            d_.face_group_names_line = c_.line_at(tag.begin);
          }
        } else if (section == "Points") {
          if (comps != 3) fail(tag, "Points need 3 components");
          std::vector<double> v;
          array(tag, close, v, true, 3 * n_points, "a point coordinate", &d_.point_lines, 3);
          if (static_cast<std::int64_t>(v.size()) != 3 * n_points) {
            fail(tag, fmt::format("Points hold {} numbers for {} points", v.size(), n_points));
          }
          for (std::size_t i = 0; i < v.size(); i += 3) d_.x.emplace_back(v[i], v[i + 1], v[i + 2]);
        } else if (section == "Cells") {
          std::vector<double> v;
          array(tag, close, v, false, -1, fmt::format("a {} entry", name),
                name == "offsets" ? &d_.cell_lines : nullptr, 1);
          auto& dst = name == "connectivity" ? conn
                      : name == "offsets"    ? offsets
                      : name == "types"      ? types
                                             : conn;
          if (name != "connectivity" && name != "offsets" && name != "types") {
            // faces/faceoffsets of polyhedra: not used here
          } else {
            dst.clear();
            for (double x : v) {
              if (x != std::floor(x) || std::abs(x) > 9.0e15)
                fail(tag, fmt::format("Cells/{} must hold integers", name));
              dst.push_back(static_cast<std::int64_t>(x));
            }
          }
          cells_line = c_.line_at(tag.begin);
        } else {
          VtkArray a{name, static_cast<int>(comps), {}};
          array(tag, close, a.values, false, -1, fmt::format("a value of {}", name), nullptr, 1);
          (section == "PointData" ? d_.point_arrays : d_.cell_arrays).push_back(std::move(a));
        }
        c_.seek(close);
      }
    }
    if (!seen_file) c_.fail(0, "not a VTU file: no <VTKFile> element");
    if (!seen_piece) c_.fail(0, "no <Piece> in the file");
    if (static_cast<std::int64_t>(d_.x.size()) != n_points)
      c_.fail(0, fmt::format("the Piece announces {} points but has {}", n_points, d_.x.size()));
    if (static_cast<std::int64_t>(offsets.size()) != n_cells ||
        static_cast<std::int64_t>(types.size()) != n_cells) {
      c_.fail(cells_line, fmt::format("the Piece announces {} cells but Cells hold {} offsets and {} types",
                                      n_cells, offsets.size(), types.size()));
    }
    std::int64_t prev = 0;
    for (std::size_t i = 0; i < offsets.size(); ++i) {
      if (offsets[i] < prev || offsets[i] > static_cast<std::int64_t>(conn.size())) {
        c_.fail(d_.cell_lines.size() > i ? d_.cell_lines[i] : cells_line,
                fmt::format("cell offset {} is out of order or past the connectivity", offsets[i]));
      }
      prev = offsets[i];
      d_.offsets.push_back(offsets[i]);
    }
    if (prev != static_cast<std::int64_t>(conn.size()))
      c_.fail(cells_line, "the last cell offset does not end the connectivity");
    d_.conn = std::move(conn);
    for (std::int64_t t : types) {
      if (t < 0 || t > 255) c_.fail(cells_line, fmt::format("cell type {} is not a VTK cell type", t));
      d_.types.push_back(static_cast<int>(t));
    }
    d_.cell_lines.resize(d_.n_cells(), cells_line);
    return std::move(d_);
  }

private:
  [[noreturn]] void fail(const XmlTag& t, const std::string& what) { c_.fail(c_.line_at(t.begin), what); }
  /// The one wording of every refusal: "FILE:LINE: WHAT is not supported (WHAT IS)".
  [[noreturn]] void refuse(const XmlTag& t, const std::string& what, std::string_view supported) {
    fail(t, fmt::format("{} is not supported ({} supported)", what, supported));
  }

  /// Locates <AppendedData ...>_ .. </AppendedData> before the XML is walked, since the DataArrays
  /// that point into it come first.
  void find_appended() {
    const std::string& s = c_.data();
    const std::size_t at = s.find("<AppendedData");
    if (at == std::string::npos) return;
    c_.seek(at);
    appended_tag_ = std::string::npos;  // let next_tag() parse the tag itself
    const std::optional<XmlTag> t = next_tag();
    if (!t || t->name != "AppendedData") c_.fail(c_.line_at(at), "malformed <AppendedData> tag");
    const std::string enc = attr(*t, "encoding");
    if (enc != "raw" && enc != "base64")
      refuse(*t, fmt::format("AppendedData encoding {}", shown(enc)), "raw and base64 are");
    appended_base64_ = enc == "base64";
    std::size_t u = t->end;
    while (u < s.size() && std::isspace(static_cast<unsigned char>(s[u]))) ++u;
    if (u >= s.size() || s[u] != '_') fail(*t, "AppendedData does not start with '_'");
    appended_begin_ = u + 1;
    const std::size_t end = s.rfind("</AppendedData");
    appended_end_ = end == std::string::npos || end < appended_begin_ ? s.size() : end;
    appended_tag_ = at;
    c_.seek(0);
  }

  void file_layout(const XmlTag& tag) {
    const std::string order = attr(tag, "byte_order");
    if (order == "BigEndian") {
      layout_.big_endian = true;
    } else if (!order.empty() && order != "LittleEndian") {
      refuse(tag, fmt::format("byte_order {}", shown(order)), "LittleEndian and BigEndian are");
    }
    const std::string head = attr(tag, "header_type");
    if (head == "UInt64") {
      layout_.header64 = true;
    } else if (!head.empty() && head != "UInt32") {
      refuse(tag, fmt::format("header_type {}", shown(head)), "UInt32 and UInt64 are");
    }
    const std::string comp = attr(tag, "compressor");
    if (comp == "vtkZLibDataCompressor") {
      layout_.zlib = true;
    } else if (!comp.empty()) {
      refuse(tag, fmt::format("compressor {}", shown(comp)),
             "uncompressed data and vtkZLibDataCompressor are");
    }
  }

  /// Byte ranges of the text inside a DataArray, child elements (<InformationKey>, comments)
  /// left out.
  std::vector<std::pair<std::size_t, std::size_t>> text_spans(const XmlTag& tag, std::size_t close) {
    const std::string& s = c_.data();
    std::vector<std::pair<std::size_t, std::size_t>> spans;
    std::size_t i = tag.end, from = tag.end;
    int depth = 0;
    while (i < close) {
      if (s[i] != '<') {
        ++i;
        continue;
      }
      if (depth == 0 && i > from) spans.emplace_back(from, i);
      std::size_t gt;
      if (s.compare(i, 4, "<!--") == 0) {
        gt = s.find("-->", i);
        gt = gt == std::string::npos || gt + 2 >= close ? close : gt + 2;
      } else {
        gt = s.find('>', i);
        if (gt == std::string::npos || gt >= close) fail(tag, "malformed element inside a DataArray");
        if (s[i + 1] == '/') {
          --depth;
        } else if (s[gt - 1] != '/' && s[i + 1] != '?' && s[i + 1] != '!') {
          ++depth;
        }
      }
      i = from = gt + 1;
    }
    if (depth == 0 && close > from) spans.emplace_back(from, close);
    return spans;
  }

  /// The values of a DataArray in any format; `lines` gets a line per `stride` values (the line of
  /// the number for ASCII, of the DataArray tag for binary data).
  void array(const XmlTag& tag, std::size_t close, std::vector<double>& out, bool finite, std::int64_t expect,
             std::string_view what, std::vector<std::int64_t>* lines, int stride) {
    std::string format = attr(tag, "format");
    if (format.empty()) format = "ascii";
    const std::string name = attr(tag, "Name");
    if (format == "ascii") {
      for (const auto& [b, e] : text_spans(tag, close))
        numbers(b, e, out, finite, expect, what, lines, stride);
      return;
    }
    const auto type = vtu_type(attr(tag, "type"));
    if (!type) {
      refuse(tag, fmt::format("DataArray {} of type {}", shown(name), shown(attr(tag, "type"))),
             "Int8..Int64, UInt8..UInt64, Float32 and Float64 are");
    }
    std::string_view data;
    std::string text;
    std::size_t origin = 0;  // file byte where `data` starts, for messages
    if (format == "binary") {
      for (const auto& [b, e] : text_spans(tag, close)) text.append(c_.data(), b, e - b);
      data = text;
      origin = tag.end;
    } else {
      if (appended_tag_ == std::string::npos)
        fail(tag, fmt::format("DataArray {} is appended but the file has no <AppendedData>", shown(name)));
      const std::string off_s = attr(tag, "offset");
      const auto off = parse_int(off_s);
      const std::size_t avail = appended_end_ - appended_begin_;
      if (!off || *off < 0 || static_cast<std::uint64_t>(*off) >= avail) {
        fail(tag, fmt::format("DataArray {} has offset {}, outside the {} bytes of appended data",
                              shown(name), shown(off_s), avail));
      }
      origin = appended_begin_ + static_cast<std::size_t>(*off);
      data = std::string_view(c_.data()).substr(origin, appended_end_ - origin);
    }
    try {
      std::vector<double> v = decode_vtu_array(data, format == "binary" || appended_base64_, layout_, *type);
      const std::int64_t ln = c_.line_at(tag.begin);
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (finite && !std::isfinite(v[i]))
          fail(tag, fmt::format("{} is not finite (value {} of DataArray {})", what, i, shown(name)));
        if (lines && i % static_cast<std::size_t>(stride) == 0) lines->push_back(ln);
      }
      if (out.empty()) {
        out = std::move(v);
      } else {
        out.insert(out.end(), v.begin(), v.end());
      }
    } catch (const VtuDataError& e) {
      fail(tag, fmt::format("DataArray {} ({} {} data{}): {}; near byte {} of the file", shown(name), format,
                            layout_.zlib ? "zlib-compressed" : "uncompressed",
                            format == "appended" ? (appended_base64_ ? ", base64" : ", raw") : "", e.what(),
                            format == "binary" ? origin : origin + e.byte()));
    }
  }

  /// A name list (block_names, face_group_names) as rigidsweep writes them: the bytes of each name
  /// followed by a 0 (the layout of VTK's String arrays, typed UInt8 because meshio cannot read
  /// String arrays).
  std::vector<std::string> field_names(const XmlTag& tag, std::size_t close, const std::string& array) {
    std::vector<double> v;
    this->array(tag, close, v, true, -1, fmt::format("a byte of {}", array), nullptr, 1);
    std::vector<std::string> names;
    std::string name;
    for (double x : v) {
      if (x < 0 || x > 255 || x != std::floor(x))
        fail(tag, fmt::format("{} must hold bytes (0..255)", array));
      if (x == 0) {
        names.push_back(std::move(name));
        name.clear();
      } else {
        name += static_cast<char>(static_cast<unsigned char>(x));
      }
    }
    if (!name.empty()) fail(tag, fmt::format("{} does not end with a 0 byte", array));
    return names;
  }

  static std::string attr(const XmlTag& t, const std::string& k) {
    auto it = t.attrs.find(k);
    return it == t.attrs.end() ? std::string() : it->second;
  }
  std::int64_t int_attr(const XmlTag& t, const std::string& k) {
    auto v = parse_int(attr(t, k));
    if (!v) fail(t, fmt::format("<{}> needs an integer {} attribute", t.name, k));
    return *v;
  }

  /// The next tag from the current position, skipping text, comments and <? ?> / <! > declarations.
  std::optional<XmlTag> next_tag() {
    const std::string& s = c_.data();
    for (;;) {
      const std::size_t lt = s.find('<', c_.pos());
      if (lt == std::string::npos) return std::nullopt;
      if (s.compare(lt, 4, "<!--") == 0) {
        const std::size_t e = s.find("-->", lt + 4);
        if (e == std::string::npos) c_.fail(c_.line_at(lt), "unterminated XML comment");
        c_.seek(e + 3);
        continue;
      }
      if (s.compare(lt, 2, "<?") == 0 || s.compare(lt, 2, "<!") == 0) {
        const std::size_t e = s.find('>', lt);
        if (e == std::string::npos) c_.fail(c_.line_at(lt), "unterminated XML declaration");
        c_.seek(e + 1);
        continue;
      }
      // Past <AppendedData> lies raw data, not XML: the arrays pointing into it were read already.
      if (lt == appended_tag_) return std::nullopt;
      XmlTag t;
      t.begin = lt;
      std::size_t i = lt + 1;
      if (i < s.size() && s[i] == '/') {
        t.closing = true;
        ++i;
      }
      const std::size_t nb = i;
      while (i < s.size() &&
             (std::isalnum(static_cast<unsigned char>(s[i])) || s[i] == '_' || s[i] == ':' || s[i] == '-'))
        ++i;
      t.name = s.substr(nb, i - nb);
      if (t.name.empty()) c_.fail(c_.line_at(lt), "malformed XML tag");
      for (;;) {
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        if (i >= s.size()) c_.fail(c_.line_at(lt), fmt::format("unterminated <{}> tag", t.name));
        if (s[i] == '>') {
          ++i;
          break;
        }
        if (s[i] == '/' && i + 1 < s.size() && s[i + 1] == '>') {
          t.empty = true;
          i += 2;
          break;
        }
        const std::size_t kb = i;
        while (i < s.size() && s[i] != '=' && s[i] != '>' && !std::isspace(static_cast<unsigned char>(s[i])))
          ++i;
        const std::string key = s.substr(kb, i - kb);
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        if (i >= s.size() || s[i] != '=')
          c_.fail(c_.line_at(kb), fmt::format("attribute {} of <{}> has no value", shown(key), t.name));
        ++i;
        while (i < s.size() && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
        if (i >= s.size() || (s[i] != '"' && s[i] != '\''))
          c_.fail(c_.line_at(kb), fmt::format("attribute {} needs a quoted value", shown(key)));
        const char q = s[i++];
        const std::size_t ve = s.find(q, i);
        if (ve == std::string::npos) c_.fail(c_.line_at(kb), "unterminated attribute value");
        t.attrs[key] = unescape(s.substr(i, ve - i));
        i = ve + 1;
      }
      t.end = i;
      c_.seek(i);
      return t;
    }
  }

  static std::string unescape(const std::string& v) {
    std::string r;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] == '&') {
        static const std::pair<const char*, char> ents[] = {
            {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
        bool done = false;
        for (const auto& [e, ch] : ents) {
          if (v.compare(i, std::strlen(e), e) == 0) {
            r += ch;
            i += std::strlen(e) - 1;
            done = true;
            break;
          }
        }
        if (done) continue;
      }
      r += v[i];
    }
    return r;
  }

  /// Numbers in [b, e); `lines` gets the line of every `stride`-th number.
  void numbers(std::size_t b, std::size_t e, std::vector<double>& out, bool finite, std::int64_t expect,
               std::string_view what, std::vector<std::int64_t>* lines, int stride) {
    out.reserve(expect > 0 ? std::min<std::size_t>(static_cast<std::size_t>(expect), kReserveCap) : 0);
    const std::string& s = c_.data();
    std::size_t i = b;
    std::size_t count = out.size();  // arrays split by child elements continue their count
    while (i < e) {
      while (i < e && std::isspace(static_cast<unsigned char>(s[i]))) ++i;
      if (i >= e) break;
      const std::size_t tb = i;
      while (i < e && !std::isspace(static_cast<unsigned char>(s[i]))) ++i;
      const std::string_view tok(s.data() + tb, i - tb);
      auto v = parse_real(tok);
      if (!v) c_.fail(c_.line_at(tb), fmt::format("expected a number ({}), found {}", what, shown(tok)));
      if (finite && !std::isfinite(*v))
        c_.fail(c_.line_at(tb), fmt::format("{} is not finite ({})", what, shown(tok)));
      if (lines && count % static_cast<std::size_t>(stride) == 0) lines->push_back(c_.line_at(tb));
      out.push_back(*v);
      ++count;
    }
  }

  Cursor c_;
  VtkData d_;
  VtuLayout layout_;
  std::size_t appended_tag_ = std::string::npos;  // byte of <AppendedData, npos without one
  std::size_t appended_begin_ = 0, appended_end_ = 0;
  bool appended_base64_ = false;
};

// ---- writers ---------------------------------------------------------------------------------------

bool fits_int32(const std::vector<std::int64_t>& v) {
  return std::all_of(v.begin(), v.end(),
                     [](std::int64_t x) { return x <= std::numeric_limits<std::int32_t>::max(); });
}

void legacy_points(Out& out, std::size_t n, const std::function<Vec3(std::size_t)>& pos) {
  out.print("POINTS {} double\n", n);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 p = pos(i);
    out.real(p[0]);
    out.text(" ");
    out.real(p[1]);
    out.text(" ");
    out.real(p[2]);
    out.text("\n");
  }
}

/// A name list as a FieldData array: each name's bytes and a 0, as VTK stores String arrays; UInt8,
/// which meshio reads (as field data) where it rejects String arrays. block_names and
/// face_group_names use it.
struct VtuNames {
  std::string_view array;
  const std::vector<std::string>* names;
};

void vtu_name_bytes(Out& out, const VtuNames& a) {
  std::size_t bytes = 0;
  for (const std::string& n : *a.names) bytes += n.size() + 1;
  out.print("      <DataArray type=\"UInt8\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">\n", a.array,
            bytes);
  for (const std::string& n : *a.names) {
    out.text("       ");
    for (char ch : n) out.print(" {}", static_cast<unsigned>(static_cast<unsigned char>(ch)));
    out.text(" 0\n");
  }
  out.text("      </DataArray>\n");
}

/// Where the DataArrays of one VTU file go: ASCII text in place (as always), or binary through
/// encode_vtu_array (vtu_data.hpp), inline base64 or appended raw after the XML.
class VtuSink {
public:
  VtuSink(Out& out, const MeshWriteOptions& o)
      : out_(out), enc_(o.vtu_encoding), zlib_(o.compress && o.vtu_encoding != VtuEncoding::ascii) {}
  Out& out() { return out_; }
  bool ascii() const { return enc_ == VtuEncoding::ascii; }
  bool zlib() const { return zlib_; }

  /// One binary DataArray: `attrs` are its type/Name/NumberOfComponents attributes, `bytes` its
  /// values in host order.
  void binary(std::string_view indent, const std::string& attrs, std::string_view bytes) {
    const std::string data = encode_vtu_array(bytes, zlib_, enc_ == VtuEncoding::binary);
    if (enc_ == VtuEncoding::binary) {
      out_.print("{}<DataArray {} format=\"binary\">\n{}  ", indent, attrs, indent);
      out_.text(data);
      out_.print("\n{}</DataArray>\n", indent);
    } else {
      out_.print("{}<DataArray {} format=\"appended\" offset=\"{}\"/>\n", indent, attrs,
                 reserved_ + appended_.size());
      appended_ += data;
    }
  }
  /// An appended raw, uncompressed DataArray of `bytes` data bytes written later by the caller
  /// (the streamed writer): only its XML element, and its place in the appended data.
  void reserve(std::string_view indent, const std::string& attrs, std::uint64_t bytes) {
    out_.print("{}<DataArray {} format=\"appended\" offset=\"{}\"/>\n", indent, attrs,
               reserved_ + appended_.size());
    reserved_ += 8 + bytes;
  }
  /// The appended data, if any, after </UnstructuredGrid>.
  void finish() {
    if (appended_.empty()) return;
    out_.text("  <AppendedData encoding=\"raw\">\n   _");
    out_.text(appended_);
    out_.text("\n  </AppendedData>\n");
  }

private:
  Out& out_;
  VtuEncoding enc_;
  bool zlib_;
  std::string appended_;
  std::uint64_t reserved_ = 0;
};

template <class T>
void put_bytes(std::string& b, T v) {
  const char* p = reinterpret_cast<const char*>(&v);
  b.append(p, sizeof(T));
}

void vtu_begin(VtuSink& sink, std::size_t np, std::size_t nc, const std::vector<VtuNames>& field_data = {}) {
  Out& out = sink.out();
  out.text("<?xml version=\"1.0\"?>\n");
  out.print(
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{}\" header_type=\"UInt64\"{}>\n",
      kHostLittle ? "LittleEndian" : "BigEndian", sink.zlib() ? " compressor=\"vtkZLibDataCompressor\"" : "");
  out.text("  <UnstructuredGrid>\n");
  if (!field_data.empty()) {
    out.text("    <FieldData>\n");
    for (const VtuNames& a : field_data) vtu_name_bytes(out, a);
    out.text("    </FieldData>\n");
  }
  out.print("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", np, nc);
}

void vtu_points_cells(VtuSink& sink, std::size_t np, const std::function<Vec3(std::size_t)>& pos,
                      std::size_t nc, const std::function<int(std::size_t)>& size,
                      const std::function<std::int64_t(std::size_t, int)>& node,
                      const std::function<int(std::size_t)>& type) {
  Out& out = sink.out();
  if (!sink.ascii()) {
    std::string b;
    out.text("      <Points>\n");
    for (std::size_t i = 0; i < np; ++i) {
      const Vec3 p = pos(i);
      for (int k = 0; k < 3; ++k) put_bytes(b, double{p[k]});
    }
    sink.binary("        ", "type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"", b);
    out.text("      </Points>\n      <Cells>\n");
    b.clear();
    for (std::size_t c = 0; c < nc; ++c) {
      for (int k = 0; k < size(c); ++k) put_bytes(b, std::int64_t{node(c, k)});
    }
    sink.binary("        ", "type=\"Int64\" Name=\"connectivity\"", b);
    b.clear();
    std::int64_t off = 0;
    for (std::size_t c = 0; c < nc; ++c) put_bytes(b, off += size(c));
    sink.binary("        ", "type=\"Int64\" Name=\"offsets\"", b);
    b.clear();
    for (std::size_t c = 0; c < nc; ++c) put_bytes(b, static_cast<std::uint8_t>(type(c)));
    sink.binary("        ", "type=\"UInt8\" Name=\"types\"", b);
    out.text("      </Cells>\n");
    return;
  }
  out.text(
      "      <Points>\n        <DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" "
      "format=\"ascii\">\n");
  for (std::size_t i = 0; i < np; ++i) {
    const Vec3 p = pos(i);
    out.text("          ");
    out.real(p[0]);
    out.text(" ");
    out.real(p[1]);
    out.text(" ");
    out.real(p[2]);
    out.text("\n");
  }
  out.text("        </DataArray>\n      </Points>\n      <Cells>\n");
  out.text("        <DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
  for (std::size_t c = 0; c < nc; ++c) {
    out.text("         ");
    for (int k = 0; k < size(c); ++k) out.print(" {}", node(c, k));
    out.text("\n");
  }
  out.text("        </DataArray>\n        <DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
  std::int64_t off = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    off += size(c);
    if (c % 16 == 0) out.text("         ");
    out.print(" {}", off);
    if (c % 16 == 15 || c + 1 == nc) out.text("\n");
  }
  out.text("        </DataArray>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
  for (std::size_t c = 0; c < nc; ++c) {
    if (c % 32 == 0) out.text("         ");
    out.print(" {}", type(c));
    if (c % 32 == 31 || c + 1 == nc) out.text("\n");
  }
  out.text("        </DataArray>\n      </Cells>\n");
}

void vtu_end(VtuSink& sink) {
  sink.out().text("    </Piece>\n  </UnstructuredGrid>\n");
  sink.finish();
  sink.out().text("</VTKFile>\n");
}

/// A one-component cell or point array: `value(i)` prints value i as ASCII, `bin(i)` is its value for
/// binary output (a double for Float64, an integer otherwise).
template <class Fn, class Bin>
void vtu_array(VtuSink& sink, std::string_view name, const char* type, std::size_t n, Fn value, Bin bin) {
  Out& out = sink.out();
  if (!sink.ascii()) {
    std::string b;
    const std::string_view t(type);
    for (std::size_t i = 0; i < n; ++i) {
      if (t == "Float64") {
        put_bytes(b, static_cast<double>(bin(i)));
      } else if (t == "Int32") {
        put_bytes(b, static_cast<std::int32_t>(bin(i)));
      } else {
        put_bytes(b, static_cast<std::int64_t>(bin(i)));
      }
    }
    sink.binary("        ", fmt::format("type=\"{}\" Name=\"{}\"", type, xml_escape(name)), b);
    return;
  }
  out.print("        <DataArray type=\"{}\" Name=\"{}\" format=\"ascii\">\n", type, xml_escape(name));
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 8 == 0) out.text("         ");
    out.text(" ");
    value(i);
    if (i % 8 == 7 || i + 1 == n) out.text("\n");
  }
  out.text("        </DataArray>\n");
}

}  // namespace

PolyMesh2 read_vtk_poly(const path& p) {
  return read_vtk_poly(Cursor::open(p));
}

PolyMesh2 read_vtk_poly(Cursor c) {
  LegacyReader r(std::move(c));
  VtkData d = r.parse();
  return poly_from_vtk(r.cursor(), d);
}

HexMesh read_vtk_hex(const path& p) {
  return read_vtk_hex(Cursor::open(p));
}

HexMesh read_vtk_hex(Cursor c) {
  LegacyReader r(std::move(c));
  VtkData d = r.parse();
  return hex_from_vtk(r.cursor(), d);
}

PolyMesh2 read_vtu_poly(const path& p) {
  return read_vtu_poly(Cursor::open(p));
}

PolyMesh2 read_vtu_poly(Cursor c) {
  VtuReader r(std::move(c));
  VtkData d = r.parse();
  return poly_from_vtk(r.cursor(), d);
}

HexMesh read_vtu_hex(const path& p) {
  return read_vtu_hex(Cursor::open(p));
}

HexMesh read_vtu_hex(Cursor c) {
  VtuReader r(std::move(c));
  VtkData d = r.parse();
  return hex_from_vtk(r.cursor(), d);
}

VtuPiece read_vtu_hex_piece(const path& p) {
  VtuReader r(Cursor::open(p));
  VtkData d = r.parse();
  VtuPiece piece;
  for (const VtkArray& a : d.cell_arrays) piece.cell_array_names.push_back(a.name);
  for (VtkArray& a : d.point_arrays) {
    if (a.components == 1 && a.values.size() == d.x.size()) piece.point_arrays.emplace_back(a.name, a.values);
  }
  if (d.n_cells() == 0) {
    // An empty part (a rank without hexes): its groups and arrays, nothing in them.
    HexMesh& m = piece.mesh;
    if (d.face_group_names)
      for (const std::string& n : *d.face_group_names) m.surfaces.push_back({n, {}, {}, {}});
    m.block_names = std::move(d.block_names);
    for (const VtkArray& a : d.cell_arrays)
      if (a.name != "layer" && a.name != "block" && a.name != "face_group")
        m.cell_fields.push_back({a.name, {}});
    m.nodes = std::move(d.x);
    return piece;
  }
  piece.mesh = hex_from_vtk(r.cursor(), d);
  return piece;
}

void write_vtk_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o) {
  check_options(o);
  check_poly_mesh(m);
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  out.text("# vtk DataFile Version 3.0\nrigidsweep planar mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  legacy_points(out, m.points.size(),
                [&](std::size_t i) { return Vec3(m.points[i].x(), m.points[i].y(), 0.0); });
  std::size_t size = 0;
  for (const Face& f : m.faces) size += static_cast<std::size_t>(f.size()) + 1;
  out.print("CELLS {} {}\n", m.faces.size(), size);
  for (const Face& f : m.faces) {
    if (f.size() == 3) {
      out.print("3 {} {} {}\n", f[0], f[1], f[2]);
    } else {
      out.print("4 {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
  }
  out.print("CELL_TYPES {}\n", m.faces.size());
  for (const Face& f : m.faces) out.print("{}\n", f.size() == 3 ? kTriangle : kQuad);
  if (!m.point_ids.empty()) {
    out.print("POINT_DATA {}\nSCALARS point_id {} 1\nLOOKUP_TABLE default\n", m.points.size(),
              fits_int32(m.point_ids) ? "int" : "long");
    for (std::int64_t id : m.point_ids) out.print("{}\n", id);
  }
  if (!m.face_ids.empty()) {
    out.print("CELL_DATA {}\nSCALARS face_id {} 1\nLOOKUP_TABLE default\n", m.faces.size(),
              fits_int32(m.face_ids) ? "int" : "long");
    for (std::int64_t id : m.face_ids) out.print("{}\n", id);
  }
  out.flush();
  file.commit();
}

namespace {

/// Node k of hex c in VTK's order (second order: VTK's, from Gmsh's HexMesh::hexes2).
Index vtk_hex_node(const HexMesh& m, std::size_t c, int k) {
  return m.nodes_per_hex == 8
             ? m.hexes[c][static_cast<std::size_t>(k)]
             : m.hexes2[c][static_cast<std::size_t>(gmsh_of_vtk[static_cast<std::size_t>(k)])];
}

/// VTK_HEXAHEDRON 12, VTK_QUADRATIC_HEXAHEDRON 25, VTK_TRIQUADRATIC_HEXAHEDRON 29.
int vtk_hex_type(int nodes) {
  return nodes == 20 ? 25 : (nodes == 27 ? 29 : 12);
}

}  // namespace

void write_vtk_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o) {
  check_options(o);
  check_hex_mesh(m);
  const std::vector<CellArray> arrays = cell_arrays(m);
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  out.text("# vtk DataFile Version 3.0\nrigidsweep hex mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n");
  legacy_points(out, m.nodes.size(), [&](std::size_t i) { return m.nodes[i]; });
  const int per_hex = check_second_order(m) ? m.nodes_per_hex : 8;
  out.print("CELLS {} {}\n", m.hexes.size(), static_cast<std::size_t>(per_hex + 1) * m.hexes.size());
  for (std::size_t c = 0; c < m.hexes.size(); ++c) {
    out.print("{}", per_hex);
    for (int k = 0; k < per_hex; ++k) out.print(" {}", vtk_hex_node(m, c, k));
    out.text("\n");
  }
  out.print("CELL_TYPES {}\n", m.hexes.size());
  for (std::size_t i = 0; i < m.hexes.size(); ++i) out.print("{}\n", vtk_hex_type(per_hex));
  if (!arrays.empty()) out.print("CELL_DATA {}\n", m.hexes.size());
  for (const CellArray& a : arrays) {
    out.print("SCALARS {} {} 1\nLOOKUP_TABLE default\n", token_name(a.name, "field"),
              a.real ? "double" : "int");
    for (std::size_t i = 0; i < m.hexes.size(); ++i) {
      if (a.real) {
        out.real((*a.real)[i]);
        out.text("\n");
      } else {
        out.print("{}\n", (*a.integer)[i]);
      }
    }
  }
  out.flush();
  file.commit();
}

void write_vtu_poly(const path& p, const PolyMesh2& m, const MeshWriteOptions& o) {
  check_options(o);
  check_poly_mesh(m);
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  VtuSink sink(out, o);
  vtu_begin(sink, m.points.size(), m.faces.size());
  if (!m.point_ids.empty()) {
    out.text("      <PointData>\n");
    vtu_array(
        sink, "point_id", "Int64", m.points.size(), [&](std::size_t i) { out.print("{}", m.point_ids[i]); },
        [&](std::size_t i) { return m.point_ids[i]; });
    out.text("      </PointData>\n");
  }
  if (!m.face_ids.empty()) {
    out.text("      <CellData>\n");
    vtu_array(
        sink, "face_id", "Int64", m.faces.size(), [&](std::size_t i) { out.print("{}", m.face_ids[i]); },
        [&](std::size_t i) { return m.face_ids[i]; });
    out.text("      </CellData>\n");
  }
  vtu_points_cells(
      sink, m.points.size(), [&](std::size_t i) { return Vec3(m.points[i].x(), m.points[i].y(), 0.0); },
      m.faces.size(), [&](std::size_t c) { return m.faces[c].size(); },
      [&](std::size_t c, int k) { return std::int64_t{m.faces[c][k]}; },
      [&](std::size_t c) { return m.faces[c].size() == 3 ? kTriangle : kQuad; });
  vtu_end(sink);
  out.flush();
  file.commit();
}

void write_vtu_hex(const path& p, const HexMesh& m, const MeshWriteOptions& o, const MeshPart* part) {
  check_options(o);
  check_hex_mesh(m);
  std::vector<CellArray> arrays = cell_arrays(m);
  // An empty part cannot tell whether the mesh has layers and blocks (no hex to hold them): its
  // piece lists both, empty, so the master's arrays (from a part with hexes) are all found.
  static const std::vector<Index> no_values;
  if (part && m.hexes.empty()) {
    for (const char* name : {"block", "layer"})
      if (std::none_of(arrays.begin(), arrays.end(), [&](const CellArray& a) { return a.name == name; }))
        arrays.insert(arrays.begin(), CellArray{name, nullptr, &no_values});
  }
  // Face groups: their quads follow the hexes as VTK_QUAD cells, group after group; the cell
  // arrays give a quad the value of the hex it bounds, `face_group` its group (-1 for hexes).
  std::vector<std::string> group_names;
  std::vector<Index> owner;
  std::vector<Index> group_of;
  if (!m.surfaces.empty()) {
    if (std::any_of(arrays.begin(), arrays.end(), [](const CellArray& a) { return a.name == "face_group"; }))
      throw InvalidInputError("a cell field is named 'face_group', the VTU array of the face groups");
    for (const FaceGroup& g : m.surfaces) {
      if (g.name.find('\0') != std::string::npos)
        throw InvalidMeshError(fmt::format("face group name '{}' holds a NUL character", g.name));
      group_names.push_back(g.name);
      group_of.insert(group_of.end(), g.quads.size(), static_cast<Index>(group_names.size() - 1));
    }
    owner = face_group_owners(m);
  }
  const std::size_t nh = m.hexes.size();
  const std::size_t nc = nh + owner.size();
  std::vector<VtuNames> field_data;
  if (!m.block_names.empty()) field_data.push_back({"block_names", &m.block_names});
  if (!m.surfaces.empty()) field_data.push_back({"face_group_names", &group_names});
  // Cell c < nh is hex c; the quads after them, in group order.
  std::vector<const Quad*> quads;
  for (const FaceGroup& g : m.surfaces) {
    for (const Quad& q : g.quads) quads.push_back(&q);
  }
  auto hex_of = [&](std::size_t c) { return c < nh ? c : static_cast<std::size_t>(owner[c - nh]); };
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  VtuSink sink(out, o);
  vtu_begin(sink, m.nodes.size(), nc, field_data);
  if (part) {
    // A .pvtu piece: the global ids (docs/FORMATS.md "Partitioned output"); a quad gets its hex's.
    if (part->global_node.size() != m.nodes.size() || part->global_hex.size() != nh)
      throw InvalidInputError(
          fmt::format("part {}: {} global node ids for {} nodes, {} global hex ids for {} hexes", part->part,
                      part->global_node.size(), m.nodes.size(), part->global_hex.size(), nh));
    out.text("      <PointData>\n");
    vtu_array(
        sink, "GlobalNodeId", "Int64", m.nodes.size(),
        [&](std::size_t i) { out.print("{}", part->global_node[i]); },
        [&](std::size_t i) { return part->global_node[i]; });
    out.text("      </PointData>\n");
  }
  if (!arrays.empty() || !m.surfaces.empty() || part) {
    out.text("      <CellData>\n");
    for (const CellArray& a : arrays) {
      vtu_array(
          sink, a.name, a.real ? "Float64" : "Int32", nc,
          [&](std::size_t i) {
            if (a.real) {
              out.real((*a.real)[hex_of(i)]);
            } else {
              out.print("{}", (*a.integer)[hex_of(i)]);
            }
          },
          [&](std::size_t i) {
            return a.real ? (*a.real)[hex_of(i)] : static_cast<double>((*a.integer)[hex_of(i)]);
          });
    }
    if (!m.surfaces.empty()) {
      vtu_array(
          sink, "face_group", "Int32", nc,
          [&](std::size_t i) { out.print("{}", i < nh ? Index{-1} : group_of[i - nh]); },
          [&](std::size_t i) { return i < nh ? Index{-1} : group_of[i - nh]; });
    }
    if (part) {
      vtu_array(
          sink, "GlobalElementId", "Int64", nc,
          [&](std::size_t i) { out.print("{}", part->global_hex[hex_of(i)]); },
          [&](std::size_t i) { return part->global_hex[hex_of(i)]; });
    }
    out.text("      </CellData>\n");
  }
  // Second order: hexes 25/29 in VTK's order, the groups' quads as VTK_QUADRATIC_QUAD (23, 8 nodes)
  // or VTK_BIQUADRATIC_QUAD (28, 9), whose order is Gmsh's quad8/quad9.
  const bool order2 = check_second_order(m);
  const int per_hex = order2 ? m.nodes_per_hex : 8;
  const int per_quad = order2 ? (per_hex == 20 ? 8 : 9) : 4;
  std::vector<std::array<Index, 9>> quad9s;
  if (order2)
    for (const FaceGroup& g : m.surfaces)
      for (std::size_t i = 0; i < g.quads.size(); ++i) {
        const auto q = group_quad9(m, g, i);
        if (!q)
          throw InvalidMeshError(fmt::format(
              "face group '{}': quad {} is not a face of its hex, so its second-order nodes are unknown",
              g.name, i));
        quad9s.push_back(*q);
      }
  vtu_points_cells(
      sink, m.nodes.size(), [&](std::size_t i) { return m.nodes[i]; }, nc,
      [nh, per_hex, per_quad](std::size_t c) { return c < nh ? per_hex : per_quad; },
      [&](std::size_t c, int k) {
        if (c < nh) return std::int64_t{vtk_hex_node(m, c, k)};
        return std::int64_t{order2 ? quad9s[c - nh][static_cast<std::size_t>(k)]
                                   : (*quads[c - nh])[static_cast<std::size_t>(k)]};
      },
      [nh, per_hex, per_quad](std::size_t c) {
        return c < nh ? vtk_hex_type(per_hex) : (per_quad == 4 ? kQuad : (per_quad == 8 ? 23 : 28));
      });
  vtu_end(sink);
  out.flush();
  file.commit();
}

std::string vtu_appended_head(std::uint64_t np, std::uint64_t nc, const std::vector<std::string>& group_names,
                              const std::vector<std::pair<std::string, std::string>>& cell_arrays,
                              std::uint64_t connectivity) {
  // write_vtu_hex's XML, element for element, with every array reserved instead of encoded.
  std::ostringstream os(std::ios::binary);
  {
    MeshWriteOptions o;
    o.vtu_encoding = VtuEncoding::appended;
    Out out(os, o.precision);
    VtuSink sink(out, o);
    std::vector<VtuNames> field_data;
    if (!group_names.empty()) field_data.push_back({"face_group_names", &group_names});
    vtu_begin(sink, np, nc, field_data);
    const auto size_of = [](const std::string& type) -> std::uint64_t {
      return type == "Float64" || type == "Int64" ? 8 : (type == "Int32" ? 4 : 1);
    };
    out.text("      <CellData>\n");
    for (const auto& [name, type] : cell_arrays)
      sink.reserve("        ", fmt::format("type=\"{}\" Name=\"{}\"", type, xml_escape(name)),
                   nc * size_of(type));
    if (!group_names.empty()) sink.reserve("        ", "type=\"Int32\" Name=\"face_group\"", nc * 4);
    out.text("      </CellData>\n");
    out.text("      <Points>\n");
    sink.reserve("        ", "type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"", np * 24);
    out.text("      </Points>\n      <Cells>\n");
    sink.reserve("        ", "type=\"Int64\" Name=\"connectivity\"", connectivity * 8);
    sink.reserve("        ", "type=\"Int64\" Name=\"offsets\"", nc * 8);
    sink.reserve("        ", "type=\"UInt8\" Name=\"types\"", nc);
    out.text("      </Cells>\n");
    out.text("    </Piece>\n  </UnstructuredGrid>\n");
    out.text("  <AppendedData encoding=\"raw\">\n   _");
    out.flush();
  }
  return os.str();
}

std::string vtu_appended_tail() {
  return "\n  </AppendedData>\n</VTKFile>\n";
}

}  // namespace rigidsweep::io_detail
