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
      EXPECT_NEAR(sum, 1.0, 1e-5) << static_cast<int>(k) << " at " << x << "," << y;
    }
  }
}

TEST(Kernel, RowsAgreeWithTheFootprint) {
  Rng rng(11);
  for (FilterKernel k : {FilterKernel::Box, FilterKernel::Tent, FilterKernel::Gaussian})
    for (int trial = 0; trial < 500; ++trial) {
      float y = rng.uniform() * 20 - 2;
      KernelFootprint f = kernelFootprint(k, 3.3f, y);
      auto [first, last] = kernelRows(k, y);
      EXPECT_EQ(first, f.y0) << y;
      EXPECT_EQ(last, f.y0 + f.size - 1) << y;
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

// Splats one sample per frame for frames [first, first + count) at raster (x, 0.5) of a
// one-row buffer, with density 1.
void splatFrames(FlowBuffer& flows, uint32_t object, float depth, Vec3 colour, float x, int first, int count) {
  for (int f = first; f < first + count; ++f)
    flows.splat(kernelFootprint(FilterKernel::Box, x, 0.5f), 1.f, object, depth, colour, f, 0, 1);
}
}  // namespace

TEST(Flow, FrontFlowCoverageBlendsAnEdgePixel) {
  // 16 frames. Pixel 0 lies inside a front object that is seen in all 16 frames; pixel 1 is
  // on its edge: the object covers a quarter of it, so 4 of the 16 frames put a sample of
  // the object there. The background fills pixel 1 in the frames where it is uncovered.
  // Expected at pixel 1: 0.25 front + 0.75 background.
  FlowBuffer flows;
  flows.reset(2, 1, 16, 4, 0.03f);
  splatFrames(flows, 1, 2.f, {1, 0, 0}, 0.5f, 0, 16);
  for (int f : {1, 5, 9, 13}) splatFrames(flows, 1, 2.f, {1, 0, 0}, 1.1f, f, 1);
  splatFrames(flows, 2, 10.f, {0, 0, 1}, 1.6f, 0, 12);  // occluded by the moving front in 4 frames
  Image colour, coverage;
  flows.resolve(blank(2, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(1, 0).x, 0.25f, 1e-5f);
  EXPECT_NEAR(colour.rgb(1, 0).z, 0.75f, 1e-5f);
  EXPECT_FLOAT_EQ(coverage.rgb(1, 0).y, 2.f);  // two flows
}

TEST(Flow, FramesWhereASurfaceWasNotSeenDoNotCountAgainstIt) {
  // The front object was off screen in the first 8 of 16 frames and covers pixel 0 fully
  // in the other 8; the background was seen in all 16. The object must still hide it.
  FlowBuffer flows;
  flows.reset(1, 1, 16, 4, 0.03f);
  splatFrames(flows, 2, 10.f, {0, 0, 1}, 0.5f, 0, 8);
  splatFrames(flows, 1, 2.f, {1, 0, 0}, 0.5f, 8, 8);
  Image colour, coverage;
  flows.resolve(blank(1, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 1.f, 1e-6f);
  EXPECT_NEAR(colour.rgb(0, 0).z, 0.f, 1e-6f);
}

TEST(Flow, FullyCoveringFrontHidesWhatIsBehind) {
  FlowBuffer flows;
  flows.reset(1, 1, 16, 4, 0.03f);
  splatFrames(flows, 2, 10.f, {0, 0, 1}, 0.5f, 0, 8);   // a surface behind, seen in some frames
  splatFrames(flows, 1, 2.f, {1, 0, 0}, 0.5f, 0, 16);   // the front covers the pixel in all 16 frames
  Image colour, coverage;
  flows.resolve(blank(1, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 1.f, 1e-6f);
  EXPECT_NEAR(colour.rgb(0, 0).z, 0.f, 1e-6f);
}

TEST(Flow, SameObjectAtSimilarDepthIsOneFlow) {
  FlowBuffer flows;
  flows.reset(1, 1, 2, 4, 0.03f);
  flows.splat(kernelFootprint(FilterKernel::Box, 0.2f, 0.5f), 1.f, 3, 5.00f, {1, 1, 1}, 0, 0, 1);
  flows.splat(kernelFootprint(FilterKernel::Box, 0.7f, 0.5f), 1.f, 3, 5.05f, {0, 0, 0}, 1, 0, 1);
  Image colour, coverage;
  flows.resolve(blank(1, 1), colour, coverage);
  EXPECT_FLOAT_EQ(coverage.rgb(0, 0).y, 1.f);
  EXPECT_NEAR(colour.rgb(0, 0).x, 0.5f, 1e-6f);  // the flow's normalised mean
}

TEST(Flow, EmptyPixelTakesTheFallback) {
  FlowBuffer flows;
  flows.reset(2, 1, 4, 4, 0.03f);
  Image fallback(2, 1);
  fallback.set(1, 0, {0.3f, 0.4f, 0.5f});
  Image colour, coverage;
  flows.resolve(fallback, colour, coverage);
  EXPECT_FLOAT_EQ(colour.rgb(1, 0).y, 0.4f);
}
