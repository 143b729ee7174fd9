#include "json_doc.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <rigidsweep/error.hpp>
#include <sstream>
#include <vector>

namespace rigidsweep::config_detail {
namespace {

// A char iterator that publishes how far the lexer has read, so the SAX handler knows the line.
class TrackingIterator {
public:
  using iterator_category = std::input_iterator_tag;
  using value_type = char;
  using difference_type = std::ptrdiff_t;
  using pointer = const char*;
  using reference = const char&;

  TrackingIterator(const char* p, const char** cursor) : p_(p), cursor_(cursor) {}
  reference operator*() const { return *p_; }
  TrackingIterator& operator++() {
    ++p_;
    if (cursor_ && p_ > *cursor_) *cursor_ = p_;
    return *this;
  }
  TrackingIterator operator++(int) {
    TrackingIterator old = *this;
    ++*this;
    return old;
  }
  bool operator==(const TrackingIterator& o) const { return p_ == o.p_; }
  bool operator!=(const TrackingIterator& o) const { return p_ != o.p_; }

private:
  const char* p_;
  const char** cursor_;
};

class PositionedSax {
public:
  using number_integer_t = Json::number_integer_t;
  using number_unsigned_t = Json::number_unsigned_t;
  using number_float_t = Json::number_float_t;
  using string_t = Json::string_t;
  using binary_t = Json::binary_t;

  PositionedSax(JsonDoc& doc, std::string_view text, const char** cursor)
      : doc_(doc), text_(text), cursor_(cursor) {}

  bool null() { return put(Json(nullptr)) != nullptr; }
  bool boolean(bool v) { return put(Json(v)) != nullptr; }
  bool number_integer(number_integer_t v) { return put(Json(v)) != nullptr; }
  bool number_unsigned(number_unsigned_t v) { return put(Json(v)) != nullptr; }
  bool number_float(number_float_t v, const string_t&) { return put(Json(v)) != nullptr; }
  bool string(string_t& v) { return put(Json(std::move(v))) != nullptr; }
  bool binary(binary_t&) { return fail_here("binary values are not JSON"); }

  bool start_object(std::size_t) { return open(Json::object()); }
  bool start_array(std::size_t) { return open(Json::array()); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }

  bool key(string_t& k) {
    Frame& top = stack_.back();
    if (top.value->contains(k)) {
      return fail_here(fmt::format("duplicate key \"{}\" in {}", k, pointer_label(top.pointer)));
    }
    pending_key_ = k;
    const std::string ptr = child_pointer(top.pointer, k);
    doc_.lines[ptr] = current_line();
    return true;
  }

  bool parse_error(std::size_t /*position*/, const std::string& /*last_token*/,
                   const nlohmann::detail::exception& ex) {
    // nlohmann: "[json.exception.parse_error.101] parse error at line L, column C: message"
    std::string what = ex.what();
    std::int64_t line = current_line();
    std::int64_t column = 0;
    const auto at = what.find("at line ");
    if (at != std::string::npos) {
      long l = 0, c = 0;
      if (std::sscanf(what.c_str() + at, "at line %ld, column %ld", &l, &c) == 2) {
        line = l;
        column = c;
      }
      const auto colon = what.find(": ", at);
      if (colon != std::string::npos) what = what.substr(colon + 2);
    } else if (what.rfind("[json.exception.", 0) == 0 && what.find("] ") != std::string::npos) {
      what = what.substr(what.find("] ") + 2);  // e.g. "number overflow parsing '1e999'"
    }
    error_line_ = line;
    error_ = column > 0 ? fmt::format("column {}: invalid JSON: {}", column, what) : "invalid JSON: " + what;
    return false;
  }

  const std::optional<std::string>& error() const { return error_; }
  std::int64_t error_line() const { return error_line_; }

private:
  struct Frame {
    Json* value;
    std::string pointer;
  };

  std::int64_t current_line() const {
    const char* end = *cursor_;
    // The lexer may have consumed one character past the token; a newline there is not "ours".
    if (end > text_.data()) --end;
    return 1 + std::count(text_.data(), end, '\n');
  }

  bool fail_here(std::string what) {
    error_line_ = current_line();
    error_ = std::move(what);
    return false;
  }

  Json* put(Json value) {
    if (stack_.empty()) {
      doc_.root = std::move(value);
      doc_.lines.emplace("", current_line());
      last_pointer_.clear();
      return &doc_.root;
    }
    Frame& top = stack_.back();
    if (top.value->is_array()) {
      const std::size_t index = top.value->size();
      top.value->push_back(std::move(value));
      last_pointer_ = child_pointer(top.pointer, index);
      doc_.lines.emplace(last_pointer_, current_line());
      return &top.value->back();
    }
    last_pointer_ = child_pointer(top.pointer, pending_key_);
    Json& slot = (*top.value)[pending_key_];
    slot = std::move(value);
    return &slot;
  }

  bool open(Json container) {
    Json* v = put(std::move(container));
    if (!v) return false;
    stack_.push_back({v, last_pointer_});
    return true;
  }

  bool close() {
    stack_.pop_back();
    return true;
  }

  JsonDoc& doc_;
  std::string_view text_;
  const char** cursor_;
  std::vector<Frame> stack_;
  std::string pending_key_;
  std::string last_pointer_;
  std::optional<std::string> error_;
  std::int64_t error_line_ = 0;
};

std::string number_text(double v) {
  return fmt::format("{}", v);
}

}  // namespace

std::int64_t JsonDoc::line_of(const std::string& pointer) const {
  std::string p = pointer;
  while (true) {
    if (auto it = lines.find(p); it != lines.end()) return it->second;
    if (p.empty()) return 0;
    p.erase(p.rfind('/'));
  }
}

JsonDoc parse_json(std::string_view text, const std::string& file) {
  JsonDoc doc;
  doc.file = file;
  const char* cursor = text.data();
  PositionedSax sax(doc, text, &cursor);
  TrackingIterator first(text.data(), &cursor);
  TrackingIterator last(text.data() + text.size(), nullptr);
  const bool ok = Json::sax_parse(first, last, &sax, nlohmann::json::input_format_t::json,
                                  /*strict=*/true, /*ignore_comments=*/true);
  if (!ok || sax.error()) {
    throw ParseError(file, sax.error_line(), sax.error().value_or("invalid JSON"));
  }
  return doc;
}

std::string read_text_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw IoError(fmt::format("cannot read '{}': it is a folder", path.string()));
  }
  // /dev/zero or /dev/urandom would be read forever; pipes (a shell's <(...)) stay readable.
  if (std::filesystem::is_character_file(path, ec) || std::filesystem::is_block_file(path, ec)) {
    throw IoError(fmt::format("cannot read '{}': it is a device, not a file", path.string()));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw IoError(fmt::format("cannot open '{}': {}", path.string(), std::strerror(errno)));
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(fmt::format("cannot read '{}'", path.string()));
  return ss.str();
}

std::string child_pointer(const std::string& parent, std::string_view key) {
  std::string out = parent;
  out += '/';
  for (char c : key) {
    if (c == '~') {
      out += "~0";
    } else if (c == '/') {
      out += "~1";
    } else {
      out += c;
    }
  }
  return out;
}

std::string child_pointer(const std::string& parent, std::size_t index) {
  return parent + "/" + std::to_string(index);
}

std::string pointer_label(const std::string& pointer) {
  if (pointer.empty()) return "the top level";
  std::string out;
  std::size_t i = 1;
  while (i <= pointer.size()) {
    std::size_t j = pointer.find('/', i);
    if (j == std::string::npos) j = pointer.size();
    std::string token = pointer.substr(i, j - i);
    std::string unescaped;
    for (std::size_t k = 0; k < token.size(); ++k) {
      if (token[k] == '~' && k + 1 < token.size()) {
        unescaped += token[k + 1] == '1' ? '/' : '~';
        ++k;
      } else {
        unescaped += token[k];
      }
    }
    const bool numeric = !unescaped.empty() && std::all_of(unescaped.begin(), unescaped.end(),
                                                           [](char c) { return c >= '0' && c <= '9'; });
    if (numeric && !out.empty()) {
      out += "[" + unescaped + "]";
    } else {
      if (!out.empty()) out += '.';
      out += unescaped;
    }
    i = j + 1;
  }
  return out;
}

std::string type_name(const Json& value) {
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "an object";
    case Json::value_t::array:
      return "an array";
    case Json::value_t::string:
      return fmt::format("a string (\"{}\")", value.get_ref<const std::string&>());
    case Json::value_t::boolean:
      return value.get<bool>() ? "true" : "false";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return fmt::format("the number {}", value.dump());
    default:
      return "a binary value";
  }
}

void JsonReader::fail(const std::string& pointer, const std::string& what) const {
  throw ParseError(doc_.file, doc_.line_of(pointer), pointer_label(pointer) + ": " + what);
}

void JsonReader::expect_object(const Json& value, const std::string& pointer,
                               std::initializer_list<std::string_view> allowed) const {
  if (!value.is_object()) fail(pointer, "must be an object, got " + type_name(value));
  for (const auto& [key, _] : value.items()) {
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string known;
    for (std::string_view a : allowed) {
      if (!known.empty()) known += ", ";
      known += a;
    }
    throw ParseError(
        doc_.file, doc_.line_of(child_pointer(pointer, key)),
        fmt::format("{}: unknown key \"{}\" (known keys: {})", pointer_label(pointer), key, known));
  }
}

const Json& JsonReader::expect_array(const Json& value, const std::string& pointer) const {
  if (!value.is_array()) fail(pointer, "must be an array, got " + type_name(value));
  return value;
}

double JsonReader::get_double(const Json& value, const std::string& pointer) const {
  if (!value.is_number()) fail(pointer, "must be a number, got " + type_name(value));
  const double v = value.get<double>();
  if (!std::isfinite(v)) fail(pointer, "must be a finite number (it overflows a double)");
  return v;
}

std::int64_t JsonReader::get_integer(const Json& value, const std::string& pointer) const {
  if (value.is_number_unsigned()) {
    const auto u = value.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail(pointer, "integer is too large");
    }
    return static_cast<std::int64_t>(u);
  }
  if (value.is_number_integer()) return value.get<std::int64_t>();
  if (value.is_number_float()) {
    const double v = value.get<double>();
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9007199254740992.0) {
      return static_cast<std::int64_t>(v);
    }
    fail(pointer, "must be an integer, got " + number_text(v));
  }
  fail(pointer, "must be an integer, got " + type_name(value));
}

bool JsonReader::get_bool(const Json& value, const std::string& pointer) const {
  if (!value.is_boolean()) fail(pointer, "must be true or false, got " + type_name(value));
  return value.get<bool>();
}

std::string JsonReader::get_string(const Json& value, const std::string& pointer) const {
  if (!value.is_string()) fail(pointer, "must be a string, got " + type_name(value));
  return value.get<std::string>();
}

void JsonReader::get_doubles(const Json& value, const std::string& pointer, double* out,
                             std::size_t n) const {
  if (!value.is_array() || value.size() != n) {
    fail(pointer,
         fmt::format("must be an array of {} numbers, got {}", n,
                     value.is_array() ? fmt::format("{} elements", value.size()) : type_name(value)));
  }
  for (std::size_t i = 0; i < n; ++i) out[i] = get_double(value[i], child_pointer(pointer, i));
}

}  // namespace rigidsweep::config_detail
