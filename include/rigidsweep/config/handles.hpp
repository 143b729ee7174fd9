#pragma once
// Handle files: which vertices of a planar mesh are controlled and where they go (docs/CLI.md,
// "Handle files").
//
//   {"handles": [
//      {"vertex": 12, "position": [1.0, 2.0]},
//      {"region": {"box": [x0, y0, x1, y1]}, "translate": [dx, dy], "rotate_deg": a, "about": [cx, cy]},
//      {"region": {"disk": [cx, cy, r]}, "name": "right hand", "rotate_deg": 30}
//    ],
//    "options": {"method": "paper", "omega": 1.0}}
//
// A region moves every vertex inside it rigidly: p' = about + R(a)(p - about) + translate, with
// `about` defaulting to the region's centre. Comments (// and /* */) are allowed.
#include <filesystem>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/mesh/poly_mesh2.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace rigidsweep {

/// One entry of the "handles" array as it was understood, for summaries.
struct HandleEntryInfo {
  enum class Kind { vertex, box, disk };
  Kind kind = Kind::vertex;
  std::string name;       ///< the entry's "name", or "" if none
  Index vertices = 0;     ///< vertices it selected (1 for a vertex entry)
  std::int64_t line = 0;  ///< line of the entry in the file
};

struct HandleFile {
  /// Deduplicated handles, in order of first appearance.
  std::vector<Handle> handles;
  std::vector<HandleEntryInfo> entries;
  /// The `base` options given to parse_handle_file() with the file's "options" applied.
  DeformOptions options;
  /// The options the "options" object set, by their names in deform_option_table() (an alias
  /// written in the file is given as the option's name).
  std::vector<std::string> option_keys;
};

/// Tolerances of the handle-file semantics, relative to the mesh's bounding-box diagonal.
struct HandleParseOptions {
  double region_tolerance = 1e-9;      ///< a vertex this close outside a box or disk is inside
  double duplicate_tolerance = 1e-10;  ///< two targets of one vertex this close are the same
};

/// Parses a handle file. `file_name` is used in messages only.
/// \throw ParseError "FILE:LINE: ..." for invalid JSON (with the column), a missing or unknown
///   key (named with the handle index), a wrong type, a non-finite number, a bad option value
/// \throw HandleError "FILE:LINE: ..." for a vertex negative or out of range, one vertex given two
///   different targets, a region that selects no vertex, an empty "handles" array
HandleFile parse_handle_file(std::string_view json_text, const std::string& file_name, const PolyMesh2& mesh,
                             const DeformOptions& base = {}, const HandleParseOptions& parse_options = {});

/// Only the handles of parse_handle_file().
std::vector<Handle> parse_handles(std::string_view json_text, const std::string& file_name,
                                  const PolyMesh2& mesh);

/// Reads and parses a handle file. \throw IoError if it cannot be read; as parse_handle_file()
HandleFile read_handle_file(const std::filesystem::path& path, const PolyMesh2& mesh,
                            const DeformOptions& base = {}, const HandleParseOptions& parse_options = {});

/// Applies a JSON object of deformation options (the names and aliases of deform_option_table(),
/// docs/CLI.md "Deformation options") to `base`.
/// \throw ParseError naming the key for an unknown key (and the option probably meant), an option
///   given twice (by its name and an alias), a wrong type or an invalid value
DeformOptions deform_options_from_json(std::string_view json_text, const std::string& file_name,
                                       const DeformOptions& base = {});

}  // namespace rigidsweep
