// The pixel-tracing filter (Shinya 1993, with the improvements of Sections 3.1-3.5).
// OIDN-style object: create it on a G-buffer sequence, set parameters, commit, then
// execute frame after frame. Frames are streamed through a sliding window (Section 3.5):
// executing output frames in increasing order reads every G-buffer frame exactly once.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pixtrace/core/image.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/gbuffer/source.h"

namespace pixtrace {

/// Counters of one executed frame, for diagnosis and the cost tables.
struct FilterStats {
  int outputFrame = 0;                ///< t0.
  int window = 0;                     ///< T, as resolved (auto gives one second of frames).
  int firstFrame = 0, lastFrame = 0;  ///< Frames actually gathered (the window, slid or clipped at the ends).
  uint64_t samplesTraced = 0;         ///< Ray-tree nodes traced to t0.
  uint64_t samplesSplatted = 0;       ///< Nodes that landed on screen and visible.
  uint64_t samplesReshaded = 0;       ///< Nodes re-shaded with t0's lighting.
  uint64_t samplesOffscreen = 0;      ///< Nodes that left the screen (or the mirror) at t0.
  uint64_t samplesHidden = 0;         ///< Nodes hidden at t0 (depth, facing, or no pencil solution).
  uint64_t edgeRays = 0;              ///< Visibility rays cast at t0 through edge pixels (FilterSettings::edgeRays).
  uint64_t topUpSamples = 0;          ///< Samples shaded at t0 where too few landed (FilterSettings::topUp).
  double seconds = 0;                 ///< Wall-clock time of execute().
};

/// The result of one output frame.
struct FilteredFrame {
  Image color;     ///< Anti-aliased frame t0, linear RGB; alpha = surface (not background) coverage.
  Image coverage;  ///< AOV: R = total kernel weight / frames gathered, G = number of flows, B = front-flow coverage.
  FilterStats stats;
};

/// The filter object. Not copyable; reusable for any number of frames.
class PixelTracingFilter {
 public:
  /// Opens the G-buffer sequence in `directory` (reads only its manifest now).
  explicit PixelTracingFilter(const std::string& directory);
  /// Filters the frames of `source` (a directory, or frames rendered in this process).
  explicit PixelTracingFilter(std::shared_ptr<GBufferSource> source);
  ~PixelTracingFilter();
  PixelTracingFilter(const PixelTracingFilter&) = delete;
  PixelTracingFilter& operator=(const PixelTracingFilter&) = delete;

  /// Replaces the settings; takes effect at the next commit().
  void setSettings(const FilterSettings& settings);
  /// Validates settings against the sequence and resolves the automatic ones (window,
  /// shadow mode, map size); throws Error on a bad combination.
  void commit();
  /// The committed settings with every automatic choice resolved.
  const FilterSettings& settings() const;
  /// Filters output frame t0 (a frame number present in the sequence).
  FilteredFrame execute(int t0);
  /// The same into `out`, reusing its images' storage (no allocation frame after frame).
  void execute(int t0, FilteredFrame& out);

  /// Output rows per region of the gather (flows.h, gatherRegionRows; a multiple of
  /// kFlowBandRows, 0 = the default): a cache tuning, and for tests, since the order in which
  /// a cell adds its samples (and so the last bits of its sums) follows the regions.
  void setGatherRegionRows(int rows);

  /// The frames output t0 gathers under the committed settings (what execute(t0) will read).
  WindowRange windowFor(int t0) const;
  /// The sequence's manifest.
  const Manifest& manifest() const;
  /// Bytes of the flow buffers (the accumulation memory besides the window's frames).
  size_t flowBufferBytes() const;
  /// Peak number of G-buffer frames held in memory so far.
  int peakFramesResident() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pixtrace
