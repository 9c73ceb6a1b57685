// Renders a tiny sequence of a built-in scene and filters one frame through the installed
// library, from memory and from disk, and checks the two agree: the package is usable.
#include <cstdio>
#include <filesystem>

#include "pixtrace/core/error.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer WORKDIR\n");
    return 2;
  }
  try {
    std::string dir = argv[1];
    pixtrace::Scene scene = pixtrace::builtinScene("checker");
    pixtrace::RunSettings run;
    run.render.frames = {0, 6};
    run.render.width = 32;
    run.render.height = 24;
    run.filter.window = 4;
    run.outDir = dir + "/run";
    run.keepGBufferDir = dir + "/gbuffer";
    pixtrace::RunReport report = pixtrace::runPipeline(scene, run);
    pixtrace::PixelTracingFilter filter(run.keepGBufferDir);
    filter.setSettings(run.filter);
    filter.commit();
    pixtrace::FilteredFrame fromDisk = filter.execute(3);
    pixtrace::Image fromRun = pixtrace::readImage(run.outDir + "/frame_000003.exr");
    // The file stores half floats (kFilteredExrPixels): compare with the result rounded alike.
    bool same = fromRun.rgba == pixtrace::roundedTo(pixtrace::kFilteredExrPixels, fromDisk.color).rgba;
    std::printf("consumer: %d frames filtered, T=%d, frame 3 %s\n", report.framesFiltered, report.window,
                same ? "identical from memory and from disk" : "DIFFERS");
    return same && report.framesFiltered == 6 ? 0 : 1;
  } catch (const pixtrace::Error& e) {
    std::fprintf(stderr, "consumer: error: %s\n", e.what());
    return 1;
  }
}
