// `pixtrace demo`: a small end-to-end run on the built-in `checker` scene: `pixtrace run`
// (render the 1-spp G-buffer and filter it in one process), then 16-spp supersampling and
// a reference of the same frames, and print PSNR and time per frame (as the user waits,
// files included) for each.
#include <filesystem>

#include <fmt/format.h>

#include "cli_common.h"
#include "cli_options.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct DemoOptions {
  CommonOptions common;
  std::string out = "pixtrace-demo";
  std::string scene = "checker";
  int size = 256;
  int frames = 24;
  int window = 16;
  int referenceSpp = 256;
};

/// The demo's inputs and where each stage writes.
struct DemoPlan {
  Scene scene;
  FrameRange frames;     ///< Rendered as the G-buffer sequence.
  FrameRange evaluated;  ///< Every frame: the run's handles give the end frames whole windows too.
  int size = 0;
  std::string oneSampleDir, filteredDir, referenceDir, supersampledDir;
};

DemoPlan planDemo(const DemoOptions& o) {
  auto dir = [&](const char* name) { return (fs::path(o.out) / name).string(); };
  DemoPlan plan{loadScene(o.scene), {}, {}, o.size, dir("1spp"), dir("filtered"), dir("reference"),
                dir("supersampled-16spp")};
  plan.frames = parseFrameRange("0:" + std::to_string(o.frames), {0, o.frames}, plan.scene.frameCount);
  // Every frame, the ends included: frames near a tracking anchor score higher than frames
  // whose window straddles two epochs (docs/RESULTS.md, "Every frame"), so a middle run would flatter.
  plan.evaluated = plan.frames;
  return plan;
}

/// PSNR (sRGB) of the evaluated frames of `dir` against the reference, over all of them.
double sequencePsnr(const DemoPlan& plan, const std::string& dir) {
  double mse = 0;
  for (int f = plan.evaluated.begin; f < plan.evaluated.end; ++f)
    mse += meanSquaredErrorSrgb(readImage(sequenceFilePath(dir, f, "exr")),
                                readImage(sequenceFilePath(plan.referenceDir, f, "exr")));
  return psnrFromMse(mse / plan.evaluated.count());
}

/// Seconds per frame as the user waits for it: the whole command, files included.
double wallPerFrame(const SequenceSummary& s) { return s.frames ? s.wallSeconds / s.frames : 0; }

SequenceSummary referenceStage(const DemoPlan& plan, FrameRange frames, int spp, uint64_t seed, const std::string& dir,
                               const char* label, bool quiet) {
  ProgressReporter progress(frames.count(), label, quiet);
  SequenceSummary s =
      renderReferenceSequence(plan.scene, frames, plan.size, plan.size, spp, seed, dir, [&] { progress.update(); });
  progress.done();
  fmt::print("  {:<24} {:>3} frames {}x{}  {:7.3f} s/frame  -> {}\n", label, s.frames, s.width, s.height,
             wallPerFrame(s), dir);
  return s;
}

void runDemo(const DemoOptions& o) {
  ThreadScope threads(o.common);
  DemoPlan plan = planDemo(o);
  fmt::print("pixtrace demo: scene '{}', frames {}:{}, {}x{}, evaluated frames {}:{}\n", plan.scene.name,
             plan.frames.begin, plan.frames.end, plan.size, plan.size, plan.evaluated.begin, plan.evaluated.end);
  RunSettings run;
  run.render.frames = plan.frames;
  run.render.width = run.render.height = plan.size;
  run.filter.window = o.window;
  run.outDir = plan.filteredDir;
  run.render.force = true;  // the demo reports the run's times: a rerun must not skip the work
  ProgressReporter progress(plan.frames.count(), "run", o.common.quiet);
  RunReport filtered = runPipeline(plan.scene, run, [&] { progress.update(); });
  progress.done();
  double filterPerFrame = filtered.wallSeconds / filtered.framesFiltered;
  fmt::print("  {:<24} {:>3} frames {}x{}  {:7.3f} s/frame  (render {:.3f}, filter {:.3f}, write {:.3f})  -> {}\n",
             "run: 1 spp + filter", filtered.framesFiltered, plan.size, plan.size, filterPerFrame,
             filtered.renderSeconds / filtered.framesRendered, filtered.filterSeconds / filtered.framesFiltered,
             filtered.writeSeconds / filtered.framesFiltered, plan.filteredDir);
  SequenceSummary supersampled =
      referenceStage(plan, plan.evaluated, 16, 2, plan.supersampledDir, "supersampling (16 spp)", o.common.quiet);
  SequenceSummary oneSample = referenceStage(plan, plan.evaluated, 1, 3, plan.oneSampleDir, "1 spp", o.common.quiet);
  referenceStage(plan, plan.evaluated, o.referenceSpp, 1, plan.referenceDir,
                 fmt::format("reference ({} spp)", o.referenceSpp).c_str(), o.common.quiet);

  fmt::print("\n  {:<34} {:>9} {:>14}\n", "method", "PSNR dB", "s/frame");
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", "1 spp", sequencePsnr(plan, plan.oneSampleDir), wallPerFrame(oneSample));
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", fmt::format("pixel-tracing filter, T={}", filtered.window),
             sequencePsnr(plan, plan.filteredDir), filterPerFrame);
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", "supersampling, 16 spp", sequencePsnr(plan, plan.supersampledDir),
             wallPerFrame(supersampled));
  fmt::print("  (PSNR on sRGB against {} spp; times are whole commands per frame, files included;\n"
             "   the filter's includes its 1-spp render)\n", o.referenceSpp);
}

}  // namespace

void registerDemoCommand(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Render, filter and evaluate a small sequence of a built-in scene");
  cmd->add_option("--scene", options->scene, "Built-in scene or scene file")->capture_default_str();
  cmd->add_option("-T,--window", options->window, "Filter window in frames")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("-o,--out", options->out, "Output directory")->capture_default_str();
  cmd->add_option("--frames", options->frames, "Number of frames")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--size", options->size, "Image width and height")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--spp", options->referenceSpp, "Reference samples per pixel")->capture_default_str()->check(CLI::PositiveNumber);
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runDemo(*options); });
}

}  // namespace pixtrace::cli
