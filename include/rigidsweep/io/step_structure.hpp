// The product structure of a STEP file (ISO 10303-21 text): which solids it holds, where the
// assembly places them and what their parts are called (docs/CAD_SWEEP.md, stage 1). Plain text
// reading, no CAD kernel: the geometry itself is not read, only each solid's vertices.
#pragma once

#include <cstdint>
#include <rigidsweep/mesh/types.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace rigidsweep {

/// One placed instance of a solid (MANIFOLD_SOLID_BREP or BREP_WITH_VOIDS).
struct StepSolid {
  /// The name OpenCASCADE gives the solid's part: its PRODUCT's name, else the PRODUCT's id (what
  /// Gmsh reports as the last part of the label "Shapes/<root>/<occurrence>/<part>").
  std::string name;
  /// The solid's VERTEX_POINTs (each once), placed into the root's frame through the chain of
  /// NEXT_ASSEMBLY_USAGE_OCCURRENCE placements, in millimetres (OpenCASCADE's default unit).
  std::vector<Vec3> vertices;
  /// The number of distinct faces of its shells.
  std::size_t faces = 0;
  /// The #N of the solid's entity (an instanced part gives several StepSolids with one id).
  std::int64_t entity = 0;
};

/// What read_step_structure() found. `unsupported` is empty when every shape-carrying entity of
/// the file was understood; otherwise it says what was not (the solids are then incomplete and a
/// caller must not rely on them).
struct StepStructure {
  std::vector<StepSolid> solids;
  std::string unsupported;
};

/// Reads `path`'s entity instances (simple `#N=TYPE(...);` and complex `#N=(A(...)B(...));`,
/// strings with '' quotes, comments, records over several lines) and follows the product
/// structure from each root PRODUCT_DEFINITION. \throw IoError if it cannot be read,
/// ParseError naming the file and line if it is not well-formed ISO 10303-21 text.
StepStructure read_step_structure(const std::string& path);
/// The same, from text in memory; `file` names it in messages.
StepStructure parse_step_structure(std::string_view text, const std::string& file);

}  // namespace rigidsweep
