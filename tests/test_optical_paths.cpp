// Reflections and refractions (Section 3.3.2): a planar mirror's image traced through its
// beam matrix (Eq. 9) and a glass sphere's image through pencil tracing (Eq. 10-11) must
// be sharper than the previous method, where they move with the mirror's or glass's own
// surface (Figures 12 and 13). Measured inside the mirror or the glass at t0 against a
// 1024-spp reference; the gaps and their margins are stated with each assertion.
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/eval/metrics.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

constexpr int kFirst = 14, kCount = 4;

struct Rendered {
  std::string gbuffer, reference;
};

Rendered render(const std::string& scene) {
  std::string base = test::scratchDir(scene);
  Rendered r{base + "/gbuffer", base + "/reference"};
  auto g = test::runCli(fmt::format("render {} --frames 0:32 --width 64 --height 64 --quiet --out {}", scene, r.gbuffer));
  EXPECT_EQ(g.exitCode, 0) << g.output;
  auto ref = test::runCli(fmt::format("reference {} --frames {}:{} --width 64 --height 64 --spp 1024 --quiet --out {}",
                                      scene, kFirst, kFirst + kCount, r.reference));
  EXPECT_EQ(ref.exitCode, 0) << ref.output;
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

double regionPsnr(const Rendered& r, bool opticalPaths, bool mirror) {
  PixelTracingFilter filter(r.gbuffer);
  FilterSettings settings;
  settings.window = 16;
  settings.opticalPaths = opticalPaths;
  filter.setSettings(settings);
  filter.commit();
  double mse = 0;
  for (int f = kFirst; f < kFirst + kCount; ++f) {
    PixelMask mask = opticalRegion(readGBufferFrame(frameFilePath(r.gbuffer, f)), filter.manifest().scene, mirror);
    mse += meanSquaredErrorSrgb(filter.execute(f).color, readImage(fmt::format("{}/frame_{:06d}.exr", r.reference, f)), mask);
  }
  return psnrFromMse(mse / kCount);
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

TEST(OpticalPaths, PencilTracingSharpensTheCurvedMirrorImage) {
  // A moving mirror sphere has no beam matrix: its reflection node is pencil-traced
  // (Eq. 10-11) instead of riding with the sphere's surface.
  Rendered r = render("curved-mirror");
  double previous = regionPsnr(r, false, true), pencil = regionPsnr(r, true, true);
  RecordProperty("curved_mirror_region_db", fmt::format("{:.2f} -> {:.2f}", previous, pencil));
  EXPECT_GT(pencil, previous + 1.0) << "curved mirror region: previous " << previous << " pencil " << pencil;
}
