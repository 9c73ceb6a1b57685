// Videos through ffmpeg: a PNG sequence becomes an H.264/yuv420p MP4 with its frame count and
// rate (checked with ffprobe), several become one side-by-side video, bad input and a missing
// ffmpeg give one clear line; `pixtrace taa --video --json` end to end.
#include <cstdlib>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/process.h"
#include "pixtrace/eval/video.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

using test::scratchDir;

// frames PNGs numbered first.. of a gradient that moves with the frame number.
std::string pngSequence(const std::string& name, int first, int frames, int width, int height) {
  std::string dir = scratchDir(name);
  for (int f = first; f < first + frames; ++f) {
    Image image(width, height);
    for (int y = 0; y < height; ++y)
      for (int x = 0; x < width; ++x) image.set(x, y, {((x + 3 * f) % width) / float(width), y / float(height), 0.5f});
    writePng((fs::path(dir) / fmt::format("frame_{:06d}.png", f)).string(), image);
  }
  return dir;
}

// ffprobe's view of the first video stream: codec, pixel format, frames counted, rate, size.
nlohmann::json probe(const std::string& video) {
  ProgramResult r = runProgram({"ffprobe", "-v", "error", "-select_streams", "v:0", "-count_frames", "-show_entries",
                                "stream=codec_name,pix_fmt,nb_read_frames,r_frame_rate,width,height", "-of", "json",
                                video});
  EXPECT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json j = nlohmann::json::parse(r.output, nullptr, false);
  if (j.is_discarded() || j["streams"].empty()) {
    ADD_FAILURE() << "ffprobe output: " << r.output;
    return {};
  }
  return j["streams"][0];
}

#define SKIP_WITHOUT_FFMPEG()                                                    \
  if (!programAvailable("ffmpeg") || !programAvailable("ffprobe"))              \
  GTEST_SKIP() << "ffmpeg is not installed (scripts/install-deps.sh installs it)"

TEST(Video, SequenceBecomesH264Yuv420pMp4WithItsFrameCountAndFps) {
  SKIP_WITHOUT_FFMPEG();
  std::string dir = pngSequence("frames", 5, 7, 32, 32);  // numbering need not start at 0
  std::string video = (fs::path(scratchDir("out")) / "seq.mp4").string();
  writeSequenceVideo(dir, 12, video);
  nlohmann::json s = probe(video);
  EXPECT_EQ(s["codec_name"], "h264");
  EXPECT_EQ(s["pix_fmt"], "yuv420p");
  EXPECT_EQ(s["nb_read_frames"], "7");
  EXPECT_EQ(s["r_frame_rate"], "12/1");
  EXPECT_EQ(s["width"], 32);
}

TEST(Video, OddSizesArePaddedToEven) {
  SKIP_WITHOUT_FFMPEG();
  std::string video = (fs::path(scratchDir("out")) / "odd.mp4").string();
  writeSequenceVideo(pngSequence("frames", 0, 3, 33, 17), 24, video);
  nlohmann::json s = probe(video);
  EXPECT_EQ(s["width"], 34);
  EXPECT_EQ(s["height"], 18);
  EXPECT_EQ(s["nb_read_frames"], "3");
}

TEST(Video, ComparisonPutsSequencesSideBySide) {
  SKIP_WITHOUT_FFMPEG();
  std::string a = pngSequence("a", 0, 4, 32, 32), b = pngSequence("b", 0, 4, 32, 32), c = pngSequence("c", 0, 4, 16, 32);
  std::string video = (fs::path(scratchDir("out")) / "side.mp4").string();
  writeComparisonVideo({a, b, c}, 24, video);
  nlohmann::json s = probe(video);
  EXPECT_EQ(s["width"], 80);
  EXPECT_EQ(s["height"], 32);
  EXPECT_EQ(s["nb_read_frames"], "4");
  EXPECT_EQ(s["codec_name"], "h264");
}

// Expects f() to throw Error whose message contains `needle` and leave no file at `path`.
template <typename F>
void expectVideoError(F f, const std::string& needle, const std::string& path) {
  try {
    f();
    ADD_FAILURE() << "no error; expected '" << needle << "'";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "one line: " << e.what();
  }
  EXPECT_FALSE(fs::exists(path));
  for (const auto& entry : fs::directory_iterator(fs::path(path).parent_path()))
    EXPECT_EQ(entry.path().filename().string().find(".tmp-"), std::string::npos) << entry.path();
}

TEST(Video, BadSequencesAreRefusedWithOneLineNamingThem) {
  SKIP_WITHOUT_FFMPEG();
  std::string out = (fs::path(scratchDir("out")) / "bad.mp4").string();
  std::string gappy = pngSequence("gappy", 0, 4, 16, 16);
  fs::remove(fs::path(gappy) / "frame_000002.png");
  expectVideoError([&] { writeSequenceVideo(gappy, 24, out); }, "frame_000002.png is missing", out);
  expectVideoError([&] { writeSequenceVideo(scratchDir("empty"), 24, out); }, "no frame_NNNNNN.png", out);
  std::string a = pngSequence("a", 0, 4, 16, 16), tall = pngSequence("tall", 0, 4, 16, 32), late = pngSequence("late", 1, 4, 16, 16);
  expectVideoError([&] { writeComparisonVideo({a, tall}, 24, out); }, "one height", out);
  expectVideoError([&] { writeComparisonVideo({a, late}, 24, out); }, "must match", out);
  expectVideoError([&] { writeSequenceVideo(a, 0, out); }, "frame rate must be positive", out);
  // A corrupt frame makes ffmpeg fail; its own last line is passed on.
  writeFileAtomically((fs::path(a) / "frame_000001.png").string(), "not a png");
  expectVideoError([&] { writeSequenceVideo(a, 24, out); }, "ffmpeg failed", out);
}

TEST(Video, MissingFfmpegIsOneClearLine) {
  std::string dir = pngSequence("frames", 0, 2, 16, 16);
  std::string out = (fs::path(scratchDir("out")) / "none.mp4").string();
  std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", scratchDir("empty-path").c_str(), 1);
  expectVideoError([&] { writeSequenceVideo(dir, 24, out); }, "ffmpeg: not found on PATH", out);
  setenv("PATH", path.c_str(), 1);
}

TEST(CliTaa, VideoAndJsonDescribeTheRun) {
  SKIP_WITHOUT_FFMPEG();
  std::string seq = scratchDir("seq"), out = (fs::path(scratchDir("taa")) / "out").string();
  std::string json = (fs::path(scratchDir("json")) / "taa.json").string();
  test::CliResult render = test::runCli("render checker --frames 0:5 --width 32 --height 32 -q --out '" + seq + "'");
  ASSERT_EQ(render.exitCode, 0) << render.output;
  test::CliResult r = test::runCli("taa '" + seq + "' --out '" + out + "' --video --json '" + json + "' -q");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json j = nlohmann::json::parse(readTextFile(json));
  EXPECT_EQ(j["frames"].size(), 5u);
  EXPECT_EQ(j["width"], 32);
  EXPECT_EQ(j["settings"]["clamp"], "minmax");
  EXPECT_DOUBLE_EQ(j["settings"]["alpha"].get<double>(), 0.1);
  EXPECT_GT(j["historyRejectedFraction"].get<double>(), 0);
  ASSERT_TRUE(j["video"].is_string());
  nlohmann::json s = probe(j["video"].get<std::string>());
  EXPECT_EQ(s["nb_read_frames"], "5");
  EXPECT_EQ(s["r_frame_rate"], "24/1");
}

TEST(CliReference, VideoAndJsonDescribeTheRun) {
  SKIP_WITHOUT_FFMPEG();
  std::string out = (fs::path(scratchDir("ref")) / "out").string();
  std::string json = (fs::path(scratchDir("json")) / "reference.json").string();
  test::CliResult r = test::runCli("reference checker --frames 2:6 --width 32 --height 32 --spp 4 -q --video --json '" +
                                   json + "' --out '" + out + "'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json j = nlohmann::json::parse(readTextFile(json));
  EXPECT_EQ(j["spp"], 4);
  EXPECT_EQ(j["scene"], "checker");
  ASSERT_TRUE(j["video"].is_string());
  nlohmann::json s = probe(j["video"].get<std::string>());
  EXPECT_EQ(s["nb_read_frames"], "4");
  EXPECT_EQ(s["r_frame_rate"], "24/1");
  EXPECT_EQ(s["codec_name"], "h264");
}

TEST(CliReference, VideoWithoutFfmpegFailsBeforeRendering) {
  std::string out = (fs::path(scratchDir("ref")) / "out").string();
  std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  setenv("PATH", scratchDir("empty-path").c_str(), 1);
  test::CliResult r = test::runCli("reference checker --frames 0:2 --width 16 --height 16 --spp 1 --video --out '" + out + "'");
  setenv("PATH", path.c_str(), 1);
  EXPECT_EQ(r.exitCode, 1) << r.output;
  EXPECT_EQ(r.output, "pixtrace: error: ffmpeg: not found on PATH; videos need it (Debian: apt-get install ffmpeg)\n");
  EXPECT_FALSE(fs::exists(out)) << "nothing is rendered when the video cannot be made";
}

}  // namespace
}  // namespace pixtrace
