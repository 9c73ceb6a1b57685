// Reflections and refractions (Section 3.3.2): a planar mirror's image traced through its
// beam matrix (Eq. 9) and a glass sphere's image through pencil tracing (Eq. 10-11) must
// be sharper than the previous method, where they move with the mirror's or glass's own
// surface (Figures 12 and 13). Measured inside the mirror or the glass at t0 against a
// 1024-spp reference; the gaps and their margins are stated with each assertion. The same
// regions, with a shadow moving in them, check that optical nodes are re-shaded at t0.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kFirst = 14, kCount = 4;

struct Rendered {
  std::string gbuffer, reference;
  int frames = kCount;  // evaluated output frames, from kFirst
};

// Renders each scene once per process, with the reference of `frames` output frames.
Rendered render(const std::string& scene, int frames = kCount) {
  static std::map<std::string, Rendered> cache;
  if (cache.count(scene)) return cache[scene];
  std::string base = test::scratchDir(std::filesystem::path(scene).stem().string());
  Rendered r{base + "/gbuffer", base + "/reference", frames};
  // PIXTRACE_OPTICAL_SIZE=128 gives the numbers of docs/RESULTS.md ("Re-shading of optical nodes").
  const char* sizeVariable = std::getenv("PIXTRACE_OPTICAL_SIZE");
  std::string size = fmt::format("--width {0} --height {0}", sizeVariable ? std::atoi(sizeVariable) : 64);
  auto g = test::runCli(fmt::format("render {} --frames 0:32 {} --quiet --out {}", scene, size, r.gbuffer));
  EXPECT_EQ(g.exitCode, 0) << g.output;
  auto ref = test::runCli(fmt::format("reference {} --frames {}:{} {} --spp 1024 --quiet --out {}", scene, kFirst,
                                      kFirst + frames, size, r.reference));
  EXPECT_EQ(ref.exitCode, 0) << ref.output;
  cache[scene] = r;
  return r;
}

// Pixels whose primary hit at t0 is an object with the given material property.
PixelMask opticalRegion(const GBufferFrame& frame, const Scene& scene, bool mirror) {
  PixelMask mask{frame.width, frame.height, std::vector<unsigned char>(frame.pixelCount(), 0)};
  for (size_t i = 0; i < frame.pixelCount(); ++i) {
    uint32_t o = frame.nodes[0].objectId[i];
    if (o == kNone) continue;
    const Material& m = scene.materials[scene.objects[o].material];
    mask.selected[i] = mirror ? m.mirror > 0 : m.transmission > 0;
  }
  return mask;
}

struct RegionResult {
  double psnr = 0;
  uint64_t reshaded = 0;  // samples re-shaded over the evaluated frames
};

// Top-up is off unless asked for: it shades pixels short of samples at t0, which would hide
// what the tracing of the optical paths does there.
RegionResult measureRegion(const Rendered& r, bool opticalPaths, bool mirror, ReshadeMode reshade = ReshadeMode::Auto,
                           float topUp = 0) {
  PixelTracingFilter filter(r.gbuffer);
  FilterSettings settings;
  settings.window = 16;
  settings.opticalPaths = opticalPaths;
  settings.reshade = reshade;
  settings.topUp = topUp;
  filter.setSettings(settings);
  filter.commit();
  double mse = 0;
  RegionResult result;
  for (int f = kFirst; f < kFirst + r.frames; ++f) {
    PixelMask mask = opticalRegion(readGBufferFrame(frameFilePath(r.gbuffer, f)), filter.manifest().scene, mirror);
    FilteredFrame out = filter.execute(f);
    result.reshaded += out.stats.samplesReshaded;
    mse += meanSquaredErrorSrgb(out.color, readImage(fmt::format("{}/frame_{:06d}.exr", r.reference, f)), mask);
  }
  result.psnr = psnrFromMse(mse / r.frames);
  return result;
}

double regionPsnr(const Rendered& r, bool opticalPaths, bool mirror) { return measureRegion(r, opticalPaths, mirror).psnr; }


// The built-in `scene` with a grey ball of `radius` moving across the line from `light` (its first
// light's position) to `target`, 40% of the way: the ball's shadow sweeps over `target`, a
// point seen in the mirror or through the glass. Written as a scene file; returns its path.
std::string withMovingShadow(const std::string& scene, Vec3 light, Vec3 target, Vec3 across, float radius = 0.2f) {
  Scene s = builtinScene(scene);
  Mesh ball = makeUvSphere(radius, 12, 24);
  ball.name = "blocker";
  s.meshes.push_back(ball);
  Material grey;
  grey.name = "blocker";
  grey.diffuse.kind = Texture::Kind::Constant;
  grey.diffuse.colorA = Vec3(0.5f);
  s.materials.push_back(grey);
  Object blocker;
  blocker.name = "blocker";
  blocker.mesh = static_cast<uint32_t>(s.meshes.size() - 1);
  blocker.material = static_cast<uint32_t>(s.materials.size() - 1);
  Vec3 centre = light + (target - light) * 0.4f;
  TransformKey from, to;
  from.translation = centre - across * 0.6f;
  to.time = static_cast<float>(s.frameCount - 1) / s.fps;
  to.translation = centre + across * 0.6f;
  blocker.motion.keys = {from, to};
  s.objects.push_back(blocker);
  std::string path = test::scratchDir(scene + "-scene") + "/" + scene + "-blocker.json";
  std::ofstream(path) << sceneToJson(s).dump();
  return path;
}

}  // namespace

TEST(OpticalPaths, BeamTracingSharpensTheMirrorImage) {
  Rendered r = render("mirror");
  double previous = regionPsnr(r, false, true), beam = regionPsnr(r, true, true);
  RecordProperty("mirror_region_db", fmt::format("{:.2f} -> {:.2f}", previous, beam));
  // Measured +5 to +6 dB at this size; 3 dB leaves room for the seed-to-seed spread.
  EXPECT_GT(beam, previous + 3.0) << "mirror region: previous " << previous << " beam " << beam;
}

TEST(OpticalPaths, PencilTracingSharpensTheRefractedImage) {
  Rendered r = render("glass");
  double previous = regionPsnr(r, false, false), pencil = regionPsnr(r, true, false);
  RecordProperty("glass_region_db", fmt::format("{:.2f} -> {:.2f}", previous, pencil));
  // Measured about +2.5 dB; 1 dB margin.
  EXPECT_GT(pencil, previous + 1.5) << "glass region: previous " << previous << " pencil " << pencil;
}

TEST(OpticalPaths, TopUpCountsTheRefractedImagesOwnSamples) {
  // Behind glass the refracted image's samples are spread by the lens (and lost where no
  // pencil solution exists), so a glass pixel can hold many primary samples and few
  // refracted ones; top-up counts the path's own samples where it shows through the pixel.
  // Measured at 128x128 over the whole frame: 33.8 -> 38.8 dB (frames 16-19) for about 0.8
  // extra samples per pixel; here in the glass region, see the record.
  Rendered r = render("glass");
  double without = measureRegion(r, true, false).psnr;
  double with = measureRegion(r, true, false, ReshadeMode::Auto, FilterSettings{}.topUp).psnr;
  RecordProperty("glass_region_top_up_db", fmt::format("{:.2f} -> {:.2f}", without, with));
  EXPECT_GT(with, without + 1.0) << "glass region: " << without << " dB without top-up, " << with << " with";
}

TEST(OpticalPaths, PencilTracingSharpensTheCurvedMirrorImage) {
  // A moving mirror sphere has no beam matrix: its reflection node is pencil-traced
  // (Eq. 10-11) instead of riding with the sphere's surface.
  Rendered r = render("curved-mirror");
  double previous = regionPsnr(r, false, true), pencil = regionPsnr(r, true, true);
  RecordProperty("curved_mirror_region_db", fmt::format("{:.2f} -> {:.2f}", previous, pencil));
  EXPECT_GT(pencil, previous + 1.0) << "curved mirror region: previous " << previous << " pencil " << pencil;
}


// Optical nodes are re-shaded with t0's lights like primary ones (Section 3.2). A ball moving
// near the lamp sweeps its shadow over what the mirror shows (the wall, beam-traced), what
// the mirror sphere shows (the floor, pencil-traced) and what the glass shows (the backdrop,
// pencil-traced); without re-shading, every gathered node keeps the shadow of its own frame.
// Measured in the mirror or glass region over frames 14-15, auto against never: +6.8 dB
// (mirror), +1.4 (curved mirror), +4.7 (glass). Never also leaves the primary nodes there
// unshaded: with only the optical nodes' re-shading switched off the gaps measured +0.0,
// +0.7 and +0.0, so the 1 dB asserted fails then (the curved mirror's margin is the
// thinnest: its image of the shadow is small).
// Re-shading (auto) must beat keeping each node's own shading (never) by 1 dB in the mirror
// region (`mirror`) or the glass region of `scene`; `key` names the recorded property.
static void expectReshadingGainsInRegion(const std::string& key, const std::string& scene, bool mirror) {
  Rendered r = render(scene, 2);
  RegionResult never = measureRegion(r, true, mirror, ReshadeMode::Never);
  RegionResult automatic = measureRegion(r, true, mirror, ReshadeMode::Auto);
  ::testing::Test::RecordProperty(key + "_reshade_db", fmt::format("{:.2f} -> {:.2f}", never.psnr, automatic.psnr));
  EXPECT_GT(automatic.psnr, never.psnr + 1.0) << key << " region: never " << never.psnr << " auto " << automatic.psnr;
}

TEST(OpticalPaths, ShadowsSeenInAPlanarMirrorAreReshaded) {
  expectReshadingGainsInRegion("mirror", withMovingShadow("mirror", {2, 5, 3}, {0.5f, 2.75f, -3}, {1, 0, 0}), true);
}

TEST(OpticalPaths, ShadowsSeenInACurvedMirrorAreReshaded) {
  expectReshadingGainsInRegion(
      "curved_mirror", withMovingShadow("curved-mirror", {2, 5, 4}, {0, 0, 1.2f}, {1, 0, -0.5f}, 0.35f), true);
}

TEST(OpticalPaths, ShadowsSeenThroughGlassAreReshaded) {
  expectReshadingGainsInRegion("glass", withMovingShadow("glass", {2, 5, 4}, {0, 1.2f, -2.5f}, {1, 0, 0}), false);
}
