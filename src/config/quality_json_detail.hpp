#pragma once
// Private to src/config: the quality report as a JSON value, for embedding in other reports (the
// sweep report carries one per stage).
#include <nlohmann/json.hpp>
#include <rigidsweep/quality/report.hpp>

namespace rigidsweep::config_detail {

/// The figures of a QualityReport (no program/file context), keys as in docs/QUALITY.md.
nlohmann::ordered_json quality_report_to_json(const QualityReport& report);

}  // namespace rigidsweep::config_detail
