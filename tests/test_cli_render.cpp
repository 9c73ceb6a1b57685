// The render/reference/scenes commands end to end, and their bad-input behaviour: one line
// naming the file or problem, a non-zero exit, and no file left under a final name.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/jitter.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

int lineCount(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines + (!text.empty() && text.back() != '\n');
}

/// Files under dir whose names are final outputs (frames, manifest, reference.json).
std::vector<std::string> finalFiles(const std::string& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string name = e.path().filename().string();
    if (name.rfind("frame_", 0) == 0 || name == "manifest.json" || name == "reference.json" || name == "geometry.bin")
      out.push_back(name);
  }
  return out;
}

TEST(CliRender, ScenesListsTheBuiltins) {
  test::CliResult r = test::runCli("scenes");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  for (const char* name : {"checker", "steady", "teapot-shadow", "moving-light", "fresnel", "mirror", "glass",
                           "wave-flag", "complexity-1k", "complexity-10m"})
    EXPECT_NE(r.output.find(name), std::string::npos) << name;
}

TEST(CliRender, RenderWritesAReadableSequence) {
  std::string dir = test::scratchDir("seq") + "/out";
  test::CliResult r = test::runCli("render checker --frames 2:5 --width 32 --height 24 --jitter halton --seed 9 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Manifest m = readManifest(dir);
  EXPECT_EQ(m.width, 32);
  EXPECT_EQ(m.height, 24);
  EXPECT_EQ(m.frames, (std::vector<int>{2, 3, 4}));
  EXPECT_EQ(m.seed, 9u);
  EXPECT_EQ(m.jitter, JitterMode::Halton);
  EXPECT_EQ(m.trackingEpoch, kTrackingEpochFrames) << "the default epoch, recorded";
  EXPECT_EQ(m.scene.objects.size(), 4u);
  EXPECT_FALSE(m.scene.meshes.empty());
  GBufferFrame f = readGBufferFrame(frameFilePath(dir, 3));
  EXPECT_EQ(f.width, 32);
  EXPECT_EQ(f.nodes.size(), m.slots);
  EXPECT_FALSE(fs::exists(frameFilePath(dir, 5)));
}

TEST(CliRender, ReferenceWritesExrPngAndInfo) {
  std::string dir = test::scratchDir("ref");
  test::CliResult r = test::runCli("reference steady --frames 0:1 --width 24 --height 16 --spp 4 --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  Image exr = readImage(dir + "/frame_000000.exr");
  Image png = readImage(dir + "/frame_000000.png");
  EXPECT_EQ(exr.width, 24);
  EXPECT_EQ(png.height, 16);
  EXPECT_TRUE(fs::exists(dir + "/reference.json"));
  // The PNG is the sRGB encoding of the linear EXR.
  EXPECT_NEAR(png.rgb(5, 12).x, exr.rgb(5, 12).x, 0.01);
}

TEST(CliRender, BadInputGivesOneLineAndNoFinalFiles) {
  std::string base = test::scratchDir("bad");
  std::string malformed = base + "/broken.json";
  std::ofstream(malformed) << "{ \"fps\": 24, \"objects\": [ }";
  std::string blocker = base + "/a-file";
  std::ofstream(blocker) << "not a directory";
  struct Case { std::string args, outDir, expect; };
  const Case cases[] = {
      {"render no-such-scene --out " + base + "/o1", base + "/o1", "no-such-scene"},
      {"render " + malformed + " --out " + base + "/o2", base + "/o2", malformed},
      {"render checker --frames 0:2 --width 16 --height 16 --out " + blocker + "/sub", blocker + "/sub", blocker},
      {"render checker --frames 40:9999 --width 16 --height 16 --out " + base + "/o4", base + "/o4", "--frames"},
      {"reference checker --frames 0:2 --spp 0 --out " + base + "/o5", base + "/o5", "spp"},
      {"render checker --jitter wobbly --out " + base + "/o6", base + "/o6", "wobbly"},
      {"render checker --tracking-epoch -4 --out " + base + "/o7", base + "/o7", "--tracking-epoch"},
      {"render checker --handles -3 --out " + base + "/o8", base + "/o8", "--handles '-3'"},
      {"run checker --handles many --out " + base + "/o9", base + "/o9", "--handles 'many'"},
      {"reference checker --kernel bicubic --out " + base + "/o10", base + "/o10", "bicubic"},
  };
  for (const Case& c : cases) {
    test::CliResult r = test::runCli(c.args);
    EXPECT_NE(r.exitCode, 0) << c.args;
    EXPECT_EQ(lineCount(r.output), 1) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.args << "\n" << r.output;
    EXPECT_TRUE(finalFiles(c.outDir).empty()) << c.args;
  }
}

TEST(CliRender, HelpWorksForEveryCommand) {
  for (const char* cmd : {"render", "reference", "scenes", "demo"}) {
    test::CliResult r = test::runCli(std::string(cmd) + " --help");
    EXPECT_EQ(r.exitCode, 0) << cmd;
    EXPECT_NE(r.output.find("--quiet"), std::string::npos) << cmd;
  }
}

TEST(CliRender, DemoRunsAndSummarises) {
  std::string dir = test::scratchDir("demo");
  test::CliResult r = test::runCli("demo --frames 2 --size 24 --spp 4 --quiet --out " + dir);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("pixel-tracing filter"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("supersampling, 16 spp"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir + "/filtered/run.json")) << "the demo runs the main job, `pixtrace run`";
  EXPECT_TRUE(fs::exists(dir + "/reference/frame_000001.png"));
}

}  // namespace
}  // namespace pixtrace
