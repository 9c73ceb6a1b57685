// `pixtrace run`: the main job in one process. Renders the 1-spp G-buffer and filters each
// output frame as soon as its window is complete; the same bits as `render` then `filter`.
#include <fmt/format.h>

#include "cli_common.h"
#include "cli_options.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/pipeline/sequence.h"

namespace pixtrace::cli {

namespace {

struct RunOptions {
  CommonOptions common;
  SceneOptions scene;
  GBufferOptions gbuffer;
  FilterOptions filter;
  std::string out, keepGBuffer, json;
};

void runRun(RunOptions& o) {
  ThreadScope threads(o.common);
  Scene scene = resolveGBufferSettings(o.scene, o.gbuffer);
  warnOfIgnoredFilterOptions(o.filter, o.common.quiet);
  RunSettings settings{o.gbuffer.settings, filterSettingsOf(o.filter), o.out, o.keepGBuffer, o.filter.maxMemoryBytes,
                       o.filter.outputs};
  ProgressReporter progress(settings.render.frames.count(), "run", o.common.quiet);
  RunReport r = runPipeline(scene, settings, [&] { progress.update(); });
  progress.done();
  if (!o.json.empty()) writeJsonSummary(o.json, runReportJson(r, settings, scene));
  if (o.json == "-") return;
  if (r.framesSkipped) fmt::print("run: {} output frames already complete, skipped\n", r.framesSkipped);
  fmt::print("run {} frames of '{}' at {}x{} (T={}) in {:.2f} s: {:.3f} s per output frame "
             "(render {:.2f} s, filter {:.2f} s, write {:.2f} s; {} G-buffer frames resident) -> {}\n",
             r.framesFiltered, scene.name, r.width, r.height, r.window, r.wallSeconds,
             r.framesFiltered ? r.wallSeconds / r.framesFiltered : 0.0, r.renderSeconds, r.filterSeconds,
             r.writeSeconds, r.peakFramesResident, o.out);
}

}  // namespace

void registerRunCommand(CLI::App& app) {
  auto options = std::make_shared<RunOptions>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Render and filter in one process: the anti-aliased frames, without a G-buffer on disk");
  addSceneOptions(cmd, options->scene);
  addGBufferOptions(cmd, options->gbuffer);
  options->gbuffer.settings.handles = kDefaultRunHandles;
  addHandlesOption(cmd, options->gbuffer.settings.handles);
  addFilterOptions(cmd, options->filter);
  cmd->add_option("-o,--out", options->out,
                  "Output directory for frame_*.exr/png (coverage_*.exr with --coverage-aov) and run.json")
      ->required();
  cmd->add_option("--keep-gbuffer", options->keepGBuffer,
                  "Also write the G-buffer sequence here (what `pixtrace filter` reads)");
  addForceFlag(cmd, options->gbuffer.settings.force);
  cmd->add_option("--json", options->json, sequence_help::kJson);
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runRun(*options); });
}

}  // namespace pixtrace::cli
