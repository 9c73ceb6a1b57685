// The report folder's layout and its index.html: summary table, SVG plots over frames, and the
// viewer's markup, style and script, all in one file (no network at view time).
#pragma once

#include <string>

#include "pixtrace/eval/report.h"

namespace pixtrace {

/// Where a sequence's PNG frames live in the report: outDir/methods/NAME, or outDir/reference
/// for an empty methodName.
std::string reportSequenceDir(const std::string& outDir, const std::string& methodName);

/// The complete index.html of a report whose measurements are `result`.
std::string reportPageHtml(const ReportSettings& settings, const ReportResult& result);

/// One line plot as inline SVG: one series per method over the report's frames (NaN = no point).
std::string svgLinePlot(const std::string& id, const std::string& yLabel, const std::vector<int>& frames,
                        const std::vector<std::vector<double>>& series);

}  // namespace pixtrace
