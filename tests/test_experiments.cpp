// Experiment helpers: x-t slices, the exact box filter of the Fresnel pattern, and the
// quality-against-cost tables (N_eq and speed-up).
#include <cmath>

#include <gtest/gtest.h>

#include "pixtrace/core/error.h"
#include "pixtrace/eval/experiments.h"

namespace pixtrace {
namespace {

TEST(XtSlice, StacksTheChosenRowOfEachFrame) {
  std::vector<Image> frames;
  for (int t = 0; t < 3; ++t) {
    Image frame(4, 2);
    for (int x = 0; x < 4; ++x) {
      frame.set(x, 0, Vec3(-1.f));
      frame.set(x, 1, Vec3(10.f * t + x));
    }
    frames.push_back(frame);
  }
  Image xt = xtSlice(frames, 1);
  ASSERT_EQ(xt.width, 4);
  ASSERT_EQ(xt.height, 3);
  for (int t = 0; t < 3; ++t)
    for (int x = 0; x < 4; ++x) EXPECT_EQ(xt.rgb(x, t).x, 10.f * t + x);
  EXPECT_THROW(xtSlice(frames, 2), Error);
  frames[1] = Image(5, 2);
  EXPECT_THROW(xtSlice(frames, 0), Error);
}

// Reference mean of sin(k s^2) over [s0, s1] by a midpoint rule with 2 million steps: its error
// is below (h^2 / 24) max|f''| ~ 1e-9 for the arguments used here.
double bruteForceAverage(double k, double s0, double s1) {
  const int n = 2000000;
  double h = (s1 - s0) / n, sum = 0;
  for (int i = 0; i < n; ++i) {
    double s = s0 + (i + 0.5) * h;
    sum += std::sin(k * s * s);
  }
  return sum / n;
}

TEST(FresnelBoxAverage, MatchesBruteForceIntegration) {
  // Slow (k s^2 < 1), a few periods, and about 30 periods inside one interval.
  for (auto [k, s0, s1] : {std::tuple{1.0, 0.0, 0.5}, {25000.0, 0.01, 0.02}, {25000.0, 0.1, 0.11}, {25000.0, -0.03, 0.02}}) {
    EXPECT_NEAR(fresnelBoxAverage(k, s0, s1), bruteForceAverage(k, s0, s1), 1e-8) << k << " " << s0 << " " << s1;
  }
}

TEST(FresnelBoxAverage, ApproachesTheFresnelIntegralLimit) {
  // The integral of sin(k s^2) over [0, inf) is sqrt(pi / (8k)); the tail beyond S is bounded by
  // 1 / (k S), so for k = 1e4 and S = 1 the mean times S is within 1e-4 of the limit.
  const double k = 1e4;
  EXPECT_NEAR(fresnelBoxAverage(k, 0, 1), std::sqrt(M_PI / (8 * k)), 1e-4);
  EXPECT_NEAR(fresnelBoxAverage(k, 0.3, 0.3), std::sin(k * 0.09), 1e-12);  // empty interval: point value
}

QualityCostPoint point(const std::string& method, double parameter, double seconds, double psnr) {
  QualityCostPoint p;
  p.scene = "checker";
  p.method = method;
  p.parameter = parameter;
  p.secondsPerFrame = seconds;
  p.psnr = psnr;
  p.ssim = 0.9;
  return p;
}

TEST(QualityCost, EqualQualityIsTheSmallestSppAtOrAboveTheTarget) {
  std::vector<QualityCostPoint> ss = {point("ss", 16, 1.6, 31), point("ss", 4, 0.4, 27), point("ss", 64, 6.4, 35),
                                      point("ss", 8, 0.8, 29)};
  auto eq = equalQualitySupersampling(ss, 30.5);
  ASSERT_TRUE(eq);
  EXPECT_EQ(eq->parameter, 16);
  EXPECT_EQ(equalQualitySupersampling(ss, 29)->parameter, 8);  // "at or above": equal counts
  EXPECT_FALSE(equalQualitySupersampling(ss, 40));
  // 1.6 s of supersampling against 0.1 s G-buffer + 0.3 s filter: 4x.
  EXPECT_DOUBLE_EQ(speedUp(*eq, 0.1, 0.3), 4.0);
}

TEST(QualityCost, CsvAndMarkdownHaveOneRowPerPoint) {
  std::vector<QualityCostPoint> points = {point("filter", 16, 0.25, 32.5), point("ss, stratified", 64, 6.4, INFINITY)};
  points[0].flickerBandEnergy = 0.00125;
  std::string csv = qualityCostCsv(points);
  EXPECT_EQ(csv,
            "scene,method,parameter,seconds_per_frame,psnr,ssim,flicker_change,flicker_band_energy\n"
            "checker,filter,16,0.25,32.5,0.900000,,0.00125\n"
            "checker,\"ss, stratified\",64,6.4,,0.900000,,\n");
  std::string md = qualityCostMarkdown(points);
  EXPECT_NE(md.find("| checker | filter | 16 | 0.25 | 32.50 | 0.9000 | - | 0.00125 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| inf |"), std::string::npos) << md;
}

}  // namespace
}  // namespace pixtrace
