// Writing one filtered output frame (EXR + PNG, atomically), which `pixtrace run` does per
// output frame beside rendering and filtering: the cost the write stage adds.
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "pixtrace/core/image.h"
#include "pixtrace/core/random.h"

namespace {

// A filtered-looking image: smooth gradients with texture-like noise, as compressible as real frames.
pixtrace::Image testImage(int size) {
  pixtrace::Image image(size, size);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      float noise = 0.05f * pixtrace::toUnitFloat(pixtrace::hashCombine(7, x, y));
      bool check = ((x / 16) + (y / 16)) % 2 == 0;
      image.set(x, y, {check ? 0.8f + noise : 0.1f + noise, 0.5f * x / size, 0.5f * y / size}, 1.f);
    }
  return image;
}

std::string scratch(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("pixtrace-bench-write-") + name)).string();
}

// Times `write` of a state.range(0)-square image to a scratch file named `name`.
template <class Write>
void timeWrites(benchmark::State& state, const char* name, Write write) {
  pixtrace::Image image = testImage(static_cast<int>(state.range(0)));
  std::string path = scratch(name);
  for (auto _ : state) write(path, image);
  state.SetItemsProcessed(state.iterations() * image.pixelCount());
  std::filesystem::remove(path);
}

void BM_WriteExr(benchmark::State& state) {
  timeWrites(state, "frame.exr", [](const std::string& path, const pixtrace::Image& image) { pixtrace::writeExr(path, image); });
}
BENCHMARK(BM_WriteExr)->Arg(256)->Arg(720)->Unit(benchmark::kMillisecond);

void BM_WritePng(benchmark::State& state) {
  timeWrites(state, "frame.png", [](const std::string& path, const pixtrace::Image& image) { pixtrace::writePng(path, image); });
}
BENCHMARK(BM_WritePng)->Arg(256)->Arg(720)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
