#include "pixtrace/pipeline/sequence.h"

#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/memory_estimate.h"

#include <array>
#include <chrono>
#include <filesystem>
#include <future>
#include <limits>
#include <mutex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/parallel_pipeline.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/interrupt.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/pipeline/frame_records.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/shade/shadow_buffers.h"

namespace fs = std::filesystem;

namespace pixtrace {

std::vector<std::string> filteredFrameFiles(int frame, const FilteredOutputs& outputs) {
  std::vector<std::string> files{sequenceFileName(frame, "exr"), sequenceFileName(frame, "png")};
  if (outputs.coverage) files.push_back(sequenceFileName(frame, "exr", "coverage"));
  return files;
}

namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

void tickOnce(const ProgressTick& tick) {
  if (tick) tick();
}

bool isWholeSequence(const GBufferRenderSettings& s) {
  return s.sequence.count() == 0 || (s.sequence.begin == s.frames.begin && s.sequence.end == s.frames.end);
}

std::string readIfPresent(const fs::path& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec) ? readTextFile(path.string()) : std::string();
}

// The identity of a sequence: its manifest's two files.
std::string manifestHashOf(const EncodedManifest& encoded) {
  return contentHash(encoded.json + "\n" + contentHash(encoded.geometry));
}

// Every shard writes the same bytes, so whichever rename lands last changes nothing. A
// different manifest belongs to another sequence: its recorded frames are forgotten first.
void writeManifestUnlessIdentical(const std::string& dir, const EncodedManifest& encoded) {
  fs::path json = fs::path(dir) / "manifest.json", geometry = fs::path(dir) / "geometry.bin";
  if (readIfPresent(json) == encoded.json && readIfPresent(geometry) == encoded.geometry) return;
  forgetFramesOfOtherSequences(dir, manifestHashOf(encoded));
  writeFileAtomically(geometry.string(), encoded.geometry);
  writeFileAtomically(json.string(), encoded.json);
}

std::vector<std::string> gbufferFrameFiles(int frame, bool shadows) {
  std::vector<std::string> files{fs::path(frameFilePath(".", frame)).filename().string()};
  if (shadows) files.push_back(shadowBufferFileName(frame));
  return files;
}

// Every file a stage writes for `frames`, with their records, for removing temporaries.
std::vector<std::string> ownedFiles(const std::vector<int>& frames, bool shadows, bool filtered) {
  std::vector<std::string> files;
  for (int f : frames) {
    std::vector<std::string> own = filtered ? filteredFrameFiles(f, kEveryFilteredOutput) : gbufferFrameFiles(f, shadows);
    files.insert(files.end(), own.begin(), own.end());
    files.push_back(fs::path(frameRecordPath(".", f)).filename().string());
  }
  return files;
}

// The directory is this process's alone (no shard beside it): every temporary is an orphan.
void removeTemporaries(const std::string& dir, const std::vector<std::string>& owned, bool wholeDirectory) {
  if (wholeDirectory) removeAllOrphanedTemporaries(dir);
  else removeOrphanedTemporaries(dir, owned);
}

// "gbuffer 2": the tracked jitter is placed at the sample, not the pixel centre (session 9), so
// frames rendered before it are not taken for complete.
std::string gbufferFrameKey(const std::string& manifestHash, const GBufferRenderSettings& s, int frame) {
  return contentHash(fmt::format("gbuffer 2; manifest {}; frame {}; compression {}; shadow buffers {}; aovs {}",
                                 manifestHash, frame, nameOf(gbufferCompressionNames(), s.compression),
                                 s.shadowMapSize, s.aovs));
}

// Every field of the filter's settings, as resolved: what the output frames depend on.
std::string filterSettingsKey(const FilterSettings& s) { return filterSettingsJson(s).dump(); }

}  // namespace

namespace {

void writeShadowBuffersOf(const std::string& dir, int frame, const std::vector<ShadowMap>& maps) {
  writeShadowBuffers((fs::path(dir) / shadowBufferFileName(frame)).string(), maps);
}

std::vector<ExrAttribute> filteredAttributes(const FilterStats& s) {
  return {{"pixtrace.window", s.window}, {"pixtrace.windowFirst", s.firstFrame}, {"pixtrace.windowLast", s.lastFrame}};
}

}  // namespace

int resolveHandles(int handles, int window) {
  if (handles == kAutoHandles) return std::max(window, 0) / 2;
  if (handles < 0 || handles > kMaxHandles)
    throw Error(fmt::format("--handles {}: must be 'auto' or a count from 0 to {}", handles, kMaxHandles));
  return handles;
}

FrameRange listedFrames(const GBufferRenderSettings& settings) {
  const FrameRange sequence = settings.sequence.count() > 0 ? settings.sequence : settings.frames;
  const int h = resolveHandles(settings.handles, FilterSettings{}.window);
  return {sequence.begin - h, sequence.end + h};
}

FrameRange renderedFrames(const GBufferRenderSettings& settings) {
  const FrameRange listed = listedFrames(settings);
  const int h = resolveHandles(settings.handles, FilterSettings{}.window);
  FrameRange rendered = settings.frames;
  if (rendered.begin == listed.begin + h) rendered.begin = listed.begin;
  if (rendered.end == listed.end - h) rendered.end = listed.end;
  return rendered;
}

Manifest makeManifest(const Scene& scene, const GBufferRenderSettings& settings) {
  if (settings.width < 1 || settings.height < 1)
    throw Error("image size must be positive, got " + std::to_string(settings.width) + "x" + std::to_string(settings.height));
  if (settings.frames.count() < 1) throw Error("the frame range is empty");
  const FrameRange sequence = settings.sequence.count() > 0 ? settings.sequence : settings.frames;
  if (settings.frames.begin < sequence.begin || settings.frames.end > sequence.end)
    throw Error(fmt::format("frames {}:{} are not inside the sequence {}:{}", settings.frames.begin, settings.frames.end,
                            sequence.begin, sequence.end));
  const FrameRange listed = listedFrames(settings);
  Manifest manifest;
  manifest.width = settings.width;
  manifest.height = settings.height;
  manifest.fps = scene.fps;
  manifest.slots = slotCount(scene.maxDepth);
  manifest.storedSlots = producibleSlots(scene);
  manifest.jitter = settings.jitter;
  manifest.seed = settings.seed;
  manifest.trackingEpoch = settings.trackingEpoch;
  manifest.scene = scene;
  manifest.shadowMapSize = settings.shadowMapSize;
  manifest.handles = resolveHandles(settings.handles, FilterSettings{}.window);
  for (int f = listed.begin; f < listed.end; ++f) {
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
  const EncodedManifest encoded = encodeManifest(manifest);
  const std::string sequenceId = manifestHashOf(encoded);
  const bool shadows = settings.shadowMapSize > 0;
  std::vector<int> frames;
  const FrameRange rendered = renderedFrames(settings);
  for (int f = rendered.begin; f < rendered.end; ++f) frames.push_back(f);
  ensureWritableDirectory(dir);
  removeTemporaries(dir, ownedFiles(frames, shadows, false), isWholeSequence(settings));
  writeManifestUnlessIdentical(dir, encoded);
  InterruptGuard interrupts;
  Renderer renderer(manifest.scene);
  renderer.setTrackingEpoch(manifest.trackingEpoch);
  SequenceSummary summary{0, 0, settings.width, settings.height};
  GBufferFrame frame;  // reused: its node channels are allocated once
  for (int f : frames) {
    throwIfInterrupted(dir);
    const std::string key = gbufferFrameKey(sequenceId, settings, f);
    const std::vector<std::string> files = gbufferFrameFiles(f, shadows);
    if (!settings.force && frameIsComplete(dir, f, key)) {
      summary.framesSkipped++;
      tickOnce(tick);
      continue;
    }
    forgetFrame(dir, f, files);
    const FrameState& state = manifest.states[manifest.indexOf(f)];
    RenderStats stats;
    renderer.renderGBuffer(state, settings.jitter, settings.seed, frame, &stats);
    if (settings.aovs) renderer.renderAovs(state, frame);
    auto writeStart = Clock::now();
    writeGBufferFrame(frameFilePath(dir, f), frame, settings.compression, manifest.fps);
    if (shadows) writeShadowBuffersOf(dir, f, buildShadowMaps(manifest.scene, state, settings.shadowMapSize));
    writeFrameRecord(dir, f, key, sequenceId, files, {{"rays", stats.rays}});  // last: the frame is complete
    summary.writeSeconds += secondsSince(writeStart);
    summary.frames++;
    summary.rays += stats.rays;
    summary.renderSeconds += stats.seconds;
    tickOnce(tick);
  }
  summary.wallSeconds = secondsSince(wallStart);
  return summary;
}

SequenceSummary renderReferenceSequence(const Scene& scene, FrameRange frames, int width, int height, int spp,
                                        uint64_t seed, const std::string& dir, const ProgressTick& tick,
                                        FilterKernel kernel) {
  auto wallStart = Clock::now();
  ensureWritableDirectory(dir);
  Renderer renderer(scene);  // renderReference validates spp, the one place that does
  SequenceSummary summary{0, 0, width, height};
  for (int f = frames.begin; f < frames.end; ++f) {
    RenderStats stats;
    Image image = renderer.renderReference(renderer.frameState(f, width, height), spp, seed, &stats, kernel);
    auto writeStart = Clock::now();
    writeExr(sequenceFilePath(dir, f, "exr"), image,
             {{"pixtrace.scene", scene.name}, {"pixtrace.spp", spp}, {"pixtrace.frame", f},
              {"pixtrace.kernel", nameOf(filterKernelNames(), kernel)}},
             scene.fps);
    writePng(sequenceFilePath(dir, f, "png"), image);
    summary.writeSeconds += secondsSince(writeStart);
    summary.frames++;
    summary.rays += stats.rays;
    summary.renderSeconds += stats.seconds;
    tickOnce(tick);
  }
  nlohmann::json info{{"scene", scene.name}, {"spp", spp}, {"seed", seed}, {"kernel", nameOf(filterKernelNames(), kernel)},
                      {"width", width},
                      {"height", height}, {"fps", scene.fps}, {"frames", {frames.begin, frames.end}},
                      {"seconds", summary.renderSeconds}, {"rays", summary.rays}};
  writeFileAtomically((fs::path(dir) / "reference.json").string(), info.dump(1) + "\n");
  summary.wallSeconds = secondsSince(wallStart);
  return summary;
}

void writeFilteredFrame(const std::string& dir, const FilteredFrame& result, double fps, const FilteredOutputs& outputs) {
  const FilterStats& s = result.stats;
  writeExr(sequenceFilePath(dir, s.outputFrame, "exr"), result.color, filteredAttributes(s), fps, kFilteredExrPixels);
  writePng(sequenceFilePath(dir, s.outputFrame, "png"), result.color);
  if (outputs.coverage)
    writeExr(sequenceFilePath(dir, s.outputFrame, "exr", "coverage"), result.coverage, filteredAttributes(s), fps,
             kFilteredExrPixels);
}

std::vector<int> outputFramesIn(const Manifest& manifest, FrameRange frames) {
  std::vector<int> outputs;
  for (int f : manifest.outputFrames())
    if (f >= frames.begin && f < frames.end) outputs.push_back(f);
  return outputs;
}

namespace {

std::string sequenceIdOf(const std::string& dir) {
  return manifestHashOf({readTextFile((fs::path(dir) / "manifest.json").string()),
                         readTextFile((fs::path(dir) / "geometry.bin").string())});
}

// What an output frame's key adds for the files asked for beyond its EXR and PNG: a frame
// done without the coverage AOV is not complete for a pass that asks for it. Nothing for the
// default, so the records of earlier versions (which always wrote it) stay valid.
std::string filteredOutputsKey(const FilteredOutputs& outputs) { return outputs.coverage ? "; coverage" : ""; }

// An output frame depends on the settings, the sequence, exactly the input frames its window
// reads, and the files asked for.
std::string filteredFrameKey(const std::string& inputDir, const Manifest& manifest, const std::string& sequenceId,
                             const FilterSettings& settings, const FilteredOutputs& outputs, int t0) {
  auto [first, last] =
      windowAround(t0, settings.window, manifest.frames.front(), manifest.frames.back(), settings.windowEnds);
  std::string inputs;
  for (int f = first; f <= last; ++f)
    inputs += "; " + inputFrameIdentity(inputDir, f, gbufferFrameFiles(f, manifest.shadowMapSize > 0));
  return contentHash(fmt::format("filtered 1; sequence {}; {}; frame {}{}{}", sequenceId, filterSettingsKey(settings),
                                 t0, inputs, filteredOutputsKey(outputs)));
}

// A frame's counters without its time: records stay the same bytes whoever makes them.
nlohmann::json recordedCounters(const FilterStats& stats) {
  nlohmann::json counters = filterStatsJson(stats);
  counters.erase("seconds");
  return counters;
}

// Writes output frame `result`'s files, then its record over exactly those files: what
// `filter` and `run` both do once a frame is filtered.
void writeFilteredFrameAndRecord(const std::string& dir, const FilteredFrame& result, double fps,
                                 const FilteredOutputs& outputs, const std::string& key, const std::string& sequenceId) {
  const int f = result.stats.outputFrame;
  writeFilteredFrame(dir, result, fps, outputs);
  writeFrameRecord(dir, f, key, sequenceId, filteredFrameFiles(f, outputs), recordedCounters(result.stats));
}

}  // namespace

FilterPass filterSequenceFrames(PixelTracingFilter& filter, const std::string& inputDir,
                                const std::vector<int>& outputs, const std::string& outDir, bool force,
                                const ProgressTick& tick, const FilteredOutputs& files) {
  const Manifest& manifest = filter.manifest();
  const std::string sequenceId = sequenceIdOf(inputDir);
  const bool wholeSequence = outputs.size() == manifest.frames.size();
  removeTemporaries(outDir, ownedFiles(outputs, false, true), wholeSequence);
  InterruptGuard interrupts;
  FilterPass pass;
  // Two output frames, reused (their images are allocated once): the filter fills one while
  // the other's files, then its record, are written on a thread of their own, as `pixtrace
  // run` overlaps its stages. A write's error surfaces at the next frame or at the end; an
  // exception here waits for the write in flight (the future's destructor) before the frames go.
  std::array<FilteredFrame, 2> results;
  std::future<void> writing;
  size_t filling = 0;
  for (int t0 : outputs) {
    throwIfInterrupted(outDir);
    const std::string key = filteredFrameKey(inputDir, manifest, sequenceId, filter.settings(), files, t0);
    if (!force && frameIsComplete(outDir, t0, key)) {
      pass.frames.push_back(filterStatsFromJson(recordedDetails(outDir, t0)));
      pass.framesSkipped++;
      tickOnce(tick);
      continue;
    }
    forgetFrame(outDir, t0, filteredFrameFiles(t0, kEveryFilteredOutput));
    FilteredFrame& result = results[filling];
    filling = 1 - filling;
    filter.execute(t0, result);  // the write in flight, if any, is of the other frame
    if (writing.valid()) writing.get();
    writing = std::async(std::launch::async, [&outDir, &manifest, &sequenceId, &result, files, key] {
      writeFilteredFrameAndRecord(outDir, result, manifest.fps, files, key, sequenceId);
    });
    pass.frames.push_back(result.stats);
    pass.framesFiltered++;
    pass.seconds += result.stats.seconds;
    pass.samplesTraced += result.stats.samplesTraced;
    tickOnce(tick);
  }
  if (writing.valid()) writing.get();
  return pass;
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

/// One token of the run's pipeline: the frame rendered for it (if any), then the output frame
/// filtered with it (if any). A token carries at most one output, so the run holds at most
/// kTokensInFlight filtered frames: where one frame completes the windows of several outputs
/// (the sequence's ends, where windows slide), the next tokens take them and render nothing.
struct RunToken {
  std::unique_ptr<RenderedFrame> rendered;
  int output = -1;  ///< Index in RunPlan::outputs, or -1.
  std::unique_ptr<FilteredFrame> filtered;
};

/// Output frames whose images the writer is done with, for the filter to fill again.
class FilteredFramePool {
 public:
  std::unique_ptr<FilteredFrame> take() {
    std::lock_guard lock(mutex_);
    if (spare_.empty()) {
      ++made_;
      return std::make_unique<FilteredFrame>();
    }
    std::unique_ptr<FilteredFrame> frame = std::move(spare_.back());
    spare_.pop_back();
    return frame;
  }
  void give(std::unique_ptr<FilteredFrame> frame) {
    std::lock_guard lock(mutex_);
    spare_.push_back(std::move(frame));
  }
  /// Frames made so far: the most that were in use at once.
  int made() {
    std::lock_guard lock(mutex_);
    return made_;
  }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<FilteredFrame>> spare_;
  int made_ = 0;
};

// At most this many frames are in flight between the stages: one is rendered while the one
// before is filtered or written, so the run holds T + 2 G-buffer frames. Three (rendering,
// filtering and writing at once) held a frame more (43 MB at 1280x720) and were not faster
// on two cores, where every stage already runs on both (docs/RESULTS.md, issue 8).
constexpr size_t kTokensInFlight = 2;

}  // namespace

namespace {

/// What a resumed run still has to do: the outputs not complete, and the frames to render for them.
struct RunPlan {
  std::vector<int> outputs;         ///< Output frames to filter and write, in order.
  std::vector<char> render, keep;   ///< Per manifest frame: render it; also store it in the kept G-buffer.
};

std::string runFrameKey(const std::string& sequenceId, const RunSettings& settings, const FilterSettings& resolved, int f) {
  return contentHash(fmt::format("run 1; sequence {}; shadow buffers {}; {}; frame {}{}", sequenceId,
                                 settings.render.shadowMapSize, filterSettingsKey(resolved), f,
                                 filteredOutputsKey(settings.outputs)));
}

RunPlan planRun(const Manifest& manifest, const std::string& sequenceId, const RunSettings& settings,
                const FilterSettings& resolved) {
  const std::vector<int>& frames = manifest.frames;
  const bool force = settings.render.force;
  RunPlan plan{{}, std::vector<char>(frames.size(), 0), std::vector<char>(frames.size(), 0)};
  for (size_t k = 0; k < frames.size(); ++k) {
    int f = frames[k];
    if (manifest.isOutputFrame(f) &&
        (force || !frameIsComplete(settings.outDir, f, runFrameKey(sequenceId, settings, resolved, f)))) {
      plan.outputs.push_back(f);
      auto [first, last] = windowAround(f, resolved.window, frames.front(), frames.back(), resolved.windowEnds);
      for (int g = first; g <= last; ++g) plan.render[manifest.indexOf(g)] = 1;
    }
    if (!settings.keepGBufferDir.empty() &&
        (force || !frameIsComplete(settings.keepGBufferDir, f, gbufferFrameKey(sequenceId, settings.render, f))))
      plan.keep[k] = plan.render[k] = 1;
  }
  return plan;
}

// Writes the rendered frame into --keep-gbuffer's sequence, its record as `render` writes it.
void keepGBufferFrame(const RunSettings& settings, const std::string& sequenceId, const RenderedFrame& rendered,
                      const RenderStats& stats, double fps) {
  const std::string& dir = settings.keepGBufferDir;
  const std::vector<std::string> files = gbufferFrameFiles(rendered.frame, !rendered.shadows.empty());
  forgetFrame(dir, rendered.frame, files);
  writeGBufferFrame(frameFilePath(dir, rendered.frame), rendered.gbuffer, settings.render.compression, fps);
  if (!rendered.shadows.empty()) writeShadowBuffersOf(dir, rendered.frame, rendered.shadows);
  writeFrameRecord(dir, rendered.frame, gbufferFrameKey(sequenceId, settings.render, rendered.frame), sequenceId, files,
                   {{"rays", stats.rays}});
}

// The log lists every output frame in order: the skipped ones as their records have them.
void addSkippedOutputs(RunReport& report, const std::string& outDir, const std::vector<int>& frames) {
  std::vector<FilterStats> all;
  size_t next = 0;
  for (int f : frames) {
    if (next < report.frames.size() && report.frames[next].outputFrame == f) all.push_back(report.frames[next++]);
    else all.push_back(filterStatsFromJson(recordedDetails(outDir, f)));
  }
  report.frames = std::move(all);
}

// The run's settings with its handles counted for its own window.
RunSettings withResolvedHandles(const Scene& scene, RunSettings settings) {
  const int window = settings.filter.window > 0 ? settings.filter.window : autoWindow(scene.fps);
  settings.render.handles = resolveHandles(settings.render.handles, window);
  return settings;
}

}  // namespace

RunReport runPipeline(const Scene& scene, const RunSettings& requested, const ProgressTick& tick) {
  auto wallStart = Clock::now();
  const RunSettings settings = withResolvedHandles(scene, requested);
  const bool keep = !settings.keepGBufferDir.empty();
  if (keep) ensureDistinctDirectories(settings.keepGBufferDir, settings.outDir);
  const Manifest manifest = normalisedManifest(makeManifest(scene, settings.render));
  const EncodedManifest encoded = encodeManifest(manifest);
  const std::string sequenceId = manifestHashOf(encoded);
  auto source = std::make_shared<MemorySource>(manifest);
  PixelTracingFilter filter(source);
  filter.setSettings(settings.filter);
  filter.commit();
  // The window plus the frames rendered ahead; refused before any output directory is made.
  enforceMemoryLimit(estimateFilterMemory(manifest, filter.settings(), static_cast<int>(kTokensInFlight)),
                     settings.maxMemoryBytes, settings.outDir);
  ensureWritableDirectory(settings.outDir);
  if (keep) {
    ensureWritableDirectory(settings.keepGBufferDir);
    removeAllOrphanedTemporaries(settings.keepGBufferDir);
    writeManifestUnlessIdentical(settings.keepGBufferDir, encoded);
  }
  removeAllOrphanedTemporaries(settings.outDir);
  const int window = filter.settings().window;
  const Scene& sequenceScene = source->manifest().scene;
  Renderer renderer(sequenceScene);
  renderer.setTrackingEpoch(manifest.trackingEpoch);
  const RunPlan plan = planRun(manifest, sequenceId, settings, filter.settings());
  InterruptGuard interrupts;

  RunReport report;
  report.width = manifest.width;
  report.height = manifest.height;
  report.window = window;
  report.handles = manifest.handles;
  report.filter = filter.settings();
  const std::vector<int> outputFrames = manifest.outputFrames();
  report.framesSkipped = static_cast<int>(outputFrames.size() - plan.outputs.size());
  for (int i = 0; i < report.framesSkipped; ++i) tickOnce(tick);
  size_t nextFrame = 0, nextOutput = 0;
  int lastRendered = std::numeric_limits<int>::min();  // frames are rendered in increasing order
  FilteredFramePool spareOutputs;
  // The render and write stages run at once: each keeps its own write time, added at the end.
  double keepWriteSeconds = 0, outputWriteSeconds = 0;
  const std::vector<int>& frames = manifest.frames;
  auto outputReady = [&] {
    return nextOutput < plan.outputs.size() && filter.windowFor(plan.outputs[nextOutput]).last <= lastRendered;
  };
  auto render = [&](size_t k) {
    auto rendered = std::make_unique<RenderedFrame>(RenderedFrame{frames[k], source->spareFrame(), {}});
    RenderStats stats;
    renderer.renderGBuffer(manifest.states[k], settings.render.jitter, settings.render.seed, rendered->gbuffer, &stats);
    if (settings.render.shadowMapSize > 0)
      rendered->shadows = buildShadowMaps(sequenceScene, manifest.states[k], settings.render.shadowMapSize);
    report.renderSeconds += stats.seconds;
    report.rays += stats.rays;
    report.framesRendered++;
    if (plan.keep[k]) {
      if (settings.render.aovs) renderer.renderAovs(manifest.states[k], rendered->gbuffer);
      auto writeStart = Clock::now();
      keepGBufferFrame(settings, sequenceId, *rendered, stats, manifest.fps);
      keepWriteSeconds += secondsSince(writeStart);
    }
    return rendered;
  };
  tbb::parallel_pipeline(
      kTokensInFlight,
      tbb::make_filter<void, RunToken*>(
          tbb::filter_mode::serial_in_order,
          [&](tbb::flow_control& control) -> RunToken* {
            while (nextFrame < frames.size() && !plan.render[nextFrame]) nextFrame++;
            if (pendingInterrupt() || (!outputReady() && nextFrame == frames.size())) {
              control.stop();
              return nullptr;
            }
            auto token = std::make_unique<RunToken>();
            if (!outputReady()) {  // a waiting output goes before the next frame is rendered
              token->rendered = render(nextFrame++);
              lastRendered = token->rendered->frame;
            }
            if (outputReady()) token->output = static_cast<int>(nextOutput++);
            return token.release();
          }) &
          tbb::make_filter<RunToken*, RunToken*>(
              tbb::filter_mode::serial_in_order,
              [&](RunToken* token) {
                if (token->rendered) {
                  RenderedFrame& r = *token->rendered;
                  source->put(r.frame, std::move(r.gbuffer), std::move(r.shadows));
                  token->rendered.reset();
                }
                if (token->output >= 0) {
                  token->filtered = spareOutputs.take();
                  filter.execute(plan.outputs[token->output], *token->filtered);
                  report.filterSeconds += token->filtered->stats.seconds;
                }
                return token;
              }) &
          tbb::make_filter<RunToken*, void>(
              tbb::filter_mode::serial_in_order, [&](RunToken* token) {
                std::unique_ptr<RunToken> owned(token);
                if (!owned->filtered) return;
                auto writeStart = Clock::now();
                FilteredFrame& result = *owned->filtered;
                const int f = result.stats.outputFrame;
                forgetFrame(settings.outDir, f, filteredFrameFiles(f, kEveryFilteredOutput));
                writeFilteredFrameAndRecord(settings.outDir, result, manifest.fps, settings.outputs,
                                            runFrameKey(sequenceId, settings, filter.settings(), f), sequenceId);
                report.frames.push_back(result.stats);
                report.samplesTraced += result.stats.samplesTraced;
                report.samplesReshaded += result.stats.samplesReshaded;
                report.framesFiltered++;
                tickOnce(tick);
                spareOutputs.give(std::move(owned->filtered));
                outputWriteSeconds += secondsSince(writeStart);
              }));
  throwIfInterrupted(settings.outDir);
  report.writeSeconds = keepWriteSeconds + outputWriteSeconds;
  addSkippedOutputs(report, settings.outDir, outputFrames);
  report.peakFramesResident = filter.peakFramesResident();
  report.peakOutputsResident = spareOutputs.made();
  report.wallSeconds = secondsSince(wallStart);
  writeFileAtomically((fs::path(settings.outDir) / "run.json").string(), runReportJson(report, settings, scene));
  return report;
}

std::string sequenceSummaryJson(const SequenceSummary& s, const std::string& dir) {
  nlohmann::json doc{{"out", dir},
                     {"width", s.width},
                     {"height", s.height},
                     {"framesRendered", s.frames},
                     {"framesSkipped", s.framesSkipped},
                     {"rays", s.rays},
                     {"seconds", {{"render", s.renderSeconds}, {"write", s.writeSeconds}, {"wall", s.wallSeconds}}},
                     {"secondsPerFrame", s.secondsPerFrame()},
                     {"raysPerSecond", s.raysPerSecond()}};
  return doc.dump(1) + "\n";
}

nlohmann::json filterSettingsJson(const FilterSettings& s) {
  return {{"window", s.window},
          {"windowEnds", nameOf(windowEndsNames(), s.windowEnds)},
          {"temporalWeight", nameOf(temporalWeightNames(), s.temporalWeight)},
          {"strata", nameOf(subpixelStrataNames(), s.strata)},
          {"flowCoverage", nameOf(flowCoverageNames(), s.flowCoverage)},
          {"hiddenTest", nameOf(hiddenTestNames(), s.hiddenTest)},
          {"edgeRays", s.edgeRays},
          {"topUp", s.topUp},
          {"kernel", nameOf(filterKernelNames(), s.kernel)},
          {"reshade", nameOf(reshadeModeNames(), s.reshade)},
          {"shadows", nameOf(shadowModeNames(), s.shadows)},
          {"shadowMapSize", s.shadowMapSize},
          {"opticalPaths", s.opticalPaths},
          {"internalReflections", s.internalReflections},
          {"maxFlows", s.maxFlows},
          {"flowDepthTolerance", s.flowDepthTolerance}};
}

nlohmann::json filterStatsJson(const FilterStats& s) {
  return {{"frame", s.outputFrame},   {"window", s.window},          {"windowFirst", s.firstFrame},
          {"windowLast", s.lastFrame}, {"traced", s.samplesTraced},   {"splatted", s.samplesSplatted},
          {"reshaded", s.samplesReshaded}, {"offscreen", s.samplesOffscreen}, {"hidden", s.samplesHidden},
          {"edgeRays", s.edgeRays}, {"topUpSamples", s.topUpSamples}, {"seconds", s.seconds}};
}

FilterStats filterStatsFromJson(const nlohmann::json& j) {
  FilterStats s;
  if (!j.is_object()) return s;
  s.outputFrame = j.value("frame", 0);
  s.window = j.value("window", 0);
  s.firstFrame = j.value("windowFirst", 0);
  s.lastFrame = j.value("windowLast", 0);
  s.samplesTraced = j.value("traced", uint64_t(0));
  s.samplesSplatted = j.value("splatted", uint64_t(0));
  s.samplesReshaded = j.value("reshaded", uint64_t(0));
  s.samplesOffscreen = j.value("offscreen", uint64_t(0));
  s.samplesHidden = j.value("hidden", uint64_t(0));
  s.edgeRays = j.value("edgeRays", uint64_t(0));
  s.topUpSamples = j.value("topUpSamples", uint64_t(0));
  s.seconds = j.value("seconds", 0.0);
  return s;
}

std::string runReportJson(const RunReport& r, const RunSettings& settings, const Scene& scene) {
  nlohmann::json frames = nlohmann::json::array();
  for (const FilterStats& s : r.frames) frames.push_back(filterStatsJson(s));
  nlohmann::json doc = {
      {"scene", scene.name},
      {"width", r.width},
      {"height", r.height},
      {"frames", {settings.render.frames.begin, settings.render.frames.end}},
      {"jitter", nameOf(jitterModeNames(), settings.render.jitter)},
      {"seed", settings.render.seed},
      {"trackingEpoch", settings.render.trackingEpoch},
      {"window", r.window},
      {"handles", r.handles},
      {"filter", filterSettingsJson(r.filter)},
      {"seconds", {{"render", r.renderSeconds}, {"filter", r.filterSeconds}, {"write", r.writeSeconds},
                   {"wall", r.wallSeconds}}},
      {"secondsPerOutputFrame", r.framesFiltered ? r.wallSeconds / r.framesFiltered : 0.0},
      {"rays", r.rays},
      {"samplesTraced", r.samplesTraced},
      {"samplesReshaded", r.samplesReshaded},
      {"peakFramesResident", r.peakFramesResident},
      {"peakOutputsResident", r.peakOutputsResident},
      {"framesSkipped", r.framesSkipped},
      {"keptGBuffer", settings.keepGBufferDir},
      {"coverage", settings.outputs.coverage},
      {"outputFrames", frames}};
  return doc.dump(1) + "\n";
}

}  // namespace pixtrace
