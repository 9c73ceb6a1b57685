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
#include <new>
#include <vector>

namespace pixtrace {

/// Bytes per block: 8 KB (256 traced samples, 341 packed box samples), so the unused tails of a
/// 720p gather's few hundred live lists stay near 6 MB (32 KB blocks left 25 MB), and a block
/// is taken (under a lock) once per few hundred samples.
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

/// One list of samples of one type (TracedSample, or PackedBoxSample for the box kernel) in the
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
  /// Appends make(0), ..., make(n - 1) as push would, the list's cursor held in a register
  /// meanwhile: a run of samples pays one look-up of its list, and no sample waits on the
  /// store of the cursor the one before it moved (issue 8: the filing loop's stall).
  template <class T, class Make>
  void pushEach(size_t n, Make&& make, SampleBlockPool& pool) {
    std::byte* cursor = cursor_;
    std::byte* end = end_;
    for (size_t j = 0; j < n; ++j) {
      if (cursor == end) [[unlikely]] {
        grow(pool, kPerBlock<T> * sizeof(T));
        cursor = cursor_;
        end = end_;
      }
      new (cursor) T(make(j));
      cursor += sizeof(T);
    }
    cursor_ = cursor;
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

}  // namespace pixtrace
