// Output images as other programs read them: typed EXR header attributes, the standard
// framesPerSecond/software/chromaticities, and alpha as coverage in reference frames.
#include <filesystem>

#include <ImfChromaticitiesAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfRationalAttribute.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/meshgen.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

TEST(OutputImages, ExrAttributesKeepTheirTypesAndCarryFpsSoftwareAndPrimaries) {
  std::string path = (fs::path(test::scratchDir("exr")) / "frame.exr").string();
  writeExr(path, Image(4, 4), {{"pixtrace.method", "taa"}, {"pixtrace.frame", 7}, {"pixtrace.taa.alpha", 0.25f}}, 24);
  Imf::InputFile file(path.c_str());
  const Imf::Header& h = file.header();
  ASSERT_NE(h.findTypedAttribute<Imf::StringAttribute>("pixtrace.method"), nullptr);
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("pixtrace.method").value(), "taa");
  ASSERT_NE(h.findTypedAttribute<Imf::IntAttribute>("pixtrace.frame"), nullptr) << "an int, not a string";
  EXPECT_EQ(h.typedAttribute<Imf::IntAttribute>("pixtrace.frame").value(), 7);
  ASSERT_NE(h.findTypedAttribute<Imf::FloatAttribute>("pixtrace.taa.alpha"), nullptr) << "a float, not a string";
  EXPECT_EQ(h.typedAttribute<Imf::FloatAttribute>("pixtrace.taa.alpha").value(), 0.25f);

  ASSERT_TRUE(Imf::hasFramesPerSecond(h));
  EXPECT_EQ(Imf::framesPerSecond(h).n, 24);
  EXPECT_EQ(Imf::framesPerSecond(h).d, 1u);
  ASSERT_NE(h.findTypedAttribute<Imf::StringAttribute>("software"), nullptr);
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("software").value(), "pixtrace 0.1.0");
  ASSERT_TRUE(Imf::hasChromaticities(h));
  const Imf::Chromaticities& c = Imf::chromaticities(h);  // Rec. 709 / sRGB primaries, D65 white
  EXPECT_FLOAT_EQ(c.red.x, 0.64f);
  EXPECT_FLOAT_EQ(c.red.y, 0.33f);
  EXPECT_FLOAT_EQ(c.green.x, 0.30f);
  EXPECT_FLOAT_EQ(c.blue.y, 0.06f);
  EXPECT_FLOAT_EQ(c.white.x, 0.3127f);
  EXPECT_FLOAT_EQ(c.white.y, 0.3290f);
}

TEST(OutputImages, NtscRatesAreStoredAsExactRationalsAndNoRateMeansNoAttribute) {
  std::string dir = test::scratchDir("exr");
  std::string ntsc = (fs::path(dir) / "ntsc.exr").string(), still = (fs::path(dir) / "still.exr").string();
  writeExr(ntsc, Image(2, 2), {}, 23.976);
  writeExr(still, Image(2, 2));
  Imf::InputFile a(ntsc.c_str()), b(still.c_str());
  ASSERT_TRUE(Imf::hasFramesPerSecond(a.header()));
  EXPECT_EQ(Imf::framesPerSecond(a.header()).n, 24000);
  EXPECT_EQ(Imf::framesPerSecond(a.header()).d, 1001u);
  EXPECT_FALSE(Imf::hasFramesPerSecond(b.header()));
  EXPECT_TRUE(Imf::hasChromaticities(b.header())) << "every output image names its primaries";
}

TEST(OutputImages, StringOnlyAttributeListsStillWork) {
  // The older form, a vector of string pairs, is stored as strings (callers not yet typed).
  std::string path = (fs::path(test::scratchDir("exr")) / "strings.exr").string();
  std::vector<std::pair<std::string, std::string>> attributes = {{"pixtrace.window", "16"}};
  writeExr(path, Image(2, 2), attributes);
  Imf::InputFile file(path.c_str());
  ASSERT_NE(file.header().findTypedAttribute<Imf::StringAttribute>("pixtrace.window"), nullptr);
  EXPECT_EQ(file.header().typedAttribute<Imf::StringAttribute>("pixtrace.window").value(), "16");
}

TEST(OutputImages, ReferenceAlphaIsTheFractionOfSamplesThatHitASurface) {
  // A unit sphere 5 units in front of the camera: its pixels are covered, the corners are
  // background, and the silhouette's pixels are partly covered.
  Scene s;
  s.name = "sphere";
  s.meshes = {makeUvSphere(1, 64, 128)};
  s.materials = {Material{}};
  Object sphere;
  sphere.mesh = 0;
  TransformKey key;
  key.translation = {0, 0, -5};
  sphere.motion.keys = {key};
  s.objects = {sphere};
  s.camera.eye.keys = {{0.f, Vec3{0, 0, 0}}};
  s.camera.target.keys = {{0.f, Vec3{0, 0, -5}}};
  s.camera.fovYDegrees.keys = {{0.f, 30.f}};
  Renderer renderer(s);
  Image ref = renderer.renderReference(renderer.frameState(0, 32, 32), 16, 1);
  auto alpha = [&](int x, int y) { return ref.rgba[4 * (static_cast<size_t>(y) * ref.width + x) + 3]; };
  EXPECT_EQ(alpha(16, 16), 1.f);
  EXPECT_EQ(alpha(0, 0), 0.f);
  EXPECT_EQ(alpha(31, 31), 0.f);
  int partial = 0;
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 32; ++x) {
      float a = alpha(x, y);
      EXPECT_GE(a, 0.f);
      EXPECT_LE(a, 1.f);
      float sixteenths = a * 16;
      EXPECT_NEAR(sixteenths, std::round(sixteenths), 1e-4) << "a fraction of 16 samples at " << x << "," << y;
      if (a > 0 && a < 1) ++partial;
    }
  EXPECT_GT(partial, 8) << "the silhouette is partly covered";
}

}  // namespace
}  // namespace pixtrace
