// The filter's sample lists (filter/sample_lists.h): blocks of one pool, recycled between
// gathers, so the storage is what one gather lands plus at most a block per list; and the
// box kernel's packed samples (flows.h), which must splat exactly what their floats would.
#include <cstring>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/sample_lists.h"
#include "pixtrace/filter/trace.h"

using namespace pixtrace;

namespace {

TracedSample numbered(size_t k) {
  return {static_cast<float>(k), 0.5f, 1.f, 1.f, 0.f, 0.f, 0.f, static_cast<uint32_t>(k)};
}

// The samples of `list` in the order forEachRun hands them.
std::vector<uint32_t> objectsOf(const SampleList& list) {
  std::vector<uint32_t> objects;
  list.forEachRun<TracedSample>([&](const TracedSample* s, size_t n) {
    for (size_t k = 0; k < n; ++k) objects.push_back(s[k].object);
  });
  return objects;
}

}  // namespace

TEST(SampleLists, AListHandsBackItsSamplesInPushOrderAcrossBlocks) {
  SampleBlockPool pool;
  SampleList a, b;
  const size_t count = 3 * SampleList::kPerBlock<TracedSample> + 7;
  for (size_t k = 0; k < count; ++k) {  // interleaved, so the two lists' blocks alternate in the pool
    a.push(numbered(k), pool);
    b.push(numbered(count + k), pool);
  }
  EXPECT_EQ(a.size<TracedSample>(), count);
  std::vector<uint32_t> objects = objectsOf(a);
  ASSERT_EQ(objects.size(), count);
  for (size_t k = 0; k < count; ++k) ASSERT_EQ(objects[k], k) << "sample " << k;
  EXPECT_EQ(objectsOf(b).front(), count);
  a.clear();
  EXPECT_EQ(a.size<TracedSample>(), 0u);
  EXPECT_TRUE(objectsOf(a).empty());
}

TEST(SampleLists, ARecycledPoolServesTheNextGatherWithoutGrowing) {
  SampleBlockPool pool;
  std::vector<SampleList> lists(5);
  size_t firstBytes = 0;
  for (int gather = 0; gather < 10; ++gather) {
    pool.recycle();
    // Each gather lands the same number of samples, but spread over other lists, as a moving
    // scene spreads a region's filed samples over other bands from frame to frame.
    for (auto& list : lists) list.clear();
    for (size_t k = 0; k < 4 * SampleList::kPerBlock<TracedSample>; ++k) lists[(gather + k % 2) % lists.size()].push(numbered(k), pool);
    if (gather == 0) firstBytes = pool.bytes();
  }
  EXPECT_EQ(firstBytes, 4 * kSampleBlockBytes);
  EXPECT_EQ(pool.bytes(), firstBytes) << "the pool holds one gather's samples, not every list's largest";
}

// The lanes file runs of their arrays by column, the scalar path one record at a time: runs of
// every length, mixed with single pushes and crossing block ends, must hand back every field of
// every sample in push order.
TEST(BoxSampleLists, RunsFiledByColumnHandBackEveryFieldInPushOrderAcrossBlocks) {
  SampleBlockPool pool;
  BoxSampleList list;
  auto record = [](size_t k) {
    const float f = static_cast<float>(k);
    return PackedBoxSample{f, f + 0.25f, f + 0.5f, f + 0.75f, -f, static_cast<uint32_t>(3 * k + 1)};
  };
  const size_t perBlock = BoxSampleList::kPerBlock;
  std::vector<PackedBoxSample> pushed;
  // The second run ends exactly on the first block's end; later ones cross block ends.
  for (size_t length : {size_t(1), perBlock - 2, size_t(3), perBlock, 2 * perBlock + 5, size_t(0), size_t(2)}) {
    std::vector<PackedBoxSample> run;
    for (size_t j = 0; j < length; ++j) run.push_back(record(pushed.size() + j));
    std::vector<float> depth, weight, r, g, b;
    std::vector<uint32_t> key;
    for (const PackedBoxSample& s : run) {
      depth.push_back(s.depth), weight.push_back(s.weight), r.push_back(s.r), g.push_back(s.g), b.push_back(s.b);
      key.push_back(s.key);
    }
    list.pushColumns(length, {depth.data(), weight.data(), r.data(), g.data(), b.data(), key.data()}, pool);
    pushed.insert(pushed.end(), run.begin(), run.end());
    pushed.push_back(record(pushed.size()));  // a single push between runs, as a re-shaded sample is
    list.push(pushed.back(), pool);
  }
  EXPECT_EQ(list.size(), pushed.size());
  std::vector<PackedBoxSample> handed;
  list.forEachRun([&](const BoxSampleColumns& s, size_t n) {
    for (size_t k = 0; k < n; ++k) handed.push_back({s.depth[k], s.weight[k], s.r[k], s.g[k], s.b[k], s.key[k]});
  });
  ASSERT_EQ(handed.size(), pushed.size());
  for (size_t k = 0; k < pushed.size(); ++k)
    ASSERT_EQ(std::memcmp(&handed[k], &pushed[k], sizeof(PackedBoxSample)), 0) << "sample " << k;
  EXPECT_EQ(pool.bytes(), (pushed.size() + perBlock - 1) / perBlock * kSampleBlockBytes) << "full blocks but the last";
  list.clear();
  EXPECT_EQ(list.size(), 0u);
  list.push(record(7), pool);  // a cleared list starts a block of its own
  list.forEachRun([&](const BoxSampleColumns& s, size_t n) {
    ASSERT_EQ(n, 1u);
    EXPECT_EQ(s.key[0], record(7).key);
  });
}

TEST(PackedBoxSamples, SplatTheSameSumsBitForBitAsTheFloatsTheyPack) {
  // Two surfaces and the background at random sub-pixel positions over two bands, in the 4x4
  // mode so every stratum's own sums are compared; one sample sits on the far edge (dropped).
  const int width = 13, height = 11, frames = 3;
  const uint32_t objects = 3;
  std::optional<BoxSampleLayout> layout = BoxSampleLayout::of(width, height, objects);
  ASSERT_TRUE(layout);
  FlowBuffer floats, packed;
  for (FlowBuffer* b : {&floats, &packed}) b->reset(width, height, frames, kMaxFlows, 0.03f, {}, SubpixelStrata::Fine);
  std::mt19937 random(7);
  std::uniform_real_distribution<float> unit(0.f, 1.f);
  for (int k = 0; k < 4000; ++k) {
    const float x = k == 0 ? static_cast<float>(width) : unit(random) * width, y = unit(random) * height;
    const uint32_t pick = random() % (objects + 1), object = pick == objects ? kBackgroundObject : pick;
    const float depth = 1.f + static_cast<float>(pick) + 0.01f * unit(random), weight = 0.5f + unit(random);
    const Vec3 colour{unit(random), unit(random), unit(random)};
    const int frame = k % frames;
    floats.splatBox(x, y, weight, object, depth, colour, frame);
    int band = 0;
    uint32_t key = 0;
    if (!layout->pack(x, y, object, band, key)) continue;
    PackedBoxSample s{depth, weight, colour.x, colour.y, colour.z, key};
    EXPECT_EQ(layout->objectOf(key), object);
    packed.splatBoxes(BoxSampleColumns::of(s), 1, frame, band, *layout);
  }
  Image fallback(width, height), colourA, coverageA, colourB, coverageB;
  floats.resolve(fallback, colourA, coverageA);
  packed.resolve(fallback, colourB, coverageB);
  EXPECT_EQ(colourA.rgba, colourB.rgba);
  EXPECT_EQ(coverageA.rgba, coverageB.rgba);
}

TEST(PackedBoxSamples, ALayoutIsRefusedWhereThePixelAndObjectIndicesDoNotFitOneWord) {
  EXPECT_TRUE(BoxSampleLayout::of(1280, 720, 1000));
  EXPECT_FALSE(BoxSampleLayout::of(1280, 720, 1u << 20)) << "14 pixel bits leave 14 for objects";
  EXPECT_FALSE(BoxSampleLayout::of(1 << 25, 8, 1));
}
