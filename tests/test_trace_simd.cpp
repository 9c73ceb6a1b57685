// The SIMD block tracer (trace_simd.h) against the scalar traceSample on real rendered
// frames: the same outcomes and the same TracedSample bits, in the same order.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "pixtrace/eval/bench.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/relight.h"
#include "pixtrace/filter/trace.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

using namespace pixtrace;

namespace {

// The scenes by name; "still-glossy" is checker with every object at rest, so under its
// camera pan the glossy boxes' re-shading turns on the view-change test alone.
Scene sceneNamed(const std::string& name) {
  if (name != "still-glossy") return builtinScene(name);
  Scene scene = builtinScene("checker");
  for (Object& object : scene.objects) {
    object.motion.keys.resize(1);
    object.motion.spinRate = 0;
  }
  return scene;
}

// wave-flag: a rigid ground and pole (the lanes' case), a deforming flag and the sky (both
// traced by traceSample), object boundaries inside a vector. checker: a camera pan and
// moving boxes, so lanes leave the screen and get hidden. still-glossy: see sceneNamed.
class TraceSimd : public ::testing::TestWithParam<const char*> {
 protected:
  void SetUp() override {
    std::string dir = test::scratchDir(std::string("trace-simd-") + GetParam());
    if (!std::filesystem::exists(dir + "/manifest.json"))
      renderBenchSequence(sceneNamed(GetParam()), 64, 48, 3, JitterMode::Halton, 1, dir);
    source_ = std::make_unique<DirectorySource>(dir, false);
    window_ = std::make_unique<FrameWindow>(*source_, FrameNeeds{false, true});  // both hidden tests run
    frames_ = window_->acquire({0, 2}, 2);
    const Scene& scene = source_->manifest().scene;
    geometry_ = TraceGeometry::of(scene);
    positionsT0_ = FramePositions(scene, frames_[2]->state->time);
    geometry_.positionsT0 = &positionsT0_;
    geometry_.faceNormalsT0.assign(scene.objects.size(), {});
    for (uint32_t o = 0; o < scene.objects.size(); ++o)
      if (scene.objects[o].deformer.active())
        geometry_.faceNormalsT0[o] = faceNormals(scene.meshes[scene.objects[o].mesh], positionsT0_.of(o));
  }

  std::unique_ptr<DirectorySource> source_;
  std::unique_ptr<FrameWindow> window_;
  std::vector<const LoadedFrame*> frames_;
  TraceGeometry geometry_;
  FramePositions positionsT0_;
};

struct Traced {
  TraceCounts counts;
  std::vector<TracedSample> samples;
};

template <class Trace>
Traced collect(Trace&& trace) {
  Traced t;
  t.counts = trace([&](const TracedSample& s) { t.samples.push_back(s); });
  return t;
}

}  // namespace

TEST_P(TraceSimd, BlockTracerGivesTheScalarPathsSamplesBitForBitOnEveryTarget) {
  const size_t n = frames_[0]->gbuffer.pixelCount();
  std::vector<std::string> targets = simdTargetNames();
  ASSERT_FALSE(targets.empty());
  // Re-shading with a shadow query that splits the scene, so Auto re-shades some nodes.
  const Scene& scene = source_->manifest().scene;
  ShadowQuery half = [](Vec3 p, Vec3) { return p.x > 0 ? ~0u : 0u; };
  const Relighter automatic(scene, *frames_[2]->state, positionsT0_, ReshadeMode::Auto, half);
  const Relighter always(scene, *frames_[2]->state, positionsT0_, ReshadeMode::Always, half);
  for (int target = 0; target < static_cast<int>(targets.size()); ++target)
  for (HiddenTest hidden : {HiddenTest::Nearest4, HiddenTest::Neighbourhood9})
  for (const Relighter* relighter : {static_cast<const Relighter*>(nullptr), &automatic, &always}) {
    SCOPED_TRACE(targets[target] + (relighter == &always ? " always" : relighter ? " auto" : " never"));
    pinSimdTarget(target);
    NodeTracer tracer(geometry_, *frames_[0], *frames_[2], relighter, 0, 1, hidden);
    ASSERT_TRUE(tracer.simdApplies());
    // Both paths must be exercised: the lanes for the rigid objects and misses, traceSample
    // for the rest (deformed objects) and for an odd range's tail shorter than a vector.
    const NodeTracer::SimdShare share = tracer.simdShare(0, n);
    EXPECT_GT(share.traced, n / 4);
    if (targets[target] != "SCALAR") EXPECT_LT(tracer.simdShare(5, n - 5).traced, n - 10);  // one lane leaves no tail
    // Under Auto the lanes settle most nodes' re-shading and leave the rest to the relighter
    // (the counts of re-shaded nodes below must still agree); under Always they settle none.
    if (relighter == &automatic) EXPECT_GT(share.settled, share.traced / 4);
    else EXPECT_EQ(share.settled, 0u);
    for (auto [begin, end] : {std::pair<size_t, size_t>{0, n}, {5, n - 5}}) {
      Traced scalar = collect([&](auto&& sink) { return tracer.traceScalar(begin, end, sink); });
      Traced blocks = collect([&](auto&& sink) { return tracer.traceBlocks(begin, end, sink); });
      EXPECT_EQ(blocks.counts.landed, scalar.counts.landed);
      EXPECT_EQ(blocks.counts.offscreen, scalar.counts.offscreen);
      EXPECT_EQ(blocks.counts.hidden, scalar.counts.hidden);
      EXPECT_EQ(blocks.counts.absent, scalar.counts.absent);
      EXPECT_EQ(blocks.counts.reshaded, scalar.counts.reshaded);
      if (relighter) EXPECT_GT(scalar.counts.reshaded, 0u);
      ASSERT_EQ(blocks.samples.size(), scalar.samples.size());
      ASSERT_GT(scalar.samples.size(), n / 2);
      size_t differing = 0;
      for (size_t k = 0; k < scalar.samples.size(); ++k)
        differing += std::memcmp(&blocks.samples[k], &scalar.samples[k], sizeof(TracedSample)) != 0;
      EXPECT_EQ(differing, 0u) << "of " << scalar.samples.size() << " samples";
    }
  }
  pinSimdTarget(-1);
}

TEST_P(TraceSimd, ReshadingForAChangedLightOrViewTakesTheShadowBitsItsNeighboursAgreeOn) {
  // Under Auto a node whose shadow bits t0's samples around it share is re-shaded with those
  // bits (ReshadeNeed::Lighting), so only the nodes whose shadows are in doubt ask the shadow
  // query; under Always every re-shaded node asks it.
  const size_t n = frames_[0]->gbuffer.pixelCount();
  const Scene& scene = source_->manifest().scene;
  size_t queries = 0;
  ShadowQuery counting = [&](Vec3 p, Vec3) {
    ++queries;
    return p.x > 0 ? ~0u : 0u;
  };
  for (ReshadeMode mode : {ReshadeMode::Auto, ReshadeMode::Always}) {
    SCOPED_TRACE(mode == ReshadeMode::Auto ? "auto" : "always");
    const Relighter relighter(scene, *frames_[2]->state, positionsT0_, mode, counting);
    NodeTracer tracer(geometry_, *frames_[0], *frames_[2], &relighter, 0, 1, HiddenTest::Nearest4);
    queries = 0;
    const TraceCounts counts = tracer.traceScalar(0, n, [](const TracedSample&) {});
    ASSERT_GT(counts.reshaded, 20u);
    if (mode == ReshadeMode::Always) EXPECT_EQ(queries, counts.reshaded);
    // At this size shadow boundaries cover much of the frame: a third of the nodes (checker)
    // to a half (wave-flag) settle without a query here, three quarters at 1280x720.
    else EXPECT_LT(queries, counts.reshaded - counts.reshaded / 4) << "of " << counts.reshaded << " re-shaded nodes";
    // ... but the nodes whose shadows t0's samples around dispute still ask it.
    if (mode == ReshadeMode::Auto) EXPECT_GT(queries, counts.reshaded / 10);
  }
}

TEST_P(TraceSimd, LanesPackTheBoxKernelsRecordsAsPackingTheScalarSamplesDoes) {
  // traceBoxes: the lanes give the colour, band and key of every sample that needs no
  // re-shading; the records must be the bits BoxSampleLayout::pack makes of traceScalar's.
  const size_t n = frames_[0]->gbuffer.pixelCount();
  const Scene& scene = source_->manifest().scene;
  const BoxSampleLayout layout = *BoxSampleLayout::of(64, 48, scene.objects.size());
  // Misses along the far edges whose offsets round them onto the edge (63 + (1 - 2^-24) is 64
  // in floats): pack() drops them, and so must the lanes.
  // A loaded frame holds a miss's raster position in PrimaryHits, summed as the tracers did.
  LoadedFrame& source = const_cast<LoadedFrame&>(*frames_[0]);
  const float lastBelowOne = std::nextafter(1.f, 0.f);
  for (int y = 0; y < 48; y += 3) {
    const size_t i = static_cast<size_t>(y) * 64 + 63;
    source.gbuffer.nodes[0].objectId[i] = kNone;
    source.primary.x[i] = 63.f + lastBelowOne;
    source.primary.y[i] = static_cast<float>(y) + 0.5f;
  }
  for (int x = 0; x < 64; x += 3) {
    const size_t i = 47 * 64 + static_cast<size_t>(x);
    source.gbuffer.nodes[0].objectId[i] = kNone;
    source.primary.x[i] = static_cast<float>(x) + 0.5f;
    source.primary.y[i] = 47.f + lastBelowOne;
  }
  ShadowQuery half = [](Vec3 p, Vec3) { return p.x > 0 ? ~0u : 0u; };
  const Relighter automatic(scene, *frames_[2]->state, positionsT0_, ReshadeMode::Auto, half);
  struct Packed {
    int band;
    PackedBoxSample sample;
  };
  std::vector<std::string> targets = simdTargetNames();
  for (int target = 0; target < static_cast<int>(targets.size()); ++target)
  for (const Relighter* relighter : {static_cast<const Relighter*>(nullptr), &automatic}) {
    SCOPED_TRACE(targets[target] + (relighter ? " auto" : " never"));
    pinSimdTarget(target);
    NodeTracer tracer(geometry_, *frames_[0], *frames_[2], relighter, 0, 1, HiddenTest::Nearest4);
    std::vector<Packed> scalar, lanes;
    size_t dropped = 0;
    const TraceCounts scalarCounts = tracer.traceScalar(0, n, [&](const TracedSample& s) {
      Packed p{};
      if (layout.pack(s.x, s.y, s.object, p.band, p.sample.key))
        p.sample = {s.depth, s.weight, s.r, s.g, s.b, p.sample.key}, scalar.push_back(p);
      else
        ++dropped;
    });
    EXPECT_GT(dropped, 0u) << "some edge misses must reach the far edges";
    // As the filter files them: single records, and runs of the lanes' arrays by column.
    const TraceCounts laneCounts = tracer.traceBoxes(
        0, n, layout, [&](int band, const PackedBoxSample& s) { lanes.push_back({band, s}); },
        [&](int band, const SimdTraceBlock& block, size_t from, size_t to) {
          const BoxSampleColumns c = NodeTracer::lanesColumns(block, from);
          for (size_t j = 0; j < to - from; ++j) lanes.push_back({band, {c.depth[j], c.weight[j], c.r[j], c.g[j], c.b[j], c.key[j]}});
        });
    EXPECT_EQ(laneCounts.landed, scalarCounts.landed);
    EXPECT_EQ(laneCounts.reshaded, scalarCounts.reshaded);
    ASSERT_EQ(lanes.size(), scalar.size());
    ASSERT_GT(scalar.size(), n / 2);
    size_t differing = 0;
    for (size_t k = 0; k < scalar.size(); ++k)
      differing += lanes[k].band != scalar[k].band ||
                   std::memcmp(&lanes[k].sample, &scalar[k].sample, sizeof(PackedBoxSample)) != 0;
    EXPECT_EQ(differing, 0u) << "of " << scalar.size() << " samples";
  }
  pinSimdTarget(-1);
}

TEST_P(TraceSimd, BlockTracerStandsAsideWhereItDoesNotApply) {
  // The mirror slot takes the scalar path only (beam and pencil tracing have one implementation).
  NodeTracer mirror(geometry_, *frames_[0], *frames_[2], nullptr, kMirrorSlot, 2, HiddenTest::Nearest4);
  EXPECT_FALSE(mirror.simdApplies());
  EXPECT_EQ(mirror.simdShare(0, frames_[0]->gbuffer.pixelCount()).traced, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scenes, TraceSimd, ::testing::Values("wave-flag", "checker", "still-glossy"), [](const auto& info) {
  std::string name = info.param;
  return name == "checker" ? name : name == "wave-flag" ? std::string("waveFlag") : std::string("stillGlossy");
});

TEST(TraceSimdScenes, CheckerPairHasEveryOutcome) {
  // The bit-for-bit test above covers offscreen and hidden lanes only if the pair has them.
  std::string dir = test::scratchDir("trace-simd-checker");
  if (!std::filesystem::exists(dir + "/manifest.json"))
    renderBenchSequence(builtinScene("checker"), 64, 48, 3, JitterMode::Halton, 1, dir);
  DirectorySource source(dir, false);
  FrameWindow window(source, FrameNeeds{});
  std::vector<const LoadedFrame*> frames = window.acquire({0, 2}, 2);
  TraceGeometry geometry = TraceGeometry::of(source.manifest().scene);
  NodeTracer tracer(geometry, *frames[0], *frames[2], nullptr, 0, 1, HiddenTest::Nearest4);
  TraceCounts counts = tracer.traceBlocks(0, frames[0]->gbuffer.pixelCount(), [](const TracedSample&) {});
  EXPECT_GT(counts.landed, 0u);
  EXPECT_GT(counts.offscreen, 0u);
  EXPECT_GT(counts.hidden, 0u);
}
