// Writing one G-buffer frame (what `pixtrace render` pays per frame beside tracing) and
// reading it back (what `pixtrace filter DIR` pays per new frame of its window, and the
// first window T times), per lossless codec, on a real 1280x720 frame.
//
//   build/bin/bench_gbuffer_io
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>
#include <fmt/format.h>

#include "pixtrace/eval/bench.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

using namespace pixtrace;

namespace {

// Frame 0 of checker at 1280x720, rendered once per process.
const GBufferFrame& sourceFrame() {
  static const GBufferFrame frame = [] {
    std::string dir = (std::filesystem::temp_directory_path() / "pixtrace-bench-read-checker-720p").string();
    if (!std::filesystem::exists(dir + "/manifest.json"))
      renderBenchSequence(builtinScene("checker"), 1280, 720, 1, kDefaultJitter, 1, dir);
    return readGBufferFrame(frameFilePath(dir, 0));
  }();
  return frame;
}

void readFrame(benchmark::State& state, GBufferCompression compression, const char* name) {
  const GBufferFrame& frame = sourceFrame();
  std::string path = (std::filesystem::temp_directory_path() / fmt::format("pixtrace-bench-read-{}.exr", name)).string();
  writeGBufferFrame(path, frame, compression);
  GBufferFrame into;
  for (auto _ : state) {
    readGBufferFrame(path, into, frame.width, frame.height);
    benchmark::DoNotOptimize(into.nodes[0].z.data());
  }
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.SetItemsProcessed(state.iterations() * frame.pixelCount());
  std::filesystem::remove(path);
}

void writeFrame(benchmark::State& state, GBufferCompression compression, const char* name) {
  const GBufferFrame& frame = sourceFrame();
  std::string path = (std::filesystem::temp_directory_path() / fmt::format("pixtrace-bench-write-{}.exr", name)).string();
  for (auto _ : state) writeGBufferFrame(path, frame, compression);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
  state.SetItemsProcessed(state.iterations() * frame.pixelCount());
  std::filesystem::remove(path);
}

}  // namespace

BENCHMARK_CAPTURE(writeFrame, none, GBufferCompression::None, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(writeFrame, rle, GBufferCompression::Rle, "rle")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(writeFrame, zips, GBufferCompression::Zips, "zips")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readFrame, none, GBufferCompression::None, "none")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readFrame, rle, GBufferCompression::Rle, "rle")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readFrame, zips, GBufferCompression::Zips, "zips")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
