#include "deform_options_json.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <rigidsweep/config/deform_option_table.hpp>
#include <rigidsweep/config/handles.hpp>
#include <rigidsweep/error.hpp>

namespace rigidsweep::config_detail {
namespace {

// Reads the value of `row` at `pointer` in the row's type ("FILE:LINE: options.iterations: ...").
OptionValue read_value(const JsonReader& reader, const Json& value, const std::string& pointer,
                       const DeformOptionRow& row) {
  switch (row.type) {
    case OptionType::number:
      return reader.get_double(value, pointer);
    case OptionType::integer: {
      const std::int64_t v = reader.get_integer(value, pointer);
      const std::string wrong = integer_range_error(row, v);
      if (!wrong.empty()) reader.fail(pointer, wrong);
      return v;
    }
    case OptionType::boolean:
      return reader.get_bool(value, pointer);
    case OptionType::choice:
      return reader.get_string(value, pointer);
  }
  return {};
}

[[noreturn]] void fail_unknown_key(const JsonReader& reader, const std::string& pointer,
                                   const std::string& key) {
  const DeformOptionRow* meant = closest_deform_option(key);
  throw ParseError(
      reader.doc().file, reader.doc().line_of(child_pointer(pointer, key)),
      fmt::format("{}: unknown key \"{}\"{} (known keys: {})", pointer_label(pointer), key,
                  meant ? fmt::format(", did you mean \"{}\"?", meant->name) : "", deform_option_names()));
}

}  // namespace

void apply_deform_options(const JsonReader& reader, const Json& object, const std::string& pointer,
                          DeformOptions& o, std::vector<std::string>* keys) {
  if (!object.is_object()) reader.fail(pointer, "must be an object, got " + type_name(object));
  std::vector<std::pair<const DeformOptionRow*, std::string>> seen;  // row, key as written
  for (const auto& [key, value] : object.items()) {
    const DeformOptionRow* row = find_deform_option(key);
    if (!row) fail_unknown_key(reader, pointer, key);
    const std::string p = child_pointer(pointer, key);
    const auto twice = std::find_if(seen.begin(), seen.end(), [&](const auto& s) { return s.first == row; });
    if (twice != seen.end())
      reader.fail(p, fmt::format("\"{}\" and \"{}\" are the same option ({}): give it once", twice->second,
                                 key, row->name));
    seen.emplace_back(row, key);
    const OptionValue v = read_value(reader, value, p, *row);
    try {
      row->set(o, v);
    } catch (const InvalidInputError& e) {
      reader.fail(p, e.what());
    }
    if (keys) keys->push_back(std::string(row->name));
  }
  try {
    check_options(o);
  } catch (const InvalidInputError& e) {
    // A standalone options object is the whole document: name just the file, not "the file".
    if (pointer.empty()) throw ParseError(reader.doc().file, 0, e.what());
    reader.fail(pointer, e.what());
  }
}

nlohmann::ordered_json deform_options_to_json(const DeformOptions& o) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  for (const DeformOptionRow& row : deform_option_table())
    std::visit([&](const auto& v) { j[std::string(row.name)] = v; }, row.get(o));
  return j;
}

}  // namespace rigidsweep::config_detail

namespace rigidsweep {

DeformOptions deform_options_from_json(std::string_view json_text, const std::string& file_name,
                                       const DeformOptions& base) {
  using namespace config_detail;
  const JsonDoc doc = parse_json(json_text, file_name);
  const JsonReader reader(doc);
  DeformOptions o = base;
  apply_deform_options(reader, doc.root, "", o);
  return o;
}

}  // namespace rigidsweep
