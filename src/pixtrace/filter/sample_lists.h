// Lists of traced samples built from fixed-size blocks of one shared pool (issue 8: the run's
// peak memory). The filter files each sample that lands outside the region it was traced in
// under its frame, that region and the output band it splats into (filter.cpp); how many
// samples a list gets changes from frame to frame
// as things move, so one growing vector per list kept every list's largest length ever seen
// (hundreds of MB at 720p). Here a list takes a block when its last one is full and every
// block goes back to the pool before the next gather: a list wastes at most one block's
// tail, and the pool holds no more than the most samples one gather has landed.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <vector>

#include "pixtrace/filter/flows.h"

namespace pixtrace {

/// Bytes per block: 8 KB (256 traced samples, 341 packed box samples), so the unused tails of a
/// 720p gather's 1 500 or so live lists stay near 6 MB, and a block is taken (under a lock)
/// once per few hundred samples.
inline constexpr size_t kSampleBlockBytes = 8192;

/// The blocks every list of a gather takes from; they are reused, never freed, until the pool is.
class SampleBlockPool {
 public:
  /// An unused block of kSampleBlockBytes (uninitialised); safe to call from any thread.
  std::byte* take();
  /// Marks every block unused again; only while no list holds or fills one.
  void recycle() { next_ = 0; }
  /// Bytes the pool's blocks occupy (used or not).
  size_t bytes() const { return blocks_.size() * kSampleBlockBytes; }

 private:
  std::mutex mutex_;
  std::vector<std::unique_ptr<std::byte[]>> blocks_;
  size_t next_ = 0;  ///< blocks_[0, next_) are in use.
};

/// One list of samples of one type (TracedSample; the box kernel's go to BoxSampleList) in the
/// order they were pushed, held in blocks of a SampleBlockPool.
class SampleList {
 public:
  /// Samples of type T one block holds.
  template <class T>
  static constexpr size_t kPerBlock = kSampleBlockBytes / sizeof(T);

  /// Empties the list; its blocks belong to the pool again once the pool is recycled.
  void clear() {
    blocks_.clear();
    cursor_ = end_ = nullptr;
  }
  /// Appends `s`, taking a block from `pool` when the last one is full. Every sample pushed
  /// between two clear() calls is of one type T.
  template <class T>
  void push(const T& s, SampleBlockPool& pool) {
    if (cursor_ == end_) [[unlikely]] grow(pool, kPerBlock<T> * sizeof(T));
    // Constructed in place, not copied bytewise: the compiler then stores the fields from
    // registers instead of building the record on the stack and reloading it (a stall).
    new (cursor_) T(s);
    cursor_ += sizeof(T);
  }
  /// Number of samples of type T pushed since the last clear().
  template <class T>
  size_t size() const {
    return blocks_.empty() ? 0 : (blocks_.size() - 1) * kPerBlock<T> + static_cast<size_t>(cursor_ - blocks_.back()) / sizeof(T);
  }
  /// Calls run(const T* first, size_t count) for each block's samples, in push order.
  template <class T, class Run>
  void forEachRun(Run&& run) const {
    for (size_t k = 0; k + 1 < blocks_.size(); ++k) run(reinterpret_cast<const T*>(blocks_[k]), kPerBlock<T>);
    if (!blocks_.empty())
      run(reinterpret_cast<const T*>(blocks_.back()), static_cast<size_t>(cursor_ - blocks_.back()) / sizeof(T));
  }

 private:
  void grow(SampleBlockPool& pool, size_t usable) {
    cursor_ = pool.take();
    end_ = cursor_ + usable;
    blocks_.push_back(cursor_);
  }

  std::vector<std::byte*> blocks_;  ///< In push order; capacity kept (a pointer per block).
  std::byte* cursor_ = nullptr;     ///< Next free byte of the last block.
  std::byte* end_ = nullptr;        ///< End of the last block's whole samples.
};

/// The box kernel's samples (PackedBoxSample) of one list in push order, each block holding
/// its samples by field, a column each (BoxSampleColumns). The lanes trace into arrays, so a
/// run of them is filed as six copies; records built one by one cost the filing loop 12% of the
/// resident filter's time at 720p (issue 8). The splat reads the six columns in step.
class BoxSampleList {
 public:
  /// Samples one block holds: as many as it would hold as records.
  static constexpr size_t kPerBlock = kSampleBlockBytes / sizeof(PackedBoxSample);

  /// Empties the list; its blocks belong to the pool again once the pool is recycled.
  void clear() {
    blocks_.clear();
    used_ = kPerBlock;
  }
  /// Appends `s`, taking a block from `pool` when the last one is full (a store per field:
  /// the scalar path's re-shaded samples come one at a time).
  void push(const PackedBoxSample& s, SampleBlockPool& pool) {
    takeBlockIfFull(pool);
    std::byte* block = blocks_.back();
    copy(block, 0, &s.depth, 1);
    copy(block, 1, &s.weight, 1);
    copy(block, 2, &s.r, 1);
    copy(block, 3, &s.g, 1);
    copy(block, 4, &s.b, 1);
    copy(block, 5, &s.key, 1);
    ++used_;
  }
  /// Appends samples [0, n) of `from`, in order.
  void pushColumns(size_t n, const BoxSampleColumns& from, SampleBlockPool& pool) {
    for (size_t done = 0; done < n;) {
      takeBlockIfFull(pool);
      const size_t take = std::min(n - done, kPerBlock - used_);
      std::byte* block = blocks_.back();
      copy(block, 0, from.depth + done, take);
      copy(block, 1, from.weight + done, take);
      copy(block, 2, from.r + done, take);
      copy(block, 3, from.g + done, take);
      copy(block, 4, from.b + done, take);
      copy(block, 5, from.key + done, take);
      used_ += take;
      done += take;
    }
  }
  /// Number of samples pushed since the last clear().
  size_t size() const { return blocks_.empty() ? 0 : (blocks_.size() - 1) * kPerBlock + used_; }
  /// Calls run(const BoxSampleColumns&, size_t count) for each block's samples, in push order.
  template <class Run>
  void forEachRun(Run&& run) const {
    for (size_t k = 0; k < blocks_.size(); ++k) {
      const std::byte* block = blocks_[k];
      const BoxSampleColumns columns{column<float>(block, 0), column<float>(block, 1), column<float>(block, 2),
                                     column<float>(block, 3), column<float>(block, 4), column<uint32_t>(block, 5)};
      run(columns, k + 1 < blocks_.size() ? kPerBlock : used_);
    }
  }

 private:
  static constexpr size_t kColumnBytes = kPerBlock * 4;
  void takeBlockIfFull(SampleBlockPool& pool) {
    if (used_ != kPerBlock) [[likely]] return;
    blocks_.push_back(pool.take());
    used_ = 0;
  }
  template <class T>
  static const T* column(const std::byte* block, int c) {
    return reinterpret_cast<const T*>(block + c * kColumnBytes);
  }
  // Copies n values of 4 bytes into column c of `block` after the ones it holds.
  template <class T>
  void copy(std::byte* block, int c, const T* values, size_t n) const {
    static_assert(sizeof(T) == 4);
    std::memcpy(block + c * kColumnBytes + used_ * 4, values, n * 4);
  }

  std::vector<std::byte*> blocks_;  ///< In push order; capacity kept (a pointer per block).
  size_t used_ = kPerBlock;         ///< Samples in the last block (kPerBlock: take a new one first).
};

}  // namespace pixtrace
