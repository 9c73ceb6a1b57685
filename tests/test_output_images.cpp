// Output images as other programs read them: typed EXR header attributes, the standard
// framesPerSecond/software/chromaticities on every output (filtered, reference, TAA and
// G-buffer frames, checked with OpenEXR and with oiiotool), and alpha as coverage in
// reference and TAA frames.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include <ImfChannelList.h>
#include <ImfChromaticitiesAttribute.h>
#include <ImfFloatAttribute.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfIntAttribute.h>
#include <ImfRationalAttribute.h>
#include <ImfStandardAttributes.h>
#include <ImfStringAttribute.h>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/taa.h"
#include "pixtrace/gbuffer/channels.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/meshgen.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

TEST(OutputImages, TheSrgbCodeTableGivesWhatTheFormulaRoundsTo) {
  // Every code's boundary and its neighbouring floats, plus a sweep of [-0.1, 1.1].
  std::vector<float> values;
  for (int code = 0; code <= 256; ++code) {
    float boundary = srgbToLinear((static_cast<float>(code) - 0.5f) / 255.f);
    float v = boundary;
    for (int step = 0; step < 4; ++step) v = std::nextafter(v, 0.f);
    for (int step = 0; step < 9; ++step, v = std::nextafter(v, 2.f)) values.push_back(v);
  }
  for (int k = -1000; k <= 11000; ++k) values.push_back(static_cast<float>(k) * 1e-4f);
  values.push_back(std::nanf(""));
  values.push_back(INFINITY);
  for (float v : values)
    ASSERT_EQ(linearToSrgb8(v), std::lround(255.f * linearToSrgb(v))) << "linear value " << v;
}

TEST(OutputImages, PngFramesReadBackAsTheirSrgbCodes) {
  Image image(37, 5);  // odd width: rows are not word-aligned
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 4; ++c) image.rgba[4 * i + c] = static_cast<float>((i * 7 + c * 13) % 101) / 90.f;
  std::string path = test::scratchDir("png-round-trip") + "/frame.png";
  writePng(path, image);
  Image back = readImage(path);
  ASSERT_EQ(back.width, image.width);
  ASSERT_EQ(back.height, image.height);
  for (size_t i = 0; i < image.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c)
      ASSERT_NEAR(linearToSrgb(back.rgba[4 * i + c]), linearToSrgb8(image.rgba[4 * i + c]) / 255.f, 1e-5f) << "pixel " << i;
}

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

// A unit sphere 5 units in front of a static camera.
Scene sphereScene() {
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
  return s;
}

TEST(OutputImages, ReferenceAlphaIsTheFractionOfSamplesThatHitASurface) {
  // The sphere's pixels are covered, the corners are background, and the silhouette's pixels
  // are partly covered.
  Scene s = sphereScene();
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

float alphaOf(const Image& image, size_t i) { return image.rgba[4 * i + 3]; }

TEST(OutputImages, TaaAlphaAccumulatesCoverageTowardsTheReference) {
  // A static sphere under Halton jitter: each 1-spp sample's coverage is 0 or 1; TAA's alpha
  // averages it over frames like the colour, so on the silhouette it approaches the 64-spp
  // reference's coverage, and it stays 0 on the background and 1 inside.
  Scene s = sphereScene();
  Renderer renderer(s);
  const int size = 32, frames = 16;
  Image ref = renderer.renderReference(renderer.frameState(frames - 1, size, size), 64, 1);
  TemporalAntiAliasing taa(TaaSettings{}, &s);
  Image out;
  GBufferFrame last;
  for (int f = 0; f < frames; ++f) {
    FrameState state = renderer.frameState(f, size, size);
    last = renderer.renderGBuffer(state, JitterMode::Halton, 1);
    out = taa.process(last, state);
  }
  // Pixels two or more pixels from the silhouette: neither the jitter nor the history's
  // resampling can bring the other side's coverage in, so alpha is exactly 0 or 1.
  auto awayFromSilhouette = [&](int x, int y) {
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        int xs = std::clamp(x + dx, 0, size - 1), ys = std::clamp(y + dy, 0, size - 1);
        if (alphaOf(ref, static_cast<size_t>(ys) * size + xs) != alphaOf(ref, static_cast<size_t>(y) * size + x)) return false;
      }
    return true;
  };
  double taaError = 0, oneSampleError = 0;
  int edge = 0, away = 0;
  for (size_t i = 0; i < ref.pixelCount(); ++i) {
    float truth = alphaOf(ref, i);
    if (awayFromSilhouette(static_cast<int>(i % size), static_cast<int>(i / size))) {
      ++away;
      EXPECT_EQ(alphaOf(out, i), truth) << "pixel " << i << " away from the silhouette";
    }
    if (truth == 0 || truth == 1) continue;
    ++edge;
    taaError += std::abs(alphaOf(out, i) - truth);
    oneSampleError += std::abs((last.nodes[0].present(i) ? 1.f : 0.f) - truth);
  }
  ASSERT_GT(edge, 20);
  EXPECT_GT(away, 500);
  // Measured: 0.068 against 0.272 per silhouette pixel (81 of them). An exponential history
  // (weight 0.1) over 16 frames keeps a standard deviation of about 0.1 of a Bernoulli coverage;
  // half the 1-spp error leaves room for that, and fails when alpha is only the current
  // sample's coverage (then both are 0.272).
  EXPECT_LT(taaError / edge, 0.5 * oneSampleError / edge) << "TAA " << taaError / edge << ", 1 spp " << oneSampleError / edge;
}

// ---------------------------------------------------------------------------------------------
// Every kind of output file as other programs see it.

// A small G-buffer sequence with AOVs, its filtered frames, a reference frame and TAA frames,
// made through the CLI in the calling test's own scratch directory (ctest runs the tests of
// this file in parallel processes).
struct OutputSet {
  std::string gbuffer, filtered, reference, taa;
};

OutputSet makeOutputSet() {
  std::string root = test::scratchDir("outputs");
  OutputSet set{root + "/gbuffer", root + "/filtered", root + "/reference", root + "/taa"};
  for (const std::string& args :
       {fmt::format("render checker --frames 0:3 --width 24 --height 24 --aovs --quiet --out {}", set.gbuffer),
        fmt::format("filter {} --window 3 --quiet --out {}", set.gbuffer, set.filtered),
        fmt::format("reference checker --frames 1:2 --width 24 --height 24 --spp 4 --quiet --out {}", set.reference),
        fmt::format("taa {} --quiet --out {}", set.gbuffer, set.taa)}) {
    auto r = test::runCli(args);
    EXPECT_EQ(r.exitCode, 0) << args << "\n" << r.output;
  }
  return set;
}

std::string frame1(const std::string& dir) { return (fs::path(dir) / "frame_000001.exr").string(); }

void expectStandardAttributes(const std::string& path) {
  SCOPED_TRACE(path);
  Imf::InputFile file(path.c_str());
  const Imf::Header& h = file.header();
  ASSERT_TRUE(Imf::hasFramesPerSecond(h));
  EXPECT_EQ(Imf::framesPerSecond(h).n, 24);
  ASSERT_NE(h.findTypedAttribute<Imf::StringAttribute>("software"), nullptr);
  EXPECT_EQ(h.typedAttribute<Imf::StringAttribute>("software").value(), kSoftwareName);
  ASSERT_TRUE(Imf::hasChromaticities(h));
  EXPECT_FLOAT_EQ(Imf::chromaticities(h).white.x, 0.3127f);
}

TEST(OutputImages, OpenExrReadsTheStandardAttributesAndAovChannelsBack) {
  const OutputSet set = makeOutputSet();
  for (const std::string& dir : {set.gbuffer, set.filtered, set.reference, set.taa}) expectStandardAttributes(frame1(dir));
  Imf::InputFile gbuffer(frame1(set.gbuffer).c_str());
  for (const auto& c : gbuffer_channels::aovChannels()) {
    const Imf::Channel* channel = gbuffer.header().channels().findChannel(c.name);
    ASSERT_NE(channel, nullptr) << c.name;
    EXPECT_EQ(channel->type, Imf::FLOAT) << c.name;
  }
  ASSERT_NE(gbuffer.header().findTypedAttribute<Imf::IntAttribute>("pixtrace.slots"), nullptr);
  Imf::InputFile reference(frame1(set.reference).c_str());
  ASSERT_NE(reference.header().channels().findChannel("A"), nullptr);
  ASSERT_NE(reference.header().findTypedAttribute<Imf::IntAttribute>("pixtrace.spp"), nullptr) << "an int, not a string";
  EXPECT_EQ(reference.header().typedAttribute<Imf::IntAttribute>("pixtrace.spp").value(), 4);
  Imf::InputFile filtered(frame1(set.filtered).c_str());
  ASSERT_NE(filtered.header().findTypedAttribute<Imf::IntAttribute>("pixtrace.window"), nullptr);
  // The AOV Z a compositor reads is finite everywhere; the checker scene has sky above its plane.
  GBufferFrame frame = readGBufferFrame(frame1(set.gbuffer));
  ASSERT_TRUE(frame.aovs.present());
  size_t misses = 0;
  for (size_t i = 0; i < frame.pixelCount(); ++i) {
    EXPECT_TRUE(std::isfinite(frame.aovs.depth[i]));
    misses += frame.aovs.depth[i] == kAovMissDepth;
  }
  EXPECT_GT(misses, 0u);
}

// stdout and stderr of a shell command, and whether it exited 0.
std::pair<bool, std::string> runCommand(const std::string& command) {
  std::string output;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (!pipe) return {false, output};
  std::array<char, 4096> buffer{};
  for (size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;) output.append(buffer.data(), n);
  return {pclose(pipe) == 0, output};
}

void expectListed(const std::string& info, const std::vector<std::string>& needles, const std::string& path) {
  for (const std::string& needle : needles)
    EXPECT_NE(info.find(needle), std::string::npos) << "oiiotool --info -v " << path << " lacks '" << needle << "':\n" << info;
}

// The entries of oiiotool's "channel list: A (float), B (uint)" line.
std::vector<std::string> channelList(const std::string& info) {
  const std::string key = "channel list: ";
  size_t start = info.find(key);
  if (start == std::string::npos) return {};
  start += key.size();
  std::string line = info.substr(start, info.find('\n', start) - start);
  std::vector<std::string> entries;
  for (size_t from = 0; from <= line.size();) {
    size_t comma = line.find(", ", from);
    entries.push_back(line.substr(from, comma == std::string::npos ? std::string::npos : comma - from));
    if (comma == std::string::npos) break;
    from = comma + 2;
  }
  return entries;
}

TEST(OutputImages, OiiotoolShowsTheChannelNamesAndTypedAttributesOfEveryOutput) {
  if (std::system("command -v oiiotool >/dev/null 2>&1") != 0)
    GTEST_SKIP() << "oiiotool not installed (Debian's openimageio-tools; scripts/install-deps.sh installs it)";
  const OutputSet set = makeOutputSet();
  const std::vector<std::string> standard = {"framesPerSecond: 24/1", "software: \"pixtrace 0.1.0\"",
                                             "chromaticities: 0.64, 0.33, 0.3, 0.6, 0.15, 0.06, 0.3127, 0.329"};
  auto info = [](const std::string& path) {
    auto [ok, text] = runCommand("oiiotool --info -v " + path);
    EXPECT_TRUE(ok) << text;
    return text;
  };
  std::string filtered = info(frame1(set.filtered)), reference = info(frame1(set.reference));
  std::string gbuffer = info(frame1(set.gbuffer)), taa = info(frame1(set.taa));
  expectListed(filtered, standard, frame1(set.filtered));
  // Unquoted values are oiiotool's ints and floats; strings are quoted.
  expectListed(filtered, {"channel list: R, G, B, A", "pixtrace.window: 3"}, frame1(set.filtered));
  expectListed(reference, standard, frame1(set.reference));
  expectListed(reference, {"channel list: R, G, B, A", "pixtrace.spp: 4", "pixtrace.frame: 1"}, frame1(set.reference));
  expectListed(taa, standard, frame1(set.taa));
  expectListed(taa, {"pixtrace.taa.alpha: 0.1", "pixtrace.method: \"taa\""}, frame1(set.taa));
  expectListed(gbuffer, standard, frame1(set.gbuffer));
  expectListed(gbuffer, {"pixtrace.slots: 1"}, frame1(set.gbuffer));
  std::vector<std::string> channels = channelList(gbuffer);
  for (const auto& c : gbuffer_channels::aovChannels())
    EXPECT_NE(std::find(channels.begin(), channels.end(), std::string(c.name) + " (float)"), channels.end())
        << c.name << " not in oiiotool's channel list:\n" << gbuffer;
}

}  // namespace
}  // namespace pixtrace
