// Shared test helpers: scratch directories, running the CLI, and image comparison
// with a two-level tolerance (mean error plus an outlier bound).
#pragma once

#include <string>
#include <vector>

#include "pixtrace/core/image.h"

namespace pixtrace::test {

/// A fresh empty directory under the build tree, unique to the calling test.
std::string scratchDir(const std::string& name);

/// The whole content of a file (empty if it cannot be read).
std::string fileBytes(const std::string& path);

/// Result of running the pixtrace CLI.
struct CliResult {
  int exitCode = -1;
  std::string output;  ///< stdout and stderr combined.
};
/// Runs the built pixtrace binary with the given argument string (shell-quoted by the caller).
CliResult runCli(const std::string& args);
/// Runs the CLI and expects a clean failure: exit code 1 (no crash), one output line
/// holding every one of `needles`.
void expectCleanFailure(const std::string& args, const std::vector<std::string>& needles);

/// Per-pixel comparison summary in linear RGB.
struct ImageDiff {
  double meanAbsError = 0;      ///< Mean over pixels and channels of |a - b|.
  double outlierFraction = 0;   ///< Fraction of pixels whose max channel error exceeds the outlier threshold.
  double maxError = 0;
};
/// Compares two same-size images; outlierThreshold is per-channel absolute error.
ImageDiff compareImages(const Image& a, const Image& b, double outlierThreshold);

/// Two-level check: mean error <= meanTolerance and outliers <= outlierFraction. On failure
/// writes a, b and their difference as PNGs under the test output folder and returns false.
bool imagesClose(const Image& a, const Image& b, double meanTolerance, double outlierThreshold,
                 double outlierFraction, const std::string& name);

/// Path of a test asset: the project's data/ copy if it has one, else ../shared/data.
std::string sharedData(const std::string& relative);
/// True if the asset exists in either place (tests of assets the project does not carry skip without it).
bool haveSharedData(const std::string& relative);

}  // namespace pixtrace::test
