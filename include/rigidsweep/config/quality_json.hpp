#pragma once
// The JSON form of a QualityReport (`rigidsweep quality --report`, and the quality part of the
// sweep report). Keys are listed in docs/QUALITY.md; non-finite numbers are written as null.
#include <filesystem>
#include <rigidsweep/quality/report.hpp>
#include <string>

namespace rigidsweep {

/// What the report says besides the figures themselves; everything optional (empty = left out).
struct QualityReportContext {
  std::string version;  ///< of the program that wrote it
  std::string mesh_file;
  std::string mesh_kind;       ///< "hex", "planar" or "surface"
  double read_seconds = -1.0;  ///< < 0: not written
  double total_seconds = -1.0;
};

/// The report as pretty-printed JSON text (ends with a newline).
std::string quality_report_json(const QualityReport& report, const QualityReportContext& context = {});

/// Writes quality_report_json() atomically. \throw IoError
void write_quality_report(const std::filesystem::path& path, const QualityReport& report,
                          const QualityReportContext& context = {});

}  // namespace rigidsweep
