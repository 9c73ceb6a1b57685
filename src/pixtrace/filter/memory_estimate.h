// The filter's peak memory, estimated from the manifest and the resolved settings before any
// frame is read (issue 13: resources bounded). The window holds T G-buffer frames with what
// the tracer derives from each (Section 3.5); besides them the flow buffers, the traced
// samples and the shadow maps of t0 dominate. A run that would not fit is refused up front,
// with the figures, rather than swapping or being killed half-way.
#pragma once

#include <cstddef>
#include <string>

#include "pixtrace/filter/settings.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// The default memory limit: what the machine has available when the run starts.
inline constexpr const char* kDefaultMemoryLimit = "auto";
/// Help of the memory-limit option.
inline constexpr const char* kMaxMemoryHelp =
    "Refuse to start when the estimated peak memory exceeds this: auto (the memory available now), none, "
    "or a size like 8G or 512M";

/// The parts of a filter run's peak memory, in bytes.
struct MemoryEstimate {
  size_t frameBytes = 0;      ///< One resident G-buffer frame with its derived maps.
  int frames = 0;             ///< Frames resident at once: the window plus frames held ahead.
  size_t flowBytes = 0;       ///< Flow buffers of every traced slot.
  size_t shadowMapBytes = 0;  ///< t0's shadow maps (re-shading with shadow maps or stored buffers).
  size_t workBytes = 0;       ///< Traced samples, bins, fallback and output images.
  size_t raySceneBytes = 0;   ///< t0's ray scene (edge rays, exact shadow rays): BVH and vertex copies.
  /// The whole estimate.
  size_t total() const { return frameBytes * frames + flowBytes + shadowMapBytes + workBytes + raySceneBytes; }
  /// One line: the total and its parts, in MB.
  std::string describe() const;
};

/// Estimates the peak memory of filtering `manifest` with resolved `settings`, holding
/// `framesAhead` frames beyond the window (the in-process pipeline renders ahead).
MemoryEstimate estimateFilterMemory(const Manifest& manifest, const FilterSettings& settings, int framesAhead = 0);

/// Throws Error naming `name` when `estimate` exceeds `limitBytes` (0: no limit). The
/// message gives the figures and what to change (--window, the size, --max-memory).
void enforceMemoryLimit(const MemoryEstimate& estimate, size_t limitBytes, const std::string& name);

}  // namespace pixtrace
