// Image-quality relations of the pixel-tracing filter (issue: the filter), measured against
// a 1024-spp reference on small renders. Every assertion compares two measured errors, so
// none depends on numbers recorded from an earlier run.
//
// Noise margin: the reference is 1024 spp, so its own error (std ~ 1/32 of a 1-spp sample's)
// is >= 15 dB below every error compared here and cannot flip a comparison. The compared
// errors are means over 4 frames x 4096 pixels; their run-to-run spread (different seeds,
// measured while writing this test) is below 0.3 dB, hence the 0.5 dB margins.
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kSize = 64;
constexpr int kFirstEvaluated = 14, kEvaluatedFrames = 4;  // T=16 windows fit inside 0:32 unclipped
const char* kFrames = "0:32";

std::string framePath(const std::string& dir, int f) { return fmt::format("{}/frame_{:06d}.exr", dir, f); }

// Renders each (scene, kind) once per test process and caches the directory. ctest runs
// every test in its own process, possibly at the same time, so each test has its own folder.
// `file`, when given, is the scene file to render under the name `scene`.
std::string rendered(const std::string& scene, const std::string& what, const std::string& file = "") {
  static std::map<std::string, std::string> cache;
  std::string key = scene + "/" + what;
  if (cache.count(key)) return cache[key];
  std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::string dir = (std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "quality" / test / scene / what).string();
  std::filesystem::remove_all(dir);
  std::string size = fmt::format("--width {0} --height {0} --quiet", kSize);
  std::string eval = fmt::format("{}:{}", kFirstEvaluated, kFirstEvaluated + kEvaluatedFrames);
  const std::string& source = file.empty() ? scene : file;
  std::string args;
  if (what.rfind("gbuffer-", 0) == 0)
    args = fmt::format("render {} --frames {} {} --jitter {} --seed 3 --out {}", source, kFrames, size, what.substr(8), dir);
  else
    args = fmt::format("reference {} --frames {} {} --spp {} --out {}", source, eval, size, what.substr(3), dir);
  test::CliResult r = test::runCli(args);
  EXPECT_EQ(r.exitCode, 0) << args << "\n" << r.output;
  cache[key] = dir;
  return dir;
}

std::vector<Image> readFrames(const std::string& dir) {
  std::vector<Image> frames;
  for (int f = kFirstEvaluated; f < kFirstEvaluated + kEvaluatedFrames; ++f) frames.push_back(readImage(framePath(dir, f)));
  return frames;
}

std::vector<Image> filtered(const std::string& gbuffer, const FilterSettings& settings, int first = kFirstEvaluated,
                            int count = kEvaluatedFrames) {
  PixelTracingFilter filter(gbuffer);
  filter.setSettings(settings);
  filter.commit();
  std::vector<Image> frames;
  for (int f = first; f < first + count; ++f) frames.push_back(filter.execute(f).color);
  return frames;
}

std::vector<Image> filtered(const std::string& gbuffer, int window, FilterKernel kernel = FilterKernel::Box,
                            int edgeRays = FilterSettings{}.edgeRays) {
  FilterSettings settings;
  settings.window = window;
  settings.kernel = kernel;
  settings.edgeRays = edgeRays;
  return filtered(gbuffer, settings);
}

// The 1-spp frames themselves (what the renderer wrote as the G-buffer's colour).
std::vector<Image> oneSample(const std::string& gbuffer) {
  std::vector<Image> frames;
  for (int f = kFirstEvaluated; f < kFirstEvaluated + kEvaluatedFrames; ++f) frames.push_back(readFrameImage(framePath(gbuffer, f)));
  return frames;
}

double meanPsnr(const std::vector<Image>& out, const std::vector<Image>& ref, const std::vector<PixelMask>& masks = {}) {
  double mse = 0;
  for (size_t i = 0; i < out.size(); ++i) mse += meanSquaredErrorSrgb(out[i], ref[i], masks.empty() ? PixelMask{} : masks[i]);
  return psnrFromMse(mse / out.size());
}

// Pixels within one pixel of a silhouette at t0: where the primary object id differs in the 3x3 neighbourhood.
std::vector<PixelMask> silhouetteBands(const std::string& gbuffer) {
  std::vector<PixelMask> masks;
  for (int f = kFirstEvaluated; f < kFirstEvaluated + kEvaluatedFrames; ++f) {
    GBufferFrame g = readGBufferFrame(frameFilePath(gbuffer, f));
    PixelMask m{g.width, g.height, std::vector<unsigned char>(g.pixelCount(), 0)};
    for (int y = 1; y + 1 < g.height; ++y)
      for (int x = 1; x + 1 < g.width; ++x) {
        uint32_t id = g.nodes[0].objectId[y * g.width + x];
        for (int d = 0; d < 9; ++d)
          if (g.nodes[0].objectId[(y + d / 3 - 1) * g.width + x + d % 3 - 1] != id) m.selected[y * g.width + x] = 1;
      }
    masks.push_back(m);
  }
  return masks;
}

}  // namespace

class FilterQuality : public ::testing::Test {
 protected:
  static std::vector<Image> reference(const std::string& scene) { return readFrames(rendered(scene, "ss-1024")); }
  static double supersampled(const std::string& scene, int spp) {
    return meanPsnr(readFrames(rendered(scene, fmt::format("ss-{}", spp))), reference(scene));
  }
};

TEST_F(FilterQuality, CheckerWindowSixteenReachesEightSppSupersampling) {
  std::string gbuffer = rendered("checker", "gbuffer-halton");
  auto ref = reference("checker");
  double t16 = meanPsnr(filtered(gbuffer, 16), ref);
  double ss8 = supersampled("checker", 8);
  double one = meanPsnr(oneSample(gbuffer), ref);
  RecordProperty("psnr_T16", fmt::format("{:.2f}", t16));
  EXPECT_GT(t16, one + 3.0) << "filtering must clearly beat 1 spp";
  EXPECT_GE(t16, ss8 - 0.5) << "T=16 " << t16 << " dB vs 8 spp " << ss8 << " dB";
}

TEST_F(FilterQuality, TrackedJitterKeepsAMovingSurfacesSamplesStratified) {
  // Halton rotated per pixel: the samples a moving surface leaves in one pixel of t0 come
  // from a different source pixel each frame, so their offsets are random. Tracked jitter
  // fixes the Halton points to the surface, so they stay T consecutive Halton points.
  // Measured at 64x64: +1.3 to +1.5 dB over seeds 1, 2, 3, 5.
  auto ref = reference("checker");
  double halton = meanPsnr(filtered(rendered("checker", "gbuffer-halton"), 16), ref);
  double tracked = meanPsnr(filtered(rendered("checker", "gbuffer-tracked"), 16), ref);
  RecordProperty("psnr_halton", fmt::format("{:.2f}", halton));
  RecordProperty("psnr_tracked", fmt::format("{:.2f}", tracked));
  EXPECT_GT(tracked, halton + 0.5) << "tracked " << tracked << " dB, halton " << halton << " dB";
  EXPECT_GE(tracked, supersampled("checker", 8)) << "tracked jitter at T=16 should reach 8-spp supersampling";
}

// Renders `cli` (a command line without --out) into `name` under the test's folder; returns the folder.
std::string renderedInto(const std::string& name, const std::string& cli) {
  std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::string dir = (std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "quality" / test / name).string();
  std::filesystem::remove_all(dir);
  test::CliResult r = test::runCli(cli + " --out " + dir);
  EXPECT_EQ(r.exitCode, 0) << cli << "\n" << r.output;
  return dir;
}

std::vector<Image> framesOf(const std::string& dir, int first, int count) {
  std::vector<Image> frames;
  for (int f = first; f < first + count; ++f) frames.push_back(readImage(framePath(dir, f)));
  return frames;
}

TEST_F(FilterQuality, TrackingEpochsKeepFramesFarFromTheFirstStratified) {
  // Tracked jitter fixes the points to where an anchor frame saw the surface. The camera of
  // checker pans and turns, so the further a window lies from its anchor, the more the
  // anchor's pixel grid is scaled and sheared there and the less one shifted run the
  // gathered points are. One anchor at frame 0 (--tracking-epoch 0, the tracking before
  // epochs) against one per 32 frames, at frames 60-63: measured +1.2 dB at 64x64 (seeds 3
  // and 5), +2.0 to +2.2 dB at 128x128 (frames 44-45 and 84-85; docs/RESULTS.md, "Tracking
  // epochs").
  const std::string size = fmt::format("--width {0} --height {0} --quiet", kSize);
  const int first = 60;
  const std::string frames = fmt::format("--frames {}:{}", first, first + kEvaluatedFrames);
  auto ref = framesOf(renderedInto("ref", fmt::format("reference checker {} {} --spp 1024 --seed 1001", frames, size)),
                      first, kEvaluatedFrames);
  auto ss8 = framesOf(renderedInto("ss8", fmt::format("reference checker {} {} --spp 8", frames, size)), first,
                      kEvaluatedFrames);
  auto filteredLate = [&](const std::string& epoch) {
    std::string gbuffer = renderedInto("gbuffer-epoch" + epoch,
                                       fmt::format("render checker --frames 0:72 {} --seed 3 --tracking-epoch {}", size, epoch));
    return meanPsnr(filtered(gbuffer, FilterSettings{}, first, kEvaluatedFrames), ref);
  };
  double oneAnchor = filteredLate("0");
  double epochs = filteredLate(std::to_string(kTrackingEpochFrames));
  RecordProperty("psnr_one_anchor", fmt::format("{:.2f}", oneAnchor));
  RecordProperty("psnr_epochs", fmt::format("{:.2f}", epochs));
  EXPECT_GT(epochs, oneAnchor + 0.5) << "frames 60-63: epochs " << epochs << " dB, one anchor " << oneAnchor << " dB";
  EXPECT_GT(epochs, meanPsnr(ss8, ref) + 1.0) << "frames 60-63 with epochs should clearly beat 8-spp supersampling";
}

// The mirror scene with its checkered wall sliding sideways: most of the mirror floor then
// shows a moving texture (the tube alone is too thin to measure stratification on), written
// as a scene file into the test's folder.
std::string movingWallMirrorScene() {
  Scene scene = builtinScene("mirror");
  for (Object& o : scene.objects)
    if (o.name == "wall") {
      TransformKey end = o.motion.keys.front();
      end.time = static_cast<float>(scene.frameCount - 1) / scene.fps;
      end.translation.x += 1.3f;
      o.motion.keys.push_back(end);
    }
  std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  std::filesystem::path dir = std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "quality" / test;
  std::filesystem::create_directories(dir);
  std::string path = (dir / "mirror-moving-wall.json").string();
  std::ofstream(path) << sceneToJson(scene).dump();
  return path;
}

// Pixels of the evaluated frames inside the image of object `reflected` in mirror `mirror`:
// the pixel and its 8 neighbours see it through the mirror (away from reflected silhouettes).
std::vector<PixelMask> reflectedInteriors(const std::string& gbuffer, uint32_t mirror, uint32_t reflected) {
  std::vector<PixelMask> masks;
  for (int f = kFirstEvaluated; f < kFirstEvaluated + kEvaluatedFrames; ++f) {
    GBufferFrame g = readGBufferFrame(frameFilePath(gbuffer, f));
    const NodeLayer &primary = g.nodes[0], &reflection = g.nodes[reflectionSlot(0)];
    auto seen = [&](int x, int y) {
      size_t i = static_cast<size_t>(y) * g.width + x;
      return primary.objectId[i] == mirror && reflection.objectId[i] == reflected;
    };
    PixelMask m{g.width, g.height, std::vector<unsigned char>(g.pixelCount(), 0)};
    for (int y = 1; y + 1 < g.height; ++y)
      for (int x = 1; x + 1 < g.width; ++x) {
        bool inside = true;
        for (int d = 0; d < 9; ++d) inside = inside && seen(x + d % 3 - 1, y + d / 3 - 1);
        m.selected[static_cast<size_t>(y) * g.width + x] = inside;
      }
    masks.push_back(m);
  }
  return masks;
}

TEST_F(FilterQuality, TrackedJitterKeepsTheSamplesOfAnImageMovingInAMirrorStratified) {
  // Most of a mirror pixel's colour is the reflected image, which the filter gathers as a
  // path of its own. Following the static mirror (tracked-primary) leaves a moving reflected
  // texture's samples at unrelated positions (random sampling); following the reflected
  // surface keeps them T consecutive Halton points under one shift. Measured at 64x64 over
  // seeds 1, 2, 3, 5: +1.6 to +4.1 dB in this region (docs/RESULTS.md, "Tracked jitter in
  // mirrors").
  std::string file = movingWallMirrorScene();
  constexpr uint32_t kMirror = 0, kWall = 1;  // the scene's first two objects
  auto ref = readFrames(rendered("mirror-moving-wall", "ss-1024", file));
  std::string primaryGbuffer = rendered("mirror-moving-wall", "gbuffer-tracked-primary", file);
  auto region = reflectedInteriors(primaryGbuffer, kMirror, kWall);
  double primary = meanPsnr(filtered(primaryGbuffer, 16), ref, region);
  double tracked = meanPsnr(filtered(rendered("mirror-moving-wall", "gbuffer-tracked", file), 16), ref, region);
  RecordProperty("reflected_wall_psnr_tracked_primary", fmt::format("{:.2f}", primary));
  RecordProperty("reflected_wall_psnr_tracked", fmt::format("{:.2f}", tracked));
  EXPECT_GT(tracked, primary + 1.0) << "reflected wall: tracked " << tracked << " dB, tracked-primary " << primary << " dB";
}

TEST_F(FilterQuality, Lattice64JitterSpreadsEveryWindowBetterThanTrackedHalton) {
  // Both follow the surface; lattice64's runs of 16-32 consecutive frames are all shifted
  // copies of one well-spread set, where Halton's runs change with their start. Measured at
  // 64x64 over seeds 1, 2, 3, 5: T=16 +0.45 to +0.66 dB, T=32 -0.10 to +0.37 dB; at
  // 128x128 in docs/RESULTS.md ("Jitter sequences across frames"). Measured off the
  // silhouettes, where edge rays, not the jitter, decide the error: with tracking epochs and
  // 36 edge rays, seed 3, T=16 38.63 -> 39.13 dB there (the whole frame only +0.23). The
  // plane strata (the default since session 19) fit each surface's colour over its samples'
  // positions, so an uneven spread costs less: this test's T=16 gain is 38.45 -> 38.60 dB.
  auto ref = reference("checker");
  auto interiors = silhouetteBands(rendered("checker", "gbuffer-tracked"));
  for (PixelMask& m : interiors)
    for (unsigned char& v : m.selected) v = !v;
  double halton = meanPsnr(filtered(rendered("checker", "gbuffer-tracked"), 16), ref, interiors);
  double lattice = meanPsnr(filtered(rendered("checker", "gbuffer-lattice64"), 16), ref, interiors);
  double halton32 = meanPsnr(filtered(rendered("checker", "gbuffer-tracked"), 32), ref, interiors);
  double lattice32 = meanPsnr(filtered(rendered("checker", "gbuffer-lattice64"), 32), ref, interiors);
  RecordProperty("psnr_tracked", fmt::format("{:.2f}", halton));
  RecordProperty("psnr_lattice64", fmt::format("{:.2f}", lattice));
  RecordProperty("psnr_tracked_T32", fmt::format("{:.2f}", halton32));
  RecordProperty("psnr_lattice64_T32", fmt::format("{:.2f}", lattice32));
  EXPECT_GT(lattice, halton + 0.08) << "T=16: lattice64 " << lattice << " dB, tracked Halton " << halton << " dB";
  EXPECT_GT(lattice32, halton32 - 0.3) << "T=32 must not lose: lattice64 " << lattice32 << " dB, tracked Halton " << halton32 << " dB";
}

TEST_F(FilterQuality, CheckerLargerWindowIsBetter) {
  std::string gbuffer = rendered("checker", "gbuffer-halton");
  auto ref = reference("checker");
  double t4 = meanPsnr(filtered(gbuffer, 4), ref);
  double t16 = meanPsnr(filtered(gbuffer, 16), ref);
  double t32 = meanPsnr(filtered(gbuffer, 32), ref);
  EXPECT_GT(t16, t4 + 1.0);
  EXPECT_GE(t32, t16 - 0.1) << "T=32 " << t32 << " vs T=16 " << t16;
}

TEST_F(FilterQuality, MovingEdgesAreNoWorseThanFourSppSupersampling) {
  std::string gbuffer = rendered("checker", "gbuffer-halton");
  auto ref = reference("checker");
  auto bands = silhouetteBands(gbuffer);
  double filteredBand = meanPsnr(filtered(gbuffer, 16), ref, bands);
  double ss4Band = meanPsnr(readFrames(rendered("checker", "ss-4")), ref, bands);
  EXPECT_GE(filteredBand, ss4Band - 0.5) << "edge band: filter " << filteredBand << " dB, 4 spp " << ss4Band << " dB";
}

TEST_F(FilterQuality, EdgeRaysGiveMovingSilhouettesTheirExactCoverage) {
  // Without them a surface occluded in some frames of the window leaves fewer samples in a
  // silhouette pixel and gets too small a share of it; T does not cure that. Measured at
  // 64x64 (tracked jitter, exact shadow rays): band +1.9 dB with 16 rays (+3 with
  // shadow maps; +5.3 dB at 128x128), so 1 dB leaves room for noise.
  std::string gbuffer = rendered("checker", "gbuffer-tracked");
  auto ref = reference("checker");
  auto bands = silhouetteBands(gbuffer);
  double without = meanPsnr(filtered(gbuffer, 16, FilterKernel::Box, 0), ref, bands);
  double with = meanPsnr(filtered(gbuffer, 16, FilterKernel::Box, 16), ref, bands);
  double ss8 = meanPsnr(readFrames(rendered("checker", "ss-8")), ref, bands);
  RecordProperty("band_without", fmt::format("{:.2f}", without));
  RecordProperty("band_with", fmt::format("{:.2f}", with));
  EXPECT_GT(with, without + 1.0) << "edge band: " << with << " dB with edge rays, " << without << " dB without";
  EXPECT_GE(with, ss8) << "edge band with edge rays " << with << " dB vs 8 spp " << ss8 << " dB";
}

TEST_F(FilterQuality, TopUpGivesTheFirstFramesTheSamplesTheSlidWindowHid) {
  // At the sequence's start the window is slid forward, so the ground a moving object is
  // about to cover is hidden in most of the window and collects few samples; top-up shades
  // the missing ones at t0. Measured at 128x128 (frames 0-1): +1.4 dB on checker, +1.3 on
  // teapot-shadow, with about 0.2 extra samples per pixel; at 64x64 here see the record.
  // The middle gained more than the first frames from tracking epochs (their anchor is frame
  // 16, no longer frame 0: start 36.38 -> 36.82, middle 36.57 -> 37.87 dB), hence 1.5 dB.
  std::string gbuffer = rendered("checker", "gbuffer-tracked");
  std::string dir = (std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "quality" / "top-up").string();
  test::CliResult r = test::runCli(fmt::format("reference checker --frames 0:2 --width {0} --height {0} --spp 1024 "
                                               "--seed 1001 --quiet --out {1}", kSize, dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::vector<Image> ref{readImage(framePath(dir, 0)), readImage(framePath(dir, 1))};
  FilterSettings off;
  off.topUp = 0;
  double without = meanPsnr(filtered(gbuffer, off, 0, 2), ref);
  double with = meanPsnr(filtered(gbuffer, FilterSettings{}, 0, 2), ref);
  double mid = meanPsnr(filtered(gbuffer, FilterSettings{}), reference("checker"));
  RecordProperty("start_without", fmt::format("{:.2f}", without));
  RecordProperty("start_with", fmt::format("{:.2f}", with));
  RecordProperty("mid", fmt::format("{:.2f}", mid));
  EXPECT_GT(with, without + 0.5) << "first frames: " << with << " dB with top-up, " << without << " dB without";
  EXPECT_GT(with, mid - 1.5) << "first frames " << with << " dB against the middle's " << mid << " dB";
}

TEST_F(FilterQuality, HandlesGiveAShortSequenceTheWindowsOfALongOne) {
  // Frames 14-17 alone: without handles every window holds the 4 frames; with 8 handles at
  // each end (what `run` renders for T = 16) each gathers the 16 frames it would in the middle
  // of the long sequence 0:32, so it matches the long sequence bit for bit (the jitter and
  // its anchors depend on the frame number alone) and beats the 4-frame windows by far.
  const std::string size = fmt::format("--width {0} --height {0} --quiet", kSize);
  const std::string frames = fmt::format("--frames {}:{}", kFirstEvaluated, kFirstEvaluated + kEvaluatedFrames);
  auto gbuffer = [&](int handles) {
    return renderedInto(fmt::format("gbuffer-handles{}", handles),
                        fmt::format("render checker {} {} --seed 3 --handles {}", frames, size, handles));
  };
  const std::vector<Image> ref = reference("checker");
  const double without = meanPsnr(filtered(gbuffer(0), FilterSettings{}), ref);
  const std::vector<Image> withHandles = filtered(gbuffer(8), FilterSettings{});
  const double with = meanPsnr(withHandles, ref);
  const std::vector<Image> longSequence = filtered(rendered("checker", "gbuffer-lattice64"), FilterSettings{});
  RecordProperty("psnr_without", fmt::format("{:.2f}", without));
  RecordProperty("psnr_with", fmt::format("{:.2f}", with));
  EXPECT_GT(with, without + 2.0) << "frames 14-17: " << with << " dB with handles, " << without << " dB without";
  for (int k = 0; k < kEvaluatedFrames; ++k)
    EXPECT_EQ(withHandles[k].rgba, longSequence[k].rgba) << "frame " << kFirstEvaluated + k;
}

TEST_F(FilterQuality, SteadySceneNeedsJitter) {
  auto ref = reference("steady");
  std::string regular = rendered("steady", "gbuffer-none");
  std::string jittered = rendered("steady", "gbuffer-halton");
  double regularGain = meanPsnr(filtered(regular, 16), ref) - meanPsnr(oneSample(regular), ref);
  double jitterGain = meanPsnr(filtered(jittered, 16), ref) - meanPsnr(oneSample(jittered), ref);
  // Section 3.1: with a static camera and regular sampling every frame samples the same
  // points, so the filter cannot gain; jitter turns it into spatial supersampling.
  EXPECT_LT(std::abs(regularGain), 0.5) << "regular sampling gained " << regularGain << " dB";
  EXPECT_GT(jitterGain, 3.0) << "jittered sampling gained only " << jitterGain << " dB";
  EXPECT_GE(meanPsnr(filtered(jittered, 16), ref), supersampled("steady", 8) - 0.5);
}
