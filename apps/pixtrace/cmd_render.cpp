// `pixtrace render`, `pixtrace reference` and `pixtrace scenes`: options in, library calls out.
#include <filesystem>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "cli_options.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/video.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

namespace {

struct RenderOptions {
  CommonOptions common;
  SceneOptions scene;
  GBufferOptions gbuffer;
  std::string out, sequence, json;
};

struct ReferenceOptions {
  CommonOptions common;
  SceneOptions scene;
  std::string out, json;
  int spp = 64;
  FilterKernel kernel = FilterKernel::Box;
  bool video = false;
};

std::string summaryLine(const std::string& what, const SequenceSummary& s, const std::string& dir) {
  return fmt::format("{} {} frames at {}x{} in {:.2f} s ({:.3f} s/frame tracing, {:.2f} Mrays/s; {:.2f} s writing) -> {}",
                     what, s.frames, s.width, s.height, s.wallSeconds, s.secondsPerFrame(), s.raysPerSecond() / 1e6,
                     s.writeSeconds, dir);
}

// --sequence takes the same A:B as --frames; its errors name --sequence.
FrameRange parseSequenceRange(const std::string& text, int frameCount) {
  try {
    return parseFrameRange(text, {}, frameCount);
  } catch (const Error& e) {
    std::string message = e.what();
    if (message.rfind("--frames", 0) == 0) message.replace(0, 8, "--sequence");
    throw Error(message);
  }
}

void runRender(RenderOptions& o) {
  ThreadScope threads(o.common);
  Scene scene = resolveGBufferSettings(o.scene, o.gbuffer);
  if (!o.sequence.empty()) o.gbuffer.settings.sequence = parseSequenceRange(o.sequence, scene.frameCount);
  ProgressReporter progress(renderedFrames(o.gbuffer.settings).count(), "render", o.common.quiet);
  SequenceSummary s = renderGBufferSequence(scene, o.gbuffer.settings, o.out, [&] { progress.update(); });
  progress.done();
  if (!o.json.empty()) writeJsonSummary(o.json, sequenceSummaryJson(s, o.out));
  if (o.json == "-") return;
  fmt::print("{}{}\n",
             summaryLine(fmt::format("rendered G-buffer ({} jitter):", nameOf(jitterModeNames(), o.gbuffer.settings.jitter)),
                         s, o.out),
             s.framesSkipped ? fmt::format(" ({} frames already complete, skipped)", s.framesSkipped) : "");
}

// The description of a reference run (reference.json plus where its video went).
void writeReferenceOutputs(const ReferenceOptions& o, double fps) {
  std::string infoPath = (fs::path(o.out) / "reference.json").string();
  nlohmann::json info = nlohmann::json::parse(readTextFile(infoPath));
  info["out"] = o.out;
  info["video"] = nullptr;
  if (o.video) {
    std::string video = (fs::path(o.out) / "video.mp4").string();
    writeSequenceVideo(o.out, fps, video);
    info["video"] = video;
    fmt::print("reference: video {}\n", video);
  }
  if (!o.json.empty()) writeFileAtomically(o.json, info.dump(2) + "\n");
}

void runReference(const ReferenceOptions& o) {
  ThreadScope threads(o.common);
  if (o.video) requireFfmpeg();  // before rendering, not after
  Scene scene = loadScene(o.scene.scene, o.scene.load);
  FrameRange range = parseFrameRange(o.scene.frames, {0, scene.frameCount}, scene.frameCount);
  int width = o.scene.width > 0 ? o.scene.width : scene.defaultWidth;
  int height = o.scene.height > 0 ? o.scene.height : scene.defaultHeight;
  ProgressReporter progress(range.count(), "reference", o.common.quiet);
  SequenceSummary s =
      renderReferenceSequence(scene, range, width, height, o.spp, o.scene.seed, o.out, [&] { progress.update(); },
                              o.kernel);
  progress.done();
  const std::string kernel =
      o.kernel == FilterKernel::Box ? "" : fmt::format(", {} kernel", nameOf(filterKernelNames(), o.kernel));
  fmt::print("{}\n", summaryLine(fmt::format("rendered reference ({} spp{}):", o.spp, kernel), s, o.out));
  if (o.video || !o.json.empty()) writeReferenceOutputs(o, scene.fps);
}

void runScenes() {
  for (const BuiltinSceneInfo& info : builtinScenes()) fmt::print("{:<16} {}\n", info.name, info.description);
}

}  // namespace

void registerSceneCommands(CLI::App& app) {
  auto render = std::make_shared<RenderOptions>();
  CLI::App* r = app.add_subcommand("render", "Render a 1-spp jittered G-buffer sequence (EXR per frame + manifest)");
  addSceneOptions(r, render->scene);
  addGBufferOptions(r, render->gbuffer);
  addHandlesOption(r, render->gbuffer.settings.handles);
  r->add_option("-o,--out", render->out, "Output directory (created if needed)")->required();
  r->add_option("--sequence", render->sequence, sequence_help::kSequence);
  addForceFlag(r, render->gbuffer.settings.force);
  r->add_option("--json", render->json, sequence_help::kJson);
  addCommonOptions(r, render->common);
  r->callback([render] { runRender(*render); });

  auto reference = std::make_shared<ReferenceOptions>();
  CLI::App* ref = app.add_subcommand("reference", "Render supersampled reference frames (EXR linear + PNG sRGB)");
  addSceneOptions(ref, reference->scene);
  ref->add_option("--spp", reference->spp, "Samples per pixel, stratified on a cols x rows grid (8 = 4x2)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1 << 20));
  addChoice(ref, "--kernel", reference->kernel, filterKernelNames(),
            "Pixel filter of the supersamples: the box averages each pixel's own; tent and gaussian weigh the "
            "neighbours' in as `filter --kernel` does, for a reference with the filter's kernel",
            "kernel");
  ref->add_option("-o,--out", reference->out, "Output directory (created if needed)")->required();
  ref->add_flag("--video", reference->video, "Also write OUT/video.mp4 (H.264, the scene's fps; needs ffmpeg)");
  ref->add_option("--json", reference->json, "Also write the run's description (reference.json and video) here");
  addCommonOptions(ref, reference->common);
  ref->callback([reference] { runReference(*reference); });

  auto sceneOptions = std::make_shared<CommonOptions>();
  CLI::App* scenes = app.add_subcommand("scenes", "List the built-in scenes");
  addCommonOptions(scenes, *sceneOptions);
  scenes->callback(runScenes);
}

}  // namespace pixtrace::cli
