// Process-wide memory tuning for frame-by-frame work.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

namespace pixtrace {

/// Keeps frame-sized buffers (up to 32 MB each, a 2K float RGBA image) in the heap when
/// freed, instead of returning them to the kernel: the next frame's buffers of the same
/// size then reuse those pages rather than faulting in fresh ones. Call once at start-up.
void keepFrameBuffersInHeap();

/// The process's peak resident set size in bytes (0 if unknown).
long peakResidentBytes();

/// Memory the machine can give a new process now (MemAvailable, capped by a cgroup limit); 0 if unknown.
size_t availableMemoryBytes();

/// Parses a memory size: "none" (0, no limit), "auto" (availableMemoryBytes()), or a number
/// with an optional K, M, G or T suffix (powers of 1024; "1.5G"). Empty on anything else.
std::optional<size_t> parseMemorySize(const std::string& text);

}  // namespace pixtrace
