// Drivers of the paper's cost experiments (Section 5, Table 1; issue 5): the filter time of the
// previous and the full method, the speed-up over supersampling at equal quality, and the
// scene-complexity sweep. Each driver renders its own sequences into a work folder, measures,
// and returns rows; the formatting functions turn rows into CSV (for gnuplot) and Markdown.
// Every time is wall-clock seconds per output frame with file input/output excluded.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pixtrace/eval/experiments.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Called once per unit of work done, for progress reporting.
using BenchProgress = std::function<void()>;

/// A G-buffer sequence a driver rendered, with its rendering cost.
struct RenderedSequence {
  std::string dir;
  int frames = 0;
  double secondsPerFrame = 0;  ///< Rendering only (writing the EXR files excluded).
};

/// Renders frames [0, frames) of scene at width x height as a G-buffer sequence into dir.
RenderedSequence renderBenchSequence(const Scene& scene, int width, int height, int frames, JitterMode jitter,
                                     uint64_t seed, const std::string& dir, const BenchProgress& progress = {});

/// The previous method (SHINYA93): no re-shading and reflections treated as the mirror's own surface.
FilterSettings previousMethodSettings(int window);
/// The full method: re-shading where lighting changed (Auto) and beam/pencil-traced reflections.
FilterSettings fullMethodSettings(int window);

/// The filter's cost over some output frames.
struct FilterTiming {
  int frames = 0;
  double secondsPerFrame = 0;
  double samplesTracedPerPixel = 0;  ///< Ray-tree nodes traced per output pixel (the cost driver).
  double reshadedFraction = 0;       ///< samplesReshaded / samplesTraced.
  double flowBufferBytes = 0;        ///< Memory of the filter's flow buffers.
};

/// Times the filter alone: each output frame is executed once to bring its window into memory,
/// then timed as the best of two more runs, so reading the G-buffer files is excluded.
FilterTiming timeFilter(const std::string& dir, const FilterSettings& settings, const std::vector<int>& outputFrames,
                        const BenchProgress& progress = {});

/// The output frames [first, first + count) whose windows of up to `window` frames lie inside a
/// sequence that starts at frame 0: first = window / 2.
std::vector<int> centredOutputFrames(int window, int count);

/// Sum over objects of their mesh's triangle count (instances count once each).
long sceneTriangles(const Scene& scene);

// ---------------------------------------------------------------------------------------------
// Table 1: the previous method against the full method.

/// What `pixtrace bench table1` measures.
struct Table1Options {
  std::vector<std::string> scenes{"checker", "teapot-shadow", "moving-light", "mirror", "glass"};
  int size = 256;     ///< Square image side in pixels (the paper's 256x256).
  int window = 16;    ///< T (the paper's 16 frames).
  int frames = 2;     ///< Output frames timed per scene and method.
  uint64_t seed = 1;
  std::string workDir;  ///< Where the G-buffer sequences are rendered.
};

/// One scene's column of Table 1.
struct Table1Row {
  std::string scene;
  int width = 0, height = 0;
  FilterTiming previous;  ///< (a) unjittered frames, SHINYA93 settings.
  FilterTiming full;      ///< (b) Halton-jittered frames, full settings.
  /// (b)/(a), the cost of the improvements.
  double ratio() const { return previous.secondsPerFrame > 0 ? full.secondsPerFrame / previous.secondsPerFrame : 0; }
};

/// Units of work runTable1 reports, for a progress total.
long table1WorkUnits(const Table1Options& options);
/// Renders, for every scene, an unjittered and a jittered sequence and times both methods.
std::vector<Table1Row> runTable1(const Table1Options& options, const BenchProgress& progress = {});
/// The rows in the paper's layout: one column per scene, one row per quantity.
std::string table1Markdown(const std::vector<Table1Row>& rows);
/// One line per scene: scene,width,height,previous_s,full_s,ratio,reshaded_fraction,nodes_per_pixel_*.
std::string table1Csv(const std::vector<Table1Row>& rows);

// ---------------------------------------------------------------------------------------------
// Speed-up over supersampling at equal quality, and PSNR against time for every method.

/// What `pixtrace bench speedup` measures.
struct SpeedupOptions {
  std::vector<std::string> scenes{"checker", "teapot-shadow", "moving-light", "mirror", "glass"};
  int size = 128;
  int window = 16;                       ///< T of the filter whose quality N_eq must match.
  std::vector<int> filterWindows{4, 8, 16};  ///< Further T for the PSNR-time curve (window is added).
  std::vector<int> supersampling{1, 2, 4, 8, 16, 32, 64, 128};
  int referenceSpp = 1024;
  int frames = 4;                        ///< Output frames compared per method.
  /// Each end-to-end wall time (`run`, supersampling's render and write) is the least of this
  /// many runs: on a shared machine the spread of one run is up to 3x.
  int repetitions = 3;
  uint64_t seed = 1;
  std::string workDir;                   ///< Sequences and every method's frames go here.
};

/// One scene's line of the speed-up table.
struct SpeedupRow {
  std::string scene;
  double filterPsnr = 0;
  double gbufferSecondsPerFrame = 0;  ///< The 1-spp G-buffer render.
  double filterSecondsPerFrame = 0;   ///< The filter alone.
  /// The supersampling point at N_eq; empty when no tested N reaches the filter's PSNR.
  std::optional<QualityCostPoint> equalQuality;
  /// The largest tested supersampling point (a lower bound on N_eq's cost when equalQuality is empty).
  QualityCostPoint largestSupersampling;
  /// time(SS at N_eq) / (1-spp G-buffer + filter); with no N_eq, the same ratio for the largest
  /// N, which is then a lower bound.
  double speedUp = 0;
  /// End to end, as the user waits: wall seconds per output frame of `pixtrace run` in steady
  /// state (render, filter and write overlapped; the marginal cost of a longer run).
  double runSecondsPerFrame = 0;
  /// Wall seconds per frame of rendering and writing supersampling at N_eq (or the largest N).
  double supersamplingWallSecondsPerFrame = 0;
  /// supersamplingWallSecondsPerFrame / runSecondsPerFrame (a lower bound without N_eq).
  double endToEndSpeedUp = 0;
};

/// Everything runSpeedup measured.
struct SpeedupResult {
  std::vector<QualityCostPoint> points;  ///< Methods "1spp", "ss", "taa", "shinya93", "filter".
  std::vector<SpeedupRow> rows;
};

/// The window list a speed-up run filters with: options.filterWindows plus options.window, sorted.
std::vector<int> speedupWindows(const SpeedupOptions& options);
/// Units of work runSpeedup reports, for a progress total.
long speedupWorkUnits(const SpeedupOptions& options);
/// Renders each scene's 1-spp sequences, reference and supersampled frames, runs the filter,
/// SHINYA93 and TAA, and compares every method with the reference on the same frames.
SpeedupResult runSpeedup(const SpeedupOptions& options, const BenchProgress& progress = {});
/// N_eq and the speed-up of one scene from its points: the "filter" point at parameter window
/// against the "ss" points. filter.secondsPerFrame must include the G-buffer render, as
/// runSpeedup records it. Throws Error if either is missing.
SpeedupRow speedupRow(const std::string& scene, const std::vector<QualityCostPoint>& points, int window,
                      double gbufferSecondsPerFrame);
/// The speed-up table as Markdown.
std::string speedupMarkdown(const std::vector<SpeedupRow>& rows);
/// One line per scene: scene,filter_psnr,gbuffer_s,filter_s,n_eq,ss_at_n_eq_s,ss_at_n_eq_psnr,speed_up,lower_bound.
std::string speedupCsv(const std::vector<SpeedupRow>& rows);

// ---------------------------------------------------------------------------------------------
// The scene-complexity sweep.

/// What `pixtrace bench complexity` measures.
struct ComplexityOptions {
  std::vector<std::string> counts{"1k", "10k", "100k", "1m", "10m"};  ///< complexity-<count> scenes.
  int size = 128;
  int window = 16;
  int frames = 2;           ///< Output frames timed (and supersampled frames rendered) per scene.
  int supersamplingSpp = 16;
  uint64_t seed = 1;
  std::string workDir;
};

/// One triangle count of the sweep.
struct ComplexityRow {
  std::string scene;
  long triangles = 0;
  double gbufferSecondsPerFrame = 0;        ///< 1-spp G-buffer render.
  double filterSecondsPerFrame = 0;         ///< Full method, frames resident.
  double previousFilterSecondsPerFrame = 0; ///< SHINYA93 settings (no re-shading), same frames.
  double supersamplingSecondsPerFrame = 0;  ///< Reference render at supersamplingSpp.
  int supersamplingSpp = 0;
  /// time(SS) / (1-spp render + filter).
  double speedUp() const { return supersamplingSecondsPerFrame / (gbufferSecondsPerFrame + filterSecondsPerFrame); }
};

/// Units of work runComplexity reports, for a progress total.
long complexityWorkUnits(const ComplexityOptions& options);
/// Renders and times every complexity-<count> scene.
std::vector<ComplexityRow> runComplexity(const ComplexityOptions& options, const BenchProgress& progress = {});
/// The sweep as Markdown.
std::string complexityMarkdown(const std::vector<ComplexityRow>& rows);
/// One line per scene: scene,triangles,gbuffer_s,filter_s,ss_s,ss_spp,speed_up,previous_filter_s.
std::string complexityCsv(const std::vector<ComplexityRow>& rows);

}  // namespace pixtrace

namespace pixtrace {

// ---------------------------------------------------------------------------------------------
// The main job's cost as the user waits for it (issue: the filter at the memory-bandwidth bound).

/// What `pixtrace bench pipeline` measures.
struct PipelineBenchOptions {
  std::string scene = "checker";
  int width = 1280, height = 720;
  int window = 16;
  int outputs = 4;          ///< Output frames timed in the resident and from-disk filter runs.
  /// Times the run, the render alone and `filter DIR` are measured, one after the other in
  /// each round; each figure is the median of its rounds (a shared machine's speed moves
  /// between the moments two figures of one ratio are taken).
  int rounds = 3;
  uint64_t seed = 1;
  std::string workDir;
};

/// Every figure of one pipeline bench run, measured in one process.
struct PipelineBenchResult {
  PipelineBenchOptions options;
  int frames = 0;                        ///< Frames rendered (window + outputs).
  double renderSecondsPerFrame = 0;      ///< The 1-spp render alone, in memory.
  double runSecondsPerFrame = 0;         ///< `pixtrace run` wall time per output frame, files included.
  double runOverRender = 0;              ///< Median over the rounds of each round's run / render alone.
  double runFilterSecondsPerFrame = 0;   ///< The filter stage inside the run.
  double residentSecondsPerFrame = 0;    ///< The filter with its window resident, --reshade auto.
  double residentSamplesPerSecond = 0;   ///< Traced samples per second of that run.
  double residentNoReshadeSamplesPerSecond = 0;  ///< The same with --reshade never.
  double diskFilterSecondsPerFrame = 0;  ///< `pixtrace filter DIR` per output frame (warm page cache), outputs written, first window read.
  double diskFilterSteadySecondsPerFrame = 0;  ///< The same per frame once the window is full (difference of two runs).
  double gbufferWriteSecondsPerFrame = 0;  ///< Encoding and writing one G-buffer frame.
  double gbufferMegabytesPerFrame = 0;   ///< One stored G-buffer frame on disk.
  double compactFrameMegabytes = 0;      ///< One G-buffer frame in memory.
  double flowBufferMegabytes = 0;        ///< The filter's flow buffers.
  double runPeakRssMegabytes = 0;        ///< Peak resident set of the process after the run.
};

/// Renders the sequence, runs it end to end and times each stage.
PipelineBenchResult runPipelineBench(const PipelineBenchOptions& options, const BenchProgress& progress = {});
/// Units of work runPipelineBench reports.
long pipelineBenchWorkUnits(const PipelineBenchOptions& options);
/// The figures as a Markdown table of values, goals and ratios.
std::string pipelineBenchMarkdown(const PipelineBenchResult& result);

}  // namespace pixtrace
