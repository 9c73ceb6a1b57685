// `--json FILE` on the bench commands: every figure the tables print, as JSON a script can read
// (reference, filter, taa, eval, render and run have their own --json tests).
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pixtrace/core/files.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

nlohmann::json readJson(const std::string& path) { return nlohmann::json::parse(readTextFile(path)); }

TEST(CliJson, BenchTable1WritesEveryRowAsJson) {
  std::string dir = test::scratchDir("table1");
  std::string json = dir + "/table1.json";
  auto r = test::runCli(fmt::format(
      "bench table1 --scenes checker --size 16 --window 2 --frames 1 --quiet --out {}/out --json {}", dir, json));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json doc = readJson(json);
  EXPECT_EQ(doc["command"], "table1");
  ASSERT_EQ(doc["results"]["rows"].size(), 1u);
  const nlohmann::json& row = doc["results"]["rows"][0];
  EXPECT_EQ(row["scene"], "checker");
  EXPECT_EQ(row["width"], 16);
  EXPECT_GT(row["previous"]["secondsPerFrame"].get<double>(), 0);
  EXPECT_GT(row["full"]["samplesTracedPerPixel"].get<double>(), 0);
  EXPECT_DOUBLE_EQ(row["ratio"].get<double>(),
                   row["full"]["secondsPerFrame"].get<double>() / row["previous"]["secondsPerFrame"].get<double>());
}

TEST(CliJson, BenchPipelineWritesItsFiguresAsJson) {
  std::string dir = test::scratchDir("pipeline");
  std::string json = dir + "/pipeline.json";
  auto r = test::runCli(fmt::format(
      "bench pipeline --width 16 --height 16 --window 2 --outputs 1 --quiet --out {}/out --json {}", dir, json));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  nlohmann::json doc = readJson(json);
  EXPECT_EQ(doc["command"], "pipeline");
  const nlohmann::json& results = doc["results"];
  EXPECT_EQ(results["width"], 16);
  EXPECT_EQ(results["frames"], 3) << "window + outputs";
  EXPECT_GT(results["gbufferMegabytesPerFrame"].get<double>(), 0);
  EXPECT_GT(results["runSecondsPerFrame"].get<double>(), 0);
}

TEST(CliJson, BenchWithoutJsonWritesNoJsonFile) {
  std::string dir = test::scratchDir("nojson");
  auto r = test::runCli(fmt::format("bench table1 --scenes checker --size 8 --window 2 --frames 1 --quiet --out {}", dir));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const auto& e : fs::recursive_directory_iterator(dir)) EXPECT_NE(e.path().extension(), ".json") << e.path();
}

}  // namespace
}  // namespace pixtrace
