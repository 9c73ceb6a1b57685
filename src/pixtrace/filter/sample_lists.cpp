#include "pixtrace/filter/sample_lists.h"

namespace pixtrace {

std::byte* SampleBlockPool::take() {
  std::lock_guard lock(mutex_);
  // Default-initialised: a block's pages are first touched by the samples written into it.
  if (next_ == blocks_.size()) blocks_.push_back(std::make_unique_for_overwrite<std::byte[]>(kSampleBlockBytes));
  return blocks_[next_++].get();
}

}  // namespace pixtrace
