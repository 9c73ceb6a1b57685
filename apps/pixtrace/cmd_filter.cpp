// `pixtrace filter`: the pixel-tracing filter over a G-buffer sequence directory.
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_options.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/video.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/filter/memory_estimate.h"
#include "pixtrace/pipeline/sequence.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct FilterCommandOptions {
  CommonOptions common;
  FilterOptions filter;
  std::string input, output, frames, json;
  bool video = false, force = false;
};

FrameRange outputRange(const FilterCommandOptions& o, const Manifest& manifest) {
  int sequenceEnd = manifest.frames.back() + 1;
  FrameRange range = parseFrameRange(o.frames, {manifest.frames.front(), sequenceEnd}, sequenceEnd);
  if (range.begin < manifest.frames.front())
    throw Error(o.input, fmt::format("--frames {} starts before the sequence's first frame {}", o.frames,
                                     manifest.frames.front()));
  return range;
}

void runFilter(const FilterCommandOptions& o) {
  ThreadScope threads(o.common);
  PixelTracingFilter filter(o.input);
  const Manifest& manifest = filter.manifest();
  ensureDistinctDirectories(o.input, o.output);
  warnOfIgnoredFilterOptions(o.filter, o.common.quiet);
  filter.setSettings(filterSettingsOf(o.filter));
  filter.commit();
  const FilterSettings& settings = filter.settings();
  // Every refusal before the output directory is made.
  enforceMemoryLimit(estimateFilterMemory(manifest, settings, kDirectoryFramesReadAhead), o.filter.maxMemoryBytes, o.input);
  if (o.video) requireFfmpeg();  // before the work, not after it
  ensureWritableDirectory(o.output);
  std::vector<int> outputs = outputFramesIn(manifest, outputRange(o, manifest));
  int sequenceLength = manifest.frames.back() - manifest.frames.front() + 1;
  if (settings.window > sequenceLength && !o.common.quiet)
    fmt::print(stderr, "pixtrace: warning: window {} is longer than the sequence ({} frames); it is clipped\n",
               settings.window, sequenceLength);

  nlohmann::json log = filterSettingsJson(settings);  // what ran, every automatic choice resolved
  log["input"] = o.input;
  log["coverage"] = o.filter.outputs.coverage;
  log["frames"] = nlohmann::json::array();
  ProgressReporter progress(static_cast<long>(outputs.size()), "filter", o.common.quiet);
  FilterPass pass =
      filterSequenceFrames(filter, o.input, outputs, o.output, o.force, [&] { progress.update(); }, o.filter.outputs);
  progress.done();
  FilterStats total;
  for (const FilterStats& stats : pass.frames) {
    log["frames"].push_back(filterStatsJson(stats));
    total.samplesTraced += stats.samplesTraced;
    total.samplesReshaded += stats.samplesReshaded;
  }
  log["framesSkipped"] = pass.framesSkipped;
  log["peakFramesResident"] = filter.peakFramesResident();
  if (o.video) {
    log["video"] = (fs::path(o.output) / "video.mp4").string();
    writeSequenceVideo(o.output, manifest.fps, log["video"]);
  }
  writeFileAtomically((fs::path(o.output) / "filter.json").string(), log.dump(1) + "\n");
  if (!o.json.empty()) writeFileAtomically(o.json, log.dump(1) + "\n");
  if (pass.framesSkipped) fmt::print("filter: {} output frames already complete, skipped\n", pass.framesSkipped);
  fmt::print("filtered {} frames of {} (T={}) in {:.2f} s: {:.1f} M traced samples/s, {:.1f}% re-shaded -> {}\n",
             pass.framesFiltered, o.input, settings.window, pass.seconds,
             pass.seconds > 0 ? pass.samplesTraced / pass.seconds / 1e6 : 0.0,
             total.samplesTraced ? 100.0 * total.samplesReshaded / total.samplesTraced : 0.0, o.output);
}

}  // namespace

void registerFilterCommands(CLI::App& app) {
  auto options = std::make_shared<FilterCommandOptions>();
  CLI::App* cmd = app.add_subcommand("filter", "Anti-alias a G-buffer sequence with the pixel-tracing filter");
  cmd->add_option("DIR", options->input, "G-buffer sequence directory (from `pixtrace render`)")->required();
  cmd->add_option("-o,--out", options->output,
                  "Output directory for frame_*.exr/png (coverage_*.exr with --coverage-aov) and filter.json")
      ->required();
  cmd->add_option("--frames", options->frames, "Output frames A:B (half-open); default: the whole sequence");
  addFilterOptions(cmd, options->filter);
  addForceFlag(cmd, options->force);
  cmd->add_flag("--video", options->video, "Also write OUT/video.mp4 (H.264, the sequence's fps; needs ffmpeg)");
  cmd->add_option("--json", options->json, "Also write the run's log (filter.json) here");
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runFilter(*options); });
}

}  // namespace pixtrace::cli
