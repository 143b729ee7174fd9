#pragma once
// The JSON report of one deformation (`rigidsweep deform --report`); keys in docs/CLI.md.
#include <filesystem>
#include <optional>
#include <rigidsweep/deform/options.hpp>
#include <rigidsweep/deform/valid_result.hpp>
#include <string>
#include <vector>

namespace rigidsweep {

/// What the report says besides the result itself; everything optional.
struct DeformReportContext {
  std::string version;  ///< of the program that wrote it
  std::string mesh_file;
  std::string handles_file;
  std::string output_file;
  std::string svg_file;
  Index n_vertices = 0;
  Index n_faces = 0;
  Index n_triangles = 0;
  Index n_quads = 0;
  Index n_components = 0;
  Index flipped_faces = 0;  ///< faces validate_mesh() flipped to counter-clockwise
  Index n_handles = 0;
  double bbox_diagonal = 0.0;
  std::vector<std::string> notes;
  double read_seconds = 0.0;
  double total_seconds = 0.0;
  int threads = 0;  ///< OpenMP threads of the run (0: not written)
  /// Whether inverted results are untangled (the report's "untangle" object says
  /// {"enabled": false} when not), and what make_deform_valid() did.
  bool untangle_enabled = true;
  std::optional<ValidResultReport> untangle;
};

/// The report's "untangle" object (docs/CLI.md): what make_deform_valid() did.
std::string valid_result_json(const ValidResultReport& report);

/// The report as pretty-printed JSON text. Non-finite numbers are written as null.
std::string deform_report_json(const DeformResult& result, const DeformOptions& options,
                               const DeformReportContext& context);

/// Writes deform_report_json() atomically. \throw IoError
void write_deform_report(const std::filesystem::path& path, const DeformResult& result,
                         const DeformOptions& options, const DeformReportContext& context);

/// The options as a JSON object text, with the keys deform_options_from_json() accepts.
std::string deform_options_json(const DeformOptions& options);

}  // namespace rigidsweep
