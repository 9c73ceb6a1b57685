#include "pixtrace/eval/bench.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/memory.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/eval/taa.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

// Seeds of the independent sample sets: supersampling and the reference must not share samples,
// or the reference would favour the supersampled frames.
constexpr uint64_t kReferenceSeedOffset = 0x5eed0000;
constexpr uint64_t kSupersamplingSeedOffset = 0x55000000;
// The filter is timed as the best of this many resident runs: other work on a shared machine
// only ever adds time, so the minimum is the most repeatable estimate.
constexpr int kTimedFilterRuns = 2;

void tick(const BenchProgress& progress) {
  if (progress) progress();
}

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string subdirectory(const std::string& parent, const std::string& name) {
  if (parent.empty()) throw Error("bench: no work directory given");
  std::string dir = (fs::path(parent) / name).string();
  ensureWritableDirectory(dir);
  return dir;
}

std::string frameExrPath(const std::string& dir, int frame) { return sequenceFilePath(dir, frame, "exr"); }

// The sequence length that holds every output frame's widest window.
int sequenceLength(int widestWindow, int outputFrames) { return widestWindow + outputFrames; }

void requirePositive(int value, const char* what) {
  if (value < 1) throw Error(fmt::format("bench: {} must be at least 1, got {}", what, value));
}

std::string formatSeconds(double seconds) { return fmt::format("{:.3f}", seconds); }

}  // namespace

RenderedSequence renderBenchSequence(const Scene& scene, int width, int height, int frames, JitterMode jitter,
                                     uint64_t seed, const std::string& dir, const BenchProgress& progress) {
  GBufferRenderSettings settings;
  settings.frames = {0, frames};
  settings.width = width;
  settings.height = height;
  settings.jitter = jitter;
  settings.seed = seed;
  settings.force = true;  // a benchmark times the rendering, never a resumed run that skips it
  SequenceSummary summary = renderGBufferSequence(scene, settings, dir, progress);
  return {dir, frames, summary.secondsPerFrame()};
}

FilterSettings previousMethodSettings(int window) {
  FilterSettings settings;
  settings.window = window;
  settings.reshade = ReshadeMode::Never;
  settings.opticalPaths = false;
  return settings;
}

FilterSettings fullMethodSettings(int window) {
  FilterSettings settings;
  settings.window = window;
  settings.reshade = ReshadeMode::Auto;
  settings.opticalPaths = true;
  return settings;
}

// Shared by timeFilter and the speed-up driver, which also keeps the filtered frames.
static FilterTiming timeFilterFrames(const std::string& dir, const FilterSettings& settings,
                                     const std::vector<int>& outputFrames, const BenchProgress& progress,
                                     const std::function<void(int, const FilteredFrame&)>& onOutput) {
  // No read ahead: a frame decoded on another thread would share the cores with the timed runs.
  PixelTracingFilter filter(std::make_shared<DirectorySource>(dir, false));
  filter.setSettings(settings);
  filter.commit();
  double seconds = 0;
  uint64_t traced = 0, reshaded = 0;
  for (int t0 : outputFrames) {
    filter.execute(t0);  // brings t0's window into memory
    FilteredFrame result;
    double best = 0;
    for (int run = 0; run < kTimedFilterRuns; ++run) {
      auto start = std::chrono::steady_clock::now();
      result = filter.execute(t0);
      double elapsed = secondsSince(start);
      best = run == 0 ? elapsed : std::min(best, elapsed);
    }
    seconds += best;
    traced += result.stats.samplesTraced;
    reshaded += result.stats.samplesReshaded;
    if (onOutput) onOutput(t0, result);
    tick(progress);
  }
  FilterTiming timing;
  timing.frames = static_cast<int>(outputFrames.size());
  if (timing.frames == 0) return timing;
  double pixels = static_cast<double>(filter.manifest().width) * filter.manifest().height * timing.frames;
  timing.secondsPerFrame = seconds / timing.frames;
  timing.samplesTracedPerPixel = traced / pixels;
  timing.reshadedFraction = traced ? static_cast<double>(reshaded) / traced : 0;
  timing.flowBufferBytes = filter.flowBufferBytes();
  return timing;
}

FilterTiming timeFilter(const std::string& dir, const FilterSettings& settings, const std::vector<int>& outputFrames,
                        const BenchProgress& progress) {
  return timeFilterFrames(dir, settings, outputFrames, progress, {});
}

std::vector<int> centredOutputFrames(int window, int count) {
  std::vector<int> frames;
  for (int i = 0; i < count; ++i) frames.push_back(window / 2 + i);
  return frames;
}

long sceneTriangles(const Scene& scene) {
  long triangles = 0;
  for (const Object& object : scene.objects) triangles += static_cast<long>(scene.meshes.at(object.mesh).triangles.size());
  return triangles;
}

// ---------------------------------------------------------------------------------------------
// Table 1

long table1WorkUnits(const Table1Options& options) {
  long perScene = 2L * sequenceLength(options.window, options.frames) + 2L * options.frames;
  return perScene * static_cast<long>(options.scenes.size());
}

std::vector<Table1Row> runTable1(const Table1Options& options, const BenchProgress& progress) {
  requirePositive(options.size, "--size");
  requirePositive(options.window, "--window");
  requirePositive(options.frames, "--frames");
  int length = sequenceLength(options.window, options.frames);
  std::vector<int> outputs = centredOutputFrames(options.window, options.frames);
  std::vector<Table1Row> rows;
  for (const std::string& name : options.scenes) {
    Scene scene = builtinScene(name);
    std::string sceneDir = subdirectory(options.workDir, name);
    // The previous method had no jitter; the full method needs it for steady objects (Sec. 3.1).
    RenderedSequence fixed = renderBenchSequence(scene, options.size, options.size, length, JitterMode::None,
                                                 options.seed, (fs::path(sceneDir) / "gbuffer-none").string(), progress);
    RenderedSequence jittered = renderBenchSequence(scene, options.size, options.size, length, kDefaultJitter,
                                                    options.seed, (fs::path(sceneDir) / "gbuffer-jittered").string(), progress);
    Table1Row row;
    row.scene = name;
    row.width = row.height = options.size;
    row.previous = timeFilter(fixed.dir, previousMethodSettings(options.window), outputs, progress);
    row.full = timeFilter(jittered.dir, fullMethodSettings(options.window), outputs, progress);
    rows.push_back(row);
  }
  return rows;
}

std::string table1Markdown(const std::vector<Table1Row>& rows) {
  auto line = [&](const std::string& label, const std::function<std::string(const Table1Row&)>& cell) {
    std::string text = fmt::format("| {} |", label);
    for (const Table1Row& row : rows) text += fmt::format(" {} |", cell(row));
    return text + "\n";
  };
  std::string md = line("image", [](const Table1Row& r) { return r.scene; });
  md += "|---|";
  for (size_t i = 0; i < rows.size(); ++i) md += "---:|";
  md += "\n";
  md += line("(a) previous method (s/frame)", [](const Table1Row& r) { return formatSeconds(r.previous.secondsPerFrame); });
  md += line("(b) + jitter + re-shading + reflection (s/frame)",
             [](const Table1Row& r) { return formatSeconds(r.full.secondsPerFrame); });
  md += line("(b)/(a)", [](const Table1Row& r) { return fmt::format("{:.2f}", r.ratio()); });
  md += line("resolution", [](const Table1Row& r) { return fmt::format("{}×{}", r.width, r.height); });
  md += line("samples re-shaded in (b)", [](const Table1Row& r) { return fmt::format("{:.1f} %", 100 * r.full.reshadedFraction); });
  md += line("nodes traced per pixel (a) / (b)", [](const Table1Row& r) {
    return fmt::format("{:.1f} / {:.1f}", r.previous.samplesTracedPerPixel, r.full.samplesTracedPerPixel);
  });
  return md;
}

std::string table1Csv(const std::vector<Table1Row>& rows) {
  std::string csv = "scene,width,height,previous_s,full_s,ratio,reshaded_fraction,nodes_per_pixel_previous,"
                    "nodes_per_pixel_full\n";
  for (const Table1Row& r : rows)
    csv += fmt::format("{},{},{},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g},{:.6g}\n", r.scene, r.width, r.height,
                       r.previous.secondsPerFrame, r.full.secondsPerFrame, r.ratio(), r.full.reshadedFraction,
                       r.previous.samplesTracedPerPixel, r.full.samplesTracedPerPixel);
  return csv;
}

// ---------------------------------------------------------------------------------------------
// Speed-up

std::vector<int> speedupWindows(const SpeedupOptions& options) {
  std::vector<int> windows = options.filterWindows;
  windows.push_back(options.window);
  std::sort(windows.begin(), windows.end());
  windows.erase(std::unique(windows.begin(), windows.end()), windows.end());
  return windows;
}

long speedupWorkUnits(const SpeedupOptions& options) {
  long frames = options.frames;
  long length = sequenceLength(speedupWindows(options).back(), options.frames);
  long windows = static_cast<long>(speedupWindows(options).size());
  long methods = 2 + static_cast<long>(options.supersampling.size()) + windows + 1;  // 1spp, taa, ss, filter, shinya93
  long perScene = 2 * length                                        // both G-buffer sequences
                  + frames * (1 + static_cast<long>(options.supersampling.size()))  // reference and SS
                  + (speedupWindows(options).back() / 2 + frames)    // TAA from frame 0
                  + frames * (windows + 1)                           // filter runs and SHINYA93
                  + methods;                                         // comparisons
  return perScene * static_cast<long>(options.scenes.size());
}

namespace {

// One scene's experiment: every method writes its output frames into a folder of its own, so
// that compareSequences measures them all the same way against the reference.
class SpeedupScene {
 public:
  SpeedupScene(const SpeedupOptions& options, const std::string& name, const BenchProgress& progress)
      : options_(options), name_(name), progress_(progress), scene_(builtinScene(name)),
        dir_(subdirectory(options.workDir, name)), outputs_(centredOutputFrames(speedupWindows(options).back(), options.frames)) {}

  std::vector<QualityCostPoint> run() {
    int length = sequenceLength(speedupWindows(options_).back(), options_.frames);
    RenderedSequence jittered = renderBenchSequence(scene_, options_.size, options_.size, length, kDefaultJitter,
                                                    options_.seed, path("gbuffer-jittered"), progress_);
    RenderedSequence fixed = renderBenchSequence(scene_, options_.size, options_.size, length, JitterMode::None,
                                                 options_.seed, path("gbuffer-none"), progress_);
    gbufferSeconds_ = jittered.secondsPerFrame;
    renderSupersampled(options_.referenceSpp, options_.seed + kReferenceSeedOffset, referenceDir());
    writeOneSample(jittered.dir);
    compare("1spp", 1, gbufferSeconds_, path("1spp"));
    for (int spp : options_.supersampling) {
      std::string dir = path(fmt::format("ss-{}", spp));
      compare("ss", spp, renderSupersampled(spp, options_.seed + kSupersamplingSeedOffset + spp, dir), dir);
    }
    compare("taa", 1, gbufferSeconds_ + runTaa(jittered.dir), path("taa"));
    for (int window : speedupWindows(options_)) filterAndCompare("filter", window, jittered, fullMethodSettings(window));
    filterAndCompare("shinya93", options_.window, fixed, previousMethodSettings(options_.window));
    return points_;
  }

  double gbufferSecondsPerFrame() const { return gbufferSeconds_; }

  // The least of options_.repetitions calls of `seconds` (a wall time): what the machine
  // gives when nothing else runs.
  template <class F>
  double fastestOf(F&& seconds) const {
    double best = seconds();
    for (int k = 1; k < options_.repetitions; ++k) best = std::min(best, seconds());
    return best;
  }

  // What the user waits for per output frame of a long `pixtrace run`: the wall time of a run
  // over T + 2n frames minus one over T + n (each the fastest of the repetitions, the first
  // of which also warms the allocator and the thread pool), per frame: the window's fill and
  // the start-up cancel out.
  double runSecondsPerFrame(int window) {
    const int n = std::max(options_.frames, 8);
    auto wall = [&](int frames) {
      RunSettings run;
      run.render.frames = FrameRange{0, frames};
      run.render.width = run.render.height = options_.size;
      run.render.seed = options_.seed;
      run.filter = fullMethodSettings(window);
      run.outDir = path(fmt::format("run-{}", frames));
      auto start = std::chrono::steady_clock::now();
      runPipeline(scene_, run);
      double seconds = secondsSince(start);
      fs::remove_all(run.outDir);
      return seconds;
    };
    double shorter = fastestOf([&] { return wall(window + n); });
    double longer = fastestOf([&] { return wall(window + 2 * n); });
    return std::max(longer - shorter, 0.0) / n;
  }

  // Wall seconds per frame of `pixtrace reference` at spp over the output frames, writes included.
  double supersamplingWallSecondsPerFrame(int spp) {
    std::string dir = path(fmt::format("ss-wall-{}", spp));
    double seconds = fastestOf([&] {
      auto start = std::chrono::steady_clock::now();
      renderReferenceSequence(scene_, FrameRange{outputs_.front(), outputs_.back() + 1}, options_.size, options_.size,
                              spp, options_.seed + kSupersamplingSeedOffset + spp, dir);
      double wall = secondsSince(start);
      fs::remove_all(dir);
      return wall;
    });
    return seconds / (outputs_.back() + 1 - outputs_.front());
  }

 private:
  std::string path(const std::string& name) const { return (fs::path(dir_) / name).string(); }
  std::string referenceDir() const { return path(fmt::format("reference-{}", options_.referenceSpp)); }

  // Renders the output frames at spp into dir; returns the rendering seconds per frame.
  double renderSupersampled(int spp, uint64_t seed, const std::string& dir) {
    ensureWritableDirectory(dir);
    Renderer renderer(scene_);
    double seconds = 0;
    for (int f : outputs_) {
      RenderStats stats;
      writeExr(frameExrPath(dir, f), renderer.renderReference(renderer.frameState(f, options_.size, options_.size), spp, seed, &stats));
      seconds += stats.seconds;
      tick(progress_);
    }
    return seconds / outputs_.size();
  }

  void writeOneSample(const std::string& gbufferDir) {
    std::string dir = path("1spp");
    ensureWritableDirectory(dir);
    for (int f : outputs_) writeExr(frameExrPath(dir, f), pixelColourImage(readGBufferFrame(frameFilePath(gbufferDir, f))));
  }

  // Runs TAA from frame 0 (its history needs the past) and keeps the output frames; returns
  // TAA's own seconds per frame.
  double runTaa(const std::string& gbufferDir) {
    std::string dir = path("taa");
    ensureWritableDirectory(dir);
    Manifest manifest = readManifest(gbufferDir);
    TemporalAntiAliasing taa(TaaSettings{}, &manifest.scene);
    double seconds = 0;
    int processed = 0;
    for (int f = 0; f <= outputs_.back(); ++f) {
      GBufferFrame frame = readGBufferFrame(frameFilePath(gbufferDir, f));
      auto start = std::chrono::steady_clock::now();
      Image image = taa.process(frame, manifest.states[manifest.indexOf(f)]);
      seconds += secondsSince(start);
      ++processed;
      if (std::find(outputs_.begin(), outputs_.end(), f) != outputs_.end()) writeExr(frameExrPath(dir, f), image);
      tick(progress_);
    }
    return seconds / processed;
  }

  void filterAndCompare(const std::string& method, int window, const RenderedSequence& sequence,
                        const FilterSettings& settings) {
    std::string dir = path(fmt::format("{}-{}", method, window));
    ensureWritableDirectory(dir);
    FilterTiming timing = timeFilterFrames(sequence.dir, settings, outputs_, progress_,
                                           [&](int t0, const FilteredFrame& result) {
                                             writeExr(frameExrPath(dir, t0), result.color);
                                           });
    compare(method, window, sequence.secondsPerFrame + timing.secondsPerFrame, dir);
  }

  void compare(const std::string& method, double parameter, double secondsPerFrame, const std::string& dir) {
    CompareOptions compareOptions;
    compareOptions.fps = scene_.fps;
    points_.push_back(qualityCostPoint(name_, method, parameter, secondsPerFrame,
                                       compareSequences(dir, referenceDir(), compareOptions)));
    tick(progress_);
  }

  const SpeedupOptions& options_;
  std::string name_;
  const BenchProgress& progress_;
  Scene scene_;
  std::string dir_;
  std::vector<int> outputs_;
  double gbufferSeconds_ = 0;
  std::vector<QualityCostPoint> points_;
};

}  // namespace

SpeedupResult runSpeedup(const SpeedupOptions& options, const BenchProgress& progress) {
  requirePositive(options.size, "--size");
  requirePositive(options.frames, "--frames");
  requirePositive(options.referenceSpp, "--reference-spp");
  for (int window : speedupWindows(options)) requirePositive(window, "--window");
  if (options.supersampling.empty()) throw Error("bench: no supersampling rates given");
  SpeedupResult result;
  for (const std::string& name : options.scenes) {
    SpeedupScene experiment(options, name, progress);
    std::vector<QualityCostPoint> points = experiment.run();
    SpeedupRow row = speedupRow(name, points, options.window, experiment.gbufferSecondsPerFrame());
    row.runSecondsPerFrame = experiment.runSecondsPerFrame(options.window);
    int spp = static_cast<int>(row.equalQuality.value_or(row.largestSupersampling).parameter);
    row.supersamplingWallSecondsPerFrame = experiment.supersamplingWallSecondsPerFrame(spp);
    row.endToEndSpeedUp = row.runSecondsPerFrame > 0 ? row.supersamplingWallSecondsPerFrame / row.runSecondsPerFrame : 0;
    result.rows.push_back(row);
    result.points.insert(result.points.end(), points.begin(), points.end());
  }
  return result;
}

SpeedupRow speedupRow(const std::string& scene, const std::vector<QualityCostPoint>& points, int window,
                      double gbufferSecondsPerFrame) {
  std::vector<QualityCostPoint> supersampling;
  std::optional<QualityCostPoint> filter;
  for (const QualityCostPoint& p : points) {
    if (p.scene != scene) continue;
    if (p.method == "ss") supersampling.push_back(p);
    if (p.method == "filter" && p.parameter == window) filter = p;
  }
  if (!filter) throw Error(fmt::format("bench: scene {} has no filter point at T = {}", scene, window));
  if (supersampling.empty()) throw Error(fmt::format("bench: scene {} has no supersampling points", scene));
  SpeedupRow row;
  row.scene = scene;
  row.filterPsnr = filter->psnr;
  row.gbufferSecondsPerFrame = gbufferSecondsPerFrame;
  row.filterSecondsPerFrame = filter->secondsPerFrame - gbufferSecondsPerFrame;
  row.equalQuality = equalQualitySupersampling(supersampling, filter->psnr);
  row.largestSupersampling = *std::max_element(supersampling.begin(), supersampling.end(),
                                               [](const auto& a, const auto& b) { return a.parameter < b.parameter; });
  row.speedUp = speedUp(row.equalQuality.value_or(row.largestSupersampling), gbufferSecondsPerFrame,
                        row.filterSecondsPerFrame);
  return row;
}

std::string speedupMarkdown(const std::vector<SpeedupRow>& rows) {
  std::string md = "| scene | filter PSNR (dB) | 1-spp G-buffer (s/frame) | filter (s/frame) | N_eq | SS at N_eq: PSNR (dB) | "
                   "SS at N_eq (s/frame) | speed-up | `run`, wall (s/frame) | SS at N_eq, wall (s/frame) | "
                   "end-to-end speed-up |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const SpeedupRow& r : rows) {
    const QualityCostPoint& ss = r.equalQuality.value_or(r.largestSupersampling);
    std::string bound = r.equalQuality ? "" : "> ";
    md += fmt::format("| {} | {:.2f} | {} | {} | {}{} | {:.2f} | {}{} | {}{:.2f} | {} | {}{} | {}{:.2f} |\n", r.scene,
                      r.filterPsnr, formatSeconds(r.gbufferSecondsPerFrame), formatSeconds(r.filterSecondsPerFrame),
                      bound, ss.parameter, ss.psnr, bound, formatSeconds(ss.secondsPerFrame), bound, r.speedUp,
                      formatSeconds(r.runSecondsPerFrame), bound, formatSeconds(r.supersamplingWallSecondsPerFrame),
                      bound, r.endToEndSpeedUp);
  }
  return md;
}

std::string speedupCsv(const std::vector<SpeedupRow>& rows) {
  std::string csv = "scene,filter_psnr,gbuffer_s,filter_s,n_eq,ss_at_n_eq_s,ss_at_n_eq_psnr,speed_up,lower_bound,"
                    "run_wall_s,ss_at_n_eq_wall_s,end_to_end_speed_up\n";
  for (const SpeedupRow& r : rows) {
    const QualityCostPoint& ss = r.equalQuality.value_or(r.largestSupersampling);
    csv += fmt::format("{},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g},{:.6g}\n", r.scene,
                       r.filterPsnr, r.gbufferSecondsPerFrame, r.filterSecondsPerFrame, ss.parameter, ss.secondsPerFrame,
                       ss.psnr, r.speedUp, r.equalQuality ? 0 : 1, r.runSecondsPerFrame,
                       r.supersamplingWallSecondsPerFrame, r.endToEndSpeedUp);
  }
  return csv;
}

// ---------------------------------------------------------------------------------------------
// Scene complexity

long complexityWorkUnits(const ComplexityOptions& options) {
  long perScene = sequenceLength(options.window, options.frames) + 3L * options.frames;
  return perScene * static_cast<long>(options.counts.size());
}

std::vector<ComplexityRow> runComplexity(const ComplexityOptions& options, const BenchProgress& progress) {
  requirePositive(options.size, "--size");
  requirePositive(options.window, "--window");
  requirePositive(options.frames, "--frames");
  requirePositive(options.supersamplingSpp, "--ss-spp");
  int length = sequenceLength(options.window, options.frames);
  std::vector<int> outputs = centredOutputFrames(options.window, options.frames);
  std::vector<ComplexityRow> rows;
  for (const std::string& count : options.counts) {
    ComplexityRow row;
    row.scene = "complexity-" + count;
    Scene scene = builtinScene(row.scene);
    row.triangles = sceneTriangles(scene);
    std::string dir = subdirectory(options.workDir, row.scene);
    RenderedSequence sequence = renderBenchSequence(scene, options.size, options.size, length, kDefaultJitter,
                                                    options.seed, (fs::path(dir) / "gbuffer-jittered").string(), progress);
    row.gbufferSecondsPerFrame = sequence.secondsPerFrame;
    row.filterSecondsPerFrame = timeFilter(sequence.dir, fullMethodSettings(options.window), outputs, progress).secondsPerFrame;
    // Without re-shading nothing in the filter looks at the geometry, which isolates what does.
    row.previousFilterSecondsPerFrame =
        timeFilter(sequence.dir, previousMethodSettings(options.window), outputs, progress).secondsPerFrame;
    row.supersamplingSpp = options.supersamplingSpp;
    Renderer renderer(scene);
    double seconds = 0;
    for (int f : outputs) {
      RenderStats stats;
      renderer.renderReference(renderer.frameState(f, options.size, options.size), options.supersamplingSpp,
                               options.seed + kSupersamplingSeedOffset, &stats);
      seconds += stats.seconds;
      tick(progress);
    }
    row.supersamplingSecondsPerFrame = seconds / outputs.size();
    rows.push_back(row);
  }
  return rows;
}

std::string complexityMarkdown(const std::vector<ComplexityRow>& rows) {
  std::string md = "| scene | triangles | 1-spp G-buffer (s/frame) | filter (s/frame) | filter, no re-shading (s/frame) | "
                   "SS (s/frame) | SS spp | SS / (G-buffer + filter) |\n|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const ComplexityRow& r : rows)
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {:.2f} |\n", r.scene, r.triangles,
                      formatSeconds(r.gbufferSecondsPerFrame), formatSeconds(r.filterSecondsPerFrame),
                      formatSeconds(r.previousFilterSecondsPerFrame), formatSeconds(r.supersamplingSecondsPerFrame),
                      r.supersamplingSpp, r.speedUp());
  return md;
}

std::string complexityCsv(const std::vector<ComplexityRow>& rows) {
  std::string csv = "scene,triangles,gbuffer_s,filter_s,ss_s,ss_spp,speed_up,previous_filter_s\n";
  for (const ComplexityRow& r : rows)
    csv += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{},{:.6g},{:.6g}\n", r.scene, r.triangles, r.gbufferSecondsPerFrame,
                       r.filterSecondsPerFrame, r.supersamplingSecondsPerFrame, r.supersamplingSpp, r.speedUp(),
                       r.previousFilterSecondsPerFrame);
  return csv;
}

}  // namespace pixtrace

namespace pixtrace {

namespace {

size_t frameBytes(const GBufferFrame& g) {
  size_t floats = g.r.size() + g.g.size() + g.b.size() + g.sampleX.size() + g.sampleY.size();
  size_t bytes = floats * sizeof(float);
  for (const NodeLayer& n : g.nodes)
    bytes += sizeof(float) * (n.r.size() + n.g.size() + n.b.size() + n.z.size() + n.u.size() + n.v.size() + n.weight.size()) +
             sizeof(uint32_t) * (n.objectId.size() + n.faceId.size() + n.shadowBits.size() + n.matrixId.size());
  return bytes;
}

// Wall seconds of `pixtrace filter DIR` over `outputs`: a fresh filter reading the directory
// (the page cache holds the files just written) through the command's own loop, which writes
// every output and its record. The first output's whole window is read before it: that is
// part of what the user waits for.
double timeFilterFromDisk(const std::string& dir, const FilterSettings& settings, const std::vector<int>& outputs,
                          const std::string& outDir) {
  fs::remove_all(outDir);
  auto start = std::chrono::steady_clock::now();
  PixelTracingFilter filter(dir);
  filter.setSettings(settings);
  filter.commit();
  ensureWritableDirectory(outDir);
  filterSequenceFrames(filter, dir, outputs, outDir, true, {});
  return secondsSince(start);
}

// Seconds per frame of the 1-spp render alone, into `frame`, over the first `count` frames.
double timeRenderAlone(const Scene& scene, const GBufferRenderSettings& render, int count, GBufferFrame& frame,
                       const BenchProgress& progress) {
  Renderer renderer(scene);
  renderer.setTrackingEpoch(render.trackingEpoch);
  double seconds = 0;
  for (int f = 0; f < count; ++f) {
    RenderStats stats;
    renderer.renderGBuffer(renderer.frameState(f, render.width, render.height), render.jitter, render.seed, frame, &stats);
    seconds += stats.seconds;
    tick(progress);
  }
  return seconds / count;
}

// `filter DIR` over the centred outputs, then over twice as many: {the shorter (the better of
// two runs, the first also warming the allocator, the thread pool and the page cache), the longer}.
std::pair<double, double> timeFilterFromDiskTwice(const std::string& dir, const FilterSettings& settings,
                                                  const PipelineBenchOptions& options, const BenchProgress& progress) {
  const std::vector<int> outputs = centredOutputFrames(options.window, options.outputs);
  const std::string filtered = subdirectory(options.workDir, "filtered");
  double once = timeFilterFromDisk(dir, settings, outputs, filtered);
  tick(progress);
  double shorter = std::min(once, timeFilterFromDisk(dir, settings, outputs, filtered));
  tick(progress);
  double longer = timeFilterFromDisk(dir, settings, centredOutputFrames(options.window, 2 * options.outputs), filtered);
  tick(progress);
  return {shorter, longer};
}

}  // namespace

long pipelineBenchWorkUnits(const PipelineBenchOptions& o) {
  // Each round: the run (a tick per frame it renders), the render alone, `filter DIR` x 3.
  const long round = (o.window + o.outputs) + o.outputs + 3;
  return (o.window + 2L * o.outputs) + 2L * o.outputs + round * o.rounds;  // the sequence, the resident filter x 2
}

namespace {

double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n == 0 ? 0 : n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

}  // namespace

PipelineBenchResult runPipelineBench(const PipelineBenchOptions& options, const BenchProgress& progress) {
  requirePositive(options.width, "--width");
  requirePositive(options.height, "--height");
  requirePositive(options.window, "--window");
  requirePositive(options.outputs, "--outputs");
  requirePositive(options.rounds, "--rounds");
  PipelineBenchResult r;
  r.options = options;
  r.frames = options.window + options.outputs;
  Scene scene = builtinScene(options.scene);
  GBufferRenderSettings render;
  render.frames = {0, r.frames};
  render.width = options.width;
  render.height = options.height;
  render.seed = options.seed;
  render.force = true;  // a benchmark times the work, never a resumed run that skips it

  // The first round's run comes first: the process's peak resident set afterwards is the run's.
  std::vector<double> run, runFilter, renderAlone, runOverRender, disk, diskSteady;
  auto timeRun = [&] {
    RunSettings settings{render, FilterSettings{}, subdirectory(options.workDir, "run"), "", 0, {}};
    settings.filter.window = options.window;
    RunReport report = runPipeline(scene, settings, progress);
    run.push_back(report.wallSeconds / report.framesFiltered);
    runFilter.push_back(report.filterSeconds / report.framesFiltered);
  };
  timeRun();
  r.runPeakRssMegabytes = peakResidentBytes() / 1e6;

  // The sequence `filter DIR` reads; its steady state is the difference of two runs over n
  // and 2n outputs, so it holds n frames more than the run renders.
  GBufferRenderSettings stored = render;
  stored.frames = {0, r.frames + options.outputs};
  std::string dir = subdirectory(options.workDir, "gbuffer");
  SequenceSummary sequence = renderGBufferSequence(scene, stored, dir, progress);
  r.gbufferWriteSecondsPerFrame = sequence.writeSeconds / sequence.frames;
  r.gbufferMegabytesPerFrame = fs::file_size(frameFilePath(dir, 0)) / 1e6;
  GBufferFrame frame = readGBufferFrame(frameFilePath(dir, 0));
  r.compactFrameMegabytes = frameBytes(frame) / 1e6;

  // The resident filter takes the best of several runs per output frame itself.
  std::vector<int> outputs = centredOutputFrames(options.window, options.outputs);
  FilterSettings full = fullMethodSettings(options.window), noReshade = full;
  noReshade.reshade = ReshadeMode::Never;
  FilterTiming timed = timeFilter(dir, full, outputs, progress);
  r.residentSecondsPerFrame = timed.secondsPerFrame;
  r.flowBufferMegabytes = timed.flowBufferBytes / 1e6;
  double samplesPerFrame = timed.samplesTracedPerPixel * options.width * options.height;
  r.residentSamplesPerSecond = samplesPerFrame / timed.secondsPerFrame;
  FilterTiming unshaded = timeFilter(dir, noReshade, outputs, progress);
  r.residentNoReshadeSamplesPerSecond =
      unshaded.samplesTracedPerPixel * options.width * options.height / unshaded.secondsPerFrame;

  for (int round = 0; round < options.rounds; ++round) {
    if (round > 0) timeRun();
    renderAlone.push_back(timeRenderAlone(scene, render, options.outputs, frame, progress));
    runOverRender.push_back(run.back() / renderAlone.back());
    const auto [shorter, longer] = timeFilterFromDiskTwice(dir, full, options, progress);
    disk.push_back(shorter / options.outputs);
    diskSteady.push_back(std::max(longer - shorter, 0.0) / options.outputs);
  }
  r.runOverRender = median(runOverRender);
  r.runSecondsPerFrame = median(run);
  r.runFilterSecondsPerFrame = median(runFilter);
  r.renderSecondsPerFrame = median(renderAlone);
  r.diskFilterSecondsPerFrame = median(disk);
  r.diskFilterSteadySecondsPerFrame = median(diskSteady);
  return r;
}

std::string pipelineBenchMarkdown(const PipelineBenchResult& r) {
  const PipelineBenchOptions& o = r.options;
  auto row = [](const std::string& what, const std::string& value, const std::string& goal, bool met) {
    return fmt::format("| {} | {} | {} | {} |\n", what, value, goal, met ? "yes" : "**no**");
  };
  double resident = (o.window + 3) * r.compactFrameMegabytes + r.flowBufferMegabytes;
  std::string md = fmt::format(
      "`{}` at {}x{}, T = {}, {} output frames timed; the run, the render alone and `filter DIR`: medians of {} "
      "rounds\n\n| measure | value | goal | met |\n|---|---|---|---|\n",
      o.scene, o.width, o.height, o.window, o.outputs, o.rounds);
  md += row("run per output frame / 1-spp render alone (each round's ratio, their median)",
            fmt::format("{:.3f} s / {:.3f} s: {:.2f}x", r.runSecondsPerFrame, r.renderSecondsPerFrame, r.runOverRender),
            "<= 2x", r.runOverRender <= 2);
  md += row("resident filter, --reshade never", fmt::format("{:.1f} M samples/s", r.residentNoReshadeSamplesPerSecond / 1e6),
            ">= 200 M/s", r.residentNoReshadeSamplesPerSecond >= 200e6);
  md += row("resident filter, --reshade auto", fmt::format("{:.1f} M samples/s ({:.3f} s/frame)", r.residentSamplesPerSecond / 1e6,
                                                          r.residentSecondsPerFrame),
            ">= 120 M/s", r.residentSamplesPerSecond >= 120e6);
  md += row(fmt::format("`filter DIR` (warm cache, outputs written, the first window's {} frames read) / resident", o.window),
            fmt::format("{:.3f} s / {:.3f} s = {:.2f}x", r.diskFilterSecondsPerFrame, r.residentSecondsPerFrame,
                        r.diskFilterSecondsPerFrame / r.residentSecondsPerFrame),
            "<= 1.5x", r.diskFilterSecondsPerFrame <= 1.5 * r.residentSecondsPerFrame);
  md += row(fmt::format("`filter DIR` steady state ({} outputs minus {}, per frame: one frame read) / resident",
                        2 * o.outputs, o.outputs),
            fmt::format("{:.3f} s / {:.3f} s = {:.2f}x", r.diskFilterSteadySecondsPerFrame, r.residentSecondsPerFrame,
                        r.diskFilterSteadySecondsPerFrame / r.residentSecondsPerFrame),
            "<= 1.5x", r.diskFilterSteadySecondsPerFrame <= 1.5 * r.residentSecondsPerFrame);
  md += row("peak RSS of the run", fmt::format("{:.0f} MB (T+3 frames {:.0f} MB + flow buffers {:.0f} MB = {:.0f} MB)",
                                                r.runPeakRssMegabytes, (o.window + 3) * r.compactFrameMegabytes,
                                                r.flowBufferMegabytes, resident),
            "<= T+3 frames + flows", r.runPeakRssMegabytes <= resident * 1.1 + 64);
  md += fmt::format("\nG-buffer frame: {:.1f} MB on disk, {:.1f} MB in memory, {:.3f} s to write; filter stage "
                    "inside the run {:.3f} s/frame.\n",
                    r.gbufferMegabytesPerFrame, r.compactFrameMegabytes, r.gbufferWriteSecondsPerFrame,
                    r.runFilterSecondsPerFrame);
  return md;
}

}  // namespace pixtrace
