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
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// The spatial anti-aliasing kernel w(x) of Eq. 2, in t0's pixel units.
enum class FilterKernel { Box, Tent, Gaussian };
/// When gathered samples are re-shaded with t0's lighting (Section 3.2, step 2.2.2).
enum class ReshadeMode { Never, Auto, Always };
/// How shadowing at t0 is computed when re-shading. Stored reads the shadow buffers the
/// renderer wrote with the sequence (`render --shadow-buffers`). Auto takes those when the
/// sequence has them, else depth maps rasterised by the filter up to
/// kShadowMapTriangleLimit scene triangles and exact rays above: rasterising a map costs
/// in proportion to the triangles, a ray only in their logarithm.
enum class ShadowMode { Auto, ShadowMap, Rays, Stored };
constexpr size_t kShadowMapTriangleLimit = 250000;

/// Parses kernel/reshade/shadow names; each throws Error on an unknown name.
FilterKernel parseFilterKernel(const std::string& name);
ReshadeMode parseReshadeMode(const std::string& name);
ShadowMode parseShadowMode(const std::string& name);

/// Every parameter of the filter, with the defaults the CLI uses.
struct FilterSettings {
  int window = 16;                  ///< T in frames: output t0 gathers [t0 - T/2, t0 - T/2 + T - 1], clipped.
  FilterKernel kernel = FilterKernel::Box;
  ReshadeMode reshade = ReshadeMode::Auto;
  ShadowMode shadows = ShadowMode::Auto;
  int shadowMapSize = 0;            ///< Texels per side of each light's depth map (per cube face); 0 = auto.
  bool reflections = true;          ///< Beam-trace mirrors and pencil-trace refractions; false = SHINYA93 (they follow the surface).
  int maxFlows = 4;                 ///< Occluding flows kept per pixel.
  float flowDepthTolerance = 0.03f; ///< Relative depth gap that separates two flows of one object.
};

/// Counters of one executed frame, for diagnosis and the cost tables.
struct FilterStats {
  int outputFrame = 0;                ///< t0.
  int firstFrame = 0, lastFrame = 0;  ///< Frames actually gathered (the window, clipped).
  uint64_t samplesTraced = 0;         ///< Ray-tree nodes traced to t0.
  uint64_t samplesSplatted = 0;       ///< Nodes that landed on screen and visible.
  uint64_t samplesReshaded = 0;       ///< Nodes re-shaded with t0's lighting.
  uint64_t samplesOffscreen = 0;      ///< Nodes that left the screen (or the mirror) at t0.
  uint64_t samplesHidden = 0;         ///< Nodes hidden at t0 (depth, facing, or no pencil solution).
  double seconds = 0;                 ///< Wall-clock time of execute().
};

/// The result of one output frame.
struct FilteredFrame {
  Image color;     ///< Anti-aliased frame t0, linear RGB.
  Image coverage;  ///< AOV: R = total kernel weight / frames gathered, G = number of flows, B = front-flow coverage.
  FilterStats stats;
};

/// The filter object. Not copyable; reusable for any number of frames.
class PixelTracingFilter {
 public:
  /// Opens the G-buffer sequence in `directory` (reads only its manifest now).
  explicit PixelTracingFilter(const std::string& directory);
  ~PixelTracingFilter();
  PixelTracingFilter(const PixelTracingFilter&) = delete;
  PixelTracingFilter& operator=(const PixelTracingFilter&) = delete;

  /// Replaces the settings; takes effect at the next commit().
  void setSettings(const FilterSettings& settings);
  /// Validates settings against the sequence; throws Error on a bad combination.
  void commit();
  /// Filters output frame t0 (a frame number present in the sequence).
  FilteredFrame execute(int t0);

  /// The sequence's manifest.
  const Manifest& manifest() const;
  /// Peak number of G-buffer frames held in memory so far.
  int peakFramesResident() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pixtrace
