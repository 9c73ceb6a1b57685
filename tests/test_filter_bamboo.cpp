// The pixel-tracing filter on the swaying bamboo (Figure 11), against a 256-spp reference at
// 64x64: jitter is what anti-aliases the steady plate and its shadow (Fig. 11b vs 11c,
// Section 3.1), and the filter must follow the modal-beam deformation (Section 3.3.1, Eq. 8).
//
// Margins: the reference's own error is about 24 dB below a 1-spp frame's, far below every
// difference asserted. Measured while writing this test: in the plate's shadow, regular
// sampling gains 0.0 dB and Halton jitter ~16 dB; ignoring the deformation costs ~2.2 dB overall.
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/masks.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kSize = 64, kFirst = 14, kCount = 4;  // T=16 windows fit inside 0:32 unclipped

std::string framePath(const std::string& dir, int f) { return fmt::format("{}/frame_{:06d}.exr", dir, f); }

/// Runs the CLI once per (what) and test process into the test's own folder.
std::string rendered(const std::string& what) {
  static std::map<std::string, std::string> cache;
  if (cache.count(what)) return cache[what];
  std::string dir = test::scratchDir("bamboo-" + what);
  std::string size = fmt::format("--width {0} --height {0} --quiet", kSize);
  std::string args = what.rfind("ss-", 0) == 0
                         ? fmt::format("reference bamboo --frames {}:{} {} --spp {} --out {}", kFirst, kFirst + kCount,
                                       size, what.substr(3), dir)
                         : fmt::format("render bamboo --frames 0:32 {} --jitter {} --seed 3 --out {}", size, what, dir);
  test::CliResult r = test::runCli(args);
  EXPECT_EQ(r.exitCode, 0) << args << "\n" << r.output;
  return cache[what] = dir;
}

std::vector<Image> frames(const std::string& dir) {
  std::vector<Image> out;
  for (int f = kFirst; f < kFirst + kCount; ++f) out.push_back(readFrameImage(framePath(dir, f)));
  return out;
}

std::vector<Image> filtered(const std::string& gbuffer, ShadowMode shadows = ShadowMode::Auto) {
  PixelTracingFilter filter(gbuffer);
  FilterSettings settings;
  settings.window = 16;
  settings.shadows = shadows;
  filter.setSettings(settings);
  filter.commit();
  std::vector<Image> out;
  for (int f = kFirst; f < kFirst + kCount; ++f) out.push_back(filter.execute(f).color);
  return out;
}

double meanPsnr(const std::vector<Image>& out, const std::vector<Image>& ref, const std::vector<PixelMask>& masks) {
  double mse = 0;
  for (size_t i = 0; i < out.size(); ++i) mse += meanSquaredErrorSrgb(out[i], ref[i], masks[i]);
  return psnrFromMse(mse / out.size());
}

uint32_t objectNamed(const Scene& scene, const std::string& name) {
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].name == name) return o;
  ADD_FAILURE() << "bamboo has no object " << name;
  return kNone;
}

/// Per evaluated frame, the pixels of `gbuffer` that `keep(frame, pixel)` selects.
template <typename Keep>
std::vector<PixelMask> masks(const std::string& gbuffer, Keep keep) {
  std::vector<PixelMask> out;
  for (int f = kFirst; f < kFirst + kCount; ++f) {
    GBufferFrame g = readGBufferFrame(frameFilePath(gbuffer, f));
    PixelMask shadow = shadowMask(g, 1);
    PixelMask m{g.width, g.height, std::vector<unsigned char>(g.pixelCount(), 0)};
    for (size_t i = 0; i < g.pixelCount(); ++i) m.selected[i] = keep(g, shadow, i) ? 1 : 0;
    out.push_back(m);
  }
  return out;
}

/// The steady plate's pixels in and around the bamboo's shadow (the shadow mask on the plate).
std::vector<PixelMask> plateShadow(const std::string& gbuffer) {
  uint32_t plate = objectNamed(builtinScene("bamboo"), "plate");
  return masks(gbuffer, [&](const GBufferFrame& g, const PixelMask& shadow, size_t i) {
    return g.nodes[0].objectId[i] == plate && shadow.selected[i];
  });
}

/// Pixels whose 3x3 neighbourhood shows the bamboo (culm or leaves) at t0.
std::vector<PixelMask> bambooPixels(const std::string& gbuffer) {
  Scene scene = builtinScene("bamboo");
  uint32_t culm = objectNamed(scene, "bamboo-culm"), leaves = objectNamed(scene, "bamboo-leaves");
  return masks(gbuffer, [&](const GBufferFrame& g, const PixelMask&, size_t i) {
    int x = int(i % g.width), y = int(i / g.width);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        int xx = std::clamp(x + dx, 0, g.width - 1), yy = std::clamp(y + dy, 0, g.height - 1);
        uint32_t o = g.nodes[0].objectId[yy * g.width + xx];
        if (o == culm || o == leaves) return true;
      }
    return false;
  });
}

/// A copy of the G-buffer whose manifest scene has every deformer removed.
std::string withoutDeformers(const std::string& gbuffer) {
  std::string copy = test::scratchDir("bamboo-rigid");
  std::filesystem::copy(gbuffer, copy, std::filesystem::copy_options::recursive |
                                           std::filesystem::copy_options::overwrite_existing);
  Manifest m = readManifest(copy);
  int removed = 0;
  for (Object& o : m.scene.objects)
    if (o.deformer.active()) o.deformer = Deformer{}, ++removed;
  EXPECT_EQ(removed, 2) << "culm and leaves carry the modal-beam deformer";
  writeManifest(copy, m);
  return copy;
}

}  // namespace

TEST(FilterBamboo, SteadyPlateShadowNeedsJitter) {
  auto ref = frames(rendered("ss-256"));
  std::string regular = rendered("none"), jittered = rendered("halton");
  auto regularMask = plateShadow(regular), jitterMask = plateShadow(jittered);
  // Shadow rays re-shade exactly; a shadow map's smoothing would blur the aliased edge a little
  // whatever the sampling, and this test is about the sampling.
  double regularGain = meanPsnr(filtered(regular, ShadowMode::Rays), ref, regularMask) -
                       meanPsnr(frames(regular), ref, regularMask);
  double jitterGain = meanPsnr(filtered(jittered, ShadowMode::Rays), ref, jitterMask) -
                      meanPsnr(frames(jittered), ref, jitterMask);
  RecordProperty("regular_gain_db", fmt::format("{:.2f}", regularGain));
  RecordProperty("jitter_gain_db", fmt::format("{:.2f}", jitterGain));
  // Fig. 11b: the plate and its shadow stay where they are on screen, so regular sampling
  // samples the same points every frame; Fig. 11c: jitter makes the window a supersampler.
  EXPECT_LT(regularGain, 0.5) << "regular sampling gained " << regularGain << " dB on the plate's shadow";
  EXPECT_GT(jitterGain, 6.0) << "jittered sampling gained only " << jitterGain << " dB";
}

TEST(FilterBamboo, FilterFollowsTheDeformation) {
  auto ref = frames(rendered("ss-256"));
  std::string jittered = rendered("halton");
  auto bamboo = bambooPixels(jittered);
  auto withBeams = filtered(jittered), atRest = filtered(withoutDeformers(jittered));
  std::vector<PixelMask> all(kCount);
  double deformed = meanPsnr(withBeams, ref, all), rigid = meanPsnr(atRest, ref, all);
  double deformedBamboo = meanPsnr(withBeams, ref, bamboo), rigidBamboo = meanPsnr(atRest, ref, bamboo);
  RecordProperty("deformed_db", fmt::format("{:.2f} (bamboo pixels {:.2f})", deformed, deformedBamboo));
  RecordProperty("rest_shape_db", fmt::format("{:.2f} (bamboo pixels {:.2f})", rigid, rigidBamboo));
  // At the rest shape the samples land where the bamboo is not, and its shadow is re-shaded in the wrong place.
  EXPECT_GT(deformed, rigid + 1.0) << "with the beams " << deformed << " dB, at the rest shape " << rigid << " dB";
  // On the bamboo itself the difference is small (~0.2 dB): samples that land off it fail the
  // filter's depth test and fall back to t0's own sample, so it is recorded, not asserted.
}
