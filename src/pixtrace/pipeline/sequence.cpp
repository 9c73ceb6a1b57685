#include "pixtrace/pipeline/sequence.h"

#include <chrono>
#include <filesystem>
#include <mutex>

#include <nlohmann/json.hpp>
#include <tbb/parallel_pipeline.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/shade/shadow_buffers.h"

namespace fs = std::filesystem;

namespace pixtrace {

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

void tickOnce(const ProgressTick& tick) {
  if (tick) tick();
}

// An older sequence's manifest would make a half-rewritten directory look complete.
void prepareSequenceDirectory(const std::string& dir) {
  ensureWritableDirectory(dir);
  std::error_code ignored;
  fs::remove(fs::path(dir) / "manifest.json", ignored);
}

void writeShadowBuffersOf(const std::string& dir, int frame, const std::vector<ShadowMap>& maps) {
  writeShadowBuffers((fs::path(dir) / shadowBufferFileName(frame)).string(), maps);
}

std::vector<ExrAttribute> filteredAttributes(const FilterStats& s) {
  return {{"pixtrace.window", s.window}, {"pixtrace.windowFirst", s.firstFrame}, {"pixtrace.windowLast", s.lastFrame}};
}

}  // namespace

Manifest makeManifest(const Scene& scene, const GBufferRenderSettings& settings) {
  if (settings.width < 1 || settings.height < 1)
    throw Error("image size must be positive, got " + std::to_string(settings.width) + "x" + std::to_string(settings.height));
  if (settings.frames.count() < 1) throw Error("the frame range is empty");
  Manifest manifest;
  manifest.width = settings.width;
  manifest.height = settings.height;
  manifest.fps = scene.fps;
  manifest.slots = slotCount(scene.maxDepth);
  manifest.storedSlots = producibleSlots(scene);
  manifest.jitter = settings.jitter;
  manifest.seed = settings.seed;
  manifest.scene = scene;
  manifest.shadowMapSize = settings.shadowMapSize;
  for (int f = settings.frames.begin; f < settings.frames.end; ++f) {
    manifest.frames.push_back(f);
    manifest.states.push_back(scene.evaluate(scene.frameTime(f), settings.width, settings.height, f));
  }
  return manifest;
}

SequenceSummary renderGBufferSequence(const Scene& scene, const GBufferRenderSettings& settings, const std::string& dir,
                                      const ProgressTick& tick) {
  auto wallStart = Clock::now();
  // Rendered from the manifest as stored, like `pixtrace run`, so the two give the same bits.
  const Manifest manifest = normalisedManifest(makeManifest(scene, settings));
  prepareSequenceDirectory(dir);
  Renderer renderer(manifest.scene);
  SequenceSummary summary{0, settings.width, settings.height};
  GBufferFrame frame;  // reused: its node channels are allocated once
  for (size_t k = 0; k < manifest.frames.size(); ++k) {
    const FrameState& state = manifest.states[k];
    RenderStats stats;
    renderer.renderGBuffer(state, settings.jitter, settings.seed, frame, &stats);
    if (settings.aovs) renderer.renderAovs(state, frame);
    auto writeStart = Clock::now();
    writeGBufferFrame(frameFilePath(dir, state.frame), frame, settings.compression, manifest.fps);
    if (settings.shadowMapSize > 0)
      writeShadowBuffersOf(dir, state.frame, buildShadowMaps(manifest.scene, state, settings.shadowMapSize));
    summary.writeSeconds += secondsSince(writeStart);
    summary.frames++;
    summary.rays += stats.rays;
    summary.renderSeconds += stats.seconds;
    tickOnce(tick);
  }
  // The manifest comes last: a directory with a manifest is a complete sequence.
  writeManifest(dir, manifest);
  summary.wallSeconds = secondsSince(wallStart);
  return summary;
}

SequenceSummary renderReferenceSequence(const Scene& scene, FrameRange frames, int width, int height, int spp,
                                        uint64_t seed, const std::string& dir, const ProgressTick& tick) {
  auto wallStart = Clock::now();
  ensureWritableDirectory(dir);
  Renderer renderer(scene);  // renderReference validates spp, the one place that does
  SequenceSummary summary{0, width, height};
  for (int f = frames.begin; f < frames.end; ++f) {
    RenderStats stats;
    Image image = renderer.renderReference(renderer.frameState(f, width, height), spp, seed, &stats);
    auto writeStart = Clock::now();
    writeExr(sequenceFilePath(dir, f, "exr"), image,
             {{"pixtrace.scene", scene.name}, {"pixtrace.spp", spp}, {"pixtrace.frame", f}}, scene.fps);
    writePng(sequenceFilePath(dir, f, "png"), image);
    summary.writeSeconds += secondsSince(writeStart);
    summary.frames++;
    summary.rays += stats.rays;
    summary.renderSeconds += stats.seconds;
    tickOnce(tick);
  }
  nlohmann::json info{{"scene", scene.name}, {"spp", spp}, {"seed", seed}, {"width", width},
                      {"height", height}, {"fps", scene.fps}, {"frames", {frames.begin, frames.end}},
                      {"seconds", summary.renderSeconds}, {"rays", summary.rays}};
  writeFileAtomically((fs::path(dir) / "reference.json").string(), info.dump(1) + "\n");
  summary.wallSeconds = secondsSince(wallStart);
  return summary;
}

void writeFilteredFrame(const std::string& dir, const FilteredFrame& result, double fps) {
  const FilterStats& s = result.stats;
  writeExr(sequenceFilePath(dir, s.outputFrame, "exr"), result.color, filteredAttributes(s), fps);
  writePng(sequenceFilePath(dir, s.outputFrame, "png"), result.color);
  writeExr(sequenceFilePath(dir, s.outputFrame, "exr", "coverage"), result.coverage, filteredAttributes(s), fps);
}

std::vector<int> outputFramesIn(const Manifest& manifest, FrameRange frames) {
  std::vector<int> outputs;
  for (int f : manifest.frames)
    if (f >= frames.begin && f < frames.end) outputs.push_back(f);
  return outputs;
}

// ---------------------------------------------------------------------------------------------
// The main job in one process.

namespace {

/// A frame on its way from the renderer to the filter.
struct RenderedFrame {
  int frame = 0;
  GBufferFrame gbuffer;
  std::vector<ShadowMap> shadows;
};

/// The last G-buffer frame output t0's window needs: t0 - T/2 + T - 1, clipped to the sequence.
int lastFrameNeeded(int t0, int window, int lastFrame) { return std::min(t0 - window / 2 + window - 1, lastFrame); }

using FilteredBatch = std::vector<std::unique_ptr<FilteredFrame>>;

/// Output frames whose images the writer is done with, for the filter to fill again.
class FilteredFramePool {
 public:
  std::unique_ptr<FilteredFrame> take() {
    std::lock_guard lock(mutex_);
    if (spare_.empty()) return std::make_unique<FilteredFrame>();
    std::unique_ptr<FilteredFrame> frame = std::move(spare_.back());
    spare_.pop_back();
    return frame;
  }
  void give(std::unique_ptr<FilteredFrame> frame) {
    std::lock_guard lock(mutex_);
    spare_.push_back(std::move(frame));
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<FilteredFrame>> spare_;
};

// At most this many frames are in flight between the stages (one rendering, one filtering,
// one writing): the renderer works ahead of the filter by at most two frames, so the run
// holds T + 3 G-buffer frames.
constexpr size_t kTokensInFlight = 3;

}  // namespace

RunReport runPipeline(const Scene& scene, const RunSettings& settings, const ProgressTick& tick) {
  auto wallStart = Clock::now();
  ensureWritableDirectory(settings.outDir);
  const bool keep = !settings.keepGBufferDir.empty();
  if (keep) {
    ensureDistinctDirectories(settings.keepGBufferDir, settings.outDir);
    prepareSequenceDirectory(settings.keepGBufferDir);
  }
  const Manifest manifest = normalisedManifest(makeManifest(scene, settings.render));
  auto source = std::make_shared<MemorySource>(manifest);
  PixelTracingFilter filter(source);
  filter.setSettings(settings.filter);
  filter.commit();
  const int window = filter.settings().window;
  const Scene& sequenceScene = source->manifest().scene;
  Renderer renderer(sequenceScene);

  RunReport report;
  report.width = manifest.width;
  report.height = manifest.height;
  report.window = window;
  size_t nextFrame = 0, nextOutput = 0;
  FilteredFramePool spareOutputs;
  const std::vector<int>& frames = manifest.frames;
  tbb::parallel_pipeline(
      kTokensInFlight,
      tbb::make_filter<void, RenderedFrame*>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& control) -> RenderedFrame* {
            if (nextFrame == frames.size()) {
              control.stop();
              return nullptr;
            }
            size_t k = nextFrame++;
            auto rendered = new RenderedFrame{frames[k], source->spareFrame(), {}};
            RenderStats stats;
            renderer.renderGBuffer(manifest.states[k], settings.render.jitter, settings.render.seed, rendered->gbuffer, &stats);
            if (settings.render.shadowMapSize > 0)
              rendered->shadows = buildShadowMaps(sequenceScene, manifest.states[k], settings.render.shadowMapSize);
            report.renderSeconds += stats.seconds;
            report.rays += stats.rays;
            report.framesRendered++;
            if (keep) {
              if (settings.render.aovs) renderer.renderAovs(manifest.states[k], rendered->gbuffer);
              auto writeStart = Clock::now();
              writeGBufferFrame(frameFilePath(settings.keepGBufferDir, rendered->frame), rendered->gbuffer,
                                settings.render.compression, manifest.fps);
              if (!rendered->shadows.empty())
                writeShadowBuffersOf(settings.keepGBufferDir, rendered->frame, rendered->shadows);
              report.writeSeconds += secondsSince(writeStart);
            }
            return rendered;
          }) &
          tbb::make_filter<RenderedFrame*, FilteredBatch*>(
              tbb::filter_mode::serial_in_order,
              [&](RenderedFrame* rendered) {
                std::unique_ptr<RenderedFrame> owned(rendered);
                source->put(owned->frame, std::move(owned->gbuffer), std::move(owned->shadows));
                auto outputs = std::make_unique<FilteredBatch>();
                while (nextOutput < frames.size() &&
                       lastFrameNeeded(frames[nextOutput], window, frames.back()) <= owned->frame) {
                  outputs->push_back(spareOutputs.take());
                  filter.execute(frames[nextOutput++], *outputs->back());
                  report.filterSeconds += outputs->back()->stats.seconds;
                }
                return outputs.release();
              }) &
          tbb::make_filter<FilteredBatch*, void>(
              tbb::filter_mode::serial_in_order, [&](FilteredBatch* batch) {
                std::unique_ptr<FilteredBatch> owned(batch);
                auto writeStart = Clock::now();
                for (std::unique_ptr<FilteredFrame>& result : *owned) {
                  writeFilteredFrame(settings.outDir, *result, manifest.fps);
                  report.frames.push_back(result->stats);
                  report.samplesTraced += result->stats.samplesTraced;
                  report.samplesReshaded += result->stats.samplesReshaded;
                  report.framesFiltered++;
                  tickOnce(tick);
                  spareOutputs.give(std::move(result));
                }
                report.writeSeconds += secondsSince(writeStart);
              }));
  if (keep) writeManifest(settings.keepGBufferDir, manifest);
  report.peakFramesResident = filter.peakFramesResident();
  report.wallSeconds = secondsSince(wallStart);
  writeFileAtomically((fs::path(settings.outDir) / "run.json").string(), runReportJson(report, settings, scene));
  return report;
}

nlohmann::json filterStatsJson(const FilterStats& s) {
  return {{"frame", s.outputFrame},   {"window", s.window},          {"windowFirst", s.firstFrame},
          {"windowLast", s.lastFrame}, {"traced", s.samplesTraced},   {"splatted", s.samplesSplatted},
          {"reshaded", s.samplesReshaded}, {"offscreen", s.samplesOffscreen}, {"hidden", s.samplesHidden},
          {"seconds", s.seconds}};
}

std::string runReportJson(const RunReport& r, const RunSettings& settings, const Scene& scene) {
  nlohmann::json frames = nlohmann::json::array();
  for (const FilterStats& s : r.frames) frames.push_back(filterStatsJson(s));
  const FilterSettings& f = settings.filter;
  nlohmann::json doc = {
      {"scene", scene.name},
      {"width", r.width},
      {"height", r.height},
      {"frames", {settings.render.frames.begin, settings.render.frames.end}},
      {"jitter", nameOf(jitterModeNames(), settings.render.jitter)},
      {"seed", settings.render.seed},
      {"window", r.window},
      {"kernel", nameOf(filterKernelNames(), f.kernel)},
      {"reshade", nameOf(reshadeModeNames(), f.reshade)},
      {"opticalPaths", f.opticalPaths},
      {"seconds", {{"render", r.renderSeconds}, {"filter", r.filterSeconds}, {"write", r.writeSeconds},
                   {"wall", r.wallSeconds}}},
      {"secondsPerOutputFrame", r.framesFiltered ? r.wallSeconds / r.framesFiltered : 0.0},
      {"rays", r.rays},
      {"samplesTraced", r.samplesTraced},
      {"samplesReshaded", r.samplesReshaded},
      {"peakFramesResident", r.peakFramesResident},
      {"keptGBuffer", settings.keepGBufferDir},
      {"outputFrames", frames}};
  return doc.dump(1) + "\n";
}

}  // namespace pixtrace
