// Process-wide memory tuning for frame-by-frame work.
#pragma once

namespace pixtrace {

/// Keeps frame-sized buffers (up to 32 MB each, a 2K float RGBA image) in the heap when
/// freed, instead of returning them to the kernel: the next frame's buffers of the same
/// size then reuse those pages rather than faulting in fresh ones. Call once at start-up.
void keepFrameBuffersInHeap();

/// The process's peak resident set size in bytes (0 if unknown).
long peakResidentBytes();

}  // namespace pixtrace
