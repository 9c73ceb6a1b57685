// `pixtrace filter` on bad input: one line naming the file and the problem, a non-zero
// exit, no crash, nothing half-written under a final name, and inputs left untouched.
#include <filesystem>
#include <fstream>
#include <map>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace pixtrace;

namespace {

std::string renderSmall(const std::string& name, int size = 16, const std::string& frames = "0:6") {
  std::string dir = test::scratchDir(name);
  auto r = test::runCli(fmt::format("render checker --frames {} --width {} --height {} --quiet --out {}", frames, size,
                                    size, dir));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

// File name -> size and modification time, to show inputs are never modified.
std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> snapshot(const std::string& dir) {
  std::map<std::string, std::pair<uintmax_t, fs::file_time_type>> files;
  for (const auto& e : fs::directory_iterator(dir)) files[e.path().filename()] = {e.file_size(), e.last_write_time()};
  return files;
}

bool hasTemporaryFiles(const std::string& dir) {
  if (!fs::exists(dir)) return false;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

int lineCount(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

// Runs the filter on dir, expects failure with one error line mentioning `needle`.
void expectCleanFailure(const std::string& dir, const std::string& needle, const std::string& extra = "") {
  auto before = snapshot(dir);
  std::string out = dir + "-out";
  fs::remove_all(out);
  auto r = test::runCli(fmt::format("filter {} --window 4 --quiet --out {} {}", dir, out, extra));
  EXPECT_NE(r.exitCode, 0) << r.output;
  EXPECT_NE(r.exitCode, -1) << "crashed: " << r.output;
  EXPECT_EQ(lineCount(r.output), 1) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
  EXPECT_FALSE(hasTemporaryFiles(out));
  EXPECT_EQ(snapshot(dir), before) << "the input directory was modified";
}

}  // namespace

TEST(CliFilter, MissingFrameIsNamed) {
  std::string dir = renderSmall("missing");
  fs::remove(frameFilePath(dir, 3));
  expectCleanFailure(dir, "frame_000003.exr");
}

TEST(CliFilter, TruncatedFrameIsNamed) {
  std::string dir = renderSmall("truncated");
  std::string frame = frameFilePath(dir, 2);
  fs::resize_file(frame, fs::file_size(frame) / 3);
  expectCleanFailure(dir, "frame_000002.exr");
}

TEST(CliFilter, FrameOfAnotherSizeIsNamed) {
  std::string dir = renderSmall("mismatch");
  std::string other = renderSmall("mismatch-other", 24);
  fs::copy_file(frameFilePath(other, 1), frameFilePath(dir, 1), fs::copy_options::overwrite_existing);
  expectCleanFailure(dir, "frame_000001.exr");
}

TEST(CliFilter, NaNInAChannelIsNamed) {
  std::string dir = renderSmall("nan");
  GBufferFrame frame = readGBufferFrame(frameFilePath(dir, 4));
  frame.nodes[0].u[7] = NAN;
  writeGBufferFrame(frameFilePath(dir, 4), frame);
  expectCleanFailure(dir, "node0.u");
}

TEST(CliFilter, LightCountChangingBetweenFramesIsNamed) {
  std::string dir = renderSmall("lights");
  std::string path = dir + "/manifest.json";
  nlohmann::json manifest;
  std::ifstream(path) >> manifest;
  manifest["frames"][2]["lights"].erase(0);
  std::ofstream(path) << manifest.dump();
  expectCleanFailure(dir, "light");
}

TEST(CliFilter, OutputInsideTheInputIsRefused) {
  std::string dir = renderSmall("inside");
  auto before = snapshot(dir);
  auto r = test::runCli(fmt::format("filter {} --quiet --out {}", dir, dir));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("must not be the input"), std::string::npos) << r.output;
  EXPECT_EQ(snapshot(dir), before);
}

TEST(CliFilter, UnwritableOutputIsNamed) {
  std::string dir = renderSmall("unwritable");
  std::string blocker = dir + "-file";
  std::ofstream(blocker) << "a file, not a directory";
  auto r = test::runCli(fmt::format("filter {} --quiet --out {}/sub", dir, blocker));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find(blocker), std::string::npos) << r.output;
}

TEST(CliFilter, MissingDirectoryIsNamed) {
  std::string dir = test::scratchDir("absent") + "/nothing-here";
  auto r = test::runCli(fmt::format("filter {} --quiet --out {}-out", dir, dir));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find(dir), std::string::npos) << r.output;
}

// The plane strata need the box kernel: asked for with a wider one they warn, and the log
// says what ran; the default strata with a wider kernel say nothing.
TEST(CliFilter, PlaneStrataWithAWiderKernelWarnAndKeepTheQuadrants) {
  std::string dir = renderSmall("plane-tent");
  auto asked =
      test::runCli(fmt::format("filter {} --frames 2:3 --window 4 --kernel tent --strata plane --force --out {}-asked", dir, dir));
  EXPECT_EQ(asked.exitCode, 0) << asked.output;
  EXPECT_NE(asked.output.find("warning: --strata plane needs the box kernel"), std::string::npos) << asked.output;
  std::ifstream log(dir + "-asked/filter.json");
  nlohmann::json j;
  log >> j;
  EXPECT_EQ(j["strata"], "2x2");
  auto defaulted = test::runCli(fmt::format("filter {} --frames 2:3 --window 4 --kernel tent --force --out {}-default", dir, dir));
  EXPECT_EQ(defaulted.exitCode, 0) << defaulted.output;
  EXPECT_EQ(defaulted.output.find("warning"), std::string::npos) << defaulted.output;
}

TEST(CliFilter, WindowLongerThanTheSequenceWarnsAndClips) {
  std::string dir = renderSmall("long-window");
  std::string out = dir + "-out";
  auto r = test::runCli(fmt::format("filter {} --window 64 --out {}", dir, out));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("warning"), std::string::npos) << r.output;
  std::ifstream log(out + "/filter.json");
  nlohmann::json j;
  log >> j;
  EXPECT_EQ(j["frames"][0]["windowFirst"], 0);
  EXPECT_EQ(j["frames"][0]["windowLast"], 5);
  EXPECT_TRUE(fs::exists(out + "/frame_000005.png"));
}

// The coverage AOV is written on request alone, and asking for it makes a frame done without
// it incomplete: the rerun redoes every frame rather than skipping frames that lack the file.
TEST(CliFilter, TheCoverageAovIsWrittenOnlyWhenAskedForAndAskingRedoesFramesWithoutIt) {
  std::string dir = renderSmall("coverage-aov");
  std::string out = dir + "-out";
  auto plain = test::runCli(fmt::format("filter {} --window 4 --quiet --out {}", dir, out));
  ASSERT_EQ(plain.exitCode, 0) << plain.output;
  EXPECT_TRUE(fs::exists(out + "/frame_000005.exr"));
  EXPECT_FALSE(fs::exists(out + "/coverage_000005.exr"));
  auto asked = test::runCli(fmt::format("filter {} --window 4 --coverage-aov --quiet --out {}", dir, out));
  ASSERT_EQ(asked.exitCode, 0) << asked.output;
  EXPECT_EQ(asked.output.find("already complete"), std::string::npos) << asked.output;
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(fs::exists(out + "/" + sequenceFileName(f, "exr", "coverage"))) << f;
  auto again = test::runCli(fmt::format("filter {} --window 4 --coverage-aov --quiet --out {}", dir, out));
  ASSERT_EQ(again.exitCode, 0) << again.output;
  EXPECT_NE(again.output.find("6 output frames already complete"), std::string::npos) << again.output;
  // A pass without it redoes its frames (their keys differ) and leaves no coverage file behind.
  auto without = test::runCli(fmt::format("filter {} --window 4 --quiet --out {}", dir, out));
  ASSERT_EQ(without.exitCode, 0) << without.output;
  for (int f = 0; f < 6; ++f) EXPECT_FALSE(fs::exists(out + "/" + sequenceFileName(f, "exr", "coverage"))) << f;
}

TEST(CliFilter, FailureMidwayLeavesOnlyCompleteFrames) {
  std::string dir = renderSmall("midway", 16, "0:10");
  fs::remove(frameFilePath(dir, 8));
  std::string out = dir + "-out";
  auto r = test::runCli(fmt::format("filter {} --window 2 --quiet --out {}", dir, out));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_FALSE(hasTemporaryFiles(out));
  EXPECT_TRUE(fs::exists(out + "/frame_000006.exr"));  // finished before the gap was reached
  EXPECT_FALSE(fs::exists(out + "/frame_000008.exr"));
  EXPECT_FALSE(fs::exists(out + "/filter.json"));       // the run's log only appears on success
}

TEST(CliFilter, HelpListsTheOptions) {
  auto r = test::runCli("filter --help");
  EXPECT_EQ(r.exitCode, 0);
  for (const char* option : {"--window", "--kernel", "--reshade", "--shadows", "--frames", "--out"})
    EXPECT_NE(r.output.find(option), std::string::npos) << option;
}

TEST(CliFilter, StoredShadowBuffersMatchTheFilterBuiltMaps) {
  std::string dir = test::scratchDir("stored");
  auto r = test::runCli(fmt::format(
      "render teapot-shadow --frames 18:30 --width 32 --height 32 --shadow-buffers --quiet --out {}", dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  ASSERT_TRUE(fs::exists(dir + "/shadows_000024.exr"));
  auto stored = test::runCli(fmt::format("filter {} --frames 24:25 --shadows stored --quiet --out {}-stored", dir, dir));
  auto built = test::runCli(fmt::format("filter {} --frames 24:25 --shadows map --quiet --out {}-built", dir, dir));
  ASSERT_EQ(stored.exitCode, 0) << stored.output;
  ASSERT_EQ(built.exitCode, 0) << built.output;
  // Same rasteriser, same size, same instant: the renderer's buffers and the filter's maps agree exactly.
  Image a = readImage(dir + "-stored/frame_000024.exr"), b = readImage(dir + "-built/frame_000024.exr");
  EXPECT_TRUE(a.rgba == b.rgba);
}

TEST(CliFilter, MissingShadowBufferIsNamed) {
  std::string dir = test::scratchDir("no-shadow-buffer");
  auto r = test::runCli(fmt::format(
      "render teapot-shadow --frames 20:26 --width 16 --height 16 --shadow-buffers --quiet --out {}", dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  fs::remove(dir + "/shadows_000022.exr");
  expectCleanFailure(dir, "shadows_000022.exr");
}

TEST(CliFilter, ShadowBufferOfTheWrongSizeIsNamed) {
  std::string dir = test::scratchDir("wrong-shadow-buffer");
  std::string other = dir + "-other";
  for (const auto& [d, size] : {std::pair{dir, 512}, std::pair{other, 256}}) {
    auto r = test::runCli(fmt::format("render teapot-shadow --frames 20:26 --width 16 --height 16 --shadow-buffers "
                                      "--shadow-buffer-size {} --quiet --out {}", size, d));
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  fs::copy_file(other + "/shadows_000021.exr", dir + "/shadows_000021.exr", fs::copy_options::overwrite_existing);
  expectCleanFailure(dir, "shadows_000021.exr");
}

TEST(CliFilter, StoredShadowsWithoutBuffersAreRefused) {
  std::string dir = renderSmall("no-buffers");
  auto r = test::runCli(fmt::format("filter {} --shadows stored --quiet --out {}-out", dir, dir));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("--shadow-buffers"), std::string::npos) << r.output;
}

TEST(CliFilter, AutoWindowIsOneSecondOfFrames) {
  std::string dir = renderSmall("auto-window");
  std::string out = dir + "-out";
  auto r = test::runCli(fmt::format("filter {} --window auto --kernel tent --quiet --out {}", dir, out));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json log;
  std::ifstream(out + "/filter.json") >> log;
  EXPECT_EQ(log["window"], 24);  // checker runs at 24 fps
  EXPECT_EQ(log["kernel"], "tent");
  EXPECT_EQ(log["shadows"], "rays") << "the log records what auto resolved to";
}

TEST(CliFilter, UnknownKernelIsRefused) {
  std::string dir = renderSmall("bad-kernel");
  auto r = test::runCli(fmt::format("filter {} --kernel lanczos --quiet --out {}-out", dir, dir));
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("lanczos"), std::string::npos) << r.output;
}
