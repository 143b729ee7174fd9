#pragma once
// The command-line overrides of a CAD sweep spec (--projection, --layers-method, --layers, --size,
// --no-optimize, --no-slide, --order, --element, --twist refused), shared by `rigidsweep sweep` on a
// CAD file and by `rigidsweep-mpi sweep` (docs/CLI.md, docs/MPI.md).
#include <CLI/CLI.hpp>
#include <rigidsweep/sweep/cad.hpp>
#include <rigidsweep/sweep/high_order.hpp>
#include <string>

namespace rigidsweep::cli {

/// The flags' values as CLI11 binds them.
struct CadFlags {
  std::string projection;
  std::string layers_method;
  int layers = 0;
  double size = 0.0;
  bool no_optimize = false;
  bool no_slide = false;
  bool no_names = false;
  int order = 1;
  std::string element;
};

/// --order / --element on top of the spec's element (the same rules as the spec's keys).
/// \throw CliError
HexElement element_override(const CLI::App& sub, int order, const std::string& element, HexElement from_spec);

/// Applies the flags given on `sub` to the spec, as `rigidsweep sweep` does for a CAD file.
/// \throw CliError for a bad value or --twist; InvalidInputError for an unknown method name
void bind_cad_flags(const CLI::App& sub, const CadFlags& f, CadSweepSpec& spec);

/// Registers the flags bind_cad_flags() reads (for a command of its own, rigidsweep-mpi).
void add_cad_flags(CLI::App& sub, CadFlags& f);

}  // namespace rigidsweep::cli
