// The memory budget (issue 13): the filter's peak memory is estimated from the manifest and
// settings before any frame is read, the estimate tracks what a run really takes, and a run
// over the limit is refused with the figures before it writes anything.
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/memory.h"
#include "pixtrace/filter/filter.h"
#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/memory_estimate.h"
#include "support/test_support.h"

using namespace pixtrace;
namespace fs = std::filesystem;

namespace {

std::string renderSequence(const std::string& scene, int size, int frames) {
  std::string dir = test::scratchDir(scene + "-budget") + "/gbuffer";
  auto r = test::runCli(fmt::format("render {} --frames 0:{} --width {} --height {} --quiet --out {}", scene, frames,
                                    size, size, dir));
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

long residentBytesNow() {
  std::ifstream statm("/proc/self/statm");
  long pages = 0, resident = 0;
  statm >> pages >> resident;
  return resident * sysconf(_SC_PAGESIZE);
}

}  // namespace

TEST(MemoryEstimate, GrowsWithTheWindowAndThePixels) {
  Manifest m;
  m.width = 100;
  m.height = 50;
  m.frames.resize(64);
  FilterSettings s;
  s.reshade = ReshadeMode::Never;
  s.window = 8;
  MemoryEstimate small = estimateFilterMemory(m, s);
  s.window = 16;
  MemoryEstimate longer = estimateFilterMemory(m, s);
  EXPECT_EQ(longer.frames, 16);
  EXPECT_EQ(longer.total() - small.total(), 8 * small.frameBytes + (longer.workBytes - small.workBytes));
  EXPECT_GT(longer.workBytes, small.workBytes) << "the samples filed across regions grow with the window";
  EXPECT_GE(small.flowBytes, size_t(100 * 50) * sizeof(FlowCell));
  s.strata = SubpixelStrata::Fine;
  EXPECT_EQ(estimateFilterMemory(m, s).flowBytes - small.flowBytes, size_t(100 * 50) * kMaxFlows * kFineStrata * 16)
      << "4x4 strata keep per-stratum sums";
  s.strata = SubpixelStrata::Quadrants;
  EXPECT_EQ(estimateFilterMemory(m, s, 3).frames, 19) << "frames held ahead count";
  m.width = 200;
  EXPECT_EQ(estimateFilterMemory(m, s).frameBytes, 2 * longer.frameBytes);
}

TEST(MemoryEstimate, MemorySizesParseWithUnitsAndRejectTheRest) {
  EXPECT_EQ(parseMemorySize("512M").value(), size_t(512) << 20);
  EXPECT_EQ(parseMemorySize("1.5G").value(), size_t(3) << 29);
  EXPECT_EQ(parseMemorySize("none").value(), size_t(0));
  EXPECT_GT(parseMemorySize("auto").value(), size_t(0)) << "MemAvailable is readable here";
  for (const char* bad : {"", "4x", "G", "-1G", "1e30T", "nan"}) EXPECT_FALSE(parseMemorySize(bad)) << bad;
}

TEST(MemoryEstimate, TracksTheMeasuredPeakOfAFilterRun) {
  std::string dir = renderSequence("glass", 160, 17);
  long before = residentBytesNow();
  PixelTracingFilter filter(dir);
  FilterSettings s;
  s.window = 16;
  filter.setSettings(s);
  filter.commit();
  MemoryEstimate estimate = estimateFilterMemory(filter.manifest(), filter.settings());
  filter.execute(8);
  double used = static_cast<double>(peakResidentBytes() - before);
  RecordProperty("estimate_mb", fmt::format("{:.1f}", estimate.total() / 1e6));
  RecordProperty("measured_mb", fmt::format("{:.1f}", used / 1e6));
  // The estimate leaves out the allocator's rounding and the scene's own data: it should be
  // within a factor of 1.5 either way (measured 351 MB against 359 MB).
  EXPECT_GT(estimate.total(), used / 1.5) << estimate.describe() << " measured " << used / 1e6 << " MB";
  EXPECT_LT(estimate.total(), used * 1.5) << estimate.describe() << " measured " << used / 1e6 << " MB";
}

TEST(MemoryBudget, AFilterOverTheLimitIsRefusedBeforeWritingAnything) {
  std::string dir = renderSequence("checker", 32, 4);
  std::string out = test::scratchDir("budget-refused") + "/out";
  test::expectCleanFailure(fmt::format("filter {} --max-memory 64K --out {}", dir, out),
                           {dir, "memory limit", "--max-memory", "G-buffer frames"});
  EXPECT_FALSE(fs::exists(out)) << "refused before the output directory was made";
  auto ok = test::runCli(fmt::format("filter {} --max-memory 1G --quiet --out {}", dir, out));
  EXPECT_EQ(ok.exitCode, 0) << ok.output;
}

TEST(MemoryBudget, ABadLimitIsACommandLineError) {
  auto r = test::runCli("filter nowhere --max-memory 4x --out nowhere-out");
  EXPECT_EQ(r.exitCode, 105) << r.output;
  EXPECT_NE(r.output.find("--max-memory"), std::string::npos) << r.output;
}

TEST(MemoryBudget, ARunOverTheLimitIsRefusedBeforeWritingAnything) {
  std::string out = test::scratchDir("budget-run-refused") + "/out";
  test::expectCleanFailure(fmt::format("run checker --frames 0:4 --width 32 --height 32 --max-memory 64K --out {}", out),
                           {out, "memory limit", "--max-memory"});
  EXPECT_FALSE(fs::exists(out)) << "refused before the output directory was made";
}
