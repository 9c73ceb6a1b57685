// Re-shading with t0's lighting (Section 3.2): measured against a 1024-spp reference inside
// the shadow region of the teapot (which moves and then stops) and on the moving lamp.
//
// Margins: the measured gaps are 7-10 dB (auto vs never in the shadow region) and 7 dB
// (moving light), so 5 dB and 3 dB leave room for seed-to-seed spread (< 1 dB over four
// frames at 64x64, measured). auto and always re-shade the same samples where it matters,
// so their gap is 0.0 dB here; 0.5 dB allows for shadow-map versus exact-state round-off.
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/masks.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kSize = 64;

struct Sequence {
  std::string gbuffer, reference;
  std::vector<int> frames;  // evaluated output frames
};

// Renders a G-buffer sequence and the reference of the evaluated frames, once per process.
Sequence renderOnce(const std::string& scene, const std::string& frames, int first, int count) {
  static std::map<std::string, Sequence> cache;
  if (cache.count(scene)) return cache[scene];
  std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  Sequence s;
  std::string base = (std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "reshade" / test / scene).string();
  std::filesystem::remove_all(base);
  s.gbuffer = base + "/gbuffer";
  s.reference = base + "/reference";
  std::string size = fmt::format("--width {0} --height {0} --quiet", kSize);
  auto render = test::runCli(fmt::format("render {} --frames {} {} --out {}", scene, frames, size, s.gbuffer));
  EXPECT_EQ(render.exitCode, 0) << render.output;
  auto ref = test::runCli(
      fmt::format("reference {} --frames {}:{} {} --spp 1024 --out {}", scene, first, first + count, size, s.reference));
  EXPECT_EQ(ref.exitCode, 0) << ref.output;
  for (int f = first; f < first + count; ++f) s.frames.push_back(f);
  cache[scene] = s;
  return s;
}

struct Measured {
  double psnr = 0;          // over the evaluated frames, in the mask if `shadowOnly`
  double reshadedFraction = 0;
};

Measured filterAndMeasure(const Sequence& s, ReshadeMode mode, bool shadowOnly, ShadowMode shadows = ShadowMode::ShadowMap) {
  PixelTracingFilter filter(s.gbuffer);
  FilterSettings settings;
  settings.window = 16;
  settings.reshade = mode;
  settings.shadows = shadows;
  filter.setSettings(settings);
  filter.commit();
  double mse = 0;
  uint64_t traced = 0, reshaded = 0;
  for (int f : s.frames) {
    FilteredFrame out = filter.execute(f);
    traced += out.stats.samplesTraced;
    reshaded += out.stats.samplesReshaded;
    PixelMask mask;
    if (shadowOnly)
      mask = shadowMask(readGBufferFrame(frameFilePath(s.gbuffer, f)),
                        static_cast<uint32_t>(filter.manifest().scene.lights.size()));
    mse += meanSquaredErrorSrgb(out.color, readImage(fmt::format("{}/frame_{:06d}.exr", s.reference, f)), mask);
  }
  return {psnrFromMse(mse / s.frames.size()), traced ? static_cast<double>(reshaded) / traced : 0};
}

}  // namespace

TEST(Reshade, MovingShadowIsSharpOnlyWithReshading) {
  // Frames 20-27 straddle the teapot's sudden stop at frame 24.
  Sequence s = renderOnce("teapot-shadow", "0:48", 20, 8);
  Measured never = filterAndMeasure(s, ReshadeMode::Never, true);
  Measured automatic = filterAndMeasure(s, ReshadeMode::Auto, true);
  Measured always = filterAndMeasure(s, ReshadeMode::Always, true);
  EXPECT_GT(automatic.psnr, never.psnr + 5.0) << "shadow region: auto " << automatic.psnr << " never " << never.psnr;
  EXPECT_NEAR(automatic.psnr, always.psnr, 0.5);
  // Depth maps at the automatic size stand in for exact shadow rays at t0 (measured 0.1-0.2 dB apart).
  Measured rays = filterAndMeasure(s, ReshadeMode::Auto, true, ShadowMode::Rays);
  EXPECT_NEAR(automatic.psnr, rays.psnr, 1.0);
  EXPECT_EQ(never.reshadedFraction, 0.0);
  // The point of the shadow bits: auto re-shades a small part of what always does.
  EXPECT_LT(automatic.reshadedFraction, 0.25 * always.reshadedFraction)
      << "auto " << automatic.reshadedFraction << " always " << always.reshadedFraction;
}

TEST(Reshade, MovingAndDimmingLampIsFollowed) {
  Sequence s = renderOnce("moving-light", "0:32", 14, 4);
  Measured never = filterAndMeasure(s, ReshadeMode::Never, false);
  Measured automatic = filterAndMeasure(s, ReshadeMode::Auto, false);
  EXPECT_GT(automatic.psnr, never.psnr + 3.0) << "auto " << automatic.psnr << " never " << never.psnr;
  // Every sample the lamp reaches changed: auto must re-shade most of them.
  EXPECT_GT(automatic.reshadedFraction, 0.3);
}
