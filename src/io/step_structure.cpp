// The product structure of a STEP file, read from its ISO 10303-21 text (docs/CAD_SWEEP.md,
// stage 1 "Names without Gmsh's labels"). One pass indexes the entity instances; the entities on
// the paths PRODUCT_DEFINITION -> representation -> solid -> vertices and NAUO -> placement are
// parsed on demand. Anything outside what is understood sets `unsupported` rather than guessing.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cctype>
#include <cmath>
#include <functional>
#include <optional>
#include <rigidsweep/error.hpp>
#include <rigidsweep/io/step_structure.hpp>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "cursor.hpp"

namespace rigidsweep {
namespace {

// A parameter value of an entity instance (ISO 10303-21 §12.2).
struct Val {
  enum class K { ref, number, string, enumeration, list, unset, derived, typed };
  K k = K::unset;
  std::int64_t ref = 0;
  double number = 0.0;
  std::string text;  // string (unquoted), enumeration (without dots), typed: its keyword
  bool escaped = false;
  std::vector<Val> items;  // list; typed: its parameters
};

struct Record {
  std::int64_t id = 0;
  std::size_t begin = 0, end = 0;  // the text after '=' up to the ';'
  std::int64_t line = 0;
  std::string_view type;  // "" for a complex instance
};

// Raised when the file is well formed but holds something this reader does not follow.
struct Unsupported {
  std::string why;
};

[[noreturn]] void unsupported(std::string why) {
  throw Unsupported{std::move(why)};
}

bool is_keyword_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
}

// Entity types that carry shapes, styles or names this reader does not follow: a file with one of
// them is read by Gmsh's labels instead (OpenCASCADE may name or colour sub-shapes from them).
const std::unordered_set<std::string_view>& refused_types() {
  static const std::unordered_set<std::string_view> s{"STYLED_ITEM",
                                                      "OVER_RIDING_STYLED_ITEM",
                                                      "MAPPED_ITEM",
                                                      "REPRESENTATION_MAP",
                                                      "SHELL_BASED_SURFACE_MODEL",
                                                      "FACE_BASED_SURFACE_MODEL",
                                                      "GEOMETRIC_SET",
                                                      "GEOMETRIC_CURVE_SET",
                                                      "FACETED_BREP",
                                                      "MATERIAL_DESIGNATION",
                                                      "PRESENTATION_LAYER_ASSIGNMENT",
                                                      "SPECIFIED_HIGHER_USAGE_OCCURRENCE",
                                                      "ASSEMBLY_COMPONENT_USAGE",
                                                      "PROMISSORY_USAGE_OCCURRENCE",
                                                      "MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
                                                      "NON_MANIFOLD_SURFACE_SHAPE_REPRESENTATION",
                                                      "FACETED_BREP_SHAPE_REPRESENTATION",
                                                      "GEOMETRICALLY_BOUNDED_SURFACE_SHAPE_REPRESENTATION",
                                                      "GEOMETRICALLY_BOUNDED_WIREFRAME_SHAPE_REPRESENTATION",
                                                      "EDGE_BASED_WIREFRAME_MODEL",
                                                      "SHELL_BASED_WIREFRAME_MODEL",
                                                      "TESSELLATED_SHAPE_REPRESENTATION",
                                                      "TESSELLATED_SOLID",
                                                      "TESSELLATED_SHELL",
                                                      "TRIANGULATED_FACE",
                                                      "COMPLEX_TRIANGULATED_FACE",
                                                      "SHAPE_ASPECT"};
  return s;
}

// A rigid placement x -> R x + t.
struct Placement {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  Vec3 t = Vec3::Zero();
  Vec3 operator()(const Vec3& x) const { return r * x + t; }
  Placement then_inner(const Placement& inner) const { return {r * inner.r, r * inner.t + t}; }
};

class Reader {
public:
  Reader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {}

  StepStructure run() {
    index();
    StepStructure out;
    if (!refused_.empty()) {
      out.unsupported = refused_;
      return out;
    }
    try {
      structure(out);
    } catch (const Unsupported& u) {
      out.solids.clear();
      out.unsupported = u.why;
    }
    return out;
  }

private:
  std::string_view text_;
  std::string file_;
  std::vector<Record> records_;
  std::unordered_map<std::int64_t, std::size_t> index_;
  std::unordered_map<std::int64_t, Val> parsed_;
  std::vector<std::int64_t> pds_, nauos_, sdrs_, cdsrs_, rrs_;
  std::string refused_;
  mutable int depth_ = 0;

  // ---- the text ----
  [[noreturn]] void fail(std::int64_t line, const std::string& what) const {
    throw ParseError(file_, line, what);
  }

  // Skips blanks and comments from p; returns the new position (counting lines).
  std::size_t skip(std::size_t p, std::int64_t& line) const {
    while (p < text_.size()) {
      const char c = text_[p];
      if (c == '\n') {
        ++line, ++p;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v') {
        ++p;
      } else if (c == '/' && p + 1 < text_.size() && text_[p + 1] == '*') {
        const std::int64_t at = line;
        const std::size_t e = text_.find("*/", p + 2);
        if (e == std::string_view::npos) fail(at, "a comment that is never closed (no '*/')");
        line += std::count(text_.begin() + static_cast<std::ptrdiff_t>(p),
                           text_.begin() + static_cast<std::ptrdiff_t>(e), '\n');
        p = e + 2;
      } else {
        break;
      }
    }
    return p;
  }

  // From p (inside a record), the position of the ';' that ends it: strings, comments and
  // parentheses are skipped over. Counts lines.
  std::size_t record_end(std::size_t p, std::int64_t& line, std::int64_t start_line) const {
    int depth = 0;
    while (true) {
      p = skip(p, line);
      if (p >= text_.size()) fail(start_line, "the record never ends (no ';' before the end of the file)");
      const char c = text_[p];
      if (c == '\'') {
        const std::int64_t at = line;
        ++p;
        while (true) {
          if (p >= text_.size()) fail(at, "a string that is never closed (no closing quote)");
          if (text_[p] == '\n') ++line;
          if (text_[p] == '\'') {
            if (p + 1 < text_.size() && text_[p + 1] == '\'') {
              p += 2;
              continue;
            }
            ++p;
            break;
          }
          ++p;
        }
      } else if (c == '(') {
        ++depth, ++p;
      } else if (c == ')') {
        if (--depth < 0) fail(line, "a ')' without its '('");
        ++p;
      } else if (c == ';') {
        if (depth != 0) fail(line, fmt::format("';' inside parentheses ({} not closed)", depth));
        return p;
      } else {
        ++p;
      }
    }
  }

  // Reads the keyword at p (letters, digits, '_', '-').
  std::string_view keyword(std::size_t& p) const {
    const std::size_t b = p;
    while (p < text_.size() && is_keyword_char(text_[p])) ++p;
    return text_.substr(b, p - b);
  }

  void index() {
    std::int64_t line = 1;
    std::size_t p = skip(0, line);
    std::size_t q = p;
    if (keyword(q) != "ISO-10303-21")
      fail(line, "not an ISO 10303-21 (STEP) file: it does not start with 'ISO-10303-21;'");
    p = skip(q, line);
    if (p >= text_.size() || text_[p] != ';') fail(line, "expected ';' after ISO-10303-21");
    ++p;
    bool in_data = false, ended = false;
    std::unordered_set<std::string_view> kinds_seen;
    while (true) {
      p = skip(p, line);
      if (p >= text_.size()) break;
      const std::int64_t at = line;
      if (text_[p] == '#') {
        if (!in_data) fail(at, "an entity instance outside the DATA section");
        ++p;
        const std::size_t b = p;
        while (p < text_.size() && text_[p] >= '0' && text_[p] <= '9') ++p;
        const auto id = io_detail::parse_int(text_.substr(b, p - b));
        if (!id || *id <= 0) fail(at, "expected an entity name '#N' with N a positive integer");
        p = skip(p, line);
        if (p >= text_.size() || text_[p] != '=') fail(line, fmt::format("expected '=' after #{}", *id));
        p = skip(p + 1, line);
        Record r;
        r.id = *id;
        r.begin = p;
        r.line = line;
        if (p < text_.size() && text_[p] != '(') {
          std::size_t k = p;
          r.type = keyword(k);
          if (r.type.empty()) fail(line, fmt::format("#{}: expected an entity type or '(' after '='", *id));
        }
        p = record_end(p, line, at);
        r.end = p;
        ++p;
        if (!index_.emplace(r.id, records_.size()).second)
          fail(at, fmt::format("#{} is defined twice", r.id));
        records_.push_back(r);
        note(records_.back());
        continue;
      }
      std::size_t k = p;
      const std::string_view word = keyword(k);
      if (word.empty()) fail(at, fmt::format("unexpected '{}'", text_[p]));
      if (word == "END-ISO-10303-21") {
        ended = true;
        break;
      }
      if (word == "ENDSEC") {
        in_data = false;
        p = skip(k, line);
        if (p >= text_.size() || text_[p] != ';') fail(line, "expected ';' after ENDSEC");
        ++p;
        continue;
      }
      if (word == "DATA") in_data = true;
      // HEADER; DATA; DATA(...); or a header entity FILE_NAME(...);
      p = record_end(k, line, at) + 1;
    }
    if (!ended) fail(line, "the file ends without 'END-ISO-10303-21;'");
  }

  void note(const Record& r) {
    const std::string_view t = r.type;
    if (t.empty()) {
      // A complex instance: its parts' keywords decide.
      const Val& v = body(r.id);
      for (const Val& part : v.items) {
        if (refused_types().count(part.text) && refused_.empty())
          refused_ = fmt::format("#{} is a {} (line {})", r.id, part.text, r.line);
        if (part.text == "REPRESENTATION_RELATIONSHIP") rrs_.push_back(r.id);
      }
      return;
    }
    if (t == "PRODUCT_DEFINITION" || t == "PRODUCT_DEFINITION_WITH_ASSOCIATED_DOCUMENTS")
      pds_.push_back(r.id);
    else if (t == "NEXT_ASSEMBLY_USAGE_OCCURRENCE")
      nauos_.push_back(r.id);
    else if (t == "SHAPE_DEFINITION_REPRESENTATION")
      sdrs_.push_back(r.id);
    else if (t == "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION")
      cdsrs_.push_back(r.id);
    else if (t == "SHAPE_REPRESENTATION_RELATIONSHIP" || t == "REPRESENTATION_RELATIONSHIP")
      rrs_.push_back(r.id);
    else if (refused_types().count(t) && refused_.empty())
      refused_ = fmt::format("#{} is a {} (line {})", r.id, t, r.line);
  }

  // ---- values ----
  Val value(std::size_t& p, std::int64_t& line) const {
    p = skip(p, line);
    if (p >= text_.size()) fail(line, "unexpected end of the file inside a record");
    Val v;
    const char c = text_[p];
    if (c == '#') {
      ++p;
      const std::size_t b = p;
      while (p < text_.size() && text_[p] >= '0' && text_[p] <= '9') ++p;
      const auto id = io_detail::parse_int(text_.substr(b, p - b));
      if (!id) fail(line, "expected a reference '#N'");
      v.k = Val::K::ref;
      v.ref = *id;
    } else if (c == '\'') {
      v.k = Val::K::string;
      ++p;
      while (true) {
        if (p >= text_.size()) fail(line, "a string that is never closed");
        const char d = text_[p];
        if (d == '\'') {
          if (p + 1 < text_.size() && text_[p + 1] == '\'') {
            v.text.push_back('\'');
            p += 2;
            continue;
          }
          ++p;
          break;
        }
        if (d == '\n') ++line;
        if (d == '\\') v.escaped = true;
        if (d != '\n' && d != '\r') v.text.push_back(d);  // a line break inside a string is not part of it
        ++p;
      }
    } else if (c == '"') {
      const std::size_t e = text_.find('"', p + 1);
      if (e == std::string_view::npos) fail(line, "a binary value that is never closed");
      v.k = Val::K::string;
      v.escaped = true;
      p = e + 1;
    } else if (c == '.') {
      const std::size_t e = text_.find('.', p + 1);
      if (e == std::string_view::npos) fail(line, "an enumeration that is never closed");
      v.k = Val::K::enumeration;
      v.text = std::string(text_.substr(p + 1, e - p - 1));
      p = e + 1;
    } else if (c == '$') {
      ++p;
    } else if (c == '*') {
      v.k = Val::K::derived;
      ++p;
    } else if (c == '(') {
      v.k = Val::K::list;
      v.items = list(p, line);
    } else if (c == '+' || c == '-' || (c >= '0' && c <= '9')) {
      const std::size_t b = p;
      ++p;
      while (p < text_.size() &&
             (std::isalnum(static_cast<unsigned char>(text_[p])) || text_[p] == '.' ||
              ((text_[p] == '+' || text_[p] == '-') && (text_[p - 1] == 'E' || text_[p - 1] == 'e'))))
        ++p;
      const auto x = io_detail::parse_real(text_.substr(b, p - b));
      if (!x) fail(line, fmt::format("'{}' is not a number", text_.substr(b, p - b)));
      v.k = Val::K::number;
      v.number = *x;
    } else if (is_keyword_char(c)) {
      v.k = Val::K::typed;
      v.text = std::string(keyword(p));
      p = skip(p, line);
      if (p >= text_.size() || text_[p] != '(') fail(line, fmt::format("expected '(' after {}", v.text));
      v.items = list(p, line);
    } else {
      fail(line, fmt::format("unexpected '{}' in a record", c));
    }
    return v;
  }

  // A parenthesised, comma-separated list starting at p ('(').
  std::vector<Val> list(std::size_t& p, std::int64_t& line) const {
    // Parameters nest a few levels (a list of lists of numbers); far deeper is not STEP.
    struct Depth {
      int& d;
      explicit Depth(int& x) : d(x) { ++d; }
      ~Depth() { --d; }
    } guard(depth_);
    if (depth_ > 32) fail(line, "lists nested more than 32 deep");
    std::vector<Val> items;
    ++p;
    p = skip(p, line);
    if (p < text_.size() && text_[p] == ')') {
      ++p;
      return items;
    }
    while (true) {
      items.push_back(value(p, line));
      p = skip(p, line);
      if (p >= text_.size()) fail(line, "unexpected end of the file inside a list");
      if (text_[p] == ',') {
        ++p;
        continue;
      }
      if (text_[p] == ')') {
        ++p;
        return items;
      }
      fail(line, fmt::format("expected ',' or ')' in a list, found '{}'", text_[p]));
    }
  }

  const Record& record(std::int64_t id, std::int64_t from) const {
    const auto it = index_.find(id);
    if (it == index_.end()) {
      const auto f = index_.find(from);
      fail(f == index_.end() ? 0 : records_[f->second].line,
           fmt::format("#{} refers to #{}, which is not defined", from, id));
    }
    return records_[it->second];
  }

  // A simple instance: a typed value; a complex one: a list of typed values (its parts).
  const Val& body(std::int64_t id, std::int64_t from = 0) {
    if (const auto it = parsed_.find(id); it != parsed_.end()) return it->second;
    const Record& r = from == 0 ? records_[index_.at(id)] : record(id, from);
    std::size_t p = r.begin;
    std::int64_t line = r.line;
    Val v;
    if (r.type.empty()) {
      v.k = Val::K::list;
      ++p;
      while (true) {
        p = skip(p, line);
        if (p >= r.end) fail(line, fmt::format("#{}: a complex instance without its closing ')'", id));
        if (text_[p] == ')') break;
        Val part = value(p, line);
        if (part.k != Val::K::typed)
          fail(line, fmt::format("#{}: a complex instance holds only TYPE(...) parts", id));
        v.items.push_back(std::move(part));
      }
      ++p;
    } else {
      v = value(p, line);
    }
    p = skip(p, line);
    if (p != r.end) fail(line, fmt::format("#{}: unexpected text before the ';'", id));
    return parsed_.emplace(id, std::move(v)).first->second;
  }

  std::string_view type_of(std::int64_t id, std::int64_t from) { return record(id, from).type; }

  // The parameters of `id` as a `type` (a simple instance of that type, or that part of a complex
  // instance); nullptr if it is neither.
  const std::vector<Val>* as(std::int64_t id, std::string_view type, std::int64_t from) {
    const Val& v = body(id, from);
    if (v.k == Val::K::typed) return v.text == type ? &v.items : nullptr;
    for (const Val& part : v.items)
      if (part.text == type) return &part.items;
    return nullptr;
  }
  const std::vector<Val>& args(std::int64_t id, std::string_view type, std::int64_t from) {
    const auto* a = as(id, type, from);
    if (!a) unsupported(fmt::format("#{} is not a {} (line {})", id, type, record(id, from).line));
    return *a;
  }
  const Val& arg(const std::vector<Val>& a, std::size_t i, std::int64_t id) {
    if (i >= a.size())
      fail(record(id, 0).line,
           fmt::format("#{}: expected at least {} parameters, found {}", id, i + 1, a.size()));
    return a[i];
  }
  std::int64_t ref(const std::vector<Val>& a, std::size_t i, std::int64_t id) {
    const Val& v = arg(a, i, id);
    if (v.k != Val::K::ref)
      fail(record(id, 0).line, fmt::format("#{}: parameter {} should be a reference", id, i + 1));
    record(v.ref, id);
    return v.ref;
  }
  const std::vector<Val>& items(const std::vector<Val>& a, std::size_t i, std::int64_t id) {
    const Val& v = arg(a, i, id);
    if (v.k != Val::K::list)
      fail(record(id, 0).line, fmt::format("#{}: parameter {} should be a list", id, i + 1));
    return v.items;
  }
  std::int64_t item_ref(const Val& v, std::int64_t id) {
    if (v.k != Val::K::ref)
      fail(record(id, 0).line, fmt::format("#{}: a list item should be a reference", id));
    record(v.ref, id);
    return v.ref;
  }

  // ---- products ----
  std::string product_name(std::int64_t pd) {
    const std::string_view t = type_of(pd, 0);
    const auto& a = args(pd, t, 0);
    const std::int64_t f = ref(a, 2, pd);
    const std::string_view ft = type_of(f, pd);
    if (ft != "PRODUCT_DEFINITION_FORMATION" && ft != "PRODUCT_DEFINITION_FORMATION_WITH_SPECIFIED_SOURCE")
      unsupported(fmt::format("#{}: the formation #{} is a {}", pd, f, ft));
    const std::int64_t product = ref(args(f, ft, pd), 2, f);
    const auto& p = args(product, "PRODUCT", f);
    // OpenCASCADE names a part by its PRODUCT's name, or by its id when the name is blank.
    auto useful = [](const Val& v) {
      return v.k == Val::K::string && v.text.find_last_not_of(" \t") != std::string::npos;
    };
    const Val& name = arg(p, 1, product);
    const Val& chosen = useful(name) ? name : arg(p, 0, product);
    if (chosen.k != Val::K::string) return {};
    if (chosen.escaped) unsupported(fmt::format("#{}: a name with escaped characters", product));
    return chosen.text;
  }

  // ---- units ----
  std::unordered_map<std::int64_t, double> factor_of_context_;

  double unit_to_mm(std::int64_t unit, std::int64_t from, int depth = 0) {
    if (depth > 8) unsupported("units defined in a loop");
    if (as(unit, "LENGTH_UNIT", from) == nullptr) unsupported(fmt::format("#{} is not a length unit", unit));
    if (const auto* si = as(unit, "SI_UNIT", from)) {
      const Val& prefix = arg(*si, 0, unit);
      const Val& name = arg(*si, 1, unit);
      if (name.k != Val::K::enumeration || name.text != "METRE")
        unsupported(fmt::format("#{}: an SI length unit not in metres", unit));
      if (prefix.k == Val::K::unset) return 1000.0;
      static const std::unordered_map<std::string, double> prefixes{
          {"KILO", 1e6},   {"HECTO", 1e5}, {"DECA", 1e4},   {"DECI", 100.0},
          {"CENTI", 10.0}, {"MILLI", 1.0}, {"MICRO", 1e-3}, {"NANO", 1e-6}};
      const auto it = prefixes.find(prefix.text);
      if (prefix.k != Val::K::enumeration || it == prefixes.end())
        unsupported(fmt::format("#{}: the SI prefix {}", unit, prefix.text));
      return it->second;
    }
    if (const auto* cb = as(unit, "CONVERSION_BASED_UNIT", from)) {
      const std::int64_t m = ref(*cb, 1, unit);
      const auto* mw = as(m, "LENGTH_MEASURE_WITH_UNIT", unit);
      if (!mw || mw->empty()) mw = as(m, "MEASURE_WITH_UNIT", unit);
      if (!mw) unsupported(fmt::format("#{}: the conversion factor #{} is not a measure with unit", unit, m));
      const Val& value = arg(*mw, 0, m);
      double x = 0.0;
      if (value.k == Val::K::number)
        x = value.number;
      else if (value.k == Val::K::typed && value.items.size() == 1 && value.items[0].k == Val::K::number)
        x = value.items[0].number;
      else
        unsupported(fmt::format("#{}: a conversion factor that is not a number", m));
      return x * unit_to_mm(ref(*mw, 1, m), m, depth + 1);
    }
    unsupported(fmt::format("#{}: a length unit neither SI nor conversion based", unit));
  }

  double context_to_mm(std::int64_t ctx, std::int64_t from) {
    if (const auto it = factor_of_context_.find(ctx); it != factor_of_context_.end()) return it->second;
    const auto* g = as(ctx, "GLOBAL_UNIT_ASSIGNED_CONTEXT", from);
    if (!g) unsupported(fmt::format("#{}: a representation context without units", ctx));
    std::optional<double> f;
    for (const Val& u : items(*g, 0, ctx)) {
      const std::int64_t unit = item_ref(u, ctx);
      if (as(unit, "LENGTH_UNIT", ctx) == nullptr) continue;
      if (f) unsupported(fmt::format("#{}: two length units", ctx));
      f = unit_to_mm(unit, ctx);
    }
    if (!f || !(*f > 0.0) || !std::isfinite(*f)) unsupported(fmt::format("#{}: no length unit", ctx));
    factor_of_context_[ctx] = *f;
    return *f;
  }

  // ---- representations and solids ----
  struct RepSolid {
    std::int64_t solid = 0;
    double to_mm = 1.0;
  };
  struct LocalSolid {
    std::vector<Vec3> vertices;  // in the file's units
    std::size_t faces = 0;
  };
  std::unordered_map<std::int64_t, LocalSolid> solids_;

  const std::vector<Val>& rep_args(std::int64_t rep, std::int64_t from) {
    const std::string_view t = type_of(rep, from);
    if (t != "SHAPE_REPRESENTATION" && t != "ADVANCED_BREP_SHAPE_REPRESENTATION")
      unsupported(fmt::format("#{}: a {} (line {})", rep, t.empty() ? "complex representation" : t,
                              record(rep, from).line));
    return args(rep, t, from);
  }

  void rep_solids(std::int64_t rep, std::vector<RepSolid>& out) {
    const auto& a = rep_args(rep, 0);
    double to_mm = 0.0;
    for (const Val& it : items(a, 1, rep)) {
      const std::int64_t item = item_ref(it, rep);
      const std::string_view t = type_of(item, rep);
      if (t == "AXIS2_PLACEMENT_3D") continue;
      if (t != "MANIFOLD_SOLID_BREP" && t != "BREP_WITH_VOIDS")
        unsupported(fmt::format("#{}: a {} in the shape representation #{}", item,
                                t.empty() ? "complex instance" : t, rep));
      if (to_mm == 0.0) to_mm = context_to_mm(ref(a, 2, rep), rep);
      out.push_back({item, to_mm});
    }
  }

  const LocalSolid& solid(std::int64_t id) {
    if (const auto it = solids_.find(id); it != solids_.end()) return it->second;
    LocalSolid s;
    std::set<std::int64_t> faces, vertices;
    std::vector<std::int64_t> shells;
    const std::string_view t = type_of(id, 0);
    const auto& a = args(id, t, 0);
    shells.push_back(ref(a, 1, id));
    if (t == "BREP_WITH_VOIDS")
      for (const Val& v : items(a, 2, id)) shells.push_back(item_ref(v, id));
    for (std::int64_t sh : shells) {
      if (const auto* o = as(sh, "ORIENTED_CLOSED_SHELL", id)) sh = ref(*o, 2, sh);
      for (const Val& fv : items(args(sh, "CLOSED_SHELL", id), 1, sh)) {
        std::int64_t f = item_ref(fv, sh);
        if (const auto* o = as(f, "ORIENTED_FACE", sh)) f = ref(*o, 2, f);
        const std::string_view ft = type_of(f, sh);
        if (ft != "ADVANCED_FACE" && ft != "FACE_SURFACE")
          unsupported(fmt::format("#{}: a {} in a shell", f, ft));
        if (!faces.insert(f).second) continue;
        for (const Val& bv : items(args(f, ft, sh), 1, f)) {
          const std::int64_t b = item_ref(bv, f);
          const std::string_view bt = type_of(b, f);
          if (bt != "FACE_BOUND" && bt != "FACE_OUTER_BOUND")
            unsupported(fmt::format("#{}: a {} as a face bound", b, bt));
          const std::int64_t loop = ref(args(b, bt, f), 1, b);
          if (const auto* vl = as(loop, "VERTEX_LOOP", b)) {
            vertices.insert(ref(*vl, 1, loop));
            continue;
          }
          for (const Val& ev : items(args(loop, "EDGE_LOOP", b), 1, loop)) {
            std::int64_t e = item_ref(ev, loop);
            for (int k = 0; k < 4; ++k) {
              const auto* oe = as(e, "ORIENTED_EDGE", loop);
              if (!oe) break;
              e = ref(*oe, 3, e);
            }
            const auto& ec = args(e, "EDGE_CURVE", loop);
            vertices.insert(ref(ec, 1, e));
            vertices.insert(ref(ec, 2, e));
          }
        }
      }
    }
    s.faces = faces.size();
    for (std::int64_t v : vertices) {
      const std::int64_t pt = ref(args(v, "VERTEX_POINT", 0), 1, v);
      s.vertices.push_back(point(pt, v));
    }
    return solids_.emplace(id, std::move(s)).first->second;
  }

  Vec3 point(std::int64_t pt, std::int64_t from) {
    const auto& c = items(args(pt, "CARTESIAN_POINT", from), 1, pt);
    if (c.size() != 3) unsupported(fmt::format("#{}: a point with {} coordinates", pt, c.size()));
    Vec3 x;
    for (int k = 0; k < 3; ++k) {
      if (c[static_cast<std::size_t>(k)].k != Val::K::number)
        fail(record(pt, 0).line, fmt::format("#{}: a coordinate that is not a number", pt));
      x[k] = c[static_cast<std::size_t>(k)].number;
    }
    return x;
  }

  Vec3 direction(const Val& v, std::int64_t from, const Vec3& fallback) {
    if (v.k == Val::K::unset) return fallback;
    if (v.k != Val::K::ref)
      fail(record(from, 0).line, fmt::format("#{}: a direction should be a reference", from));
    const auto& r = items(args(v.ref, "DIRECTION", from), 1, v.ref);
    if (r.size() != 3) unsupported(fmt::format("#{}: a direction with {} ratios", v.ref, r.size()));
    Vec3 d;
    for (int k = 0; k < 3; ++k) {
      if (r[static_cast<std::size_t>(k)].k != Val::K::number)
        fail(record(v.ref, 0).line, fmt::format("#{}: a ratio that is not a number", v.ref));
      d[k] = r[static_cast<std::size_t>(k)].number;
    }
    return d;
  }

  // The frame of an AXIS2_PLACEMENT_3D (its local coordinates -> its representation's), in mm.
  Placement frame(std::int64_t ax, double to_mm, std::int64_t from) {
    const auto& a = args(ax, "AXIS2_PLACEMENT_3D", from);
    Placement f;
    f.t = point(ref(a, 1, ax), ax) * to_mm;
    Vec3 z = direction(arg(a, 2, ax), ax, Vec3(0, 0, 1));
    Vec3 x = direction(arg(a, 3, ax), ax, Vec3(1, 0, 0));
    if (!(z.norm() > 0.0)) unsupported(fmt::format("#{}: a zero axis", ax));
    z.normalize();
    x -= x.dot(z) * z;
    if (!(x.norm() > 1e-12)) unsupported(fmt::format("#{}: a reference direction along the axis", ax));
    x.normalize();
    f.r.col(0) = x;
    f.r.col(1) = z.cross(x);
    f.r.col(2) = z;
    return f;
  }

  // ---- the structure ----
  void structure(StepStructure& out) {
    // Representations of each product definition: through its SHAPE_DEFINITION_REPRESENTATIONs,
    // and those tied to them by representation relationships without a transformation.
    std::unordered_map<std::int64_t, std::vector<std::int64_t>> reps_of_pd;
    for (std::int64_t sdr : sdrs_) {
      const auto& a = args(sdr, "SHAPE_DEFINITION_REPRESENTATION", 0);
      const std::int64_t pds = ref(a, 0, sdr);
      const auto* d = as(pds, "PRODUCT_DEFINITION_SHAPE", sdr);
      if (!d) unsupported(fmt::format("#{}: the definition #{} is not a PRODUCT_DEFINITION_SHAPE", sdr, pds));
      const std::int64_t pd = ref(*d, 2, pds);
      const std::string_view t = type_of(pd, pds);
      if (t != "PRODUCT_DEFINITION" && t != "PRODUCT_DEFINITION_WITH_ASSOCIATED_DOCUMENTS")
        unsupported(fmt::format("#{}: the shape of a {}", sdr, t.empty() ? "complex instance" : t));
      reps_of_pd[pd].push_back(ref(a, 1, sdr));
    }
    std::unordered_set<std::int64_t> placing_rrs;
    std::unordered_map<std::int64_t, std::int64_t> cdsr_of_nauo;
    for (std::int64_t c : cdsrs_) {
      const auto& a = args(c, "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION", 0);
      placing_rrs.insert(ref(a, 0, c));
      const std::int64_t pds = ref(a, 1, c);
      const std::int64_t nauo = ref(args(pds, "PRODUCT_DEFINITION_SHAPE", c), 2, pds);
      if (type_of(nauo, pds) != "NEXT_ASSEMBLY_USAGE_OCCURRENCE")
        unsupported(fmt::format("#{}: places a {}", c, type_of(nauo, pds)));
      if (!cdsr_of_nauo.emplace(nauo, c).second) unsupported(fmt::format("#{} is placed twice", nauo));
    }
    std::unordered_map<std::int64_t, std::vector<std::int64_t>> linked;
    for (std::int64_t rr : rrs_) {
      if (placing_rrs.count(rr)) continue;
      if (as(rr, "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION", 0))
        unsupported(fmt::format("#{}: a transformed representation relationship outside an assembly", rr));
      const std::string_view t = type_of(rr, 0);
      const auto& a = args(rr, t.empty() ? std::string_view("REPRESENTATION_RELATIONSHIP") : t, 0);
      const std::int64_t r1 = ref(a, 2, rr), r2 = ref(a, 3, rr);
      linked[r1].push_back(r2);
      linked[r2].push_back(r1);
    }
    for (auto& [pd, reps] : reps_of_pd) {
      std::set<std::int64_t> seen(reps.begin(), reps.end());
      for (std::size_t i = 0; i < reps.size(); ++i)
        for (std::int64_t r : linked[reps[i]])
          if (seen.insert(r).second) reps.push_back(r);
    }
    auto has_rep = [&](std::int64_t pd, std::int64_t rep) {
      const auto it = reps_of_pd.find(pd);
      return it != reps_of_pd.end() &&
             std::find(it->second.begin(), it->second.end(), rep) != it->second.end();
    };

    // The assembly: children of each product definition with their placements.
    struct Child {
      std::int64_t pd = 0;
      Placement place;
    };
    std::unordered_map<std::int64_t, std::vector<Child>> children;
    std::unordered_set<std::int64_t> used;
    for (std::int64_t n : nauos_) {
      const auto& a = args(n, "NEXT_ASSEMBLY_USAGE_OCCURRENCE", 0);
      const std::int64_t parent = ref(a, 3, n), child = ref(a, 4, n);
      used.insert(child);
      const auto it = cdsr_of_nauo.find(n);
      if (it == cdsr_of_nauo.end()) unsupported(fmt::format("#{}: an occurrence without a placement", n));
      const std::int64_t rr =
          ref(args(it->second, "CONTEXT_DEPENDENT_SHAPE_REPRESENTATION", 0), 0, it->second);
      const auto& r = args(rr, "REPRESENTATION_RELATIONSHIP", it->second);
      const auto& w = args(rr, "REPRESENTATION_RELATIONSHIP_WITH_TRANSFORMATION", it->second);
      const std::int64_t rep1 = ref(r, 2, rr), rep2 = ref(r, 3, rr);
      if (!has_rep(child, rep1) || !has_rep(parent, rep2))
        unsupported(fmt::format(
            "#{}: a relationship whose representations are not the occurrence's (child, parent)", rr));
      const std::int64_t idt = ref(w, 0, rr);
      const auto& tr = args(idt, "ITEM_DEFINED_TRANSFORMATION", rr);
      const double f1 = context_to_mm(ref(rep_args(rep1, rr), 2, rep1), rep1);
      const double f2 = context_to_mm(ref(rep_args(rep2, rr), 2, rep2), rep2);
      const Placement a1 = frame(ref(tr, 2, idt), f1, idt), a2 = frame(ref(tr, 3, idt), f2, idt);
      // The child's item_1 frame lands on the parent's item_2 frame: x -> A2 A1^-1 x.
      Placement p;
      p.r = a2.r * a1.r.transpose();
      p.t = a2.t - p.r * a1.t;
      children[parent].push_back({child, p});
    }

    std::unordered_map<std::int64_t, std::vector<RepSolid>> solids_of_pd;
    auto pd_solids = [&](std::int64_t pd) -> const std::vector<RepSolid>& {
      if (const auto it = solids_of_pd.find(pd); it != solids_of_pd.end()) return it->second;
      std::vector<RepSolid> s;
      if (const auto it = reps_of_pd.find(pd); it != reps_of_pd.end())
        for (std::int64_t rep : it->second) rep_solids(rep, s);
      return solids_of_pd.emplace(pd, std::move(s)).first->second;
    };
    std::unordered_map<std::int64_t, std::string> names;
    std::function<void(std::int64_t, const Placement&, int)> visit = [&](std::int64_t pd,
                                                                         const Placement& place, int depth) {
      if (depth > 64) unsupported("an assembly nested more than 64 deep (or a loop)");
      const std::vector<RepSolid>& s = pd_solids(pd);
      const auto kids = children.find(pd);
      if (!s.empty() && kids != children.end())
        unsupported(fmt::format("#{}: an assembly with solids of its own", pd));
      if (s.size() > 1) unsupported(fmt::format("#{}: a part of {} solids", pd, s.size()));
      if (s.size() == 1) {
        auto n = names.find(pd);
        if (n == names.end()) n = names.emplace(pd, product_name(pd)).first;
        const LocalSolid& local = solid(s[0].solid);
        StepSolid out_solid;
        out_solid.name = n->second;
        out_solid.entity = s[0].solid;
        out_solid.faces = local.faces;
        out_solid.vertices.reserve(local.vertices.size());
        for (const Vec3& v : local.vertices) out_solid.vertices.push_back(place(v * s[0].to_mm));
        out.solids.push_back(std::move(out_solid));
      }
      if (kids != children.end())
        for (const Child& c : kids->second) visit(c.pd, place.then_inner(c.place), depth + 1);
    };
    for (std::int64_t pd : pds_)
      if (!used.count(pd)) visit(pd, Placement{}, 0);
  }
};

}  // namespace

StepStructure parse_step_structure(std::string_view text, const std::string& file) {
  return Reader(text, file).run();
}

StepStructure read_step_structure(const std::string& path) {
  io_detail::Cursor c = io_detail::Cursor::open(path);
  return parse_step_structure(c.data(), path);
}

}  // namespace rigidsweep
