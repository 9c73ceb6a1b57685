// Whole-sequence render jobs shared by `pixtrace render`, `pixtrace reference` and `pixtrace demo`.
#pragma once

#include <cstdint>
#include <string>

#include "cli_common.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace::cli {

/// What a sequence render did, for the one-line summaries.
struct SequenceSummary {
  int frames = 0;
  int width = 0, height = 0;
  uint64_t rays = 0;
  double seconds = 0;  ///< Rendering time only (file writing excluded).
  double secondsPerFrame() const { return frames ? seconds / frames : 0; }
  double raysPerSecond() const { return seconds > 0 ? rays / seconds : 0; }
};

/// Image size: the given one, or the scene's default where a dimension is 0.
struct ImageSize {
  int width = 0, height = 0;
};
ImageSize resolveSize(const Scene& scene, ImageSize requested);

/// Renders frames [range) as a G-buffer sequence into dir (frame EXRs, then the manifest).
/// With shadowMapSize > 0 it also stores every frame's shadow buffers at that size.
SequenceSummary renderGBufferSequence(const Scene& scene, FrameRange range, ImageSize size, JitterMode jitter,
                                      uint64_t seed, const std::string& dir, bool quiet, int shadowMapSize = 0,
                                      GBufferCompression compression = GBufferCompression::Zip);

/// Renders frames [range) at spp samples per pixel into dir: frame_%06d.exr/.png and reference.json.
SequenceSummary renderReferenceSequence(const Scene& scene, FrameRange range, ImageSize size, int spp, uint64_t seed,
                                        const std::string& dir, bool quiet);

}  // namespace pixtrace::cli
