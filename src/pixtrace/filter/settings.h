// The filter's parameters (Sections 3.1-3.5) and the one name table of each choice: the
// library, the CLI's options and their help all read them from here.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "pixtrace/core/names.h"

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
/// Scenes up to this many triangles get rasterised depth maps under ShadowMode::Auto.
constexpr size_t kShadowMapTriangleLimit = 250000;

/// Names of the kernels.
const std::vector<NamedValue<FilterKernel>>& filterKernelNames();
/// Names of the re-shading modes.
const std::vector<NamedValue<ReshadeMode>>& reshadeModeNames();
/// Names of the shadow modes.
const std::vector<NamedValue<ShadowMode>>& shadowModeNames();

/// Every parameter of the filter. The defaults here are the CLI's defaults.
struct FilterSettings {
  /// T in frames: output t0 gathers [t0 - T/2, t0 - T/2 + T - 1], clipped to the sequence.
  /// 0 = auto: one second of frames at the sequence's frame rate.
  int window = 16;
  FilterKernel kernel = FilterKernel::Box;    ///< The anti-aliasing kernel w.
  ReshadeMode reshade = ReshadeMode::Auto;    ///< When samples are re-shaded with t0's lights.
  ShadowMode shadows = ShadowMode::Auto;      ///< How shadowing at t0 is found when re-shading.
  int shadowMapSize = 0;                      ///< Texels per side of each light's depth map (per cube face); 0 = auto.
  /// Beam-trace mirrors and pencil-trace refractions (the optical paths of Section 3.3.2);
  /// false = SHINYA93, where reflections and refractions move with their surface.
  bool opticalPaths = true;
  int maxFlows = 4;                           ///< Occluding flows kept per pixel.
  float flowDepthTolerance = 0.03f;           ///< Relative depth gap that separates two flows of one object.
};

/// The window the auto setting gives at `fps`: one second of frames, at least 1.
int autoWindow(float fps);

/// Help texts of the settings, next to their defaults above, for the CLI.
namespace settings_help {
inline constexpr const char* kWindow = "Window T in frames, or 'auto' (one second of frames)";
inline constexpr const char* kKernel = "Anti-aliasing kernel w";
inline constexpr const char* kReshade = "Re-shade gathered samples with t0's lights";
inline constexpr const char* kShadows = "Shadowing at t0 when re-shading";
inline constexpr const char* kShadowMapSize = "Depth-map texels per side (0 = 4 per image pixel, 512..2048)";
inline constexpr const char* kFlowDepthTolerance = "Relative depth gap that splits samples of one object into separate flows";
inline constexpr const char* kNoOpticalPaths =
    "Do not beam/pencil-trace: reflections and refractions move with the mirror or glass (the previous method)";
}  // namespace settings_help

}  // namespace pixtrace
