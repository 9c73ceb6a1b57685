// `pixtrace render`, `pixtrace reference` and `pixtrace scenes`.
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/render/shadow_buffers.h"
#include "pixtrace/scene/scene_io.h"
#include "render_jobs.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {

ImageSize resolveSize(const Scene& scene, ImageSize requested) {
  ImageSize size{requested.width > 0 ? requested.width : scene.defaultWidth,
                 requested.height > 0 ? requested.height : scene.defaultHeight};
  if (size.width > 16384 || size.height > 16384)
    throw Error(fmt::format("image size {}x{} is too large (at most 16384 per side)", size.width, size.height));
  return size;
}

SequenceSummary renderGBufferSequence(const Scene& scene, FrameRange range, ImageSize size, JitterMode jitter,
                                      uint64_t seed, const std::string& dir, bool quiet, int shadowMapSize,
                                      GBufferCompression compression) {
  ensureWritableDirectory(dir);
  // An older sequence's manifest would make a half-rewritten directory look complete.
  std::filesystem::remove(std::filesystem::path(dir) / "manifest.json");
  Renderer renderer(scene);
  Manifest manifest;
  manifest.width = size.width;
  manifest.height = size.height;
  manifest.fps = scene.fps;
  manifest.slots = slotCount(scene.maxDepth);
  manifest.jitter = jitter;
  manifest.seed = seed;
  manifest.scene = scene;
  manifest.shadowMapSize = shadowMapSize;
  SequenceSummary summary{0, size.width, size.height, 0, 0};
  ProgressReporter progress(range.count(), "render", quiet);
  GBufferFrame frame;  // reused: its node channels are allocated once
  for (int f = range.begin; f < range.end; ++f) {
    FrameState state = renderer.frameState(f, size.width, size.height);
    RenderStats stats;
    renderer.renderGBuffer(state, jitter, seed, frame, &stats);
    writeGBufferFrame(frameFilePath(dir, f), frame, compression);
    if (shadowMapSize > 0)
      writeShadowBuffers((fs::path(dir) / shadowBufferFileName(f)).string(), buildShadowMaps(scene, state, shadowMapSize));
    manifest.frames.push_back(f);
    manifest.states.push_back(state);
    summary.frames++;
    summary.rays += stats.rays;
    summary.seconds += stats.seconds;
    progress.update();
  }
  progress.done();
  // The manifest comes last: a directory with a manifest is a complete sequence.
  writeManifest(dir, manifest);
  return summary;
}

SequenceSummary renderReferenceSequence(const Scene& scene, FrameRange range, ImageSize size, int spp, uint64_t seed,
                                        const std::string& dir, bool quiet) {
  if (spp < 1) throw Error(fmt::format("--spp must be at least 1, got {}", spp));
  ensureWritableDirectory(dir);
  Renderer renderer(scene);
  SequenceSummary summary{0, size.width, size.height, 0, 0};
  ProgressReporter progress(range.count(), "reference", quiet);
  for (int f = range.begin; f < range.end; ++f) {
    RenderStats stats;
    Image image = renderer.renderReference(renderer.frameState(f, size.width, size.height), spp, seed, &stats);
    std::string stem = (fs::path(dir) / fmt::format("frame_{:06d}", f)).string();
    writeExr(stem + ".exr", image, {{"pixtrace.scene", scene.name}, {"pixtrace.spp", std::to_string(spp)},
                                    {"pixtrace.frame", std::to_string(f)}});
    writePng(stem + ".png", image);
    summary.frames++;
    summary.rays += stats.rays;
    summary.seconds += stats.seconds;
    progress.update();
  }
  progress.done();
  nlohmann::json info{{"scene", scene.name}, {"spp", spp}, {"seed", seed}, {"width", size.width},
                      {"height", size.height}, {"fps", scene.fps}, {"frames", {range.begin, range.end}},
                      {"seconds", summary.seconds}, {"rays", summary.rays}};
  writeFileAtomically((fs::path(dir) / "reference.json").string(), info.dump(1) + "\n");
  return summary;
}

namespace {

/// Options shared by render and reference.
struct SequenceOptions {
  CommonOptions common;
  std::string scene, frames, out;
  ImageSize size;
  uint64_t seed = 1;
  SceneLoadOptions load;
};

/// --animation and --fps: how the scene is loaded.
void addSceneLoadOptions(CLI::App* cmd, SceneLoadOptions& o) {
  cmd->add_option("--animation", o.animation, "glTF: the animation clip to play, NAME or INDEX (default: the first)");
  cmd->add_option("--fps", o.fps, "Frames per second (default: the scene's; glTF 24); the frame count follows")
      ->check(CLI::PositiveNumber);
}

struct RenderOptions : SequenceOptions {
  std::string jitter = "halton";
  bool shadowBuffers = false;
  int shadowMapSize = 0;
  std::string compression = "zip";
};

struct ReferenceOptions : SequenceOptions {
  int spp = 64;
};

void addSequenceOptions(CLI::App* cmd, SequenceOptions& o) {
  cmd->add_option("SCENE", o.scene, "Built-in scene name (see `pixtrace scenes`) or a .json/.gltf/.glb file")->required();
  cmd->add_option("--frames", o.frames, "Frames A:B, half-open (default: all of the scene's frames)");
  cmd->add_option("--width", o.size.width, "Image width in pixels (default: the scene's)")->check(CLI::PositiveNumber);
  cmd->add_option("--height", o.size.height, "Image height in pixels (default: the scene's)")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", o.seed, "Seed of every random choice (jitter, strata)")->capture_default_str();
  cmd->add_option("-o,--out", o.out, "Output directory (created if needed)")->required();
  addSceneLoadOptions(cmd, o.load);
  addCommonOptions(cmd, o.common);
}

std::string summaryLine(const char* what, const SequenceSummary& s, const std::string& dir) {
  return fmt::format("{} {} frames at {}x{} in {:.2f} s ({:.3f} s/frame, {:.2f} Mrays/s) -> {}", what, s.frames,
                     s.width, s.height, s.seconds, s.secondsPerFrame(), s.raysPerSecond() / 1e6, dir);
}

void runRender(const RenderOptions& o) {
  ThreadScope threads(o.common);
  JitterMode jitter = parseJitterMode(o.jitter);
  Scene scene = loadScene(o.scene, o.load);
  FrameRange range = parseFrameRange(o.frames, {0, scene.frameCount}, scene.frameCount);
  ImageSize size = resolveSize(scene, o.size);
  int shadowMapSize = !o.shadowBuffers ? 0 : o.shadowMapSize > 0 ? o.shadowMapSize : autoShadowMapSize(size.width, size.height);
  GBufferCompression compression = parseGBufferCompression(o.compression);
  SequenceSummary s =
      renderGBufferSequence(scene, range, size, jitter, o.seed, o.out, o.common.quiet, shadowMapSize, compression);
  fmt::print("{}\n", summaryLine(("rendered G-buffer (" + o.jitter + " jitter):").c_str(), s, o.out));
}

void runReference(const ReferenceOptions& o) {
  ThreadScope threads(o.common);
  if (o.spp < 1) throw Error(fmt::format("--spp must be at least 1, got {}", o.spp));
  Scene scene = loadScene(o.scene, o.load);
  FrameRange range = parseFrameRange(o.frames, {0, scene.frameCount}, scene.frameCount);
  SequenceSummary s = renderReferenceSequence(scene, range, resolveSize(scene, o.size), o.spp, o.seed, o.out, o.common.quiet);
  fmt::print("{}\n", summaryLine(fmt::format("rendered reference ({} spp):", o.spp).c_str(), s, o.out));
}

void runScenes() {
  for (const BuiltinSceneInfo& info : builtinScenes()) fmt::print("{:<16} {}\n", info.name, info.description);
}

}  // namespace

void registerSceneCommands(CLI::App& app) {
  auto render = std::make_shared<RenderOptions>();
  CLI::App* r = app.add_subcommand("render", "Render a 1-spp jittered G-buffer sequence (EXR per frame + manifest)");
  addSequenceOptions(r, *render);
  r->add_option("--jitter", render->jitter, "Sub-pixel jitter over frames: none, random or halton")->capture_default_str();
  r->add_option("--compression", render->compression, "G-buffer EXR compression: zip or none (both lossless)")
      ->capture_default_str();
  r->add_flag("--shadow-buffers", render->shadowBuffers,
              "Also store each frame's shadow depth maps (filter re-shading then costs no scene work)");
  r->add_option("--shadow-map-size", render->shadowMapSize, "Texels per side of the stored maps (0 = auto)")
      ->capture_default_str()->check(CLI::Range(0, 16384));
  r->callback([render] { runRender(*render); });

  auto reference = std::make_shared<ReferenceOptions>();
  CLI::App* ref = app.add_subcommand("reference", "Render supersampled reference frames (EXR linear + PNG sRGB)");
  addSequenceOptions(ref, *reference);
  ref->add_option("--spp", reference->spp, "Samples per pixel, stratified on a cols x rows grid (8 = 4x2)")->capture_default_str();
  ref->callback([reference] { runReference(*reference); });

  auto sceneOptions = std::make_shared<CommonOptions>();
  CLI::App* scenes = app.add_subcommand("scenes", "List the built-in scenes");
  addCommonOptions(scenes, *sceneOptions);
  scenes->callback(runScenes);
}

}  // namespace pixtrace::cli
