// `pixtrace report`: a self-contained folder with index.html that compares methods' frame
// sequences with a reference: before/after slider, synchronised zoomed crops, a player per
// method with error heat maps, PSNR/SSIM/flicker plots over frames and a summary table. The
// page needs no network (JS and CSS inline, frames as PNG files beside it). docs/EVAL.md.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "pixtrace/eval/metrics.h"

namespace pixtrace {

/// One compared method: a display name and a directory of frame_NNNNNN.exr (or .png) files,
/// which may be a G-buffer sequence (its 1-spp colour is compared).
struct ReportMethod {
  std::string name;  ///< Letters, digits and . _ + - only (it names a folder of the report).
  std::string dir;
};

/// What to put in a report and where.
struct ReportSettings {
  std::vector<ReportMethod> methods;
  std::string referenceDir;   ///< Frames every method is measured against.
  std::string outDir;         ///< Receives index.html, report.json and the PNG/MP4 files.
  std::string title = "pixtrace report";
  CompareOptions compare;     ///< Frame range and fps (mask: measured pixels only; images stay whole).
  float heatMapScale = 0.25f; ///< Luma error |Y'(out) - Y'(ref)| shown as the hottest colour.
  bool video = false;         ///< Also write an MP4 per sequence and a side-by-side comparison.
};

/// One method's measurements as the report shows them.
struct ReportedMethod {
  std::string name;
  SequenceMetrics metrics;
};

/// What writeReport wrote.
struct ReportResult {
  std::string indexPath;
  std::vector<int> frames;
  double fps = 0;
  std::vector<ReportedMethod> methods;
  std::vector<std::string> videos;  ///< Paths of the MP4 files (empty without settings.video).
};

/// Called as work proceeds with the units done so far and the total (frames x sequences).
using ReportProgress = std::function<void(long done, long total)>;

/// Throws Error naming the offending option or directory when settings cannot make a report
/// (no method, a bad or repeated name, an output folder inside an input).
void validateReportSettings(const ReportSettings& settings);

/// Measures every method against the reference, then writes the report folder. Bad input
/// throws Error before anything is written; index.html is written last, so a folder with one
/// is complete.
ReportResult writeReport(const ReportSettings& settings, const ReportProgress& progress = {});

/// The heat-map colour (display sRGB in [0,1]) of a luma error, 0 = black to scale = pale yellow.
Vec3 heatMapColour(float error, float scale);

}  // namespace pixtrace
