// `pixtrace demo`: a small end-to-end run on the built-in `checker` scene: render the 1-spp
// G-buffer sequence, filter it, render the reference and 16-spp supersampling of the same
// frames, and print PSNR and time per frame for each.
#include <chrono>
#include <filesystem>

#include <fmt/format.h>

#include "cli_common.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/scene_io.h"
#include "render_jobs.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct DemoOptions {
  CommonOptions common;
  std::string out = "pixtrace-demo";
  std::string scene = "checker";
  int size = 96;
  int frames = 24;
  int window = 16;
  int referenceSpp = 256;
};

/// The demo's inputs and where each stage writes.
struct DemoPlan {
  Scene scene;
  FrameRange frames;     ///< Rendered as the G-buffer sequence.
  FrameRange evaluated;  ///< The middle frames, whose windows lie inside the sequence.
  ImageSize size;
  std::string gbufferDir, filteredDir, referenceDir, supersampledDir;
};

DemoPlan planDemo(const DemoOptions& o) {
  auto dir = [&](const char* name) { return (fs::path(o.out) / name).string(); };
  DemoPlan plan{loadScene(o.scene), {}, {}, {o.size, o.size}, dir("gbuffer"), dir("filtered"), dir("reference"),
                dir("supersampled-16spp")};
  plan.frames = parseFrameRange("0:" + std::to_string(o.frames), {0, o.frames}, plan.scene.frameCount);
  int margin = std::min(o.window / 2, (o.frames - 1) / 2);
  plan.evaluated = {margin, std::max(margin + 1, o.frames - margin)};
  return plan;
}

/// Filters the evaluated frames, writing frame_*.exr/png; returns seconds per frame.
double filterSequence(const DemoPlan& plan, int window, bool quiet) {
  ensureWritableDirectory(plan.filteredDir);
  PixelTracingFilter filter(plan.gbufferDir);
  FilterSettings settings;
  settings.window = window;
  filter.setSettings(settings);
  filter.commit();
  double seconds = 0;
  for (int t0 = plan.evaluated.begin; t0 < plan.evaluated.end; ++t0) {
    FilteredFrame result = filter.execute(t0);
    seconds += result.stats.seconds;
    writeExr(fmt::format("{}/frame_{:06d}.exr", plan.filteredDir, t0), result.color);
    writePng(fmt::format("{}/frame_{:06d}.png", plan.filteredDir, t0), result.color);
  }
  if (!quiet) fmt::print(stderr, "\n");
  return seconds / plan.evaluated.count();
}

/// PSNR (sRGB) of the evaluated frames of `dir` against the reference, over all of them.
double sequencePsnr(const DemoPlan& plan, const std::string& dir) {
  double mse = 0;
  for (int f = plan.evaluated.begin; f < plan.evaluated.end; ++f)
    mse += meanSquaredErrorSrgb(readImage(fmt::format("{}/frame_{:06d}.exr", dir, f)),
                                readImage(fmt::format("{}/frame_{:06d}.exr", plan.referenceDir, f)));
  return psnrFromMse(mse / plan.evaluated.count());
}

void printStage(const char* stage, const SequenceSummary& s, const std::string& dir) {
  fmt::print("  {:<22} {:>3} frames {}x{}  {:7.3f} s/frame  {:7.2f} Mrays/s  -> {}\n", stage, s.frames, s.width,
             s.height, s.secondsPerFrame(), s.raysPerSecond() / 1e6, dir);
}

void runDemo(const DemoOptions& o) {
  ThreadScope threads(o.common);
  DemoPlan plan = planDemo(o);
  fmt::print("pixtrace demo: scene '{}', frames {}:{}, {}x{}, evaluated frames {}:{}\n", plan.scene.name,
             plan.frames.begin, plan.frames.end, plan.size.width, plan.size.height, plan.evaluated.begin,
             plan.evaluated.end);
  SequenceSummary gbuffer = renderGBufferSequence(plan.scene, plan.frames, plan.size, JitterMode::Halton, 1,
                                                  plan.gbufferDir, o.common.quiet);
  printStage("G-buffer (1 spp)", gbuffer, plan.gbufferDir);
  double filterSeconds = filterSequence(plan, o.window, o.common.quiet);
  SequenceSummary supersampled = renderReferenceSequence(plan.scene, plan.evaluated, plan.size, 16, 2,
                                                         plan.supersampledDir, o.common.quiet);
  printStage("supersampling (16 spp)", supersampled, plan.supersampledDir);
  SequenceSummary reference = renderReferenceSequence(plan.scene, plan.evaluated, plan.size, o.referenceSpp, 1,
                                                      plan.referenceDir, o.common.quiet);
  printStage(fmt::format("reference ({} spp)", o.referenceSpp).c_str(), reference, plan.referenceDir);

  fmt::print("\n  {:<34} {:>9} {:>14}\n", "method", "PSNR dB", "s/frame");
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", "1 spp (the G-buffer's colour)", sequencePsnr(plan, plan.gbufferDir),
             gbuffer.secondsPerFrame());
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", fmt::format("pixel-tracing filter, T={}", o.window),
             sequencePsnr(plan, plan.filteredDir), gbuffer.secondsPerFrame() + filterSeconds);
  fmt::print("  {:<34} {:9.2f} {:14.4f}\n", "supersampling, 16 spp", sequencePsnr(plan, plan.supersampledDir),
             supersampled.secondsPerFrame());
  fmt::print("  (PSNR on sRGB against {} spp; the filter's time includes its 1-spp render)\n", o.referenceSpp);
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
