// The procedure of Section 3.5: a sliding window read in order, bounded memory,
// deterministic multi-threading, and what the filter must reproduce exactly.
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/image.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

std::string renderSequence(const std::string& scene, const std::string& frames, int size, const std::string& jitter) {
  std::string dir = test::scratchDir(scene + "-" + jitter);
  auto r = test::runCli(fmt::format("render {} --frames {} --width {} --height {} --jitter {} --quiet --out {}", scene,
                                    frames, size, size, jitter, dir));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

PixelTracingFilter& configured(PixelTracingFilter& filter, int window) {
  FilterSettings settings;
  settings.window = window;
  filter.setSettings(settings);
  filter.commit();
  return filter;
}

}  // namespace

TEST(FilterStream, MemoryIsBoundedByTheWindowNotTheSequence) {
  std::string dir = renderSequence("checker", "0:40", 16, "halton");
  PixelTracingFilter filter(dir);
  configured(filter, 4);
  for (int t0 = 0; t0 < 40; ++t0) filter.execute(t0);
  EXPECT_LE(filter.peakFramesResident(), 4);
}

// The hiding maps are read at t0 only, so the window holds them for its target alone (5 MB a
// frame at 720p); a frame that was the target, evicted and read again, or the target again
// after another, gets its own maps back: outputs in any order match outputs made afresh.
TEST(FilterStream, TheWindowHoldsHidingMapsForItsTargetAloneAndOutputsInAnyOrderMatch) {
  std::string dir = renderSequence("mirror", "0:12", 24, "tracked");
  DirectorySource source(dir, false);
  FrameWindow window(source, FrameNeeds{});
  std::vector<const LoadedFrame*> frames = window.acquire({0, 3}, 2);
  for (const LoadedFrame* f : frames) {
    EXPECT_EQ(f->depthMax2x2[0].empty(), f->frame != 2) << "frame " << f->frame;
    EXPECT_EQ(f->uniformShadows[0].empty(), f->frame != 2) << "frame " << f->frame;
  }
  EXPECT_EQ(frames[2]->depthMax2x2[1].size(), frames[2]->gbuffer.pixelCount()) << "mirror: slot 1's maps too";

  PixelTracingFilter shuffled(dir);
  configured(shuffled, 4);
  for (int t0 : {9, 2, 10, 9, 1}) shuffled.execute(t0);  // back and forth: frames evicted and read again
  for (int t0 : {9, 1, 6}) {
    PixelTracingFilter fresh(dir);
    configured(fresh, 4);
    FilteredFrame a = shuffled.execute(t0), b = fresh.execute(t0);
    EXPECT_EQ(a.color.rgba, b.color.rgba) << "frame " << t0;
  }
}

// A frame of slot 0 alone is traced without its sample offsets once loaded, and one of rigid
// objects without its slot-0 u, v: their storage holds its hit points (a miss keeps its
// raster position there), 16 bytes per pixel less of every resident frame; a frame read into
// a recycled one hands that storage back to the producer. Frames with reflections keep their
// offsets (pencils and slot 1's misses read them), deforming ones their u, v.
TEST(FilterStream, FramesOfSlotZeroAloneGiveTheirOffsetsAndUvToTheirHitPoints) {
  std::string dir = renderSequence("checker", "0:8", 16, "halton");
  Manifest manifest = DirectorySource(dir, false).manifest();
  MemorySource source(manifest);
  for (int f = 0; f < 8; ++f) source.put(f, readGBufferFrame(frameFilePath(dir, f)));
  FrameWindow window(source, FrameNeeds{});
  // The hits derived in place are the bits of a derivation beside the frame's own channels.
  const Scene& scene = manifest.scene;
  const std::vector<std::vector<Vec3>> rest = restFaceNormals(scene);
  auto expectTheHitsOfADerivationAside = [&](const LoadedFrame& f) {
    const GBufferFrame file = readGBufferFrame(frameFilePath(dir, f.frame));
    std::vector<const std::vector<Vec3>*> normals;
    for (const Object& o : scene.objects) normals.push_back(&rest[o.mesh]);
    PrimaryHits aside;
    derivePrimaryHits(scene, file, *f.state, f.positions, normals, aside);
    EXPECT_EQ(f.primary.x, aside.x) << "frame " << f.frame;
    EXPECT_EQ(f.primary.y, aside.y) << "frame " << f.frame;
    EXPECT_EQ(f.primary.z, aside.z) << "frame " << f.frame;
    EXPECT_EQ(f.primary.area, aside.area) << "frame " << f.frame;
  };
  size_t misses = 0;
  for (const LoadedFrame* f : window.acquire({0, 3}, 1)) {
    expectTheHitsOfADerivationAside(*f);
    EXPECT_TRUE(f->gbuffer.sampleX.empty() && f->gbuffer.sampleY.empty()) << "frame " << f->frame;
    EXPECT_TRUE(f->gbuffer.nodes[0].u.empty() && f->gbuffer.nodes[0].v.empty()) << "frame " << f->frame;
    const GBufferFrame file = readGBufferFrame(frameFilePath(dir, f->frame));
    ASSERT_EQ(f->primary.x.size(), file.pixelCount());
    for (size_t i = 0; i < file.pixelCount(); ++i) {
      if (file.nodes[0].objectId[i] != kNone) continue;
      ++misses;
      EXPECT_EQ(f->primary.missRaster(i).x, static_cast<float>(i % 16) + file.sampleX[i]);
      EXPECT_EQ(f->primary.missRaster(i).y, static_cast<float>(i / 16) + file.sampleY[i]);
    }
  }
  EXPECT_GT(misses, 0u) << "checker's sky";
  for (int k = 0; k < 4; ++k) EXPECT_EQ(source.spareFrame().pixelCount(), 0u) << "the first reads' new frames";
  for (const LoadedFrame* f : window.acquire({4, 7}, 5)) {  // frames 4-7 read into frames 0-3's storage
    EXPECT_TRUE(f->gbuffer.sampleX.empty() && f->gbuffer.nodes[0].u.empty()) << "frame " << f->frame;
    expectTheHitsOfADerivationAside(*f);
  }
  GBufferFrame returned = source.spareFrame();
  EXPECT_EQ(returned.sampleX.size(), returned.pixelCount()) << "the producer gets offset storage back";
  EXPECT_EQ(returned.nodes[0].u.size(), returned.pixelCount()) << "and u, v storage";
  EXPECT_GT(returned.pixelCount(), 0u);

  std::string mirrorDir = renderSequence("mirror", "0:12", 24, "tracked");
  DirectorySource mirror(mirrorDir, false);
  FrameWindow mirrorWindow(mirror, FrameNeeds{});
  for (const LoadedFrame* f : mirrorWindow.acquire({0, 1}, 0))
    EXPECT_EQ(f->gbuffer.sampleX.size(), f->gbuffer.pixelCount()) << "mirror frame " << f->frame;

  std::string flagDir = renderSequence("wave-flag", "0:2", 16, "halton");
  DirectorySource flag(flagDir, false);
  FrameWindow flagWindow(flag, FrameNeeds{});
  for (const LoadedFrame* f : flagWindow.acquire({0, 1}, 0)) {
    EXPECT_TRUE(f->gbuffer.sampleX.empty()) << "wave-flag frame " << f->frame;
    EXPECT_EQ(f->gbuffer.nodes[0].u.size(), f->gbuffer.pixelCount()) << "the flag deforms: frame " << f->frame;
  }
}

TEST(FilterStream, WindowSlidesInwardAtTheEndsAndSaysSo) {
  std::string dir = renderSequence("checker", "0:12", 16, "halton");
  PixelTracingFilter filter(dir);
  configured(filter, 8);
  FilteredFrame first = filter.execute(0);
  EXPECT_EQ(first.stats.firstFrame, 0);
  EXPECT_EQ(first.stats.lastFrame, 7);  // [t0 - T/2, t0 - T/2 + T - 1] = [-4, 3], slid to [0, 7]
  FilteredFrame middle = filter.execute(6);
  EXPECT_EQ(middle.stats.firstFrame, 2);
  EXPECT_EQ(middle.stats.lastFrame, 9);
  FilteredFrame last = filter.execute(11);
  EXPECT_EQ(last.stats.firstFrame, 4);
  EXPECT_EQ(last.stats.lastFrame, 11);
}

TEST(FilterStream, ClippedWindowShrinksAtTheEndsAndSaysSo) {
  std::string dir = renderSequence("checker", "0:12", 16, "halton");
  PixelTracingFilter filter(dir);
  FilterSettings settings;
  settings.window = 8;
  settings.windowEnds = WindowEnds::Clip;
  filter.setSettings(settings);
  filter.commit();
  FilteredFrame first = filter.execute(0);
  EXPECT_EQ(first.stats.firstFrame, 0);
  EXPECT_EQ(first.stats.lastFrame, 3);  // [-4, 3], clipped
  FilteredFrame last = filter.execute(11);
  EXPECT_EQ(last.stats.firstFrame, 7);
  EXPECT_EQ(last.stats.lastFrame, 11);
}

TEST(FilterStream, OutputDoesNotDependOnTheThreadCount) {
  std::string dir = renderSequence("teapot-shadow", "18:30", 48, "halton");
  auto run = [&](int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    PixelTracingFilter filter(dir);
    configured(filter, 8);
    return filter.execute(24);
  };
  FilteredFrame one = run(1), two = run(2);
  ASSERT_EQ(one.color.rgba.size(), two.color.rgba.size());
  EXPECT_TRUE(one.color.rgba == two.color.rgba) << "colour differs between 1 and 2 threads";
  EXPECT_TRUE(one.coverage.rgba == two.coverage.rgba);
  EXPECT_EQ(one.stats.samplesReshaded, two.stats.samplesReshaded);
}

// A gather splats a region's own samples first and those traced in other regions (motion
// across its edges, and wider kernels' footprints) after them (flows.h, gatherRegionRows).
// That changes only the order in which a cell adds its samples. With regions of one band
// (most samples cross an edge) against one region (nothing crosses), every pixel collects
// the same weight to float rounding, for every kernel: no sample is lost or added twice.
// The colours agree to 1e-5 but where a surface's flow is keyed by another first sample and a
// sample within the depth tolerance of one key but not the other joins another flow: at most
// 0.1% of the values for the one-pixel kernels, 2% for the Gaussian, whose samples reach 16
// pixels each (measured 1.5% on teapot-shadow, 1.9% on mirror).
TEST(FilterStream, RegionsOfTheGatherChangeOnlyTheOrderOfTheSums) {
  for (const char* scene : {"teapot-shadow", "mirror"}) {
    std::string dir = renderSequence(scene, "18:30", 136, "tracked");
    for (FilterKernel kernel : {FilterKernel::Box, FilterKernel::Tent, FilterKernel::Gaussian}) {
      auto run = [&](int rows) {
        PixelTracingFilter filter(dir);
        filter.setGatherRegionRows(rows);
        FilterSettings settings;
        settings.window = 8;
        settings.kernel = kernel;
        filter.setSettings(settings);
        filter.commit();
        return filter.execute(24);
      };
      FilteredFrame whole = run(136 + 8 - 136 % 8), banded = run(8);
      ASSERT_EQ(whole.color.rgba.size(), banded.color.rgba.size());
      const std::string what = fmt::format("{}, kernel {}", scene, static_cast<int>(kernel));
      float worstWeight = 0;  // coverage R: the pixel's weight per gathered frame
      for (size_t k = 0; k < whole.coverage.rgba.size(); k += 4)
        worstWeight = std::max(worstWeight, std::abs(whole.coverage.rgba[k] - banded.coverage.rgba[k]) /
                                                std::max(1e-6f, whole.coverage.rgba[k]));
      EXPECT_LT(worstWeight, 1e-5f) << what << ": a pixel's weight differs";
      size_t differing = 0;
      for (size_t k = 0; k < whole.color.rgba.size(); ++k)
        differing += std::abs(whole.color.rgba[k] - banded.color.rgba[k]) > 1e-5f;
      const size_t allowed = whole.color.rgba.size() / (kernel == FilterKernel::Gaussian ? 50 : 1000);
      EXPECT_LE(differing, allowed) << what << ": colour";
      EXPECT_EQ(whole.stats.samplesSplatted, banded.stats.samplesSplatted) << what;
      EXPECT_EQ(whole.stats.samplesReshaded, banded.stats.samplesReshaded) << what;
    }
  }
  PixelTracingFilter filter(renderSequence("checker", "0:4", 16, "tracked"));
  EXPECT_THROW(filter.setGatherRegionRows(12), Error) << "regions are whole bands";
}

TEST(FilterStream, RegularSamplingOfAStaticSceneReproducesTheOneSampleImage) {
  // Section 3.1's correlated case: nothing moves and the sample points never change, so
  // every frame contributes the same sample and the filter can only return it.
  std::string dir = renderSequence("steady", "0:9", 32, "none");
  PixelTracingFilter filter(dir);
  configured(filter, 8);
  Image filtered = filter.execute(4).color;
  Image oneSample = readFrameImage(frameFilePath(dir, 4));
  EXPECT_TRUE(test::imagesClose(filtered, oneSample, 1e-5, 1e-4, 0.0, "regular_static"));
}

TEST(FilterStream, OneFrameWindowOfAnUnjitteredFrameIsTheFrameItself) {
  std::string dir = renderSequence("checker", "0:3", 32, "none");
  PixelTracingFilter filter(dir);
  configured(filter, 1);
  Image filtered = filter.execute(1).color;
  EXPECT_TRUE(test::imagesClose(filtered, readFrameImage(frameFilePath(dir, 1)), 1e-5, 1e-4, 0.0, "window_one"));
}
