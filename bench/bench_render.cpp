// Render cost per frame for every built-in scene: the 1-spp G-buffer and the 16/64-spp
// reference, at 256x256 and 1280x720. Counters: rays/s and rays per pixel.
//   bench_render --benchmark_filter='checker/256x256'      (one scene, one size)
// Scene set-up (mesh generation, BVH builds) happens outside the timed loop; the G-buffer
// frame is reused across iterations like `pixtrace render` does (the first one allocates).
#include <algorithm>
#include <map>
#include <memory>
#include <string>

#include <benchmark/benchmark.h>

#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/scene_io.h"

namespace {

using namespace pixtrace;

/// A scene and its renderer, built once per benchmark and reused over iterations.
struct Prepared {
  Scene scene;
  std::unique_ptr<Renderer> renderer;
};

std::shared_ptr<Prepared> prepare(const std::string& name) {
  auto p = std::make_shared<Prepared>();
  p->scene = builtinScene(name);
  p->renderer = std::make_unique<Renderer>(p->scene);
  return p;
}

/// spp == 0 renders the G-buffer; otherwise the reference at spp samples per pixel.
void renderFrame(benchmark::State& state, const std::string& name, int width, int height, int spp) {
  static std::map<std::string, std::shared_ptr<Prepared>> cache;  // benchmarks run one at a time
  if (!cache.count(name)) {
    cache.clear();  // keep at most one (possibly 10M-triangle) scene alive
    cache[name] = prepare(name);
  }
  Prepared& p = *cache[name];
  int frame = std::min(1, p.scene.frameCount - 1);
  FrameState fs = p.renderer->frameState(frame, width, height);
  uint64_t rays = 0;
  GBufferFrame gbuffer;  // reused across frames, as `pixtrace render` does
  for (auto _ : state) {
    RenderStats stats;
    if (spp == 0) p.renderer->renderGBuffer(fs, kDefaultJitter, 1, gbuffer, &stats);
    else benchmark::DoNotOptimize(p.renderer->renderReference(fs, spp, 1, &stats));
    rays += stats.rays;
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate);
  state.counters["rays/px"] = static_cast<double>(rays) / state.iterations() / (width * height * std::max(spp, 1));
}

void registerAll() {
  const std::pair<int, int> sizes[] = {{256, 256}, {1280, 720}};
  for (const BuiltinSceneInfo& info : builtinScenes())
    for (auto [w, h] : sizes)
      for (int spp : {0, 16, 64}) {
        std::string label = info.name + "/" + std::to_string(w) + "x" + std::to_string(h) + "/" +
                            (spp == 0 ? std::string("gbuffer-1spp") : "reference-" + std::to_string(spp) + "spp");
        std::string name = info.name;
        auto* b = benchmark::RegisterBenchmark(label.c_str(), [name, w, h, spp](benchmark::State& s) {
          renderFrame(s, name, w, h, spp);
        });
        b->Unit(benchmark::kMillisecond)->UseRealTime();
        // Big frames take seconds each: time a few iterations, not benchmark's default second.
        double megaSamples = w * h * std::max(spp, 1) / 1e6;
        b->Iterations(megaSamples > 10 ? 1 : (megaSamples > 1 ? 2 : 5));
      }
}

}  // namespace

int main(int argc, char** argv) {
  registerAll();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
