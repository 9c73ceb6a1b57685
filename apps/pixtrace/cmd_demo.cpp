// `pixtrace demo`: a small end-to-end run on the built-in `checker` scene. Each stage is its
// own function so later stages (the filter, its evaluation) slot in after the renders.
#include <filesystem>

#include <fmt/format.h>

#include "cli_common.h"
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
  int frames = 8;
  int referenceSpp = 64;
};

/// The demo's inputs and where each stage writes.
struct DemoPlan {
  Scene scene;
  FrameRange frames;
  ImageSize size;
  std::string gbufferDir, referenceDir;
};

DemoPlan planDemo(const DemoOptions& o) {
  DemoPlan plan{loadScene(o.scene), {}, {o.size, o.size}, (fs::path(o.out) / "gbuffer").string(),
                (fs::path(o.out) / "reference").string()};
  plan.frames = parseFrameRange("0:" + std::to_string(o.frames), {0, o.frames}, plan.scene.frameCount);
  return plan;
}

void printStage(const char* stage, const SequenceSummary& s, const std::string& dir) {
  fmt::print("  {:<22} {:>3} frames {}x{}  {:7.3f} s/frame  {:7.2f} Mrays/s  -> {}\n", stage, s.frames, s.width,
             s.height, s.secondsPerFrame(), s.raysPerSecond() / 1e6, dir);
}

void runDemo(const DemoOptions& o) {
  ThreadScope threads(o.common);
  DemoPlan plan = planDemo(o);
  fmt::print("pixtrace demo: scene '{}', frames {}:{}, {}x{}\n", plan.scene.name, plan.frames.begin, plan.frames.end,
             plan.size.width, plan.size.height);
  SequenceSummary gbuffer = renderGBufferSequence(plan.scene, plan.frames, plan.size, JitterMode::Halton, 1,
                                                  plan.gbufferDir, o.common.quiet);
  printStage("G-buffer (1 spp)", gbuffer, plan.gbufferDir);
  SequenceSummary reference = renderReferenceSequence(plan.scene, plan.frames, plan.size, o.referenceSpp, 1,
                                                      plan.referenceDir, o.common.quiet);
  printStage(fmt::format("reference ({} spp)", o.referenceSpp).c_str(), reference, plan.referenceDir);
  fmt::print("  supersampling costs {:.1f}x the 1-spp G-buffer render per frame\n",
             gbuffer.seconds > 0 ? reference.seconds / gbuffer.seconds : 0.0);
}

}  // namespace

void registerDemoCommand(CLI::App& app) {
  auto options = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Render a small G-buffer sequence and its reference, and summarise");
  cmd->add_option("-o,--out", options->out, "Output directory")->capture_default_str();
  cmd->add_option("--frames", options->frames, "Number of frames")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--size", options->size, "Image width and height")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--spp", options->referenceSpp, "Reference samples per pixel")->capture_default_str()->check(CLI::PositiveNumber);
  addCommonOptions(cmd, options->common);
  cmd->callback([options] { runDemo(*options); });
}

}  // namespace pixtrace::cli
