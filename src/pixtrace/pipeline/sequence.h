// Sequences on disk and the main job in one process. This stage owns everything a
// sequence directory holds: the 1-spp G-buffer sequence (frames, shadow buffers, manifest),
// supersampled reference frames, filtered frames; the CLI, the bench drivers and the
// tests all write through it. `runPipeline` is `pixtrace run`: render the 1-spp G-buffer
// into an in-memory window and filter each output frame as soon as its window is complete
// (Section 3.5), rendering ahead while filtering.
// Resume (issue 13) and farm shards (issue 14): render, filter and run skip frames whose
// per-frame record (frame_records.h) says they are complete for the same settings; the
// manifest describes the whole sequence and is written first, identically by every shard.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "pixtrace/core/image.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// A half-open frame range [begin, end).
struct FrameRange {
  int begin = 0, end = 0;
  /// Number of frames.
  int count() const { return end - begin; }
};

/// The jitter a render uses unless told otherwise: the best measured on moving scenes
/// (docs/RESULTS.md, issue 11: lattice64 over tracked Halton once both were anchored per
/// tracking epoch, "Tracking epochs").
constexpr JitterMode kDefaultJitter = JitterMode::Lattice64;

/// How the 1-spp G-buffer of a sequence is rendered and stored.
struct GBufferRenderSettings {
  FrameRange frames;                 ///< Frames to render.
  int width = 0, height = 0;         ///< Image size in pixels.
  JitterMode jitter = kDefaultJitter;
  uint64_t seed = 1;                 ///< Seed of every random choice (jitter).
  int trackingEpoch = kTrackingEpochFrames;  ///< Frames per tracking epoch of the surface-tracked jitter (render/jitter.h).
  int shadowMapSize = 0;             ///< > 0: also store each frame's shadow buffers at this size.
  GBufferCompression compression = kDefaultGBufferCompression;  ///< EXR codec of stored frames.
  /// The whole sequence the manifest lists when `frames` is one shard of it (farm jobs);
  /// empty (count 0) = `frames`. Every shard of a sequence writes the same manifest.
  FrameRange sequence;
  /// Frames rendered beyond each end of the sequence so that its end frames gather whole
  /// windows (a shot's handles; Manifest::handles): never output. kAutoHandles = half the window.
  int handles = 0;
  bool force = false;                ///< Redo frames whose records say they are complete.
  bool aovs = false;                 ///< Also store the AOV channels (albedo, N, Z, motion; docs/FORMAT.md).
};

/// GBufferRenderSettings::handles meaning half the filter's window T (rounded down): every
/// output frame then gathers the frames a frame in the middle of a long sequence does.
/// `run` knows its T; `render` takes the filter's default window.
constexpr int kAutoHandles = -1;
/// What `pixtrace run` renders beyond the sequence's ends unless told otherwise: the end
/// frames score like the middle ones for T/2 more 1-spp frames at each end (docs/RESULTS.md,
/// issue 11, "Handles"). `pixtrace render` renders none unless asked: it knows no window.
constexpr int kDefaultRunHandles = kAutoHandles;
/// The handle count `handles` (kAutoHandles, or a count) stands for with a window of `window` frames.
int resolveHandles(int handles, int window);
/// The frames a render with `settings` lists in its manifest: the sequence (settings.sequence
/// when given, else settings.frames) and its handles.
FrameRange listedFrames(const GBufferRenderSettings& settings);
/// The frames it renders: settings.frames, and the handles beyond the sequence's ends it reaches.
FrameRange renderedFrames(const GBufferRenderSettings& settings);

/// Called after each unit of work (a frame), for progress reporting.
using ProgressTick = std::function<void()>;

/// What rendering a sequence did, for summaries and cost tables.
struct SequenceSummary {
  int frames = 0;            ///< Frames rendered now.
  int framesSkipped = 0;     ///< Frames already complete (their records matched), not redone.
  int width = 0, height = 0;
  uint64_t rays = 0;
  double renderSeconds = 0;  ///< Ray tracing only.
  double writeSeconds = 0;   ///< Encoding and writing files.
  double wallSeconds = 0;    ///< The whole call, as the user waits for it.
  /// Ray-tracing seconds per frame.
  double secondsPerFrame() const { return frames ? renderSeconds / frames : 0; }
  /// Rays per ray-tracing second.
  double raysPerSecond() const { return renderSeconds > 0 ? rays / renderSeconds : 0; }
};

/// The manifest of a sequence before any frame exists: size, settings, every frame's exact
/// state (of settings.sequence when given, else settings.frames) and the scene. Which of
/// its frames are complete is for their records to say (frame_records.h).
Manifest makeManifest(const Scene& scene, const GBufferRenderSettings& settings);

/// Renders the G-buffer sequence into dir: the manifest (unless identical bytes are there),
/// then each frame of settings.frames not already complete: frame EXR (and shadow buffers),
/// then its record. Several processes may render disjoint shards into one dir at once.
/// SIGINT/SIGTERM stop it after the frame in hand with Error (see core/interrupt.h).
SequenceSummary renderGBufferSequence(const Scene& scene, const GBufferRenderSettings& settings,
                                      const std::string& dir, const ProgressTick& tick = {});

/// Renders frames at spp stratified samples per pixel, filtered by `kernel` (Renderer::renderReference),
/// into dir: frame_*.exr/.png and reference.json.
SequenceSummary renderReferenceSequence(const Scene& scene, FrameRange frames, int width, int height, int spp,
                                        uint64_t seed, const std::string& dir, const ProgressTick& tick = {},
                                        FilterKernel kernel = FilterKernel::Box);

/// How filtered frames store their EXR channels: half floats, as renderers' beauty passes do
/// (the write stage runs on the filter's cores; at 720p half is 4x faster than float).
constexpr ExrPixels kFilteredExrPixels = ExrPixels::Half;
/// What a filter pass writes per output frame besides frame_*.exr and frame_*.png.
struct FilteredOutputs {
  /// coverage_*.exr, the filter's diagnostic AOV (FilteredFrame::coverage). Off by default:
  /// at 1280x720 it is three times the frame's EXR on disk and 40% of the write stage's time.
  bool coverage = false;
  bool operator==(const FilteredOutputs&) const = default;
};
/// Every file a filter pass may write per output frame: what an old frame's redo removes.
inline constexpr FilteredOutputs kEveryFilteredOutput{.coverage = true};  // name every new output here
/// The files of output frame `frame` that `outputs` asks for, in the order they are written.
std::vector<std::string> filteredFrameFiles(int frame, const FilteredOutputs& outputs);
/// Help text of the option that asks for the coverage AOV (filter and run).
inline constexpr const char* kCoverageAovHelp =
    "Also write coverage_*.exr per output frame (R: kernel weight / frames gathered, G: flows, B: front flow's coverage)";

/// Writes one filtered frame: frame_*.exr (linear, kFilteredExrPixels) and .png (sRGB), and
/// the `outputs` asked for, at `fps`.
void writeFilteredFrame(const std::string& dir, const FilteredFrame& result, double fps, const FilteredOutputs& outputs);

/// The output frames a filter run produces over `frames` of a sequence: every listed frame
/// in the range but the handles.
std::vector<int> outputFramesIn(const Manifest& manifest, FrameRange frames);

/// What one filter pass over a directory did.
struct FilterPass {
  std::vector<FilterStats> frames;  ///< Every output in order; a skipped one as its record has it (seconds 0).
  int framesFiltered = 0;           ///< Outputs filtered now.
  int framesSkipped = 0;            ///< Outputs already complete for these settings and inputs.
  double seconds = 0;               ///< The filter's execute() over the frames filtered now.
  uint64_t samplesTraced = 0;       ///< Ray-tree nodes traced by the frames filtered now.
};

/// Filters `outputs` of the committed filter's sequence in inputDir into outDir, skipping
/// (unless force) those whose record matches the settings, the manifest and the records of
/// the input frames their window reads; writes each frame's record after its files. Filter
/// shards over disjoint outputs may share outDir. SIGINT/SIGTERM stop it between frames.
FilterPass filterSequenceFrames(PixelTracingFilter& filter, const std::string& inputDir,
                                const std::vector<int>& outputs, const std::string& outDir, bool force,
                                const ProgressTick& tick = {}, const FilteredOutputs& files = {});

/// What `pixtrace run` does: render, filter and write in one process.
struct RunSettings {
  /// The G-buffer: its frames are the output frames, and its handles kDefaultRunHandles unless set.
  GBufferRenderSettings render = [] {
    GBufferRenderSettings defaults;
    defaults.handles = kDefaultRunHandles;
    return defaults;
  }();
  FilterSettings filter;
  std::string outDir;            ///< Filtered frames (and what `outputs` asks for) and run.json.
  std::string keepGBufferDir;    ///< Non-empty: also write the G-buffer sequence here.
  size_t maxMemoryBytes = 0;     ///< Refuse to start above this estimated peak (0: no limit).
  FilteredOutputs outputs;       ///< What each output frame writes besides its EXR and PNG.
};

/// Per-stage times of one run, and what it held in memory.
struct RunReport {
  int framesRendered = 0, framesFiltered = 0;
  int framesSkipped = 0;         ///< Output frames already complete (records matched), not redone.
  int width = 0, height = 0;
  int window = 0;                ///< T as resolved.
  int handles = 0;               ///< Handle frames at each end of the sequence, as resolved.
  FilterSettings filter;         ///< Every filter setting as resolved.
  double renderSeconds = 0;      ///< Ray tracing the 1-spp G-buffer.
  double filterSeconds = 0;      ///< The filter's execute().
  double writeSeconds = 0;       ///< Writing filtered frames (and the kept G-buffer).
  double wallSeconds = 0;        ///< The whole run, as the user waits for it.
  uint64_t rays = 0, samplesTraced = 0, samplesReshaded = 0;
  int peakFramesResident = 0;    ///< G-buffer frames held by the filter's window at once.
  int peakOutputsResident = 0;   ///< Filtered frames held at once (being filtered or waiting to be written).
  std::vector<FilterStats> frames;  ///< Per output frame (a skipped one as its record has it).
};

/// Renders and filters in one process (overlapping the two) and writes the outputs. The
/// result is bit-identical to renderGBufferSequence then the filter over that directory.
/// Resumes: only the frames the incomplete outputs' windows need are rendered.
RunReport runPipeline(const Scene& scene, const RunSettings& settings, const ProgressTick& tick = {});

/// Every filter setting (resolved), as filter.json, run.json and the frame records name it.
nlohmann::json filterSettingsJson(const FilterSettings& settings);
/// One output frame's counters as the JSON object filter.json and run.json list.
nlohmann::json filterStatsJson(const FilterStats& stats);
/// The counters back from that object (fields it lacks stay zero).
FilterStats filterStatsFromJson(const nlohmann::json& json);

/// A render's summary as JSON text (`pixtrace render --json`).
std::string sequenceSummaryJson(const SequenceSummary& summary, const std::string& dir);

/// Help texts of the resume and shard options, next to the settings they set, for the CLI.
namespace sequence_help {
inline constexpr const char* kForce = "Redo every frame, even those whose record says they are complete";
inline constexpr const char* kSequence =
    "The whole sequence A:B when --frames is one shard of it (farm jobs; every shard writes the same manifest)";
inline constexpr const char* kJson = "Also write a machine-readable summary here ('-' = stdout, instead of the line)";
inline constexpr const char* kHandles =
    "Frames also rendered beyond each end of the sequence (a shot's handles), gathered but never output, so the "
    "end frames get whole windows: N, or 'auto' (half the window T; render, which knows no T, takes the filter's "
    "default)";
}  // namespace sequence_help

/// The run's report as JSON text (run.json).
std::string runReportJson(const RunReport& report, const RunSettings& settings, const Scene& scene);

}  // namespace pixtrace
