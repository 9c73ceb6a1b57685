#include "cli_options.h"

#include <optional>

#include <fmt/format.h>

#include "pixtrace/filter/edge_visibility.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/memory.h"
#include "pixtrace/filter/memory_estimate.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/scene_io.h"
#include "pixtrace/shade/shadow_buffers.h"

namespace pixtrace::cli {

namespace {
constexpr int kMaxImageSide = 16384;

// --window takes a number of frames or "auto" (stored as 0, which the library resolves).
std::string parseWindow(std::string& text) {
  if (text == "auto") {
    text = "0";
    return {};
  }
  size_t used = 0;
  try {
    int value = std::stoi(text, &used);
    if (used == text.size() && value >= 1) return {};
  } catch (const std::exception&) {
  }
  return "--window '" + text + "': expected a number of frames (at least 1) or 'auto'";
}
}  // namespace

void addSceneOptions(CLI::App* cmd, SceneOptions& o) {
  cmd->add_option("SCENE", o.scene, "Built-in scene name (see `pixtrace scenes`) or a .json/.gltf/.glb/.obj file")->required();
  cmd->add_option("--frames", o.frames, "Frames A:B, half-open (default: all of the scene's frames)");
  cmd->add_option("--width", o.width, "Image width in pixels (default: the scene's)")->check(CLI::Range(1, kMaxImageSide));
  cmd->add_option("--height", o.height, "Image height in pixels (default: the scene's)")->check(CLI::Range(1, kMaxImageSide));
  cmd->add_option("--seed", o.seed, "Seed of every random choice (jitter, strata)")->capture_default_str();
  cmd->add_option("--animation", o.load.animation, "glTF: the animation clip to play, NAME or INDEX (default: the first)");
  cmd->add_option("--fps", o.load.fps, "Frames per second (default: the scene's; glTF 24); the frame count follows")
      ->check(CLI::PositiveNumber);
}

void addGBufferOptions(CLI::App* cmd, GBufferOptions& o) {
  addChoice(cmd, "--jitter", o.settings.jitter, jitterModeNames(), "Sub-pixel jitter over frames", "jitter mode");
  cmd->add_option("--tracking-epoch", o.settings.trackingEpoch,
                  "Frames per epoch of the surface-tracked jitter: each frame's points are fixed to where its "
                  "epoch's middle frame saw the surface (0 = one epoch anchored at frame 0)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxTrackingEpoch));
  addChoice(cmd, "--compression", o.settings.compression, gbufferCompressionNames(), "G-buffer EXR codec, all lossless", "compression");
  cmd->add_flag("--shadow-buffers", o.shadowBuffers,
                "Also store each frame's shadow depth maps (filter re-shading then costs no scene work)");
  cmd->add_option("--shadow-buffer-size", o.settings.shadowMapSize, "Texels per side of the stored maps (0 = auto)")
      ->capture_default_str()
      ->check(CLI::Range(0, 16384));
  cmd->add_flag("--aovs", o.settings.aovs,
                "Also store AOVs other tools read: albedo.RGB, N.XYZ (world), Z (finite), forward.uv: motion to "
                "the next frame (pixels, +Y up); run stores them only with --keep-gbuffer (docs/FORMAT.md)");
}

void addHandlesOption(CLI::App* cmd, int& handles) {
  cmd->add_option_function<std::string>(
         "--handles",
         [&handles](const std::string& text) {
           if (text == "auto") {
             handles = kAutoHandles;
             return;
           }
           size_t used = 0;
           try {
             int value = std::stoi(text, &used);
             if (used == text.size() && value >= 0 && value <= kMaxHandles) {
               handles = value;
               return;
             }
           } catch (const std::exception&) {
           }
           throw CLI::ValidationError(
               fmt::format("--handles '{}': expected 'auto' or a number of frames from 0 to {}", text, kMaxHandles));
         },
         sequence_help::kHandles)
      ->default_str(handles == kAutoHandles ? "auto" : std::to_string(handles));
}

Scene resolveGBufferSettings(const SceneOptions& s, GBufferOptions& g) {
  Scene scene = loadScene(s.scene, s.load);
  g.settings.frames = parseFrameRange(s.frames, {0, scene.frameCount}, scene.frameCount);
  g.settings.width = s.width > 0 ? s.width : scene.defaultWidth;
  g.settings.height = s.height > 0 ? s.height : scene.defaultHeight;
  g.settings.seed = s.seed;
  if (!g.shadowBuffers) g.settings.shadowMapSize = 0;
  else if (g.settings.shadowMapSize == 0) g.settings.shadowMapSize = autoShadowMapSize(g.settings.width, g.settings.height);
  return scene;
}

void addFilterOptions(CLI::App* cmd, FilterOptions& o) {
  const FilterSettings defaults;
  cmd->add_option_function<std::string>(
         "-T,--window",
         [&o](std::string text) {
           std::string problem = parseWindow(text);
           if (!problem.empty()) throw CLI::ValidationError(problem);
           o.settings.window = std::stoi(text);
         },
         settings_help::kWindow)
      ->default_str(std::to_string(defaults.window));
  addChoice(cmd, "--window-ends", o.settings.windowEnds, windowEndsNames(), settings_help::kWindowEnds, "window ends");
  addChoice(cmd, "--temporal-weight", o.settings.temporalWeight, temporalWeightNames(), settings_help::kTemporalWeight,
            "temporal weight");
  o.strata = addChoice(cmd, "--strata", o.settings.strata, subpixelStrataNames(), settings_help::kStrata, "strata");
  addChoice(cmd, "--flow-coverage", o.settings.flowCoverage, flowCoverageNames(), settings_help::kFlowCoverage, "flow coverage");
  addChoice(cmd, "--hidden-test", o.settings.hiddenTest, hiddenTestNames(), settings_help::kHiddenTest, "hidden test");
  cmd->add_option("--edge-rays", o.settings.edgeRays, settings_help::kEdgeRays)
      ->capture_default_str()
      ->check([](const std::string& text) {
        try {
          return validEdgeRayCount(std::stoi(text)) ? std::string() : "must be 0 or a square from 1 to 64, got " + text;
        } catch (const std::exception&) {
          return "must be 0 or a square from 1 to 64, got " + text;
        }
      });
  cmd->add_option("--top-up", o.settings.topUp, settings_help::kTopUp)->capture_default_str()->check(CLI::Range(0.0, 1.0));
  addChoice(cmd, "--kernel", o.settings.kernel, filterKernelNames(), settings_help::kKernel, "kernel");
  addChoice(cmd, "--reshade", o.settings.reshade, reshadeModeNames(), settings_help::kReshade, "reshade mode");
  addChoice(cmd, "--shadows", o.settings.shadows, shadowModeNames(), settings_help::kShadows, "shadow mode");
  cmd->add_option("--shadow-map-size", o.settings.shadowMapSize, settings_help::kShadowMapSize)
      ->capture_default_str()
      ->check(CLI::Range(0, 16384));
  cmd->add_option("--flow-depth-tolerance", o.settings.flowDepthTolerance, settings_help::kFlowDepthTolerance)
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_flag("--no-optical-paths,--no-reflections", o.noOpticalPaths, settings_help::kNoOpticalPaths);
  cmd->add_flag("--internal-reflections", o.settings.internalReflections, settings_help::kInternalReflections);
  o.maxMemoryBytes = *parseMemorySize(kDefaultMemoryLimit);
  cmd->add_option_function<std::string>(
         "--max-memory",
         [&o](const std::string& text) {
           std::optional<size_t> bytes = parseMemorySize(text);
           if (!bytes) throw CLI::ValidationError("--max-memory: expected auto, none or a size like 8G or 512M, got '" + text + "'");
           o.maxMemoryBytes = *bytes;
         },
         kMaxMemoryHelp)
      ->default_str(kDefaultMemoryLimit);
  cmd->add_flag("--coverage-aov", o.outputs.coverage, kCoverageAovHelp);
}

FilterSettings filterSettingsOf(const FilterOptions& o) {
  FilterSettings settings = o.settings;
  settings.opticalPaths = !o.noOpticalPaths;
  return settings;
}

void warnOfIgnoredFilterOptions(const FilterOptions& o, bool quiet) {
  if (quiet || !o.strata || o.strata->count() == 0) return;
  if (o.settings.strata == SubpixelStrata::Plane && o.settings.kernel != FilterKernel::Box)
    fmt::print(stderr, "pixtrace: warning: --strata plane needs the box kernel; --kernel {} keeps 2x2\n",
               nameOf(filterKernelNames(), o.settings.kernel));
}

}  // namespace pixtrace::cli
