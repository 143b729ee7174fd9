// Wavefront OBJ and OFF: planar tri/quad meshes (docs/FORMATS.md).
#include <algorithm>
#include <cmath>
#include <limits>
#include <rigidsweep/io/atomic_file.hpp>

#include "cursor.hpp"
#include "formats.hpp"

namespace rigidsweep::io_detail {

namespace {

constexpr std::int64_t kMaxIndex = std::numeric_limits<Index>::max();

/// Whitespace-separated words of a line with any '#' comment removed.
void split_words(std::string_view line, std::vector<std::string_view>& words) {
  words.clear();
  const std::size_t hash = line.find('#');
  if (hash != std::string_view::npos) line = line.substr(0, hash);
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() &&
           (line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == '\f' || line[i] == '\v'))
      ++i;
    const std::size_t b = i;
    while (i < line.size() &&
           !(line[i] == ' ' || line[i] == '\t' || line[i] == '\r' || line[i] == '\f' || line[i] == '\v'))
      ++i;
    if (i > b) words.push_back(line.substr(b, i - b));
  }
}

double coordinate(Cursor& c, std::int64_t line, std::string_view word, std::size_t axis) {
  auto v = parse_real(word);
  if (!v) c.fail(line, fmt::format("coordinate {} is not a number: {}", "xyz"[axis], shown(word)));
  if (!std::isfinite(*v))
    c.fail(line, fmt::format("coordinate {} is not finite ({})", "xyz"[axis], shown(word)));
  return *v;
}

}  // namespace

PolyMesh2 read_obj(const path& p) {
  return read_obj(Cursor::open(p));
}

PolyMesh2 read_obj(Cursor c) {
  std::vector<Vec3> x;
  std::vector<std::int64_t> lines;
  PolyMesh2 m;
  std::vector<std::string_view> w;
  std::string_view line;
  for (;;) {
    const std::int64_t ln = c.line();
    if (!c.next_line(line)) break;
    split_words(line, w);
    if (w.empty()) continue;
    const std::string_view kw = w[0];
    if (kw == "v") {
      if (w.size() < 3 || w.size() > 5) {
        c.fail(ln, fmt::format("a vertex needs x y [z [w]], found {} numbers", w.size() - 1));
      }
      if (x.size() >= static_cast<std::size_t>(kMaxIndex)) c.fail(ln, "too many vertices");
      Vec3 v(coordinate(c, ln, w[1], 0), coordinate(c, ln, w[2], 1),
             w.size() > 3 ? coordinate(c, ln, w[3], 2) : 0.0);
      x.push_back(v);
      lines.push_back(ln);
    } else if (kw == "f") {
      const std::size_t n = w.size() - 1;
      if (n < 3 || n > 4) {
        c.fail(ln, fmt::format("a face with {} vertices: only triangles and quads are supported", n));
      }
      Face f;
      for (std::size_t k = 0; k < n; ++k) {
        const std::string_view ref = w[k + 1].substr(0, w[k + 1].find('/'));
        auto r = parse_int(ref);
        if (!r) c.fail(ln, fmt::format("vertex reference {} is not an integer", shown(w[k + 1])));
        const auto nv = static_cast<std::int64_t>(x.size());
        std::int64_t idx = *r > 0 ? *r - 1 : nv + *r;  // negative: relative to the last vertex
        if (*r == 0) c.fail(ln, "vertex reference 0 (OBJ indices start at 1)");
        if (idx < 0 || idx >= nv) {
          c.fail(ln,
                 fmt::format("vertex reference {} is out of range: {} vertices are defined so far", *r, nv));
        }
        f[static_cast<int>(k)] = static_cast<Index>(idx);
      }
      if (m.faces.size() >= static_cast<std::size_t>(kMaxIndex)) c.fail(ln, "too many faces");
      m.faces.push_back(f);
    }
    // Everything else (vt, vn, g, o, s, usemtl, mtllib, l, p...) carries nothing a planar mesh needs;
    // but a word that is no OBJ keyword at all (binary bytes, a stray byte-order mark) is garbage,
    // not a statement to skip.
    else if (!std::all_of(kw.begin(), kw.end(), [](char ch) {
               return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                      ch == '_';
             })) {
      c.fail(ln,
             fmt::format("{} is not an OBJ statement (binary data or a stray byte-order mark?)", shown(kw)));
    }
  }
  if (x.empty()) c.fail(0, "no vertices ('v' lines) in the file");
  m.points = planar_points(x, lines, {}, c.label());
  return m;
}

PolyMesh2 read_off(const path& p) {
  return read_off(Cursor::open(p));
}

PolyMesh2 read_off(Cursor c) {
  std::vector<std::string_view> w;
  std::string_view line;
  std::int64_t ln = 0;
  // The next line with content (comments and blank lines skipped), split into words.
  // `what`, `i` and `n` make the end-of-file message ("vertex 3 of 10"); formatted only then.
  auto next_content = [&](const char* what, std::int64_t i = -1, std::int64_t n = 0) {
    for (;;) {
      ln = c.line();
      if (!c.next_line(line)) c.fail_eof(i < 0 ? std::string(what) : fmt::format("{} {} of {}", what, i, n));
      split_words(line, w);
      if (!w.empty()) return;
    }
  };
  next_content("the OFF header");
  const std::string head(w[0]);
  const bool off_family = head.size() >= 3 && head.compare(head.size() - 3, 3, "OFF") == 0;
  if (!off_family)
    c.fail(ln, fmt::format("not an OFF file: the first word is {}, expected 'OFF'", shown(w[0])));
  if (head.find('4') != std::string::npos || head.find('n') != std::string::npos) {
    c.fail(ln, fmt::format("{} (other than 3-D) files are not supported", shown(w[0])));
  }
  for (std::size_t k = 1; k < w.size(); ++k) {
    if (lower(w[k]) == "binary") c.fail(ln, "binary OFF is not supported");
  }
  std::vector<std::string_view> counts(w.begin() + 1, w.end());
  std::int64_t counts_line = ln;
  if (counts.empty()) {
    next_content("the vertex and face counts");
    counts = w;
    counts_line = ln;
  }
  if (counts.size() < 2) c.fail(counts_line, "expected the counts 'vertices faces [edges]'");
  auto count = [&](std::string_view s, const char* what) {
    auto v = parse_int(s);
    if (!v) c.fail(counts_line, fmt::format("the {} count is not an integer: {}", what, shown(s)));
    if (*v < 0 || *v > kMaxIndex)
      c.fail(counts_line, fmt::format("the {} count {} is out of range", what, *v));
    return *v;
  };
  const std::int64_t nv = count(counts[0], "vertex");
  const std::int64_t nf = count(counts[1], "face");
  if (nv == 0) c.fail(counts_line, "the file declares no vertices");

  std::vector<Vec3> x;
  std::vector<std::int64_t> lines;
  x.reserve(c.reserve_hint(nv, 6));
  lines.reserve(c.reserve_hint(nv, 6));
  for (std::int64_t i = 0; i < nv; ++i) {
    next_content("vertex", i, nv);
    if (w.size() < 3) c.fail(ln, fmt::format("vertex {} needs x y z, found {} numbers", i, w.size()));
    x.emplace_back(coordinate(c, ln, w[0], 0), coordinate(c, ln, w[1], 1), coordinate(c, ln, w[2], 2));
    lines.push_back(ln);
  }
  PolyMesh2 m;
  m.faces.reserve(c.reserve_hint(nf, 6));
  for (std::int64_t f = 0; f < nf; ++f) {
    next_content("face", f, nf);
    auto k = parse_int(w[0]);
    if (!k) c.fail(ln, fmt::format("face {}: the vertex count is not an integer: {}", f, shown(w[0])));
    if (*k < 3 || *k > 4)
      c.fail(ln, fmt::format("face {} has {} vertices: only triangles and quads are supported", f, *k));
    if (w.size() < static_cast<std::size_t>(*k) + 1) {
      c.fail(ln, fmt::format("face {} lists {} of its {} vertices", f, w.size() - 1, *k));
    }
    Face face;
    for (int j = 0; j < *k; ++j) {
      auto v = parse_int(w[static_cast<std::size_t>(j) + 1]);
      if (!v)
        c.fail(ln, fmt::format("face {}: vertex {} is not an integer", f,
                               shown(w[static_cast<std::size_t>(j) + 1])));
      if (*v < 0 || *v >= nv) c.fail(ln, fmt::format("face {}: vertex {} is outside 0..{}", f, *v, nv - 1));
      face[j] = static_cast<Index>(*v);
    }
    m.faces.push_back(face);
  }
  // Data after the declared faces means the counts are wrong: say so rather than drop it.
  for (;;) {
    ln = c.line();
    if (!c.next_line(line)) break;
    split_words(line, w);
    if (!w.empty())
      c.fail(ln,
             fmt::format("data after the {} faces the header declares (line {}): the face count is wrong or "
                         "the file has extra lines",
                         nf, counts_line));
  }
  m.points = planar_points(x, lines, {}, c.label());
  return m;
}

void write_obj(const path& p, const PolyMesh2& m, const MeshWriteOptions& o) {
  check_poly_mesh(m);
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  out.print("# rigidsweep planar mesh: {} vertices, {} faces (z = 0)\n", m.n_vertices(), m.n_faces());
  for (const Vec2& v : m.points) {
    out.text("v ");
    out.real(v.x());
    out.text(" ");
    out.real(v.y());
    out.text(" 0\n");
  }
  for (const Face& f : m.faces) {
    if (f.size() == 3) {
      out.print("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    } else {
      out.print("f {} {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1, f[3] + 1);
    }
  }
  out.flush();
  file.commit();
}

void write_off(const path& p, const PolyMesh2& m, const MeshWriteOptions& o) {
  check_poly_mesh(m);
  AtomicFile file(p);
  Out out(file.stream(), o.precision);
  // No comment line: several OFF readers (Gmsh's among them) reject comments.
  out.print("OFF\n{} {} 0\n", m.n_vertices(), m.n_faces());
  for (const Vec2& v : m.points) {
    out.real(v.x());
    out.text(" ");
    out.real(v.y());
    out.text(" 0\n");
  }
  for (const Face& f : m.faces) {
    if (f.size() == 3) {
      out.print("3 {} {} {}\n", f[0], f[1], f[2]);
    } else {
      out.print("4 {} {} {} {}\n", f[0], f[1], f[2], f[3]);
    }
  }
  out.flush();
  file.commit();
}

}  // namespace rigidsweep::io_detail
