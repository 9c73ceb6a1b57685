// `pixtrace report`: the HTML comparison page of several methods against a reference (eval/report.h).
#include <climits>
#include <cstdio>
#include <memory>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/report.h"

namespace pixtrace::cli {
namespace {

struct ReportArgs {
  CommonOptions common;
  std::vector<std::string> methods;  ///< NAME=DIR each.
  ReportSettings settings;
  std::string frames;
  double fps = 0;
};

ReportMethod parseMethod(const std::string& text) {
  size_t equals = text.find('=');
  if (equals == std::string::npos || equals == 0 || equals + 1 == text.size())
    throw Error("--method '" + text + "': expected NAME=DIR");
  return {text.substr(0, equals), text.substr(equals + 1)};
}

void runReport(ReportArgs args) {
  ThreadScope threads(args.common);
  for (const std::string& text : args.methods) args.settings.methods.push_back(parseMethod(text));
  if (!args.frames.empty()) {
    FrameRange range = parseFrameRange(args.frames, FrameRange{0, INT_MAX});
    args.settings.compare.firstFrame = range.begin;
    args.settings.compare.endFrame = range.end;
  }
  if (args.fps > 0) args.settings.compare.fps = args.fps;
  std::unique_ptr<ProgressReporter> progress;
  ReportResult result = writeReport(args.settings, [&](long done, long total) {
    if (!progress) progress = std::make_unique<ProgressReporter>(total, "report", args.common.quiet);
    if (done > 0) progress->update();
  });
  if (progress) progress->done();
  std::printf("report: %zu method(s) over %zu frame(s) at %g fps -> %s\n", result.methods.size(), result.frames.size(),
              result.fps, result.indexPath.c_str());
  for (const ReportedMethod& m : result.methods)
    std::printf("  %-16s PSNR %7.3f dB  SSIM %.5f\n", m.name.c_str(), m.metrics.psnr, m.metrics.meanSsim);
  for (const std::string& video : result.videos) std::printf("  video %s\n", video.c_str());
}

}  // namespace

void registerReportCommand(CLI::App& app) {
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report", "Write an HTML page comparing methods with a reference: slider, crops, heat maps, plots, table");
  cmd->add_option("--method", args->methods,
                  "NAME=DIR of frames to compare (frame_NNNNNN.exr/.png or a G-buffer sequence); repeat")
      ->required()->take_all();
  cmd->add_option("--reference", args->settings.referenceDir, "Directory of the reference frames")->required();
  cmd->add_option("-o,--out", args->settings.outDir, "Report folder (index.html, report.json, PNG/MP4 files)")
      ->required();
  cmd->add_option("--title", args->settings.title, "Page title")->capture_default_str();
  cmd->add_option("--frames", args->frames, "Frames A:B (half-open) to show; default all the reference has");
  cmd->add_option("--fps", args->fps, "Frame rate for playback and the flicker band (default: manifest.json, else 24)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--heat-scale", args->settings.heatMapScale, "Luma error shown as the hottest heat-map colour")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_flag("--video", args->settings.video, "Also write H.264 MP4s per sequence and a side-by-side one (ffmpeg)");
  addCommonOptions(cmd, args->common);
  cmd->callback([args] { runReport(*args); });
}

}  // namespace pixtrace::cli
