// `pixtrace run` in the library: the in-process pipeline gives the same bits as rendering a
// sequence to disk and filtering it, keeps memory bounded by the window, and reports its stages.
#include <filesystem>
#include <fstream>
#include <iterator>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>

#include "pixtrace/core/files.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/pipeline/frame_records.h"
#include "pixtrace/pipeline/sequence.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

using test::fileBytes;

bool sameBits(const Image& a, const Image& b) {
  return a.width == b.width && a.height == b.height && a.rgba == b.rgba;
}

RunSettings smallRun(const std::string& dir, int frames, int window, int shadowMapSize = 0) {
  RunSettings run;
  run.render.frames = {0, frames};
  run.render.width = 32;
  run.render.height = 24;
  run.render.shadowMapSize = shadowMapSize;
  run.render.handles = 0;  // the tests below count frames; handles have tests of their own
  run.filter.window = window;
  run.outDir = dir + "/run";
  run.keepGBufferDir = dir + "/kept";
  return run;
}

// smallRun, rendered in memory only (no G-buffer kept on disk).
RunSettings inMemoryRun(const std::string& dir, int frames, int window) {
  RunSettings run = smallRun(dir, frames, window);
  run.keepGBufferDir = "";
  return run;
}

// Renders the same sequence to disk, filters it from there, and compares with the run.
void expectRunMatchesRenderThenFilter(const std::string& sceneName, int shadowMapSize, ShadowMode shadows) {
  std::string dir = test::scratchDir("pipeline_" + sceneName);
  Scene scene = builtinScene(sceneName);
  RunSettings run = smallRun(dir, 8, 4, shadowMapSize);
  run.filter.shadows = shadows;
  run.outputs.coverage = true;
  RunReport report = runPipeline(scene, run);
  ASSERT_EQ(report.framesFiltered, 8);

  std::string sequence = dir + "/sequence";
  renderGBufferSequence(scene, run.render, sequence);
  PixelTracingFilter filter(sequence);
  filter.setSettings(run.filter);
  filter.commit();
  for (int t0 = 0; t0 < 8; ++t0) {
    FilteredFrame fromDisk = filter.execute(t0);
    Image fromRun = readImage(sequenceFilePath(run.outDir, t0, "exr"));
    EXPECT_TRUE(sameBits(fromRun, roundedTo(kFilteredExrPixels, fromDisk.color))) << sceneName << " frame " << t0;
    EXPECT_TRUE(sameBits(readImage(sequenceFilePath(run.outDir, t0, "exr", "coverage")),
                         roundedTo(kFilteredExrPixels, fromDisk.coverage)))
        << sceneName << " coverage of frame " << t0;
    EXPECT_EQ(fileBytes(frameFilePath(sequence, t0)), fileBytes(frameFilePath(run.keepGBufferDir, t0)))
        << "kept G-buffer frame " << t0 << " differs from `render`'s";
    EXPECT_EQ(recordedDetails(run.keepGBufferDir, t0), recordedDetails(sequence, t0))
        << "the kept frame's record (its ray count) is `render`'s, frame " << t0;
  }
  EXPECT_EQ(fileBytes(sequence + "/manifest.json"), fileBytes(run.keepGBufferDir + "/manifest.json"));
}

TEST(Pipeline, RunIsBitIdenticalToRenderThenFilterOnAMovingScene) {
  expectRunMatchesRenderThenFilter("checker", 0, ShadowMode::Auto);
}

TEST(Pipeline, RunIsBitIdenticalToRenderThenFilterThroughMirrorsAndGlass) {
  expectRunMatchesRenderThenFilter("mirror", 0, ShadowMode::Auto);
  expectRunMatchesRenderThenFilter("glass", 0, ShadowMode::Auto);
}

TEST(Pipeline, RunIsBitIdenticalToRenderThenFilterWithStoredShadowBuffers) {
  expectRunMatchesRenderThenFilter("teapot-shadow", 256, ShadowMode::Stored);
}

TEST(Pipeline, RunIsTheSameWhateverTheThreadCount) {
  std::string dir = test::scratchDir("pipeline_threads");
  Scene scene = builtinScene("teapot-shadow");
  RunSettings one = smallRun(dir + "/one", 6, 4), two = smallRun(dir + "/two", 6, 4);
  one.keepGBufferDir = two.keepGBufferDir = "";
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    runPipeline(scene, one);
  }
  runPipeline(scene, two);
  for (int t0 = 0; t0 < 6; ++t0)
    EXPECT_TRUE(sameBits(readImage(sequenceFilePath(one.outDir, t0, "exr")), readImage(sequenceFilePath(two.outDir, t0, "exr"))))
        << "frame " << t0;
}

// At the sequence's start a window of 8 slides: frame 7 completes outputs 0-4 at once. They
// are filtered one per pipeline token, not as one batch, so the filtered frames held at once
// (images of the whole output size) stay within the tokens in flight (2).
TEST(Pipeline, OutputsCompletedByOneFrameAreHeldAtMostTwoAtATime) {
  std::string dir = test::scratchDir("pipeline_outputs_held");
  RunSettings run = inMemoryRun(dir, 12, 8);
  RunReport report = runPipeline(builtinScene("checker"), run);
  EXPECT_EQ(report.framesFiltered, 12);
  EXPECT_GE(report.peakOutputsResident, 1);
  EXPECT_LE(report.peakOutputsResident, 2);
  for (int k = 0; k < 12; ++k) EXPECT_EQ(report.frames[k].outputFrame, k) << "outputs in order";
}

TEST(Pipeline, MemoryHoldsTheWindowAndNoMoreAndTheReportNamesEveryStage) {
  std::string dir = test::scratchDir("pipeline_report");
  RunSettings run = inMemoryRun(dir, 12, 4);
  RunReport report = runPipeline(builtinScene("checker"), run);
  EXPECT_EQ(report.framesRendered, 12);
  EXPECT_EQ(report.framesFiltered, 12);
  EXPECT_LE(report.peakFramesResident, 4);
  EXPECT_GT(report.renderSeconds, 0);
  EXPECT_GT(report.filterSeconds, 0);
  EXPECT_GE(report.wallSeconds, report.filterSeconds);
  nlohmann::json doc = nlohmann::json::parse(readTextFile(run.outDir + "/run.json"));
  EXPECT_EQ(doc.at("window").get<int>(), 4);
  for (const char* stage : {"render", "filter", "write", "wall"}) EXPECT_TRUE(doc.at("seconds").contains(stage)) << stage;
  EXPECT_EQ(doc.at("outputFrames").size(), 12u);
  EXPECT_FALSE(fs::exists(dir + "/kept"));
}

TEST(Pipeline, RunRendersHandlesOfHalfTheWindowByDefaultAndOutputsOnlyTheFramesAsked) {
  std::string dir = test::scratchDir("pipeline_handles");
  RunSettings run = smallRun(dir, 8, 4);
  run.render.handles = RunSettings{}.render.handles;  // the default
  Scene scene = builtinScene("checker");
  RunReport report = runPipeline(scene, run);
  EXPECT_EQ(report.handles, 2);
  EXPECT_EQ(report.framesRendered, 12) << "frames -2..9";
  ASSERT_EQ(report.framesFiltered, 8);
  for (int k = 0; k < 8; ++k) {
    const FilterStats& s = report.frames[k];
    EXPECT_EQ(s.outputFrame, k);
    EXPECT_EQ(s.firstFrame, k - 2) << "a whole window centred as in mid-sequence, at the ends too";
    EXPECT_EQ(s.lastFrame, k + 1);
  }
  for (int f : {-2, -1, 8, 9}) {
    EXPECT_FALSE(fs::exists(sequenceFilePath(run.outDir, f, "exr"))) << "handle " << f << " is never output";
    EXPECT_TRUE(fs::exists(frameFilePath(run.keepGBufferDir, f))) << "the kept G-buffer holds handle " << f;
  }
  // The kept sequence records its handles: `filter` outputs the same frames, bit for bit.
  PixelTracingFilter filter(run.keepGBufferDir);
  EXPECT_EQ(filter.manifest().handles, 2);
  EXPECT_EQ(outputFramesIn(filter.manifest(), {-100, 100}).size(), 8u);
  filter.setSettings(run.filter);
  filter.commit();
  for (int t0 : {0, 7})
    EXPECT_TRUE(sameBits(readImage(sequenceFilePath(run.outDir, t0, "exr")),
                         roundedTo(kFilteredExrPixels, filter.execute(t0).color)))
        << "frame " << t0;
}

TEST(Pipeline, AutoWindowIsResolvedByTheLibraryToOneSecondOfFrames) {
  std::string dir = test::scratchDir("pipeline_auto");
  RunSettings run = inMemoryRun(dir, 3, 0);
  RunReport report = runPipeline(builtinScene("checker"), run);
  EXPECT_EQ(report.window, 24);  // checker runs at 24 fps
  for (const FilterStats& s : report.frames) EXPECT_EQ(s.window, 24);
}

}  // namespace
}  // namespace pixtrace
