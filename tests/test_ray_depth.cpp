// Every ray-tree node (Section 3.4, issue 10 item 4): the filter traces three nodes of each
// sample on their own (the primary hit, its reflection, its refraction chain's leaf) and
// lets every node below depth 1 ride with its ancestor there. This measures what that
// cut-off can cost: the colour of the riders at t0 (C), and the largest change in PSNR
// against a 1024-spp reference that any other placement of them could make,
//   |dPSNR| <= 20 log10(1 + 2 ||C|| / ||F - R||)
// (the triangle inequality: a placement differs from riding by at most the riders' colour
// twice, once where they were, once where they go). F is the filter's output, R the reference.
//
// C is estimated by t0's own sample (one per pixel), for both the riding and any other
// placement. PIXTRACE_RAY_DEPTH_SIZE=128 runs it at the size of docs/RESULTS.md ("Every
// ray-tree node: the depth cut-off").
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kFirst = 12, kCount = 2;

int imageSize() {
  const char* size = std::getenv("PIXTRACE_RAY_DEPTH_SIZE");
  return size ? std::atoi(size) : 48;
}

uint32_t depthOf(uint32_t slot) { return static_cast<uint32_t>(std::log2(static_cast<double>(slot) + 1.0)); }

// What pixel i's riders add at cut-off `cutoff`: the nodes below that depth that are not
// traced on their own. At 1 (the filter's) the refraction chain's leaf is traced; at 0
// (--no-optical-paths) every node below the primary hit rides with it.
Vec3 riderColour(const GBufferFrame& g, size_t i, uint32_t cutoff) {
  Vec3 sum{0, 0, 0};
  uint32_t leaf = cutoff >= 1 ? refractionLeaf(g, i) : kNone;
  for (uint32_t slot = 1; slot < g.nodes.size(); ++slot) {
    if (!g.hasSlot(slot) || slot == leaf || depthOf(slot) <= cutoff) continue;
    const NodeLayer& node = g.nodes[slot];
    if (node.weight[i] > 0) sum = sum + Vec3{node.r[i], node.g[i], node.b[i]} * node.weight[i];
  }
  return sum;
}

// Pixels whose primary hit at t0 mirrors or refracts: where riders can be.
PixelMask opticalRegion(const GBufferFrame& g, const Scene& scene) {
  PixelMask mask{g.width, g.height, std::vector<unsigned char>(g.pixelCount(), 0)};
  for (size_t i = 0; i < g.pixelCount(); ++i) {
    uint32_t o = g.nodes[0].objectId[i];
    if (o == kNone) continue;
    const Material& m = scene.materials[scene.objects[o].material];
    mask.selected[i] = m.mirror > 0 || m.transmission > 0;
  }
  return mask;
}

struct RiderBound {
  double psnr = 0;        // filter against the reference, in the optical region
  double riderPsnr = 0;   // F against F - C: how much colour the riders carry
  double boundDb = 0;     // the largest PSNR change a placement of the riders can make
  double droppedDb = 0;   // PSNR change when the riders are dropped altogether
};

struct Sequence {
  std::string gbuffer, reference;
};

// Renders `scene` and its reference once per process.
Sequence render(const std::string& scene) {
  static std::map<std::string, Sequence> cache;
  if (cache.count(scene)) return cache[scene];
  std::string base = test::scratchDir(scene);
  Sequence s{base + "/gbuffer", base + "/reference"};
  std::string common = fmt::format("--width {0} --height {0} --quiet", imageSize());
  auto g = test::runCli(fmt::format("render {} --frames 0:24 {} --out {}", scene, common, s.gbuffer));
  EXPECT_EQ(g.exitCode, 0) << g.output;
  auto ref = test::runCli(
      fmt::format("reference {} --frames {}:{} --spp 1024 {} --out {}", scene, kFirst, kFirst + kCount, common, s.reference));
  EXPECT_EQ(ref.exitCode, 0) << ref.output;
  cache[scene] = s;
  return s;
}

RiderBound measure(const std::string& scene, uint32_t cutoff = 1) {
  const int size = imageSize();
  Sequence seq = render(scene);
  const std::string &gbuffer = seq.gbuffer, &reference = seq.reference;
  PixelTracingFilter filter(gbuffer);
  FilterSettings settings;
  settings.opticalPaths = cutoff >= 1;
  filter.setSettings(settings);
  filter.commit();
  double errorMse = 0, riderMse = 0, droppedMse = 0;
  for (int f = kFirst; f < kFirst + kCount; ++f) {
    GBufferFrame frame = readGBufferFrame(frameFilePath(gbuffer, f));
    PixelMask mask = opticalRegion(frame, filter.manifest().scene);
    Image out = filter.execute(f).color, dropped = out;
    for (size_t i = 0; i < frame.pixelCount(); ++i) {
      Vec3 c = riderColour(frame, i, cutoff);
      for (int k = 0; k < 3; ++k) dropped.rgba[4 * i + k] = std::max(0.f, out.rgba[4 * i + k] - (&c.x)[k]);
    }
    Image r = readImage(fmt::format("{}/frame_{:06d}.exr", reference, f));
    errorMse += meanSquaredErrorSrgb(out, r, mask);
    droppedMse += meanSquaredErrorSrgb(dropped, r, mask);
    riderMse += meanSquaredErrorSrgb(out, dropped, mask);
  }
  RiderBound b;
  b.psnr = psnrFromMse(errorMse / kCount);
  b.riderPsnr = riderMse > 0 ? psnrFromMse(riderMse / kCount) : INFINITY;
  b.boundDb = 20 * std::log10(1 + 2 * std::sqrt(riderMse / errorMse));
  b.droppedDb = psnrFromMse(droppedMse / kCount) - b.psnr;
  std::string line = fmt::format("{} {}x{} cut-off {}: region PSNR {:.2f} dB, riders {:.1f} dB, bound {:.3f} dB, dropped {:+.3f} dB",
                                 scene, size, size, cutoff, b.psnr, b.riderPsnr, b.boundDb, b.droppedDb);
  ::testing::Test::RecordProperty(fmt::format("{}_cutoff{}", scene, cutoff), line);
  std::printf("%s\n", line.c_str());
  return b;
}

}  // namespace

// The claim of the cut-off at depth 1, scene by scene; the bound is a ceiling, not an
// estimate. Here no node below depth 1 carries colour (no mirror sees another), so the bound
// is exactly 0; the same measure at cut-off 0 (every reflection riding with the mirror) must
// see the reflections, or it would pass for nothing.
TEST(RayDepth, NodesBelowDepthOneMoveTheMirrorRegionsByLessThanATenthOfADecibel) {
  for (const char* scene : {"mirror", "curved-mirror", "pond"}) EXPECT_LT(measure(scene).boundDb, 0.1) << scene;
  EXPECT_GT(measure("mirror", 0).boundDb, 1.0) << "the measure must see the mirror's reflections as riders at cut-off 0";
}

// Glass is where the cut-off does not hold: internal reflections (slot 5 and below) ride with
// the glass's surface and carry enough colour (measured 27 dB against the output at 48x48,
// dropping them costs 3 dB) that the bound says nothing; which ancestor they ride with moves
// the glass region by 0.2 dB at 128x128 (docs/RESULTS.md). This records it; tracing them on
// their own is not done.
TEST(RayDepth, GlassCarriesColourBelowDepthOne) {
  RiderBound glass = measure("glass");
  EXPECT_GT(glass.boundDb, 0.1);
  EXPECT_LT(glass.droppedDb, -0.5) << "dropping the glass's riders must cost PSNR";
}
