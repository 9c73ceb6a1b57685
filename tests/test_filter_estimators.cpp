// The filter's estimators beyond the paper's box window (issue 11): the window slid inward
// at the sequence's ends, temporal weights that keep the coverage estimate unbiased, and
// the alpha of filtered frames (issue 12: surface coverage, not 1 everywhere).
#include <filesystem>
#include <optional>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/eval/masks.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/pipeline/sequence.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kSize = 64;

std::string renderGBuffer(const std::string& scene, const std::string& frames, int size = kSize) {
  std::string dir = test::scratchDir(fmt::format("estimators-{}-{}-gbuffer", scene, size));
  test::CliResult r = test::runCli(fmt::format("render {} --frames {} --width {} --height {} --jitter halton --seed 3 "
                                               "--quiet --out {}", scene, frames, size, size, dir));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

// Supersampling at `spp`; the 1024-spp reference (seed 11) has a seed of its own.
std::string renderReference(const std::string& scene, const std::string& frames, int spp, const std::string& name,
                            int size = kSize) {
  std::string dir = test::scratchDir("estimators-" + scene + "-" + name);
  test::CliResult r = test::runCli(fmt::format("reference {} --frames {} --width {} --height {} --spp {} --seed {} "
                                               "--quiet --out {}", scene, frames, size, size, spp,
                                               spp >= 1024 ? 11 : 7, dir));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

PixelTracingFilter& configured(PixelTracingFilter& filter, FilterSettings settings) {
  filter.setSettings(settings);
  filter.commit();
  return filter;
}

double psnrOver(PixelTracingFilter& filter, const std::string& reference, const std::vector<int>& frames) {
  double mse = 0;
  for (int f : frames) mse += meanSquaredErrorSrgb(filter.execute(f).color, readImage(frameFilePath(reference, f)), {});
  return psnrFromMse(mse / static_cast<double>(frames.size()));
}

}  // namespace

TEST(FilterWindowEnds, SlidingKeepsTFramesInsideTheSequence) {
  EXPECT_EQ(windowAround(0, 8, 0, 11, WindowEnds::Slide).first, 0);
  EXPECT_EQ(windowAround(0, 8, 0, 11, WindowEnds::Slide).last, 7);
  EXPECT_EQ(windowAround(2, 8, 0, 11, WindowEnds::Slide).count(), 8);
  EXPECT_EQ(windowAround(10, 8, 0, 11, WindowEnds::Slide).first, 4);
  EXPECT_EQ(windowAround(6, 8, 0, 11, WindowEnds::Slide).first, 2);  // inside: the centred window
  EXPECT_EQ(windowAround(6, 8, 0, 11, WindowEnds::Clip).first, 2);
  EXPECT_EQ(windowAround(0, 8, 0, 11, WindowEnds::Clip).last, 3);
  // A sequence shorter than T: the whole sequence.
  WindowRange all = windowAround(1, 16, 0, 4, WindowEnds::Slide);
  EXPECT_EQ(all.first, 0);
  EXPECT_EQ(all.last, 4);
}

static double psnrOfFrames(const std::string& dir, const std::string& reference, const std::vector<int>& frames) {
  double mse = 0;
  for (int f : frames)
    mse += meanSquaredErrorSrgb(readImage(frameFilePath(dir, f)), readImage(frameFilePath(reference, f)), {});
  return psnrFromMse(mse / static_cast<double>(frames.size()));
}

// Frames 0-1 and 30-31 lie within T/2 = 8 of the ends of 0:32; frames 15-16 are mid-sequence.
// The frames differ in content (the camera pans), so each is scored as its gain over 8-spp
// supersampling of the same frames. Measured while writing this test (64x64 checker, T=16),
// gain over SS8 at start / middle / end: slid -0.2 / 1.6 / -0.7 dB, clipped -2.3 / 1.6 /
// -2.6 dB. Sliding lifts the ends by about 2 dB, but not to within the 0.5 dB of
// the middle: a one-sided window sees content leaving the view (the pan) in fewer frames.
// The 1 dB bar is half the measured lift, well above the 0.3 dB run-to-run spread.
TEST(FilterWindowEnds, SlidingTheWindowLiftsEndFramesOverClipping) {
  std::string gbuffer = renderGBuffer("checker", "0:32");
  const std::vector<std::vector<int>> groups = {{0, 1}, {15, 16}, {30, 31}};
  std::vector<std::string> refs, ss8;
  for (const auto& g : groups) {
    std::string range = fmt::format("{}:{}", g.front(), g.back() + 1);
    refs.push_back(renderReference("checker", range, 1024, "ref-" + std::to_string(g.front())));
    ss8.push_back(renderReference("checker", range, 8, "ss8-" + std::to_string(g.front())));
  }
  auto gains = [&](WindowEnds mode) {
    FilterSettings settings;
    settings.window = 16;
    settings.windowEnds = mode;
    PixelTracingFilter filter(gbuffer);
    configured(filter, settings);
    std::array<double, 3> gain{};
    for (size_t k = 0; k < groups.size(); ++k) {
      // SS's own seed differs from the reference's (11), so it is not scored against itself.
      gain[k] = psnrOver(filter, refs[k], groups[k]) - psnrOfFrames(ss8[k], refs[k], groups[k]);
    }
    return gain;
  };
  auto slid = gains(WindowEnds::Slide);
  auto clipped = gains(WindowEnds::Clip);
  RecordProperty("slide_gain_over_ss8", fmt::format("{:.2f} {:.2f} {:.2f}", slid[0], slid[1], slid[2]));
  RecordProperty("clip_gain_over_ss8", fmt::format("{:.2f} {:.2f} {:.2f}", clipped[0], clipped[1], clipped[2]));
  EXPECT_GE(slid[0], clipped[0] + 1.0) << "first frames' gain over SS8: slid " << slid[0] << " dB, clipped " << clipped[0];
  EXPECT_GE(slid[2], clipped[2] + 1.0) << "last frames' gain over SS8: slid " << slid[2] << " dB, clipped " << clipped[2];
  EXPECT_NEAR(slid[1], clipped[1], 1e-9) << "mid-sequence windows are not at an end";
}

// A front surface seen only in the lightly weighted first frame of a window still covers
// the pixel fully: its expected weight counts that frame with its own weight, not as 1.
TEST(FilterTemporalWeight, WeightedWindowKeepsTheCoverageUnbiased) {
  FlowBuffer buffer;
  buffer.reset(1, 1, 3, kMaxFlows, 0.03f, {0.2f, 1.f, 1.8f});
  const Vec3 front{1, 0, 0}, back{0, 0, 1};
  const float quadrantX[4] = {0.25f, 0.75f, 0.25f, 0.75f}, quadrantY[4] = {0.25f, 0.25f, 0.75f, 0.75f};
  for (int q = 0; q < 4; ++q) buffer.splatBox(quadrantX[q], quadrantY[q], 0.25f, 1, 1.f, front, 0);
  for (int frame = 1; frame < 3; ++frame)
    for (int q = 0; q < 4; ++q) buffer.splatBox(quadrantX[q], quadrantY[q], 0.25f, 2, 5.f, back, frame);
  Image fallback(1, 1), colour, coverage;
  buffer.resolve(fallback, colour, coverage);
  Vec3 c = colour.rgb(0, 0);
  EXPECT_NEAR(c.x, 1.f, 1e-4) << "the front surface must cover the pixel (blue " << c.z << " shows through)";
  EXPECT_NEAR(c.z, 0.f, 1e-4);
}

// Every weight gives the same image on a sequence whose frames all agree (a static scene
// without jitter): the weights only decide how the samples are averaged.
TEST(FilterTemporalWeight, WeightsLeaveAgreeingFramesUnchanged) {
  std::string dir = test::scratchDir("estimators-steady-none");
  test::CliResult r = test::runCli(fmt::format(
      "render steady --frames 0:9 --width 32 --height 32 --jitter none --quiet --out {}", dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Image oneSample = readFrameImage(frameFilePath(dir, 4));
  for (TemporalWeight w : {TemporalWeight::Tent, TemporalWeight::Hann, TemporalWeight::Gaussian}) {
    FilterSettings settings;
    settings.window = 8;
    settings.temporalWeight = w;
    PixelTracingFilter filter(dir);
    configured(filter, settings);
    EXPECT_TRUE(test::imagesClose(filter.execute(4).color, oneSample, 1e-5, 1e-4, 0.0, "weighted_static"))
        << nameOf(temporalWeightNames(), w);
  }
}

// Issue 12, item 4: alpha is the surface coverage. The checker's ground plane ends below
// the top of the image, where the rays miss: background there, the plane and the boxes
// elsewhere, and the horizon between them.
TEST(FilterAlpha, BackgroundIsTransparentSurfacesOpaqueEdgesFractional) {
  std::string gbuffer = renderGBuffer("checker", "0:32");
  PixelTracingFilter filter(gbuffer);
  FilterSettings settings;
  configured(filter, settings);
  const int t0 = 16;
  FilteredFrame out = filter.execute(t0);
  GBufferFrame g = readGBufferFrame(frameFilePath(gbuffer, t0));
  Image oneSample = readFrameImage(frameFilePath(gbuffer, t0));
  int background = 0, surface = 0, fractional = 0, backgroundRgbKept = 0;
  for (int y = 1; y + 1 < g.height; ++y)
    for (int x = 1; x + 1 < g.width; ++x) {
      int misses = 0;
      for (int d = 0; d < 9; ++d) misses += g.nodes[0].objectId[(y + d / 3 - 1) * g.width + x + d % 3 - 1] == kNone;
      float alpha = out.color.rgba[4 * (static_cast<size_t>(y) * g.width + x) + 3];
      if (misses == 9) {
        ++background;
        EXPECT_EQ(alpha, 0.f) << "background pixel " << x << "," << y;
        // Not premultiplied: the background keeps its colour.
        Vec3 d = out.color.rgb(x, y) - oneSample.rgb(x, y);
        backgroundRgbKept += std::abs(d.x) + std::abs(d.y) + std::abs(d.z) < 1e-4f;
      } else if (misses == 0) {
        ++surface;
        EXPECT_NEAR(alpha, 1.f, 1e-5) << "surface pixel " << x << "," << y;
      } else {
        fractional += alpha > 0.02f && alpha < 0.98f;
      }
    }
  ASSERT_GT(background, 20) << "the test needs background pixels";
  ASSERT_GT(surface, 1000);
  EXPECT_EQ(backgroundRgbKept, background) << "background RGB changed";
  EXPECT_GT(fractional, 10) << "silhouette pixels should be partly covered";
}

// The alpha survives the written EXR (`pixtrace filter` writes through writeFilteredFrame).
TEST(FilterAlpha, WrittenFilteredFrameKeepsItsAlpha) {
  std::string gbuffer = renderGBuffer("checker", "12:20");
  std::string out = test::scratchDir("estimators-alpha-out");
  test::CliResult r = test::runCli(fmt::format("filter {} --frames 16:17 --quiet --out {}", gbuffer, out));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Image written = readImage(sequenceFilePath(out, 16, "exr"));
  PixelTracingFilter filter(gbuffer);
  configured(filter, FilterSettings{});
  Image direct = roundedTo(kFilteredExrPixels, filter.execute(16).color);
  ASSERT_EQ(written.rgba.size(), direct.rgba.size());
  int transparent = 0;
  for (size_t i = 0; i < direct.pixelCount(); ++i) {
    EXPECT_EQ(written.rgba[4 * i + 3], direct.rgba[4 * i + 3]) << "pixel " << i;
    transparent += written.rgba[4 * i + 3] == 0.f;
  }
  EXPECT_GT(transparent, 20) << "the frame shows background";
}

// The same test for mirrored nodes, on virtual depths (the points seen in the mirror, placed
// behind it): judged against the 3x3 pixels, the reflected wall behind the thin reflected tube
// always finds a wall depth among the nine and leaks into the tube's reflection, which then
// comes out too bright and stays biased whatever T (issue 11). Measured on mirror at 128x128
// (scripts/experiments/beat-ss.sh, tracked jitter): the pixels around the tube's reflection
// 25.9 -> 27.5 dB, the whole frame 40.60 -> 41.46 dB (seed 5: 40.96 -> 41.86). With the plane
// strata (the default since session 19) this test's region gains 25.98 -> 26.26 dB: each
// flow's plane weighs a leaked clump less than the quadrants' means did.
TEST(FilterHiddenTest, TheFourNearestVirtualDepthsKeepTheReflectedWallOutOfTheReflectedTube) {
  constexpr int kSize128 = 128;
  const std::string gbuffer = renderGBuffer("mirror", "8:24", kSize128);
  const std::string reference = renderReference("mirror", "15:17", 256, "ref-hidden-mirror", kSize128);
  const uint32_t tube = 2;  // mirrorScene: mirror, wall, tube
  auto regionPsnr = [&](HiddenTest test) {
    PixelTracingFilter filter(gbuffer);
    FilterSettings settings;
    settings.hiddenTest = test;
    settings.topUp = 0;     // t0's own shading would stand in for the traced samples
    settings.edgeRays = 0;  // t0's rays through the mirror would decide these pixels' shares instead
    configured(filter, settings);
    double mse = 0;
    for (int f : {15, 16})
      mse += meanSquaredErrorSrgb(filter.execute(f).color, readImage(frameFilePath(reference, f)),
                                  reflectionMask(readGBufferFrame(frameFilePath(gbuffer, f)), tube));
    return psnrFromMse(mse / 2);
  };
  double nearest = regionPsnr(HiddenTest::Nearest4), wide = regionPsnr(HiddenTest::Neighbourhood9);
  RecordProperty("tube_reflection_db", fmt::format("3x3 {:.2f} -> 2x2 {:.2f}", wide, nearest));
  EXPECT_GT(nearest, wide + 0.15) << "3x3 " << wide << " dB, 2x2 " << nearest << " dB";
}

// Edge rays through planar mirrors: where the reflected image's flows hold several objects
// (a reflected silhouette), t0's rays through the mirror give each reflected surface its
// exact share, as the edge rays do for direct silhouettes. In the pixels around the tube's
// reflection no primary flow holds a second object, so only the mirror's rays act there.
// Measured on mirror at 128x128 (beat-ss.sh, tracked jitter): that region 27.5 -> 32.2 dB,
// the whole frame 41.46 -> 43.42 dB (seed 5: 41.86 -> 43.44; SS 16: 43.37).
TEST(FilterEdgeRays, RaysThroughTheMirrorGiveReflectedSilhouettesTheirExactShare) {
  constexpr int kSize128 = 128;
  const std::string gbuffer = renderGBuffer("mirror", "8:24", kSize128);
  const std::string reference = renderReference("mirror", "15:17", 256, "ref-edges-mirror", kSize128);
  const std::string ss8 = renderReference("mirror", "15:17", 8, "ss8-edges-mirror", kSize128);
  const uint32_t tube = 2;  // mirrorScene: mirror, wall, tube
  auto regionMse = [&](auto frameAt) {
    double mse = 0;
    for (int f : {15, 16})
      mse += meanSquaredErrorSrgb(frameAt(f), readImage(frameFilePath(reference, f)),
                                  reflectionMask(readGBufferFrame(frameFilePath(gbuffer, f)), tube));
    return mse / 2;
  };
  auto filtered = [&](int edgeRays) {
    PixelTracingFilter filter(gbuffer);
    FilterSettings settings;
    settings.edgeRays = edgeRays;
    settings.topUp = 0;
    configured(filter, settings);
    return psnrFromMse(regionMse([&](int f) { return filter.execute(f).color; }));
  };
  const double with = filtered(16), without = filtered(0);
  const double supersampled = psnrFromMse(regionMse([&](int f) { return readImage(frameFilePath(ss8, f)); }));
  RecordProperty("tube_reflection_db", fmt::format("no edge rays {:.2f}, 16 {:.2f}, SS 8 {:.2f}", without, with, supersampled));
  EXPECT_GT(with, without + 2.0) << "edge rays " << with << " dB, none " << without << " dB";
  EXPECT_GT(with, supersampled) << "edge rays " << with << " dB, SS 8 " << supersampled << " dB";
}

namespace {
// Resolves a one-pixel buffer into its colour.
Vec3 resolvedColour(const FlowBuffer& buffer) {
  Image fallback(1, 1), colour, coverage;
  buffer.resolve(fallback, colour, coverage);
  return colour.rgb(0, 0);
}
}  // namespace

// Three red samples clumped in one 4x4 cell and one blue sample in another cell of the same
// quadrant: 2x2 strata average the samples (3/4 red), 4x4 strata average the cells (1/2).
TEST(FilterStrata, FineStrataWeighAClumpLikeOneCell) {
  auto red = [](SubpixelStrata strata) {
    FlowBuffer buffer;
    buffer.reset(1, 1, 4, kMaxFlows, 0.03f, {}, strata);
    for (int k = 0; k < 3; ++k) buffer.splatBox(0.05f + 0.05f * k, 0.1f, 0.25f, 1, 1.f, {1, 0, 0}, k);
    buffer.splatBox(0.4f, 0.1f, 0.25f, 1, 1.f, {0, 0, 1}, 3);
    return resolvedColour(buffer).x;
  };
  EXPECT_NEAR(red(SubpixelStrata::Quadrants), 0.75f, 1e-5);
  EXPECT_NEAR(red(SubpixelStrata::Fine), 0.5f, 1e-5);
}

// A colour ramp c = x across the pixel, sampled only in each quadrant's left column of 4x4
// cells (x = 1/8 and 5/8): each quadrant's mean is 1/8 too low, so 2x2 strata give 3/8
// where the pixel's mean is 1/2. The plane mode's plane through the samples recovers the
// ramp (its slope shrunk a little by the ridge), so it lands much nearer 1/2.
TEST(FilterStrata, PlaneStrataFollowARampThatQuadrantsSampleOnOneSide) {
  auto mean = [](SubpixelStrata strata) {
    FlowBuffer buffer;
    buffer.reset(1, 1, 4, kMaxFlows, 0.03f, {}, strata);
    const float xs[2] = {0.1f, 0.6f}, ys[2] = {0.2f, 0.7f};
    int frame = 0;
    for (float y : ys)
      for (float x : xs) {
        const float c = (std::floor(x * 4.f) + 0.5f) / 4.f;  // the ramp at the 4x4 cell's centre
        buffer.splatBox(x, y, 0.25f, 1, 1.f, {c, c, c}, frame++);
      }
    return resolvedColour(buffer).x;
  };
  const float quadrants = mean(SubpixelStrata::Quadrants), plane = mean(SubpixelStrata::Plane);
  EXPECT_NEAR(quadrants, 0.375f, 1e-5);
  EXPECT_LT(std::abs(plane - 0.5f), 0.5f * std::abs(quadrants - 0.5f)) << "plane " << plane;
}

// The plane strata (the default) fit each surface's colour over its samples' positions and
// take it at the pixel's centre; the quadrants average the samples of each quarter. Over all
// 96 frames of checker at 128x128 the plane scores 41.47 dB against the quadrants' 40.71 (SS
// 16: 41.12), teapot-shadow 42.28 against 42.08, mirror 45.21 against 44.58; at 64x64, where
// more pixels hold a texture edge that a plane fits badly, checker loses 0.15 dB
// (docs/RESULTS.md, issue 11). Hence this test's 128x128.
TEST(FilterStrata, ThePlaneBeatsTheQuadrantsOnATexturedMovingSurface) {
  constexpr int kSize128 = 128;
  const std::string gbuffer = renderGBuffer("checker", "0:32", kSize128);
  const std::string reference = renderReference("checker", "14:18", 1024, "ref-plane", kSize128);
  const std::string ss8 = renderReference("checker", "14:18", 8, "ss8-plane", kSize128);
  auto psnr = [&](std::optional<SubpixelStrata> strata) {
    PixelTracingFilter filter(gbuffer);
    FilterSettings settings;
    settings.window = 16;
    if (strata) settings.strata = *strata;
    configured(filter, settings);
    double mse = 0;
    for (int f = 14; f < 18; ++f) {
      const Image out = strata ? filter.execute(f).color : readImage(frameFilePath(ss8, f));
      mse += meanSquaredErrorSrgb(out, readImage(frameFilePath(reference, f)));
    }
    return psnrFromMse(mse / 4);
  };
  const double plane = psnr(SubpixelStrata::Plane), quadrants = psnr(SubpixelStrata::Quadrants), supersampled = psnr({});
  RecordProperty("psnr_db", fmt::format("plane {:.2f}, quadrants {:.2f}, SS 8 {:.2f}", plane, quadrants, supersampled));
  EXPECT_GT(plane, quadrants + 0.2) << "plane " << plane << " dB, quadrants " << quadrants << " dB";
  EXPECT_GT(plane, supersampled) << "plane " << plane << " dB, SS 8 " << supersampled << " dB";
}

// A front flow A estimated to cover a quarter of the quadrant, over a back flow B also at a
// quarter: estimated shares what they leave in proportion, back-fills gives it to B,
// nearest gives the whole quadrant to A.
TEST(FilterFlowCoverage, EachRuleSharesTheCellAsDocumented) {
  auto redShare = [](FlowCoverage rule) {
    FlowBuffer buffer;
    buffer.reset(1, 1, 4, kMaxFlows, 0.03f, {}, SubpixelStrata::Quadrants, rule);
    buffer.splatBox(0.2f, 0.2f, 0.0625f, 1, 1.f, {1, 0, 0}, 0);  // A, near
    buffer.splatBox(0.3f, 0.3f, 0.0625f, 2, 5.f, {0, 0, 1}, 0);  // B, far
    return resolvedColour(buffer).x;
  };
  EXPECT_NEAR(redShare(FlowCoverage::Estimated), 0.25f / (0.25f + 0.75f * 0.25f), 1e-5);
  EXPECT_NEAR(redShare(FlowCoverage::BackFills), 0.25f, 1e-5);
  EXPECT_NEAR(redShare(FlowCoverage::Nearest), 1.f, 1e-5);
}

// The hidden test (HiddenTest): judging a traced primary node against the four t0 samples
// around where it lands, instead of the 3x3 pixels around the landing pixel, stops
// background samples from leaking into silhouettes. Measured on checker at 128x128 (frames
// 16-19, scripts/experiments/beat-ss.sh): the silhouette band 26.2 -> 28.2 dB, the whole
// frame 35.4 -> 36.1 dB; teapot-shadow +1.2 and +0.8 dB; glass unchanged. At 64x64 the gain
// is small (+0.1 to +0.4 dB in the band), so this test runs at 128x128. With the plane
// strata (the default since session 19) the band here gains 27.32 -> 27.94 dB (with 2x2
// strata 1 dB more).
TEST(FilterHiddenTest, TheFourNearestSamplesKeepBackgroundOutOfSilhouettes) {
  constexpr int kBandSize = 128;
  const std::string gbuffer = renderGBuffer("checker", "0:32", kBandSize);
  const std::string reference = renderReference("checker", "15:17", 1024, "ref-hidden", kBandSize);
  auto bandPsnr = [&](HiddenTest test) {
    PixelTracingFilter filter(gbuffer);
    FilterSettings settings;
    settings.hiddenTest = test;
    settings.edgeRays = 0;  // t0's visibility rays would decide these pixels' coverage instead
    configured(filter, settings);
    double mse = 0;
    for (int f : {15, 16}) {
      PixelMask band = silhouetteMask(readGBufferFrame(frameFilePath(gbuffer, f)));
      mse += meanSquaredErrorSrgb(filter.execute(f).color, readImage(frameFilePath(reference, f)), band);
    }
    return psnrFromMse(mse / 2);
  };
  double nearest = bandPsnr(HiddenTest::Nearest4), wide = bandPsnr(HiddenTest::Neighbourhood9);
  RecordProperty("silhouette_band_db", fmt::format("3x3 {:.2f} -> 2x2 {:.2f}", wide, nearest));
  EXPECT_GT(nearest, wide + 0.4) << "3x3 " << wide << " dB, 2x2 " << nearest << " dB";
}
