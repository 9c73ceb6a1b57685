// `pixtrace report`: the folder it writes (frames, heat maps, metrics, page), its refusal of bad
// input without writing anything, and the page checked in a real headless Chromium: the parts
// exist, every image loads and no console error occurs. Also saves a screenshot of the page.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/files.h"
#include "pixtrace/core/process.h"
#include "pixtrace/eval/report.h"
#include "pixtrace/eval/report_page.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

using test::runCli;
using test::scratchDir;

constexpr int kSize = 32, kFrames = 4;

std::string framePath(const std::string& dir, int frame) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06d.exr", frame);
  return (fs::path(dir) / name).string();
}

// A bright square moving right one pixel per frame on a dark background, plus `noise` of a
// fixed per-pixel pattern (so two methods differ from the reference by known amounts).
Image movingSquare(int frame, float noise) {
  Image image(kSize, kSize);
  for (int y = 0; y < kSize; ++y)
    for (int x = 0; x < kSize; ++x) {
      bool inside = x >= 8 + frame && x < 20 + frame && y >= 10 && y < 22;
      float wobble = noise * static_cast<float>(((x * 7 + y * 13 + frame * 5) % 11) - 5) / 5.f;
      image.set(x, y, Vec3(std::clamp((inside ? 0.8f : 0.1f) + wobble, 0.f, 1.f)));
    }
  return image;
}

std::string sequence(const std::string& name, float noise) {
  std::string dir = scratchDir(name);
  for (int f = 0; f < kFrames; ++f) writeExr(framePath(dir, f), movingSquare(f, noise));
  return dir;
}

std::string shellQuoted(const std::string& s) { return "'" + s + "'"; }

struct Inputs {
  std::string reference, good, poor, out;
};

Inputs makeInputs() {
  return {sequence("reference", 0), sequence("good", 0.02f), sequence("poor", 0.1f),
          (fs::path(scratchDir("out")) / "report").string()};
}

std::string reportArgs(const Inputs& in) {
  return "report --method good=" + shellQuoted(in.good) + " --method poor=" + shellQuoted(in.poor) + " --reference " +
         shellQuoted(in.reference) + " --out " + shellQuoted(in.out) + " --title 'test report' -q";
}

size_t countOf(const std::string& text, const std::string& what) {
  size_t n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

bool leftoverTemporaryFiles(const std::string& dir) {
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.path().filename().string().find(".tmp-") != std::string::npos) return true;
  return false;
}

TEST(Report, WritesFramesHeatMapsAndMetricsForEveryMethod) {
  Inputs in = makeInputs();
  test::CliResult r = runCli(reportArgs(in));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const char* dir : {"reference", "methods/good", "methods/poor"})
    for (int f = 0; f < kFrames; ++f)
      EXPECT_TRUE(fs::exists(fs::path(in.out) / dir / fmt::format("frame_{:06d}.png", f))) << dir << " " << f;
  EXPECT_TRUE(fs::exists(fs::path(in.out) / "methods/poor/error_000003.png"));
  EXPECT_FALSE(fs::exists(fs::path(in.out) / "reference/error_000000.png")) << "the reference has no error";
  EXPECT_FALSE(leftoverTemporaryFiles(in.out));

  // report.json carries the same numbers as `pixtrace eval`, and the better method scores better.
  nlohmann::json j = nlohmann::json::parse(readTextFile((fs::path(in.out) / "report.json").string()));
  ASSERT_EQ(j["methods"].size(), 2u);
  SequenceMetrics good = compareSequences(in.good, in.reference, {});
  EXPECT_NEAR(j["methods"][0]["psnr"].get<double>(), good.psnr, 1e-9);
  EXPECT_GT(j["methods"][0]["psnr"].get<double>(), j["methods"][1]["psnr"].get<double>() + 6);
  EXPECT_EQ(j["frames"].size(), static_cast<size_t>(kFrames));

  // The heat map is black where a method equals the reference and bright where it differs most.
  Image heat = readImage((fs::path(in.out) / "methods/poor/error_000000.png").string());
  Image poor = movingSquare(0, 0.1f), ref = movingSquare(0, 0);
  size_t equal = 0, differing = 0;
  for (size_t i = 0; i < heat.pixelCount(); ++i) {
    float error = std::abs(poor.rgba[4 * i] - ref.rgba[4 * i]);
    float brightness = heat.rgba[4 * i] + heat.rgba[4 * i + 1];
    if (error == 0) {
      EXPECT_LT(brightness, 0.01f) << "pixel " << i;
      ++equal;
    }
    if (error > 0.09f) {
      EXPECT_GT(brightness, 0.05f) << "pixel " << i;
      ++differing;
    }
  }
  EXPECT_GT(equal, 0u);
  EXPECT_GT(differing, 0u);

  std::string page = readTextFile((fs::path(in.out) / "index.html").string());
  EXPECT_NE(page.find("<title>test report</title>"), std::string::npos);
  // Nothing is fetched from a network: the only URLs are the SVG namespace names.
  EXPECT_EQ(countOf(page, "http"), countOf(page, "http://www.w3.org/2000/svg")) << page;
}

// Runs the command and expects exit code 1, one "pixtrace: error:" line containing `needle`,
// and no report folder.
void expectRefused(const std::string& args, const std::string& needle, const std::string& out) {
  test::CliResult r = runCli(args);
  EXPECT_EQ(r.exitCode, 1) << args << "\n" << r.output;
  EXPECT_EQ(r.output.rfind("pixtrace: error: ", 0), 0u) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in:\n" << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_FALSE(fs::exists(out)) << "nothing may be written for bad input: " << args;
}

TEST(Report, BadInputFailsWithOneLineNamingItAndWritesNothing) {
  Inputs in = makeInputs();
  std::string ref = " --reference " + shellQuoted(in.reference) + " --out " + shellQuoted(in.out) + " -q";
  fs::remove(framePath(in.poor, 2));
  expectRefused("report --method good=" + shellQuoted(in.good) + " --method poor=" + shellQuoted(in.poor) + ref,
                in.poor + ": frame 2 is missing", in.out);
  expectRefused("report --method " + shellQuoted(in.good) + ref, "expected NAME=DIR", in.out);
  expectRefused("report --method 'a b='" + shellQuoted(in.good) + ref, "NAME must be letters", in.out);
  expectRefused("report --method a=" + shellQuoted(in.good) + " --method a=" + shellQuoted(in.good) + ref, "given twice", in.out);
  expectRefused("report --method reference=" + shellQuoted(in.good) + ref, "'reference'", in.out);
  expectRefused("report --method a=" + shellQuoted(in.good + "/missing") + ref, "missing: is not a directory", in.out);
  std::string inside = (fs::path(in.good) / "report").string();
  expectRefused("report --method a=" + shellQuoted(in.good) + " --reference " + shellQuoted(in.reference) + " --out " + shellQuoted(inside),
                "must not be, contain or lie inside the input", inside);
  // A frame of another size is named with both sizes.
  writeExr(framePath(in.good, 1), Image(kSize, kSize + 1));
  expectRefused("report --method good=" + shellQuoted(in.good) + ref, framePath(in.good, 1), in.out);
}

TEST(Report, HeatMapColourGrowsBrighterWithTheError) {
  float previous = -1;
  for (float e : {0.f, 0.05f, 0.1f, 0.15f, 0.2f, 0.25f}) {
    Vec3 c = heatMapColour(e, 0.25f);
    float brightness = 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
    EXPECT_GT(brightness, previous) << "error " << e;
    previous = brightness;
  }
  EXPECT_LT(heatMapColour(0, 0.25f).x, 0.01f);
  Vec3 top = heatMapColour(0.25f, 0.25f), beyond = heatMapColour(2.f, 0.25f);
  EXPECT_EQ(top.x, beyond.x);
  EXPECT_EQ(top.y, beyond.y);
}

TEST(Report, PlotBreaksLinesWhereValuesAreMissingAndMarksLonePoints) {
  double none = std::nan("");
  std::string svg = svgLinePlot("p", "PSNR", {0, 1, 2, 3, 4}, {{1, 2, none, 3, 4}, {none, none, 5, none, none}});
  EXPECT_EQ(countOf(svg, "<polyline"), 2u) << svg;
  EXPECT_EQ(countOf(svg, "<circle"), 1u) << svg;
  EXPECT_NE(svg.find("class=\"cursor\""), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// The page in a real browser

const char* kChromium = "chromium";

std::vector<std::string> chromiumArguments(const std::string& profile) {
  // timeout: a browser that hangs fails the test instead of stalling the suite.
  return {"timeout", "120", kChromium, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
          "--disable-background-networking", "--disable-component-update", "--disable-sync",
          "--user-data-dir=" + profile, "--enable-logging=stderr", "--v=0", "--virtual-time-budget=3000"};
}

// Lines in which Chromium reports a message the page wrote to its console (errors included).
std::vector<std::string> consoleLines(const std::string& output) {
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < output.size()) {
    size_t end = output.find('\n', start);
    if (end == std::string::npos) end = output.size();
    std::string line = output.substr(start, end - start);
    if (line.find(":CONSOLE") != std::string::npos) lines.push_back(line);
    start = end + 1;
  }
  return lines;
}

TEST(Report, PageHasSliderCropsAndPlotsAndNoConsoleErrors) {
  if (!programAvailable(kChromium)) GTEST_SKIP() << "chromium is not installed (scripts/install-deps.sh installs it)";
  Inputs in = makeInputs();
  test::CliResult r = runCli(reportArgs(in));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // #selfcheck makes the page drive each of its controls once before it checks itself.
  std::string url = "file://" + fs::absolute(fs::path(in.out) / "index.html").string() + "#selfcheck";

  std::vector<std::string> dump = chromiumArguments(scratchDir("profile-dom"));
  dump.insert(dump.end(), {"--dump-dom", url});
  ProgramResult dom = runProgram(dump);
  ASSERT_EQ(dom.exitCode, 0) << lastLine(dom.output);
  EXPECT_EQ(consoleLines(dom.output), std::vector<std::string>{}) << "the page wrote to the console";
  EXPECT_NE(dom.output.find("ok: slider,crops,plots,players,images,controls"), std::string::npos)
      << "self-check did not pass; its line: "
      << dom.output.substr(std::min(dom.output.size(), dom.output.find("id=\"selfcheck\"")), 300);
  EXPECT_NE(dom.output.find("id=\"slider\""), std::string::npos);
  EXPECT_NE(dom.output.find("id=\"split\""), std::string::npos);
  EXPECT_NE(dom.output.find("class=\"crop\""), std::string::npos);
  EXPECT_NE(dom.output.find("id=\"plot-psnr\""), std::string::npos);
  EXPECT_NE(dom.output.find("id=\"plot-flicker\""), std::string::npos);
  // The script ran: it moved the right image's clip to the split position.
  EXPECT_NE(dom.output.find("clip-path: inset(0px 0px 0px 50%)"), std::string::npos);

  std::string screenshot = (fs::path(scratchDir("screenshot")) / "report.png").string();
  std::vector<std::string> shoot = chromiumArguments(scratchDir("profile-shot"));
  shoot.insert(shoot.end(), {"--window-size=1200,1600", "--screenshot=" + screenshot, url});
  ProgramResult shot = runProgram(shoot);
  ASSERT_EQ(shot.exitCode, 0) << lastLine(shot.output);
  Image image = readImage(screenshot);
  EXPECT_EQ(image.width, 1200);
  EXPECT_EQ(image.height, 1600);
}

}  // namespace
}  // namespace pixtrace
