// The exit codes the top-level --help documents, as the real binary returns them.
#include <gtest/gtest.h>

#include "support/test_support.h"

namespace pixtrace {
namespace {

using test::runCli;

TEST(CliExitCodes, TopLevelHelpListsThem) {
  test::CliResult r = runCli("--help");
  EXPECT_EQ(r.exitCode, 0);
  for (const char* line : {"Exit codes:", "0        success", "1        bad input or output", "2        internal error",
                           "106 missing option", "109 unexpected argument"})
    EXPECT_NE(r.output.find(line), std::string::npos) << line << " in:\n" << r.output;
}

TEST(CliExitCodes, EachKindOfFailureHasItsDocumentedCode) {
  EXPECT_EQ(runCli("--version").exitCode, 0);
  EXPECT_EQ(runCli("taa /nonexistent-sequence --out /tmp/pixtrace-never-written").exitCode, 1);
  EXPECT_EQ(runCli("taa x --out y --alpha 7").exitCode, 105);
  for (const char* edgeRays : {"5", "-4", "81", "x"}) {  // not a square from 0 to 64
    test::CliResult r = runCli(std::string("filter x --out y --edge-rays ") + edgeRays);
    EXPECT_EQ(r.exitCode, 105) << edgeRays;
    EXPECT_NE(r.output.find("--edge-rays"), std::string::npos) << r.output;
  }
  for (const char* topUp : {"1.5", "-0.1", "x"}) {  // a share of the window
    test::CliResult r = runCli(std::string("filter x --out y --top-up ") + topUp);
    EXPECT_EQ(r.exitCode, 105) << topUp;
    EXPECT_NE(r.output.find("--top-up"), std::string::npos) << r.output;
  }
  EXPECT_EQ(runCli("taa x").exitCode, 106);
  EXPECT_EQ(runCli("").exitCode, 106);
  EXPECT_EQ(runCli("taa x --out y --no-such-option").exitCode, 109);
}

}  // namespace
}  // namespace pixtrace
