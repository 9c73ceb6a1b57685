// The filter's parameters (Sections 3.1-3.5) and the one name table of each choice: the
// library, the CLI's options and their help all read them from here.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pixtrace/core/names.h"
#include "pixtrace/core/pixel_kernel.h"

namespace pixtrace {

/// When gathered samples are re-shaded with t0's lighting (Section 3.2, step 2.2.2).
enum class ReshadeMode { Never, Auto, Always };
/// How shadowing at t0 is computed when re-shading. Stored reads the shadow buffers the
/// renderer wrote with the sequence (`render --shadow-buffers`). Auto takes those when the
/// sequence has them, else exact rays (Embree): the filter holds t0's ray scene anyway for
/// its edge rays, and rays were both faster and closer to the reference than depth maps
/// rasterised per output frame (the paper's shadow buffers, ShadowMap) at every size
/// measured (docs/RESULTS.md, issue 8: checker 256x256 and 640x360, teapot-shadow 256x256).
enum class ShadowMode { Auto, ShadowMap, Rays, Stored };
/// What the window does within T/2 of either end of the sequence (Section 3.5). Slide
/// shifts it inward so the output frame still gathers T frames (asymmetric around t0);
/// Clip cuts it at the end, so end frames gather as few as T/2 + 1 frames.
enum class WindowEnds { Slide, Clip };
/// The weight of each gathered frame over the window. Every sample is traced to t0, so
/// the weight does not blur motion: it sets how gradually a frame's samples enter and
/// leave the estimate from one output frame to the next (flicker) against how many
/// samples effectively count (noise). Centred on the window's centre.
enum class TemporalWeight { Box, Tent, Hann, Gaussian };
/// How each pixel's samples are post-stratified before their flows are blended (Section
/// 3.4's averaging): Quadrants = 2x2 cells; Fine = 4x4 cells, empty cells filled from
/// their quadrant (4x the accumulation memory); Plane = one cell, each flow's colour the
/// value at the pixel's centre of a least-squares plane through its samples' positions
/// (issue 11: a clump of samples on one side of a gradient no longer pulls the mean).
enum class SubpixelStrata { Quadrants, Fine, Plane };
/// How the flows of one post-stratification cell share it. Estimated: each flow covers its
/// weight over the weight a fully covered cell collects (SHINYA93), blended front to back,
/// and what they leave uncovered is shared in proportion. BackFills: the same, but the
/// rearmost flow with samples there takes the uncovered rest (an opaque back). Nearest:
/// the nearest flow with samples in the cell takes all of it (a sub-pixel z-buffer: back
/// samples that leak past silhouettes never show where a front sample landed).
enum class FlowCoverage { Estimated, BackFills, Nearest };
/// Which of t0's samples decide that a traced primary node landing at (x, y) is hidden at t0
/// (more than 2% behind them all): Nearest4, the four t0 samples whose pixels surround
/// (x, y); Neighbourhood9, the 3x3 pixels around the landing pixel (the wider test lets
/// background samples leak up to a pixel and a half into a silhouette).
enum class HiddenTest { Nearest4, Neighbourhood9 };

/// Names of the kernels.
/// Names of the re-shading modes.
const std::vector<NamedValue<ReshadeMode>>& reshadeModeNames();
/// Names of the window-end behaviours.
const std::vector<NamedValue<WindowEnds>>& windowEndsNames();
/// Names of the temporal weights.
const std::vector<NamedValue<TemporalWeight>>& temporalWeightNames();
/// Names of the sub-pixel strata.
const std::vector<NamedValue<SubpixelStrata>>& subpixelStrataNames();
/// Names of the flow-coverage rules.
const std::vector<NamedValue<FlowCoverage>>& flowCoverageNames();
/// Names of the hidden-sample tests.
const std::vector<NamedValue<HiddenTest>>& hiddenTestNames();
/// Names of the shadow modes.
const std::vector<NamedValue<ShadowMode>>& shadowModeNames();

/// Every parameter of the filter. The defaults here are the CLI's defaults.
struct FilterSettings {
  /// T in frames: output t0 gathers [t0 - T/2, t0 - T/2 + T - 1], slid inward (or clipped,
  /// see windowEnds) at the ends of the sequence. 0 = auto: one second of frames at the
  /// sequence's frame rate.
  int window = 16;
  WindowEnds windowEnds = WindowEnds::Slide;  ///< Slide the window inward at the sequence's ends, or clip it.
  TemporalWeight temporalWeight = TemporalWeight::Box;  ///< Weight of each gathered frame.
  SubpixelStrata strata = SubpixelStrata::Plane;        ///< Post-stratification of each pixel's samples.
  FlowCoverage flowCoverage = FlowCoverage::Estimated;  ///< How the flows of a stratum share it.
  HiddenTest hiddenTest = HiddenTest::Nearest4;          ///< Which t0 samples hide a traced primary node.
  /// Visibility rays cast at t0 through each pixel where several surfaces landed (a square,
  /// 0 = off): their coverage then comes from t0's geometry (edge_visibility.h).
  int edgeRays = 36;
  /// Pixels where fewer than topUp x T samples landed (a surface the window hid in most of
  /// its frames: disocclusions, and the window slid at the sequence's ends) get the missing
  /// ones as full samples shaded at t0 by the renderer, blended by sample count (0 = off).
  float topUp = 0.5f;
  FilterKernel kernel = FilterKernel::Box;    ///< The anti-aliasing kernel w.
  ReshadeMode reshade = ReshadeMode::Auto;    ///< When samples are re-shaded with t0's lights.
  ShadowMode shadows = ShadowMode::Auto;      ///< How shadowing at t0 is found when re-shading.
  int shadowMapSize = 0;                      ///< Texels per side of each light's depth map (per cube face); 0 = auto.
  /// Beam-trace mirrors and pencil-trace refractions (the optical paths of Section 3.3.2);
  /// false = SHINYA93, where reflections and refractions move with their surface.
  bool opticalPaths = true;
  /// With opticalPaths: pencil-trace the reflections inside glass (the ray that entered,
  /// reflected off the far side and left) as a path of their own; false = they ride with the
  /// glass's surface (ray_tree.h, the cut-off). Off by default: on the glass scene it changed
  /// PSNR by -0.04 dB for 12% more traced samples (docs/RESULTS.md, "Every ray-tree node").
  bool internalReflections = false;
  int maxFlows = 4;                           ///< Occluding flows kept per pixel.
  float flowDepthTolerance = 0.03f;           ///< Relative depth gap that separates two flows of one object.
};

/// Weight of a frame `offset` frames from the window's centre in a window of `frames`
/// frames (a half-integer offset for an even window); the box gives 1 everywhere.
float temporalWeightAt(TemporalWeight weight, float offset, int frames);

/// What `shadows` means for a sequence that stores shadow buffers or not: Auto becomes
/// Stored or Rays (see ShadowMode); the other modes stay.
ShadowMode resolveShadowMode(ShadowMode shadows, bool sequenceHasShadowBuffers);

/// The window the auto setting gives at `fps`: one second of frames, at least 1.
int autoWindow(float fps);

/// Help texts of the settings, next to their defaults above, for the CLI.
namespace settings_help {
inline constexpr const char* kWindow = "Window T in frames, or 'auto' (one second of frames)";
inline constexpr const char* kWindowEnds = "Window within T/2 of the sequence's ends";
inline constexpr const char* kTemporalWeight = "Weight of each gathered frame over the window";
inline constexpr const char* kStrata = "Post-stratification of each pixel's samples";
inline constexpr const char* kHiddenTest = "Which of t0's samples decide that a traced sample is hidden at t0";
inline constexpr const char* kEdgeRays =
    "Visibility rays cast at t0 through each pixel where samples of several surfaces landed (0 = off; 1, 4, 9, "
    "16 ... 64): the surfaces' shares of the pixel then come from t0's exact geometry, their colours from the "
    "traced samples; likewise through planar mirrors where the reflected image's samples of several surfaces landed";
inline constexpr const char* kTopUp =
    "Pixels where fewer than F x T samples landed (surfaces hidden in most of the window: disocclusions, the "
    "sequence's ends) get the missing samples shaded at t0 by the renderer (F in [0, 1]; 0 = off)";
inline constexpr const char* kFlowCoverage = "How the flows (surfaces) in one sub-pixel stratum share it";
inline constexpr const char* kKernel = "Anti-aliasing kernel w";
inline constexpr const char* kReshade = "Re-shade gathered samples with t0's lights";
inline constexpr const char* kShadows = "Shadowing at t0 when re-shading";
inline constexpr const char* kShadowMapSize = "Depth-map texels per side (0 = 4 per image pixel, 512..2048)";
inline constexpr const char* kFlowDepthTolerance = "Relative depth gap that splits samples of one object into separate flows";
inline constexpr const char* kInternalReflections =
    "Also pencil-trace the reflections inside glass on their own (by default they move with the glass's surface)";
inline constexpr const char* kNoOpticalPaths =
    "Do not beam/pencil-trace: reflections and refractions move with the mirror or glass (the previous method)";
}  // namespace settings_help

}  // namespace pixtrace
