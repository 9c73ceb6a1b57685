// Lists of traced samples built from fixed-size blocks of one shared pool (issue 8: the run's
// peak memory). The filter files each landed sample under its tracing chunk and the output
// band it splats into (filter.cpp); how many samples a list gets changes from frame to frame
// as things move, so one growing vector per list kept every list's largest length ever seen
// (hundreds of MB at 720p). Here a list takes a block when its last one is full and every
// block goes back to the pool before the next gather: a list wastes at most one block's
// tail, and the pool holds no more than the most samples one gather has landed.
#pragma once

#include <cstddef>
#include <memory>
#include <mutex>
#include <vector>

#include "pixtrace/filter/trace.h"

namespace pixtrace {

/// Samples per block: 8 KB, so the unused tails of a 720p gather's few hundred live lists stay
/// near 6 MB (32 KB blocks left 25 MB), and a block is taken (under a lock) once per 256 samples.
inline constexpr size_t kSampleBlockSamples = 256;

/// The blocks every list of a gather takes from; they are reused, never freed, until the pool is.
class SampleBlockPool {
 public:
  /// An unused block of kSampleBlockSamples samples (uninitialised); safe to call from any thread.
  TracedSample* take();
  /// Marks every block unused again; only while no list holds or fills one.
  void recycle() { next_ = 0; }
  /// Bytes the pool's blocks occupy (used or not).
  size_t bytes() const { return blocks_.size() * kSampleBlockSamples * sizeof(TracedSample); }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<TracedSample[]>> blocks_;
  size_t next_ = 0;  ///< blocks_[0, next_) are in use.
};

/// One list of samples in the order they were pushed, held in blocks of a SampleBlockPool.
class SampleList {
 public:
  /// Empties the list; its blocks belong to the pool again once the pool is recycled.
  void clear() {
    blocks_.clear();
    cursor_ = end_ = nullptr;
  }
  /// Appends `s`, taking a block from `pool` when the last one is full.
  void push(const TracedSample& s, SampleBlockPool& pool) {
    if (cursor_ == end_) [[unlikely]] grow(pool);
    *cursor_++ = s;
  }
  /// Number of samples pushed since the last clear().
  size_t size() const {
    return blocks_.empty() ? 0 : (blocks_.size() - 1) * kSampleBlockSamples + static_cast<size_t>(cursor_ - blocks_.back());
  }
  /// Calls run(const TracedSample* first, size_t count) for each block's samples, in push order.
  template <class Run>
  void forEachRun(Run&& run) const {
    for (size_t k = 0; k + 1 < blocks_.size(); ++k) run(static_cast<const TracedSample*>(blocks_[k]), kSampleBlockSamples);
    if (!blocks_.empty()) run(static_cast<const TracedSample*>(blocks_.back()), static_cast<size_t>(cursor_ - blocks_.back()));
  }

 private:
  void grow(SampleBlockPool& pool) {
    cursor_ = pool.take();
    end_ = cursor_ + kSampleBlockSamples;
    blocks_.push_back(cursor_);
  }

  std::vector<TracedSample*> blocks_;  ///< In push order; capacity kept (a pointer per block).
  TracedSample* cursor_ = nullptr;     ///< Next free sample of the last block.
  TracedSample* end_ = nullptr;        ///< End of the last block.
};

}  // namespace pixtrace
