#pragma once
// Sweep spec files (JSON) -> SweepSpec, and the sweep report (`rigidsweep sweep --report`).
// Every key, its default and an example: docs/SWEEP.md.
//
//   {"source": {"mesh": "disk.msh"},
//    "target": {"loops": [[[-1, -1], [1, -1], [1, 1], [-1, 1]]]},
//    "path": {"type": "extrude", "direction": [0, 0, 1], "length": 3.0, "layers": 12},
//    "projection": "paper", "layers_method": "auto"}
//
// Relative mesh paths are resolved against the spec file's folder. Comments are allowed.
#include <filesystem>
#include <rigidsweep/quality/report.hpp>
#include <rigidsweep/sweep/cad_sweep.hpp>
#include <rigidsweep/sweep/sweeper.hpp>
#include <string>
#include <string_view>

namespace rigidsweep {

/// Parses a sweep spec; meshes named in it are read (read_poly_mesh) relative to `base_dir`.
/// `file_name` is used in messages only.
/// \throw ParseError "FILE:LINE: key: ..." for invalid JSON, an unknown or missing key, a wrong
///   type, an invalid value (a loop with fewer than 3 points, a clockwise outer loop, crossing
///   segments (named), a zero-length path, zero layers, ...); the mesh readers' ParseError and
///   IoError for a mesh that cannot be read (prefixed with the spec's FILE:LINE)
SweepSpec parse_sweep_spec(std::string_view json_text, const std::string& file_name,
                           const std::filesystem::path& base_dir);

/// Reads a spec file. \throw IoError if it cannot be read; as parse_sweep_spec()
SweepSpec read_sweep_spec(const std::filesystem::path& path);

/// What the sweep report says besides the result; everything optional.
struct SweepReportContext {
  std::string version;
  std::string spec_file;
  std::string output_file;
  double read_seconds = 0.0;   ///< reading the spec and its meshes
  double write_seconds = 0.0;  ///< writing the hex mesh
  /// The quality report of the hex mesh, embedded as "quality" when given.
  const QualityReport* quality = nullptr;
};

/// The sweep report as pretty-printed JSON: spec summary, corner matches, projection and per-layer
/// figures, the hex check, times. Non-finite numbers are written as null.
std::string sweep_report_json(const SweepSpec& spec, const SweepResult& result,
                              const SweepReportContext& context = {});

/// Writes sweep_report_json() atomically. \throw IoError
void write_sweep_report(const std::filesystem::path& path, const SweepSpec& spec, const SweepResult& result,
                        const SweepReportContext& context = {});

// ---- the CAD sweep's spec: {"geometry": {"file": "part.step"}, "size": 0.05, "layers": 20,
//      "volumes": {"3": {"source": 12, "target": 17, "layers": 20}}} (docs/CAD_SWEEP.md) ----

/// True when the spec's root object has a "geometry" key (a CAD sweep) rather than "source".
/// \throw ParseError for invalid JSON
bool spec_names_geometry(std::string_view json_text, const std::string& file_name);

/// Parses a CAD sweep spec; the geometry file is resolved against `base_dir`. Faces and volumes
/// are given by tag (a number or a string of digits) or by name.
/// \throw ParseError "FILE:LINE: key: ..." for an unknown key, a wrong type or value
CadSweepSpec parse_cad_sweep_spec(std::string_view json_text, const std::string& file_name,
                                  const std::filesystem::path& base_dir);

/// Reads a spec file with a "geometry" key. \throw IoError; as parse_cad_sweep_spec()
CadSweepSpec read_cad_sweep_spec(const std::filesystem::path& path);

/// The classification as JSON: per volume its name, whether it sweeps (or why not), source,
/// target, linking faces and layers.
std::string cad_classification_json(const CadClassification& cls);

/// The CAD sweep report: the classification, per volume the mesh figures and projection, the
/// stage times (with the part inside Gmsh), the quality report of the whole mesh.
std::string cad_sweep_report_json(const CadSweepSpec& spec, const CadSweepResult& result,
                                  const SweepReportContext& context = {});
void write_cad_sweep_report(const std::filesystem::path& path, const CadSweepSpec& spec,
                            const CadSweepResult& result, const SweepReportContext& context = {});

}  // namespace rigidsweep
