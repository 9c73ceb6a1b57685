// `pixtrace filter`: the pixel-tracing filter over a G-buffer sequence directory.
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/window_guidance.h"
#include "pixtrace/filter/filter.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct FilterCommandOptions {
  CommonOptions common;
  std::string input, output, frames, window = "16", kernel = "box", reshade = "auto", shadows = "auto";
  int shadowMapSize = 0;
  float flowDepthTolerance = FilterSettings{}.flowDepthTolerance;
  bool noReflections = false;
};

std::string outputPath(const std::string& dir, const char* stem, int frame, const char* ext) {
  return (fs::path(dir) / fmt::format("{}_{:06d}.{}", stem, frame, ext)).string();
}

nlohmann::json statsToJson(const FilterStats& s) {
  return {{"frame", s.outputFrame},   {"windowFirst", s.firstFrame},      {"windowLast", s.lastFrame},
          {"traced", s.samplesTraced}, {"splatted", s.samplesSplatted},    {"reshaded", s.samplesReshaded},
          {"offscreen", s.samplesOffscreen}, {"hidden", s.samplesHidden}, {"seconds", s.seconds}};
}

void writeFilteredFrame(const std::string& dir, const FilteredFrame& result, int window) {
  const FilterStats& s = result.stats;
  std::vector<std::pair<std::string, std::string>> attributes = {
      {"pixtrace.window", std::to_string(window)},
      {"pixtrace.windowFirst", std::to_string(s.firstFrame)},
      {"pixtrace.windowLast", std::to_string(s.lastFrame)}};
  writeExr(outputPath(dir, "frame", s.outputFrame, "exr"), result.color, attributes);
  writePng(outputPath(dir, "frame", s.outputFrame, "png"), result.color);
  writeExr(outputPath(dir, "coverage", s.outputFrame, "exr"), result.coverage, attributes);
}

void runFilter(const FilterCommandOptions& o) {
  ThreadScope threads(o.common);
  PixelTracingFilter filter(o.input);
  const Manifest& manifest = filter.manifest();
  ensureDistinctDirectories(o.input, o.output);
  ensureWritableDirectory(o.output);

  FilterSettings settings;
  settings.window = o.window == "auto" ? autoWindow(manifest.fps) : std::stoi(o.window);
  settings.kernel = parseFilterKernel(o.kernel);
  settings.reshade = parseReshadeMode(o.reshade);
  settings.shadows = parseShadowMode(o.shadows);
  settings.shadowMapSize = o.shadowMapSize;
  settings.reflections = !o.noReflections;
  settings.flowDepthTolerance = o.flowDepthTolerance;
  filter.setSettings(settings);
  filter.commit();

  int sequenceEnd = manifest.frames.back() + 1;
  FrameRange range = parseFrameRange(o.frames, {manifest.frames.front(), sequenceEnd}, sequenceEnd);
  if (range.begin < manifest.frames.front())
    throw Error(o.input, fmt::format("--frames {} starts before the sequence's first frame {}", o.frames,
                                     manifest.frames.front()));
  int sequenceLength = manifest.frames.back() - manifest.frames.front() + 1;
  if (settings.window > sequenceLength && !o.common.quiet)
    fmt::print(stderr, "pixtrace: warning: window {} is longer than the sequence ({} frames); it is clipped\n",
               settings.window, sequenceLength);

  nlohmann::json log = {{"input", o.input}, {"window", settings.window}, {"kernel", o.kernel},
                        {"reshade", o.reshade}, {"shadows", o.shadows}, {"frames", nlohmann::json::array()}};
  ProgressReporter progress(range.count(), "filter", o.common.quiet);
  FilterStats total;
  for (int t0 = range.begin; t0 < range.end; ++t0) {
    if (manifest.indexOf(t0) < 0) continue;
    FilteredFrame result = filter.execute(t0);
    writeFilteredFrame(o.output, result, settings.window);
    log["frames"].push_back(statsToJson(result.stats));
    total.samplesTraced += result.stats.samplesTraced;
    total.samplesReshaded += result.stats.samplesReshaded;
    total.seconds += result.stats.seconds;
    progress.update();
  }
  progress.done();
  log["peakFramesResident"] = filter.peakFramesResident();
  std::string logPath = (fs::path(o.output) / "filter.json").string();
  writeFileAtomically(logPath, log.dump(1) + "\n");
  fmt::print("filtered {} frames of {} (T={}) in {:.2f} s: {:.1f} M traced samples/s, {:.1f}% re-shaded -> {}\n",
             log["frames"].size(), o.input, settings.window, total.seconds,
             total.seconds > 0 ? total.samplesTraced / total.seconds / 1e6 : 0.0,
             total.samplesTraced ? 100.0 * total.samplesReshaded / total.samplesTraced : 0.0, o.output);
}

}  // namespace

void registerFilterCommands(CLI::App& app) {
  auto options = std::make_shared<FilterCommandOptions>();
  CLI::App* cmd = app.add_subcommand("filter", "Anti-alias a G-buffer sequence with the pixel-tracing filter");
  cmd->add_option("DIR", options->input, "G-buffer sequence directory (from `pixtrace render`)")->required();
  cmd->add_option("-o,--out", options->output, "Output directory for frame_*.exr/png and coverage_*.exr")->required();
  cmd->add_option("-T,--window", options->window, "Window T in frames, or 'auto' (one second of frames)")
      ->capture_default_str();
  cmd->add_option("--frames", options->frames, "Output frames A:B (half-open); default: the whole sequence");
  cmd->add_option("--kernel", options->kernel, "Anti-aliasing kernel w: box, tent or gaussian")->capture_default_str();
  cmd->add_option("--reshade", options->reshade, "Re-shade with t0's lights: auto, always or never")
      ->capture_default_str();
  cmd->add_option("--shadows", options->shadows, "Shadowing when re-shading: auto (maps up to 250k triangles, else rays), map or rays")
      ->capture_default_str();
  cmd->add_option("--shadow-map-size", options->shadowMapSize, "Depth-map texels per side (0 = 4 per image pixel, 512..2048)")->capture_default_str();
  cmd->add_option("--flow-depth-tolerance", options->flowDepthTolerance,
                  "Relative depth gap that splits samples of one object into separate flows")
      ->capture_default_str();
  cmd->add_flag("--no-reflections", options->noReflections,
                "Do not beam/pencil-trace: reflections and refractions move with the mirror or glass (the previous method)");
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runFilter(*options); });
}

}  // namespace pixtrace::cli
