#include "pixtrace/core/memory.h"

#include <malloc.h>
#include <sys/resource.h>

namespace pixtrace {

void keepFrameBuffersInHeap() {
  constexpr int kLargestHeapBlock = 32 << 20;  // glibc's upper limit for the mmap threshold
  mallopt(M_MMAP_THRESHOLD, kLargestHeapBlock);
  mallopt(M_TRIM_THRESHOLD, 4 * kLargestHeapBlock);
}

long peakResidentBytes() {
  rusage usage{};
  if (getrusage(RUSAGE_SELF, &usage) != 0) return 0;
  return usage.ru_maxrss * 1024L;  // kilobytes on Linux
}

}  // namespace pixtrace
