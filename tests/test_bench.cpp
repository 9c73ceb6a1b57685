// The bench drivers at tiny sizes: the tables have the right rows and columns, N_eq and the
// speed-up follow from synthetic numbers, and the sweep yields one row per triangle count.
// Timings are never asserted: they depend on the machine and its load.
#include <algorithm>
#include <filesystem>
#include <sstream>

#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/eval/bench.h"
#include "support/test_support.h"

namespace pixtrace {
namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> result;
  std::istringstream stream(text);
  for (std::string line; std::getline(stream, line);) result.push_back(line);
  return result;
}

size_t countOf(const std::string& text, char c) { return static_cast<size_t>(std::count(text.begin(), text.end(), c)); }

QualityCostPoint point(const std::string& scene, const std::string& method, double parameter, double seconds,
                       double psnr) {
  QualityCostPoint p;
  p.scene = scene;
  p.method = method;
  p.parameter = parameter;
  p.secondsPerFrame = seconds;
  p.psnr = psnr;
  return p;
}

std::vector<QualityCostPoint> syntheticCurve(double filterPsnr) {
  return {point("a", "ss", 1, 0.1, 20), point("a", "ss", 2, 0.2, 23), point("a", "ss", 4, 0.4, 26),
          point("a", "ss", 8, 0.8, 29), point("a", "filter", 8, 0.35, 25), point("a", "filter", 16, 0.6, filterPsnr),
          point("b", "ss", 16, 9.0, 99)};  // another scene's point must be ignored
}

TEST(BenchSpeedupRow, FindsTheSmallestRateThatMatchesTheFilter) {
  // Filter T=16: 0.6 s in total of which the G-buffer render is 0.1 s; SS 4 is the first >= 25.5 dB.
  SpeedupRow row = speedupRow("a", syntheticCurve(25.5), 16, 0.1);
  ASSERT_TRUE(row.equalQuality);
  EXPECT_EQ(row.equalQuality->parameter, 4);
  EXPECT_DOUBLE_EQ(row.filterSecondsPerFrame, 0.5);
  EXPECT_DOUBLE_EQ(row.speedUp, 0.4 / 0.6);
  EXPECT_DOUBLE_EQ(row.filterPsnr, 25.5);
}

TEST(BenchSpeedupRow, EqualPsnrCountsAsReached) {
  SpeedupRow row = speedupRow("a", syntheticCurve(26), 16, 0.1);
  ASSERT_TRUE(row.equalQuality);
  EXPECT_EQ(row.equalQuality->parameter, 4);
}

TEST(BenchSpeedupRow, BeyondTheTestedRatesGivesALowerBound) {
  SpeedupRow row = speedupRow("a", syntheticCurve(35), 16, 0.1);
  EXPECT_FALSE(row.equalQuality);
  EXPECT_EQ(row.largestSupersampling.parameter, 8);
  EXPECT_DOUBLE_EQ(row.speedUp, 0.8 / 0.6);
  std::string md = speedupMarkdown({row});
  EXPECT_NE(md.find("> 8"), std::string::npos) << md;
  EXPECT_NE(lines(speedupCsv({row})).at(1).find(",1"), std::string::npos);  // lower_bound flag
}

TEST(BenchSpeedupRow, MissingPointsAreErrors) {
  EXPECT_THROW(speedupRow("a", syntheticCurve(25), 32, 0.1), Error);  // no filter at T=32
  EXPECT_THROW(speedupRow("a", {point("a", "filter", 16, 1, 30)}, 16, 0.1), Error);  // no SS
}

TEST(BenchHelpers, OutputFramesCentreTheWidestWindow) {
  EXPECT_EQ(centredOutputFrames(16, 3), (std::vector<int>{8, 9, 10}));
  SpeedupOptions options;
  options.window = 12;
  options.filterWindows = {16, 4, 12};
  EXPECT_EQ(speedupWindows(options), (std::vector<int>{4, 12, 16}));
}

TEST(BenchHelpers, MethodSettingsMatchThePaper) {
  FilterSettings previous = previousMethodSettings(8), full = fullMethodSettings(8);
  EXPECT_EQ(previous.window, 8);
  EXPECT_EQ(previous.reshade, ReshadeMode::Never);
  EXPECT_FALSE(previous.opticalPaths);
  EXPECT_EQ(full.reshade, ReshadeMode::Auto);
  EXPECT_TRUE(full.opticalPaths);
}

TEST(BenchTable1, OneColumnPerSceneAndTheQuantitiesOfThePaper) {
  Table1Options options;
  options.scenes = {"checker", "mirror"};
  options.size = 16;
  options.window = 2;
  options.frames = 1;
  options.workDir = test::scratchDir("bench_table1");
  long ticks = 0;
  std::vector<Table1Row> rows = runTable1(options, [&] { ++ticks; });
  EXPECT_EQ(ticks, table1WorkUnits(options));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].scene, "mirror");
  EXPECT_EQ(rows[0].width, 16);
  for (const Table1Row& row : rows) {
    EXPECT_EQ(row.full.frames, 1);
    EXPECT_GT(row.full.samplesTracedPerPixel, 0);
    EXPECT_GE(row.full.reshadedFraction, 0);
    EXPECT_LE(row.full.reshadedFraction, 1);
  }
  std::vector<std::string> md = lines(table1Markdown(rows));
  ASSERT_EQ(md.size(), 8u);  // header, rule, (a), (b), ratio, resolution, re-shaded, nodes
  for (const std::string& line : md) EXPECT_EQ(countOf(line, '|'), 4u) << line;
  EXPECT_NE(md[0].find("mirror"), std::string::npos);
  EXPECT_NE(md[5].find("16×16"), std::string::npos);
  std::vector<std::string> csv = lines(table1Csv(rows));
  ASSERT_EQ(csv.size(), 3u);
  for (const std::string& line : csv) EXPECT_EQ(countOf(line, ','), 8u) << line;
}

TEST(BenchSpeedup, EveryMethodIsMeasuredOnEveryScene) {
  SpeedupOptions options;
  options.scenes = {"checker"};
  options.size = 12;
  options.window = 2;
  options.filterWindows = {};
  options.supersampling = {1, 4};
  options.referenceSpp = 16;
  options.frames = 2;
  options.repetitions = 2;  // the fastest-of loop runs
  options.workDir = test::scratchDir("bench_speedup");
  long ticks = 0;
  SpeedupResult result = runSpeedup(options, [&] { ++ticks; });
  EXPECT_EQ(ticks, speedupWorkUnits(options));
  ASSERT_EQ(result.rows.size(), 1u);
  std::vector<std::string> methods;
  for (const QualityCostPoint& p : result.points) methods.push_back(p.method);
  EXPECT_EQ(methods, (std::vector<std::string>{"1spp", "ss", "ss", "taa", "filter", "shinya93"}));
  for (const QualityCostPoint& p : result.points) EXPECT_GT(p.psnr, 5) << p.method;
  EXPECT_EQ(lines(speedupMarkdown(result.rows)).size(), 3u);
  EXPECT_EQ(lines(speedupCsv(result.rows)).size(), 2u);
  // End to end: the run's and supersampling's wall times (at 12x12 the run's marginal cost
  // may round to 0, so only its sign is checked), and no timing output left behind.
  const SpeedupRow& row = result.rows[0];
  EXPECT_GT(row.supersamplingWallSecondsPerFrame, 0);
  EXPECT_GE(row.runSecondsPerFrame, 0);
  if (row.runSecondsPerFrame > 0)
    EXPECT_DOUBLE_EQ(row.endToEndSpeedUp, row.supersamplingWallSecondsPerFrame / row.runSecondsPerFrame);
  for (const auto& entry : std::filesystem::directory_iterator(options.workDir + "/checker"))
    EXPECT_EQ(entry.path().filename().string().find("run-"), std::string::npos) << entry.path();
}

TEST(BenchComplexity, OneRowPerTriangleCount) {
  ComplexityOptions options;
  options.counts = {"1k", "10k"};
  options.size = 12;
  options.window = 2;
  options.frames = 1;
  options.supersamplingSpp = 2;
  options.workDir = test::scratchDir("bench_complexity");
  long ticks = 0;
  std::vector<ComplexityRow> rows = runComplexity(options, [&] { ++ticks; });
  EXPECT_EQ(ticks, complexityWorkUnits(options));
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].scene, "complexity-1k");
  EXPECT_LT(rows[0].triangles, rows[1].triangles);
  EXPECT_EQ(rows[1].supersamplingSpp, 2);
  EXPECT_EQ(lines(complexityMarkdown(rows)).size(), 4u);
  EXPECT_EQ(lines(complexityCsv(rows)).size(), 3u);
}

TEST(BenchPipeline, EveryRoundIsTimedAndTheProgressCountsEachUnit) {
  PipelineBenchOptions options;
  options.width = 16;
  options.height = 12;
  options.window = 2;
  options.outputs = 1;
  options.workDir = test::scratchDir("bench_pipeline");
  for (int rounds : {1, 2}) {
    options.rounds = rounds;
    long ticks = 0;
    PipelineBenchResult r = runPipelineBench(options, [&] { ++ticks; });
    EXPECT_EQ(ticks, pipelineBenchWorkUnits(options)) << rounds << " rounds";
    EXPECT_GT(r.runOverRender, 0);
    EXPECT_GT(r.renderSecondsPerFrame, 0);
    EXPECT_GT(r.runPeakRssMegabytes, 0);
  }
}

TEST(BenchErrors, BadSizesAreRejected) {
  Table1Options options;
  options.size = 0;
  options.workDir = test::scratchDir("bench_errors");
  EXPECT_THROW(runTable1(options), Error);
  ComplexityOptions complexity;
  complexity.counts = {"1k"};
  complexity.frames = 0;
  complexity.workDir = options.workDir;
  EXPECT_THROW(runComplexity(complexity), Error);
}

}  // namespace
}  // namespace pixtrace
