// `pixtrace bench table1|speedup|complexity`: the paper's cost experiments (Table 1, the speed-up
// over supersampling at equal quality, the scene-complexity sweep), written as CSV, Markdown and
// gnuplot PNGs into --out, and with --json FILE every measured figure as JSON for scripts. The
// drivers live in pixtrace/eval/bench.h; docs/results-bench.md holds the results.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/progress.h"
#include "pixtrace/eval/bench.h"

namespace fs = std::filesystem;

namespace pixtrace::cli {
namespace {

/// Options every bench subcommand shares.
struct BenchCommon {
  CommonOptions common;
  std::string out = "bench-results";
  std::string plotScripts;  ///< Folder of the .gp scripts; empty = search (see findPlotScripts).
  std::string json;         ///< Non-empty: also write the results as JSON here.
  bool keepWork = false;
  uint64_t seed = 1;
};

void addBenchOptions(CLI::App* cmd, BenchCommon& options) {
  cmd->add_option("--out", options.out, "Directory for the CSV, Markdown and PNG results")->capture_default_str();
  cmd->add_flag("--keep-work", options.keepWork, "Keep the rendered sequences and frames in OUT/work");
  cmd->add_option("--plot-scripts", options.plotScripts,
                  "Folder of the gnuplot scripts (default: $PIXTRACE_PLOT_SCRIPTS, else scripts/plots of the source tree)");
  cmd->add_option("--seed", options.seed, "Seed of the 1-spp jitter and of the supersampling")->capture_default_str();
  cmd->add_option("--json", options.json, "Also write every measured figure as JSON to this file");
  addCommonOptions(cmd, options.common);
}

std::string workDir(const BenchCommon& options) { return (fs::path(options.out) / "work").string(); }

std::string outPath(const BenchCommon& options, const std::string& name) {
  return (fs::path(options.out) / name).string();
}

void prepareOut(const BenchCommon& options) {
  ensureWritableDirectory(options.out);
  ensureWritableDirectory(workDir(options));
}

void finishWork(const BenchCommon& options) {
  if (!options.keepWork) fs::remove_all(workDir(options));
}

// The scripts ship in the source tree, not beside the binary: look where a build tree or an
// install would put them relative to the executable, then in the working directory.
std::string findPlotScripts(const BenchCommon& options) {
  if (!options.plotScripts.empty()) return options.plotScripts;
  if (const char* env = std::getenv("PIXTRACE_PLOT_SCRIPTS")) return env;
  std::error_code error;
  fs::path exe = fs::read_symlink("/proc/self/exe", error);
  std::vector<fs::path> candidates;
  if (!error) {
    fs::path bin = exe.parent_path();
    candidates = {bin / "../../scripts/plots", bin / "../share/pixtrace/plots", bin / "../../../scripts/plots"};
  }
  candidates.push_back(fs::current_path() / "scripts/plots");
  for (const fs::path& dir : candidates)
    if (fs::is_directory(dir)) return fs::weakly_canonical(dir).string();
  return {};
}

std::string shellQuoted(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// Runs `gnuplot -c script args...`; a missing gnuplot or script is a warning, not an error,
// because the tables are the primary result.
void plot(const BenchCommon& options, const std::string& script, const std::vector<std::string>& args) {
  std::string dir = findPlotScripts(options);
  std::string scriptPath = (fs::path(dir) / script).string();
  if (dir.empty() || !fs::exists(scriptPath)) {
    std::fprintf(stderr, "pixtrace: warning: %s not found (use --plot-scripts); no plot written\n", script.c_str());
    return;
  }
  std::string command = "gnuplot -c " + shellQuoted(scriptPath);
  for (const std::string& arg : args) command += " " + shellQuoted(arg);
  if (std::system(command.c_str()) != 0)
    std::fprintf(stderr, "pixtrace: warning: gnuplot failed (is gnuplot installed? scripts/install-deps.sh): %s\n",
                 command.c_str());
}

void writeResult(const BenchCommon& options, const std::string& name, const std::string& text) {
  writeFileAtomically(outPath(options, name), text);
}

// JSON has no infinity or NaN: a figure that is not finite (the PSNR of identical images) is null.
nlohmann::json jsonNumber(double value) { return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json(); }
nlohmann::json jsonNumber(const std::optional<double>& value) { return value ? jsonNumber(*value) : nlohmann::json(); }

// Writes {"command": ..., "seed": ..., "results": ...} to --json when it was given.
void writeJsonResult(const BenchCommon& options, const char* command, nlohmann::json results) {
  if (options.json.empty()) return;
  nlohmann::json doc = {{"command", command}, {"seed", options.seed}, {"out", options.out},
                        {"definitions", "seconds are wall-clock per output frame, file input/output excluded"},
                        {"results", std::move(results)}};
  writeFileAtomically(options.json, doc.dump(2) + "\n");
}

nlohmann::json filterTimingJson(const FilterTiming& t) {
  return {{"frames", t.frames}, {"secondsPerFrame", t.secondsPerFrame}, {"samplesTracedPerPixel", t.samplesTracedPerPixel},
          {"reshadedFraction", t.reshadedFraction}, {"flowBufferBytes", t.flowBufferBytes}};
}

nlohmann::json qualityCostJson(const QualityCostPoint& p) {
  return {{"scene", p.scene}, {"method", p.method}, {"parameter", p.parameter}, {"secondsPerFrame", p.secondsPerFrame},
          {"psnr", jsonNumber(p.psnr)}, {"ssim", p.ssim}, {"flickerChange", jsonNumber(p.flickerChange)},
          {"flickerBandEnergy", jsonNumber(p.flickerBandEnergy)}};
}

// Runs one driver with what every subcommand shares: the thread limit, the output and work
// folders, the seed and a progress line.
template <typename Options, typename Result>
Result runDriver(const BenchCommon& bench, Options& options, const char* label, long (*workUnits)(const Options&),
                 Result (*driver)(const Options&, const BenchProgress&)) {
  ThreadScope threads(bench.common);
  prepareOut(bench);
  options.workDir = workDir(bench);
  options.seed = bench.seed;
  ProgressReporter progress(workUnits(options), label, bench.common.quiet);
  Result result = driver(options, [&] { progress.update(); });
  progress.done();
  return result;
}

// ---------------------------------------------------------------------------------------------
// table1

struct Table1Args {
  BenchCommon bench;
  Table1Options options;
};

void runTable1Command(Table1Args& args) {
  std::vector<Table1Row> rows = runDriver(args.bench, args.options, "bench table1", table1WorkUnits, runTable1);
  writeResult(args.bench, "table1.csv", table1Csv(rows));
  writeResult(args.bench, "table1.md", table1Markdown(rows));
  nlohmann::json json = nlohmann::json::array();
  for (const Table1Row& row : rows)
    json.push_back({{"scene", row.scene}, {"width", row.width}, {"height", row.height},
                    {"previous", filterTimingJson(row.previous)}, {"full", filterTimingJson(row.full)},
                    {"ratio", row.ratio()}});
  writeJsonResult(args.bench, "table1", {{"window", args.options.window}, {"rows", json}});
  finishWork(args.bench);
  std::printf("%s\nbench table1: T = %d, %d output frame(s) per scene; results in %s\n",
              table1Markdown(rows).c_str(), args.options.window, args.options.frames, args.bench.out.c_str());
}

void registerTable1(CLI::App* bench) {
  auto args = std::make_shared<Table1Args>();
  Table1Options& o = args->options;
  CLI::App* cmd = bench->add_subcommand(
      "table1", "Table 1: filter time per frame of the previous method (SHINYA93) and the full method");
  cmd->add_option("--scenes", o.scenes, "Built-in scenes, comma separated")->delimiter(',')->capture_default_str();
  cmd->add_option("--size", o.size, "Image side in pixels (square)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--window", o.window, "Filter size T in frames")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--frames", o.frames, "Output frames timed per scene and method")
      ->check(CLI::PositiveNumber)->capture_default_str();
  addBenchOptions(cmd, args->bench);
  cmd->callback([args] { runTable1Command(*args); });
}

// ---------------------------------------------------------------------------------------------
// speedup

struct SpeedupArgs {
  BenchCommon bench;
  SpeedupOptions options;
};

void plotPsnrAgainstTime(const BenchCommon& bench, const SpeedupResult& result) {
  std::string csv = outPath(bench, "quality-cost.csv");
  for (const SpeedupRow& row : result.rows)
    plot(bench, "psnr_time.gp", {csv, row.scene, outPath(bench, "psnr-time-" + row.scene + ".png")});
}

nlohmann::json speedupJson(const SpeedupOptions& options, const SpeedupResult& result) {
  nlohmann::json points = nlohmann::json::array(), rows = nlohmann::json::array();
  for (const QualityCostPoint& p : result.points) points.push_back(qualityCostJson(p));
  for (const SpeedupRow& row : result.rows)
    rows.push_back({{"scene", row.scene}, {"filterPsnr", jsonNumber(row.filterPsnr)},
                    {"gbufferSecondsPerFrame", row.gbufferSecondsPerFrame}, {"filterSecondsPerFrame", row.filterSecondsPerFrame},
                    {"equalQuality", row.equalQuality ? qualityCostJson(*row.equalQuality) : nlohmann::json()},
                    {"largestSupersampling", qualityCostJson(row.largestSupersampling)},
                    {"speedUp", row.speedUp}, {"speedUpIsLowerBound", !row.equalQuality.has_value()},
                    {"runSecondsPerFrame", row.runSecondsPerFrame},
                    {"supersamplingWallSecondsPerFrame", row.supersamplingWallSecondsPerFrame},
                    {"endToEndSpeedUp", row.endToEndSpeedUp}});
  return {{"size", options.size}, {"window", options.window}, {"referenceSpp", options.referenceSpp},
          {"frames", options.frames}, {"repetitions", options.repetitions}, {"points", points}, {"rows", rows}};
}

void runSpeedupCommand(SpeedupArgs& args) {
  SpeedupResult result = runDriver(args.bench, args.options, "bench speedup", speedupWorkUnits, runSpeedup);
  writeQualityCostCsv(outPath(args.bench, "quality-cost.csv"), result.points);
  writeResult(args.bench, "quality-cost.md", qualityCostMarkdown(result.points));
  writeResult(args.bench, "speedup.csv", speedupCsv(result.rows));
  writeResult(args.bench, "speedup.md", speedupMarkdown(result.rows));
  plotPsnrAgainstTime(args.bench, result);
  writeJsonResult(args.bench, "speedup", speedupJson(args.options, result));
  finishWork(args.bench);
  std::printf("%s\nbench speedup: %dx%d, T = %d, reference %d spp, %d frame(s); results in %s\n",
              speedupMarkdown(result.rows).c_str(), args.options.size, args.options.size, args.options.window,
              args.options.referenceSpp, args.options.frames, args.bench.out.c_str());
}

void registerSpeedup(CLI::App* bench) {
  auto args = std::make_shared<SpeedupArgs>();
  SpeedupOptions& o = args->options;
  CLI::App* cmd = bench->add_subcommand(
      "speedup", "Speed-up over supersampling at equal PSNR (N_eq) and PSNR against time for every method");
  cmd->add_option("--scenes", o.scenes, "Built-in scenes, comma separated")->delimiter(',')->capture_default_str();
  cmd->add_option("--size", o.size, "Image side in pixels (square)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--window", o.window, "Filter size T whose PSNR supersampling must match")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--curve-windows", o.filterWindows, "Further filter sizes T for the PSNR-time curve")
      ->delimiter(',')->capture_default_str();
  cmd->add_option("--ss", o.supersampling, "Supersampling rates N tried for N_eq")->delimiter(',')->capture_default_str();
  cmd->add_option("--reference-spp", o.referenceSpp, "Samples per pixel of the reference")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--frames", o.frames, "Output frames compared per method")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--repetitions", o.repetitions, "End-to-end wall times are the least of this many runs")
      ->check(CLI::Range(1, 20))->capture_default_str();
  addBenchOptions(cmd, args->bench);
  cmd->callback([args] { runSpeedupCommand(*args); });
}

// ---------------------------------------------------------------------------------------------
// complexity

struct ComplexityArgs {
  BenchCommon bench;
  ComplexityOptions options;
};

void runComplexityCommand(ComplexityArgs& args) {
  std::vector<ComplexityRow> rows = runDriver(args.bench, args.options, "bench complexity", complexityWorkUnits, runComplexity);
  writeResult(args.bench, "complexity.csv", complexityCsv(rows));
  writeResult(args.bench, "complexity.md", complexityMarkdown(rows));
  plot(args.bench, "complexity.gp", {outPath(args.bench, "complexity.csv"), outPath(args.bench, "complexity.png")});
  nlohmann::json json = nlohmann::json::array();
  for (const ComplexityRow& row : rows)
    json.push_back({{"scene", row.scene}, {"triangles", row.triangles}, {"gbufferSecondsPerFrame", row.gbufferSecondsPerFrame},
                    {"filterSecondsPerFrame", row.filterSecondsPerFrame},
                    {"previousFilterSecondsPerFrame", row.previousFilterSecondsPerFrame},
                    {"supersamplingSecondsPerFrame", row.supersamplingSecondsPerFrame},
                    {"supersamplingSpp", row.supersamplingSpp}, {"speedUp", jsonNumber(row.speedUp())}});
  writeJsonResult(args.bench, "complexity", {{"size", args.options.size}, {"window", args.options.window}, {"rows", json}});
  finishWork(args.bench);
  std::printf("%s\nbench complexity: %dx%d, T = %d, SS %d spp, %d frame(s); results in %s\n",
              complexityMarkdown(rows).c_str(), args.options.size, args.options.size, args.options.window,
              args.options.supersamplingSpp, args.options.frames, args.bench.out.c_str());
}

void registerComplexity(CLI::App* bench) {
  auto args = std::make_shared<ComplexityArgs>();
  ComplexityOptions& o = args->options;
  CLI::App* cmd = bench->add_subcommand(
      "complexity", "Scene-complexity sweep: filter, 1-spp and supersampling time against triangle count");
  cmd->add_option("--counts", o.counts, "Triangle counts of the complexity-<count> scenes, comma separated")
      ->delimiter(',')->check(CLI::IsMember({"1k", "10k", "100k", "1m", "10m"}))->capture_default_str();
  cmd->add_option("--size", o.size, "Image side in pixels (square)")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--window", o.window, "Filter size T in frames")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--ss-spp", o.supersamplingSpp, "Samples per pixel of the supersampling compared")
      ->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--frames", o.frames, "Output frames timed per scene")->check(CLI::PositiveNumber)->capture_default_str();
  addBenchOptions(cmd, args->bench);
  cmd->callback([args] { runComplexityCommand(*args); });
}

// ---------------------------------------------------------------------------------------------
// pipeline

struct PipelineArgs {
  BenchCommon bench;
  PipelineBenchOptions options;
};

nlohmann::json pipelineJson(const PipelineBenchResult& r) {
  const PipelineBenchOptions& o = r.options;
  return {{"scene", o.scene}, {"width", o.width}, {"height", o.height}, {"window", o.window}, {"outputs", o.outputs}, {"rounds", o.rounds},
          {"frames", r.frames}, {"renderSecondsPerFrame", r.renderSecondsPerFrame},
          {"runSecondsPerFrame", r.runSecondsPerFrame}, {"runOverRender", r.runOverRender},
          {"runFilterSecondsPerFrame", r.runFilterSecondsPerFrame},
          {"residentSecondsPerFrame", r.residentSecondsPerFrame}, {"residentSamplesPerSecond", r.residentSamplesPerSecond},
          {"residentNoReshadeSamplesPerSecond", r.residentNoReshadeSamplesPerSecond},
          {"diskFilterSecondsPerFrame", r.diskFilterSecondsPerFrame},
          {"diskFilterSteadySecondsPerFrame", r.diskFilterSteadySecondsPerFrame},
          {"gbufferWriteSecondsPerFrame", r.gbufferWriteSecondsPerFrame},
          {"gbufferMegabytesPerFrame", r.gbufferMegabytesPerFrame}, {"compactFrameMegabytes", r.compactFrameMegabytes},
          {"flowBufferMegabytes", r.flowBufferMegabytes}, {"runPeakRssMegabytes", r.runPeakRssMegabytes}};
}

void runPipelineCommand(PipelineArgs& args) {
  PipelineBenchResult result = runDriver(args.bench, args.options, "bench pipeline", pipelineBenchWorkUnits, runPipelineBench);
  writeResult(args.bench, "pipeline.md", pipelineBenchMarkdown(result));
  writeJsonResult(args.bench, "pipeline", pipelineJson(result));
  finishWork(args.bench);
  std::printf("%s\nbench pipeline: results in %s\n", pipelineBenchMarkdown(result).c_str(), args.bench.out.c_str());
}

void registerPipeline(CLI::App* bench) {
  auto args = std::make_shared<PipelineArgs>();
  PipelineBenchOptions& o = args->options;
  CLI::App* cmd = bench->add_subcommand(
      "pipeline", "The main job as the user waits for it: run, render alone, resident and from-disk filter, memory");
  cmd->add_option("--scene", o.scene, "Built-in scene")->capture_default_str();
  cmd->add_option("--width", o.width, "Image width")->check(CLI::Range(1, 16384))->capture_default_str();
  cmd->add_option("--height", o.height, "Image height")->check(CLI::Range(1, 16384))->capture_default_str();
  cmd->add_option("--window", o.window, "Filter size T in frames")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--outputs", o.outputs, "Output frames timed")->check(CLI::PositiveNumber)->capture_default_str();
  cmd->add_option("--rounds", o.rounds,
                  "Rounds of the run, the render alone and `filter DIR`; each figure is its rounds' median")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  addBenchOptions(cmd, args->bench);
  cmd->callback([args] { runPipelineCommand(*args); });
}

}  // namespace

void registerBenchCommands(CLI::App& app) {
  CLI::App* bench = app.add_subcommand("bench", "The paper's cost experiments: Table 1, speed-up, scene complexity");
  bench->require_subcommand(1);
  registerTable1(bench);
  registerSpeedup(bench);
  registerComplexity(bench);
  registerPipeline(bench);
}

}  // namespace pixtrace::cli
