#include "pixtrace/filter/settings.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace pixtrace {

namespace {
// The span of animation `window = 0` (auto) covers: the paper's lower bound of one second
// pushes residual flicker below the 3-8 Hz band the eye is most sensitive to (docs/EVAL.md).
constexpr double kAutoWindowSeconds = 1.0;

const std::string& autoShadowHelp() {
  static const std::string text = "stored buffers if the sequence has them, else depth maps up to " +
                                  std::to_string(kShadowMapTriangleLimit) + " triangles, else exact rays";
  return text;
}
}  // namespace

const std::vector<NamedValue<FilterKernel>>& filterKernelNames() {
  static const std::vector<NamedValue<FilterKernel>> names = {
      {"box", FilterKernel::Box, "one pixel, weight 1"},
      {"tent", FilterKernel::Tent, "2x2 pixels, bilinear"},
      {"gaussian", FilterKernel::Gaussian, "4x4 pixels, sigma 0.5 pixel"}};
  return names;
}

const std::vector<NamedValue<ReshadeMode>>& reshadeModeNames() {
  static const std::vector<NamedValue<ReshadeMode>> names = {
      {"auto", ReshadeMode::Auto, "where shadows, lights or the view changed"},
      {"always", ReshadeMode::Always, "every sample"},
      {"never", ReshadeMode::Never, "keep each sample's own shading"}};
  return names;
}

const std::vector<NamedValue<ShadowMode>>& shadowModeNames() {
  static const std::vector<NamedValue<ShadowMode>> names = {
      {"auto", ShadowMode::Auto, autoShadowHelp().c_str()},
      {"map", ShadowMode::ShadowMap, "depth maps rasterised by the filter at t0"},
      {"rays", ShadowMode::Rays, "exact shadow rays at t0 (Embree)"},
      {"stored", ShadowMode::Stored, "the shadow buffers written by `render --shadow-buffers`"}};
  return names;
}

int autoWindow(float fps) {
  if (!(std::isfinite(fps) && fps > 0)) throw Error("--window auto: frame rate " + std::to_string(fps) + " is not positive");
  return std::max(1, static_cast<int>(std::lround(kAutoWindowSeconds * fps)));
}

}  // namespace pixtrace
