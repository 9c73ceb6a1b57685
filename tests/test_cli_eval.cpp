// `pixtrace eval`, `taa` and `flicker-stimulus` through the real binary: results on small
// synthetic frame directories, one clear error line for each kind of bad input, and the
// stimulus frames' temporal mean and amplitude.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/files.h"
#include "pixtrace/eval/flicker_stimulus.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

using test::runCli;
using test::scratchDir;

Image greyImage(int w, int h, float display) {
  Image image(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) image.set(x, y, Vec3(srgbToLinear(display)));
  return image;
}

std::string framePath(const std::string& dir, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.exr", frame);
  return (fs::path(dir) / name).string();
}

// A directory of `frames` grey frames whose display value is value(frame).
std::string frameDir(const std::string& name, int frames, int size, const std::function<float(int)>& value) {
  std::string dir = scratchDir(name);
  for (int f = 0; f < frames; ++f) writeExr(framePath(dir, f), greyImage(size, size, value(f)));
  return dir;
}

std::string shellQuoted(const std::string& s) { return "'" + s + "'"; }

// Runs the command and expects exit code 1 with a single "pixtrace: error:" line containing `needle`.
void expectError(const std::string& args, const std::string& needle) {
  test::CliResult r = runCli(args);
  EXPECT_EQ(r.exitCode, 1) << args << "\n" << r.output;
  EXPECT_NE(r.output.find("pixtrace: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in:\n" << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(CliEval, HelpIsAvailableForEveryCommand) {
  for (const char* command : {"eval", "taa", "flicker-stimulus", "report"}) {
    test::CliResult r = runCli(std::string(command) + " --help");
    EXPECT_EQ(r.exitCode, 0) << command;
    EXPECT_NE(r.output.find("--threads"), std::string::npos) << command << ": " << r.output;
  }
}

TEST(CliEval, ConstantOffsetSequenceReportsTwentyDecibelsAndJson) {
  // Every output frame is 0.1 above its reference in display values: PSNR 20 dB per frame and
  // overall. The error is constant in time, so both flicker measures are 0.
  std::string out = frameDir("out", 4, 8, [](int) { return 0.6f; });
  std::string ref = frameDir("ref", 4, 8, [](int) { return 0.5f; });
  std::string json = scratchDir("json") + "/result.json";
  test::CliResult r = runCli("eval " + shellQuoted(out) + " " + shellQuoted(ref) + " --json " + shellQuoted(json) + " --fps 24");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("20.000"), std::string::npos) << r.output;
  nlohmann::json j = nlohmann::json::parse(readTextFile(json));
  ASSERT_EQ(j["frames"].size(), 4u);
  EXPECT_NEAR(j["frames"][2]["psnr"].get<double>(), 20.0, 1e-3);  // float round trip of sRGB only
  EXPECT_NEAR(j["overall"]["psnr"].get<double>(), 20.0, 1e-3);
  EXPECT_NEAR(j["overall"]["flickerMeanAbsChange"].get<double>(), 0.0, 1e-7);
  EXPECT_NEAR(j["overall"]["flickerBandEnergy"].get<double>(), 0.0, 1e-9);
  EXPECT_TRUE(j["frames"][0]["flickerChange"].is_null());
  EXPECT_EQ(j["fps"].get<double>(), 24.0);
}

TEST(CliEval, FlickeringErrorIsMeasuredInTheBand) {
  // The output alternates 0.1 above and below the reference at 12 fps: a 6 Hz (Nyquist) error
  // of amplitude 0.1, so the band energy is 0.1^2 = 0.01 and |e_t - e_(t-1)| = 0.2.
  std::string out = frameDir("out", 12, 4, [](int f) { return f % 2 ? 0.4f : 0.6f; });
  std::string ref = frameDir("ref", 12, 4, [](int) { return 0.5f; });
  std::string json = scratchDir("json") + "/result.json";
  test::CliResult r = runCli("eval -q " + shellQuoted(out) + " " + shellQuoted(ref) + " --fps 12 --json " + shellQuoted(json));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json j = nlohmann::json::parse(readTextFile(json));
  // Tolerances: display values pass through sRGB decode/encode in float (~1e-7 relative).
  EXPECT_NEAR(j["overall"]["flickerBandEnergy"].get<double>(), 0.01, 1e-5);
  EXPECT_NEAR(j["overall"]["flickerMeanAbsChange"].get<double>(), 0.2, 1e-5);
  // The same error seen at 30 fps is at 15 Hz, outside the band.
  r = runCli("eval -q " + shellQuoted(out) + " " + shellQuoted(ref) + " --fps 30 --json " + shellQuoted(json));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  j = nlohmann::json::parse(readTextFile(json));
  EXPECT_NEAR(j["overall"]["flickerBandEnergy"].get<double>(), 0.0, 1e-9);
}

TEST(CliEval, FrameRangeAndMaskSelectWhatIsMeasured) {
  // Frame 3 differs by 0.5 in the left half only. Frames 0:3 are identical; with a mask of the
  // right half every frame is identical.
  std::string ref = frameDir("ref", 4, 8, [](int) { return 0.25f; });
  std::string out = frameDir("out", 4, 8, [](int) { return 0.25f; });
  Image changed = greyImage(8, 8, 0.25f);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 4; ++x) changed.set(x, y, Vec3(srgbToLinear(0.75f)));
  writeExr(framePath(out, 3), changed);
  Image mask = greyImage(8, 8, 0.f);
  for (int y = 0; y < 8; ++y)
    for (int x = 4; x < 8; ++x) mask.set(x, y, Vec3(1.f));
  std::string maskPath = scratchDir("mask") + "/mask.png";
  writePng(maskPath, mask);
  std::string json = scratchDir("json") + "/result.json";
  auto overallPsnr = [&](const std::string& extra) {
    test::CliResult r = runCli("eval -q " + shellQuoted(out) + " " + shellQuoted(ref) + " --json " + shellQuoted(json) + extra);
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return nlohmann::json::parse(readTextFile(json))["overall"]["psnr"];
  };
  EXPECT_TRUE(overallPsnr(" --frames 0:3").is_null());  // identical: infinite PSNR is written as null
  EXPECT_TRUE(overallPsnr(" --mask " + shellQuoted(maskPath)).is_null());
  // All four frames, no mask: one frame of four has MSE 0.25 / 2, so mean MSE = 1/32, PSNR = 15.05 dB.
  EXPECT_NEAR(overallPsnr("").get<double>(), 10 * std::log10(32.0), 1e-3);
}

TEST(CliEval, TwoSingleImagesCanBeCompared) {
  std::string dir = scratchDir("images");
  writePng(dir + "/a.png", greyImage(5, 5, 0.2f));
  writePng(dir + "/b.png", greyImage(5, 5, 0.4f));
  test::CliResult r = runCli("eval " + shellQuoted(dir + "/a.png") + " " + shellQuoted(dir + "/b.png"));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // 8-bit codes 51 and 102: difference 51/255 = 0.2, PSNR = 13.979 dB.
  double expected = -20 * std::log10(0.2);
  EXPECT_NE(r.output.find(std::to_string(expected).substr(0, 5)), std::string::npos) << expected << "\n" << r.output;
}

TEST(CliEval, BadInputGivesOneClearErrorNamingTheFile) {
  std::string ref = frameDir("ref", 3, 8, [](int) { return 0.5f; });
  std::string small = frameDir("small", 3, 4, [](int) { return 0.5f; });
  expectError("eval " + shellQuoted(small) + " " + shellQuoted(ref), framePath(ref, 0) + ": is 8x8 but");

  std::string shorter = frameDir("shorter", 2, 8, [](int) { return 0.5f; });
  expectError("eval " + shellQuoted(shorter) + " " + shellQuoted(ref), shorter + ": frame 2 is missing");

  std::string maskPath = scratchDir("mask") + "/mask.png";
  writePng(maskPath, greyImage(5, 5, 1.f));
  expectError("eval " + shellQuoted(ref) + " " + shellQuoted(ref) + " --mask " + shellQuoted(maskPath), maskPath + ": is 5x5 but");

  expectError("eval " + shellQuoted(ref) + " " + shellQuoted(ref) + " --frames 2:2", "--frames '2:2': empty");
  expectError("eval " + shellQuoted(ref) + " " + shellQuoted(ref) + " --frames 10:20", "no frames in range 10:20");

  std::string corrupt = frameDir("corrupt", 3, 8, [](int) { return 0.5f; });
  { std::ofstream(framePath(corrupt, 1)) << "not an EXR file"; }
  expectError("eval " + shellQuoted(corrupt) + " " + shellQuoted(ref), framePath(corrupt, 1));

  std::string withNan = frameDir("nan", 3, 8, [](int) { return 0.5f; });
  Image nanImage = greyImage(8, 8, 0.5f);
  nanImage.rgba[4 * (3 * 8 + 2)] = NAN;
  writeExr(framePath(withNan, 2), nanImage);
  expectError("eval " + shellQuoted(withNan) + " " + shellQuoted(ref), framePath(withNan, 2) + ": NaN at pixel (2, 3)");

  expectError("eval " + shellQuoted(ref + "/absent") + " " + shellQuoted(ref), ref + "/absent: does not exist");
  expectError("eval " + shellQuoted(framePath(ref, 0)) + " " + shellQuoted(ref), "compare like with like");
}

TEST(CliFlickerStimulus, FramesHaveTheRequestedMeanAndAmplitude) {
  // 30 frames of f = 4 Hz at 60 fps are exactly two periods, so per pixel the temporal mean is
  // I0 and the first Fourier coefficient (2/N) sum v_n sin(2 pi f n / fps) is m I1. The PNG's
  // 8-bit rounding (<= 0.5/255 per frame) bounds both errors by about 0.002 per pixel.
  const double m = 0.1;
  const int frames = 30, size = 16;
  std::string dir = scratchDir("stimulus");
  test::CliResult r = runCli("flicker-stimulus --freq 4 --amplitude 0.1 --frames 30 --fps 60 --size 16 --seed 7 --html --out " +
                             shellQuoted(dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  FlickerPatterns patterns = makeFlickerPatterns(size, 7);
  std::vector<double> mean(size * size, 0), coefficient(size * size, 0);
  for (int n = 0; n < frames; ++n) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%06d.png", n);
    Image frame = readImage(dir + name);
    ASSERT_EQ(frame.width, size);
    ASSERT_TRUE(fs::exists(framePath(dir, n)));
    for (int i = 0; i < size * size; ++i) {
      double display = linearToSrgb(frame.rgba[4 * i]);
      mean[i] += display / frames;
      coefficient[i] += 2.0 / frames * display * std::sin(2 * M_PI * 4 * n / 60.0);
    }
  }
  ASSERT_FALSE(fs::exists(framePath(dir, frames)));
  double fitNumerator = 0, fitDenominator = 0;
  for (int i = 0; i < size * size; ++i) {
    EXPECT_NEAR(mean[i], patterns.base[i], 0.0025) << i;
    EXPECT_NEAR(coefficient[i], m * patterns.modulation[i], 0.0035) << i;
    fitNumerator += coefficient[i] * patterns.modulation[i];
    fitDenominator += patterns.modulation[i] * patterns.modulation[i];
  }
  // The least-squares amplitude over 256 pixels averages the rounding out: within 2% of m.
  EXPECT_NEAR(fitNumerator / fitDenominator, m, 0.02 * m);
  std::string html = readTextFile(dir + "/index.html");
  EXPECT_NE(html.find("id=\"m\""), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);  // self-contained: no network resource
  EXPECT_NE(readTextFile(dir + "/stimulus.json").find("\"frequencyHz\": 4"), std::string::npos);
}

TEST(CliFlickerStimulus, InvalidParametersAreRejected) {
  std::string dir = scratchDir("stimulus");
  expectError("flicker-stimulus --freq 4 --amplitude 0.5 --frames 3 --out " + shellQuoted(dir), "--amplitude 0.5");
  expectError("flicker-stimulus --freq 40 --amplitude 0.1 --frames 3 --out " + shellQuoted(dir), "--freq 40");
  EXPECT_FALSE(fs::exists(dir + "/frame_000000.png"));
}

// A three-frame G-buffer sequence of a static empty scene (background only, jittered).
std::string gbufferDir() {
  std::string dir = scratchDir("gbuffer");
  Manifest manifest;
  manifest.width = 8;
  manifest.height = 6;
  manifest.fps = 24;
  for (int f = 0; f < 3; ++f) {
    manifest.frames.push_back(f);
    FrameState state;
    state.frame = f;
    state.time = f / 24.f;
    state.camera.width = 8;
    state.camera.height = 6;
    manifest.states.push_back(state);
    GBufferFrame frame;
    frame.allocate(8, 6, 1, {0});
    for (size_t i = 0; i < frame.pixelCount(); ++i) {
      NodeLayer& node = frame.nodes[0];
      node.r[i] = node.g[i] = node.b[i] = f == 0 ? 0.f : 1.f;  // misses: the background's colour
      frame.sampleX[i] = frame.sampleY[i] = 0.5f;
    }
    frame.derivePixelColour();
    writeGBufferFrame(framePath(dir, f), frame);
  }
  writeManifest(dir, manifest);
  return dir;
}

TEST(CliTaa, WritesEveryFrameAndNeverIntoTheInput) {
  std::string dir = gbufferDir();
  std::string out = scratchDir("taa");
  test::CliResult r = runCli("taa " + shellQuoted(dir) + " --out " + shellQuoted(out));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (int f = 0; f < 3; ++f) ASSERT_TRUE(fs::exists(framePath(out, f))) << f;
  // Frame 0 is black, frames 1-2 white: the min/max clamp to the white neighbourhood lets the
  // history catch up at once, so frame 1 is white.
  EXPECT_NEAR(readImage(framePath(out, 1)).rgb(3, 3).x, 1.0, 1e-6);
  expectError("taa " + shellQuoted(dir) + " --out " + shellQuoted(dir + "/inside"), "must not be the input directory");
  EXPECT_FALSE(fs::exists(dir + "/inside"));
  expectError("taa " + shellQuoted(dir) + " --out " + shellQuoted(out) + " --frames 5:9", "out of range");
}

double overallPsnr(const std::string& out, const std::string& ref) {
  std::string json = scratchDir("psnr-json") + "/result.json";
  test::CliResult r = runCli("eval -q " + shellQuoted(out) + " " + shellQuoted(ref) + " --json " + shellQuoted(json));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return nlohmann::json::parse(readTextFile(json))["overall"]["psnr"].get<double>();
}

TEST(CliFresnel, AnalyticTruthIsWhatSupersamplingConvergesTo) {
  // The exact box-filtered truth of the moving Fresnel pattern: 64-spp stratified supersampling
  // (a box filter too) lands within its sampling noise of it (measured 31.9 dB here; 28 dB
  // bound), while one jittered sample per pixel is pure aliasing (measured 10.2 dB; 15 dB bound).
  // A wrong u mapping, speed or phase in the truth drops supersampling to the 1-spp level.
  std::string gbuffer = scratchDir("gbuffer"), ss = scratchDir("ss64"), truth = scratchDir("truth");
  std::string common = " fresnel --width 64 --height 32 --frames 0:3 -q -o ";
  ASSERT_EQ(runCli("render" + common + shellQuoted(gbuffer)).exitCode, 0);
  ASSERT_EQ(runCli("reference --spp 64" + common + shellQuoted(ss)).exitCode, 0);
  test::CliResult r = runCli("fresnel-truth -q " + shellQuoted(gbuffer) + " --out " + shellQuoted(truth));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_GT(overallPsnr(ss, truth), 28);
  EXPECT_LT(overallPsnr(gbuffer, truth), 15);
  // x-t image of the truth: one row per frame.
  std::string xt = scratchDir("xt") + "/xt.png";
  r = runCli("xt " + shellQuoted(truth) + " --row 5 --out " + shellQuoted(xt));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Image slice = readImage(xt);
  EXPECT_EQ(slice.width, 64);
  EXPECT_EQ(slice.height, 3);
  expectError("xt " + shellQuoted(truth) + " --row 40 --out " + shellQuoted(xt), "has no row 40");
}

// `mask --kind reflection --object NAME`: the pixels where the object shows in a mirror, and
// a clear error naming the scene's objects for a name it does not have.
TEST(CliMask, ReflectionMaskSelectsWhereTheObjectShowsInTheMirror) {
  std::string dir = scratchDir("mask-reflection");
  test::CliResult r = runCli("render mirror --frames 0:1 --width 64 --height 64 --quiet --out " + shellQuoted(dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::string png = dir + "/tube.png";
  r = runCli("mask " + shellQuoted(dir) + " --frame 0 --kind reflection --object tube --quiet --out " + shellQuoted(png));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Image mask = readImage(png);
  int selected = 0;
  for (size_t i = 0; i < mask.pixelCount(); ++i) selected += mask.rgba[4 * i] > 0.5f;
  EXPECT_GT(selected, 10) << "the tube's reflection";
  EXPECT_LT(selected, static_cast<int>(mask.pixelCount()) / 4) << "only around the tube's reflection";
  expectError("mask " + shellQuoted(dir) + " --frame 0 --kind reflection --object teapot --out " + shellQuoted(png),
              "--object 'teapot': the scene's objects are mirror, wall, tube");
}

}  // namespace
}  // namespace pixtrace
