// Throughput of the pixel-tracing filter alone: traced samples per second (T x W x H per
// output frame), with the window's frames already in memory. Also reports the peak number
// of G-buffer frames resident, which bounds memory.
//
//   build/bin/bench_filter                       # all cases
//   build/bin/bench_filter --benchmark_filter=256
#include <sys/resource.h>

#include <filesystem>
#include <map>
#include <optional>

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <tbb/global_control.h>

#include "pixtrace/core/memory.h"

#include "pixtrace/eval/bench.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

using namespace pixtrace;

namespace {

// CPU seconds of every thread of the process so far: on a shared machine the work per
// frame, which wall time hides behind other processes.
double processCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

// Renders `frames` G-buffer frames of a built-in scene once per process into a temp folder.
std::string sequence(const std::string& sceneName, int width, int height, int frames) {
  static std::map<std::string, std::string> cache;
  std::string key = fmt::format("{}-{}x{}-{}", sceneName, width, height, frames);
  if (cache.count(key)) return cache[key];
  std::string dir = (std::filesystem::temp_directory_path() / ("pixtrace-bench-" + key)).string();
  if (!std::filesystem::exists(dir + "/manifest.json"))
    renderBenchSequence(builtinScene(sceneName), width, height, frames, kDefaultJitter, 1, dir);
  cache[key] = dir;
  return dir;
}

void filterThroughput(benchmark::State& state, const char* sceneName, int width, int height, int window,
                      ReshadeMode reshade, int threads = 0) {
  // One thread: the CPU column is then the whole cost per frame, unaffected by other
  // processes on a shared machine and by idle workers spinning.
  std::optional<tbb::global_control> limit;
  if (threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, threads);
  std::string dir = sequence(sceneName, width, height, window + 1);
  PixelTracingFilter filter(dir);
  FilterSettings settings;
  settings.window = window;
  settings.reshade = reshade;
  filter.setSettings(settings);
  filter.commit();
  int t0 = window / 2;
  filter.execute(t0);  // loads the window once; later iterations measure the filter alone
  uint64_t traced = 0, reshaded = 0;
  FilteredFrame result;
  double cpuStart = processCpuSeconds();
  for (auto _ : state) {
    filter.execute(t0, result);
    traced += result.stats.samplesTraced;
    reshaded += result.stats.samplesReshaded;
    benchmark::DoNotOptimize(result.color.rgba.data());
  }
  double cpu = processCpuSeconds() - cpuStart;
  state.counters["ns/sample (CPU, all threads)"] = traced ? 1e9 * cpu / static_cast<double>(traced) : 0;
  state.counters["samples/s"] = benchmark::Counter(static_cast<double>(traced), benchmark::Counter::kIsRate);
  state.counters["reshaded"] = traced ? static_cast<double>(reshaded) / traced : 0;
  state.counters["framesResident"] = filter.peakFramesResident();
}

}  // namespace

BENCHMARK_CAPTURE(filterThroughput, checker_256_T16_noreshade, "checker", 256, 256, 16, ReshadeMode::Never)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(filterThroughput, checker_256_T16_noreshade_1thread, "checker", 256, 256, 16, ReshadeMode::Never, 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(filterThroughput, checker_256_T16_auto_1thread, "checker", 256, 256, 16, ReshadeMode::Auto, 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(filterThroughput, checker_256_T16_auto, "checker", 256, 256, 16, ReshadeMode::Auto)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(filterThroughput, checker_720p_T16_noreshade_1thread, "checker", 1280, 720, 16, ReshadeMode::Never, 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(filterThroughput, checker_720p_T16_noreshade, "checker", 1280, 720, 16, ReshadeMode::Never)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(filterThroughput, checker_720p_T16_auto, "checker", 1280, 720, 16, ReshadeMode::Auto)
    ->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(filterThroughput, teapot_256_T16_auto, "teapot-shadow", 256, 256, 16, ReshadeMode::Auto)
    ->Unit(benchmark::kMillisecond)->UseRealTime();

int main(int argc, char** argv) {
  pixtrace::keepFrameBuffersInHeap();  // as the CLI does
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
