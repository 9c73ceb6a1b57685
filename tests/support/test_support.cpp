#include "support/test_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

#include <gtest/gtest.h>

namespace pixtrace::test {

std::string fileBytes(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>()};
}

std::string scratchDir(const std::string& name) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string leaf = name;
  if (info) leaf = std::string(info->test_suite_name()) + "." + info->name() + "." + name;
  std::filesystem::path dir = std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "scratch" / leaf;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

CliResult runCli(const std::string& args) {
  CliResult result;
  std::string command = std::string(PIXTRACE_CLI) + " " + args + " 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  int status = pclose(pipe);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

void expectCleanFailure(const std::string& args, const std::vector<std::string>& needles) {
  CliResult r = runCli(args);
  EXPECT_EQ(r.exitCode, 1) << "pixtrace " << args << "\n" << r.output;
  size_t lines = std::count(r.output.begin(), r.output.end(), '\n');
  EXPECT_EQ(lines, 1u) << r.output;
  for (const std::string& needle : needles)
    EXPECT_NE(r.output.find(needle), std::string::npos) << "expected '" << needle << "' in: " << r.output;
}

ImageDiff compareImages(const Image& a, const Image& b, double outlierThreshold) {
  ImageDiff d;
  if (a.width != b.width || a.height != b.height) {
    d.meanAbsError = d.maxError = INFINITY;
    d.outlierFraction = 1;
    return d;
  }
  size_t outliers = 0;
  double sum = 0;
  for (size_t i = 0; i < a.pixelCount(); ++i) {
    double worst = 0;
    for (int c = 0; c < 3; ++c) {
      double e = std::abs(a.rgba[4 * i + c] - b.rgba[4 * i + c]);
      sum += e;
      worst = std::max(worst, e);
    }
    d.maxError = std::max(d.maxError, worst);
    if (worst > outlierThreshold) ++outliers;
  }
  d.meanAbsError = sum / (3.0 * a.pixelCount());
  d.outlierFraction = static_cast<double>(outliers) / a.pixelCount();
  return d;
}

bool imagesClose(const Image& a, const Image& b, double meanTolerance, double outlierThreshold,
                 double outlierFraction, const std::string& name) {
  ImageDiff d = compareImages(a, b, outlierThreshold);
  bool ok = d.meanAbsError <= meanTolerance && d.outlierFraction <= outlierFraction;
  if (!ok) {
    std::filesystem::path dir = std::filesystem::path(PIXTRACE_TEST_OUTPUT_DIR) / "failures";
    std::filesystem::create_directories(dir);
    writePng((dir / (name + "_a.png")).string(), a);
    writePng((dir / (name + "_b.png")).string(), b);
    if (a.width == b.width && a.height == b.height) {
      Image diff(a.width, a.height);
      for (size_t i = 0; i < a.rgba.size(); ++i) diff.rgba[i] = std::abs(a.rgba[i] - b.rgba[i]) * 4.f;
      writePng((dir / (name + "_diff.png")).string(), diff);
    }
    ADD_FAILURE() << name << ": mean error " << d.meanAbsError << " (tolerance " << meanTolerance
                  << "), outliers " << d.outlierFraction << " (allowed " << outlierFraction
                  << "); images written to " << dir;
  }
  return ok;
}

std::string sharedData(const std::string& relative) {
  // The project's own copies (data/, with their licences) first, then the shared data set
  // beside the checkout; a missing file is reported by the caller's loader.
  for (const std::filesystem::path root : {std::filesystem::path(PIXTRACE_SOURCE_DIR) / "data",
                                           std::filesystem::path(PIXTRACE_SHARED_DIR) / "data"}) {
    std::filesystem::path candidate = root / relative;
    if (std::filesystem::exists(candidate)) return candidate.string();
  }
  return (std::filesystem::path(PIXTRACE_SHARED_DIR) / "data" / relative).string();
}

bool haveSharedData(const std::string& relative) { return std::filesystem::exists(sharedData(relative)); }

}  // namespace pixtrace::test
