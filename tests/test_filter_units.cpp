// Pieces of the pixel-tracing filter checked against exact answers: kernel weights and
// the occluding-flow blend.
#include <cmath>

#include <gtest/gtest.h>

#include "pixtrace/core/random.h"
#include "pixtrace/filter/flows.h"

using namespace pixtrace;

TEST(Kernel, EveryKernelIntegratesToOneAtAnyPosition) {
  Rng rng(7);
  for (FilterKernel k : {FilterKernel::Box, FilterKernel::Tent, FilterKernel::Gaussian}) {
    for (int trial = 0; trial < 200; ++trial) {
      float x = 10 + rng.uniform() * 5, y = 10 + rng.uniform() * 5;
      KernelFootprint f = kernelFootprint(k, x, y);
      double sum = 0;
      for (int j = 0; j < f.size; ++j)
        for (int i = 0; i < f.size; ++i) sum += f.wx[i] * f.wy[j];
      // The Gaussian is truncated at 3 sigma (1.5 px): its mass there is erf(3/sqrt2)^2 = 0.9946.
      double tolerance = k == FilterKernel::Gaussian ? 6e-3 : 1e-5;
      EXPECT_NEAR(sum, 1.0, tolerance) << static_cast<int>(k) << " at " << x << "," << y;
    }
  }
}

TEST(Kernel, BoxTouchesOnlyThePixelContainingTheSample) {
  KernelFootprint f = kernelFootprint(FilterKernel::Box, 3.99f, 7.01f);
  EXPECT_EQ(f.x0, 3);
  EXPECT_EQ(f.y0, 7);
  EXPECT_EQ(f.size, 1);
}

TEST(Kernel, TentWeightsFollowDistanceToPixelCentres) {
  KernelFootprint f = kernelFootprint(FilterKernel::Tent, 5.75f, 2.5f);
  EXPECT_EQ(f.x0, 5);
  EXPECT_NEAR(f.wx[0], 0.75f, 1e-6f);  // pixel 5's centre is 0.25 away
  EXPECT_NEAR(f.wx[1], 0.25f, 1e-6f);
  EXPECT_NEAR(f.wy[0], 1.0f, 1e-6f);   // exactly on row 2's centre
}

namespace {
Image blank(int w, int h) { return Image(w, h); }

// Splats `count` box samples of one surface, spread evenly over the left `fraction` of
// pixel (0,0), each with density 1.
void splatCoverage(FlowBuffer& flows, uint32_t object, float depth, Vec3 colour, float fraction, int count) {
  for (int i = 0; i < count; ++i) {
    float x = fraction * (i + 0.5f) / count;
    flows.splat(kernelFootprint(FilterKernel::Box, x, 0.5f), 1.f, object, depth, colour, 0, 1);
  }
}
}  // namespace

TEST(Flow, FrontFlowCoverageBlendsAnEdgePixel) {
  // 16 frames: the front object covers the left 25% of the pixel in every frame (4 of 16
  // samples land in it per the area), the background object fills the whole pixel in the
  // frames where it is visible. Expected: 0.25 front + 0.75 back.
  FlowBuffer flows;
  flows.reset(1, 1, 4, 0.03f);
  splatCoverage(flows, 1, 2.f, {1, 0, 0}, 1.f, 4);     // front: 4 samples of weight 1 -> coverage 4/16
  splatCoverage(flows, 2, 10.f, {0, 0, 1}, 1.f, 16);   // background seen through the other 75%
  Image colour, coverage;
  flows.resolve(16.f, blank(1, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 0.25f, 1e-5f);
  EXPECT_NEAR(colour.rgb(0, 0).z, 0.75f, 1e-5f);
  EXPECT_FLOAT_EQ(coverage.rgb(0, 0).y, 2.f);  // two flows
}

TEST(Flow, FullyCoveringFrontHidesWhatIsBehind) {
  FlowBuffer flows;
  flows.reset(1, 1, 4, 0.03f);
  splatCoverage(flows, 2, 10.f, {0, 0, 1}, 1.f, 8);   // a surface behind, seen in other frames
  splatCoverage(flows, 1, 2.f, {1, 0, 0}, 1.f, 16);   // the front covers the pixel in all 16 frames
  Image colour, coverage;
  flows.resolve(16.f, blank(1, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 1.f, 1e-6f);
  EXPECT_NEAR(colour.rgb(0, 0).z, 0.f, 1e-6f);
}

TEST(Flow, SameObjectAtSimilarDepthIsOneFlow) {
  FlowBuffer flows;
  flows.reset(1, 1, 4, 0.03f);
  flows.splat(kernelFootprint(FilterKernel::Box, 0.2f, 0.5f), 1.f, 3, 5.00f, {1, 1, 1}, 0, 1);
  flows.splat(kernelFootprint(FilterKernel::Box, 0.7f, 0.5f), 1.f, 3, 5.05f, {0, 0, 0}, 0, 1);
  Image colour, coverage;
  flows.resolve(2.f, blank(1, 1), colour, coverage);
  EXPECT_FLOAT_EQ(coverage.rgb(0, 0).y, 1.f);
  EXPECT_NEAR(colour.rgb(0, 0).x, 0.5f, 1e-6f);  // the flow's normalised mean
}

TEST(Flow, EmptyPixelTakesTheFallback) {
  FlowBuffer flows;
  flows.reset(2, 1, 4, 0.03f);
  Image fallback(2, 1);
  fallback.set(1, 0, {0.3f, 0.4f, 0.5f});
  Image colour, coverage;
  flows.resolve(4.f, fallback, colour, coverage);
  EXPECT_FLOAT_EQ(colour.rgb(1, 0).y, 0.4f);
}
