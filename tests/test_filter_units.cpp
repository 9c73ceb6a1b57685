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

// Splats one sample per frame, on a 4x4 grid of sub-pixel positions over 16 frames, into
// pixel `px` of a one-row buffer, choosing the surface by the position: `front` where
// x - px < edge, `back` elsewhere.
void splatEdge(FlowBuffer& flows, int px, float edge) {
  for (int f = 0; f < 16; ++f) {
    float sx = (f % 4 + 0.5f) / 4, sy = (f / 4 + 0.5f) / 4;
    bool front = sx < edge;
    flows.splat(kernelFootprint(FilterKernel::Box, px + sx, sy), 1.f, front ? 1 : 2, front ? 2.f : 10.f,
                front ? Vec3{1, 0, 0} : Vec3{0, 0, 1}, f, 0, 1);
  }
}

TEST(Flow, FrontFlowCoverageBlendsAnEdgePixel) {
  // 16 frames. Pixel 0 lies inside a front object; pixel 1 is on its edge, which covers its
  // left half; pixel 2 shows only the background. Expected at pixel 1: half and half.
  FlowBuffer flows;
  flows.reset(3, 1, 16, 4, 0.03f);
  splatEdge(flows, 0, 1.f);
  splatEdge(flows, 1, 0.5f);
  splatEdge(flows, 2, 0.f);
  Image colour, coverage;
  flows.resolve(blank(3, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(1, 0).x, 0.5f, 1e-5f);
  EXPECT_NEAR(colour.rgb(1, 0).z, 0.5f, 1e-5f);
  EXPECT_FLOAT_EQ(coverage.rgb(1, 0).y, 2.f);  // two flows
  EXPECT_NEAR(colour.rgb(0, 0).x, 1.f, 1e-6f);
  EXPECT_NEAR(colour.rgb(2, 0).z, 1.f, 1e-6f);
}

TEST(Flow, ResetForgetsTheLastFramesFlowsWithoutClearingTheCells) {
  // Cells are emptied lazily (an epoch stamp): a second output frame must see only its own
  // samples, not a surface the first frame left in the same pixel.
  FlowBuffer flows;
  flows.reset(2, 1, 1, 4, 0.03f);
  flows.splatBox(0.5f, 0.5f, 1.f, 1, 2.f, {1, 0, 0}, 0);
  Image colour, coverage;
  flows.resolve(blank(2, 1), colour, coverage);
  ASSERT_NEAR(colour.rgb(0, 0).x, 1.f, 1e-6f);
  flows.reset(2, 1, 1, 4, 0.03f);
  flows.splatBox(0.5f, 0.5f, 1.f, 2, 5.f, {0, 1, 0}, 0);
  flows.resolve(blank(2, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 0.f, 1e-6f) << "the first frame's red surface is gone";
  EXPECT_NEAR(colour.rgb(0, 0).y, 1.f, 1e-6f);
  EXPECT_EQ(coverage.rgb(0, 0).y, 1.f) << "one flow in the pixel";
  EXPECT_EQ(coverage.rgb(1, 0).y, 0.f) << "the untouched pixel holds no flow";
}

TEST(Flow, QuadrantsWeighAClumpOfSamplesLikeOneStratum) {
  // One surface: three samples of value 1 clumped in the top-left quadrant and one sample
  // of value 0 in each other quadrant. A plain mean gives 3/6 = 0.5; post-stratified, the
  // quadrant means (1, 0, 0, 0) average to 0.25, as a stratified estimate of the pixel.
  FlowBuffer flows;
  flows.reset(1, 1, 6, 4, 0.03f);
  const float positions[6][2] = {{0.1f, 0.1f}, {0.2f, 0.3f}, {0.3f, 0.2f}, {0.7f, 0.2f}, {0.2f, 0.7f}, {0.8f, 0.8f}};
  for (int s = 0; s < 6; ++s) {
    float value = s < 3 ? 1.f : 0.f;
    flows.splat(kernelFootprint(FilterKernel::Box, positions[s][0], positions[s][1]), 1.f, 7, 3.f,
                {value, value, value}, s, 0, 1);
  }
  Image colour, coverage;
  flows.resolve(blank(1, 1), colour, coverage);
  EXPECT_NEAR(colour.rgb(0, 0).x, 0.25f, 1e-6f);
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
