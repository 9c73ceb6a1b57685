// The filter's sample lists (filter/sample_lists.h): blocks of one pool, recycled between
// gathers, so the storage is what one gather lands plus at most a block per list.
#include <gtest/gtest.h>

#include "pixtrace/filter/sample_lists.h"

using namespace pixtrace;

namespace {

TracedSample numbered(size_t k) {
  return {static_cast<float>(k), 0.5f, 1.f, 1.f, 0.f, 0.f, 0.f, static_cast<uint32_t>(k)};
}

// The samples of `list` in the order forEachRun hands them.
std::vector<uint32_t> objectsOf(const SampleList& list) {
  std::vector<uint32_t> objects;
  list.forEachRun([&](const TracedSample* s, size_t n) {
    for (size_t k = 0; k < n; ++k) objects.push_back(s[k].object);
  });
  return objects;
}

}  // namespace

TEST(SampleLists, AListHandsBackItsSamplesInPushOrderAcrossBlocks) {
  SampleBlockPool pool;
  SampleList a, b;
  const size_t count = 3 * kSampleBlockSamples + 7;
  for (size_t k = 0; k < count; ++k) {  // interleaved, so the two lists' blocks alternate in the pool
    a.push(numbered(k), pool);
    b.push(numbered(count + k), pool);
  }
  EXPECT_EQ(a.size(), count);
  std::vector<uint32_t> objects = objectsOf(a);
  ASSERT_EQ(objects.size(), count);
  for (size_t k = 0; k < count; ++k) ASSERT_EQ(objects[k], k) << "sample " << k;
  EXPECT_EQ(objectsOf(b).front(), count);
  a.clear();
  EXPECT_EQ(a.size(), 0u);
  EXPECT_TRUE(objectsOf(a).empty());
}

TEST(SampleLists, ARecycledPoolServesTheNextGatherWithoutGrowing) {
  SampleBlockPool pool;
  std::vector<SampleList> lists(5);
  size_t firstBytes = 0;
  for (int gather = 0; gather < 10; ++gather) {
    pool.recycle();
    // Each gather lands the same number of samples, but spread over other lists, as a moving
    // scene spreads a chunk's samples over other bands from frame to frame.
    for (auto& list : lists) list.clear();
    for (size_t k = 0; k < 4 * kSampleBlockSamples; ++k) lists[(gather + k % 2) % lists.size()].push(numbered(k), pool);
    if (gather == 0) firstBytes = pool.bytes();
  }
  EXPECT_EQ(firstBytes, 4 * kSampleBlockSamples * sizeof(TracedSample));
  EXPECT_EQ(pool.bytes(), firstBytes) << "the pool holds one gather's samples, not every list's largest";
}
