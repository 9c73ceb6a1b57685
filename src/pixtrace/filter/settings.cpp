#include "pixtrace/filter/settings.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "pixtrace/core/math.h"

namespace pixtrace {

namespace {
// The span of animation `window = 0` (auto) covers: the paper's lower bound of one second
// pushes residual flicker below the 3-8 Hz band the eye is most sensitive to (docs/EVAL.md).
constexpr double kAutoWindowSeconds = 1.0;

}  // namespace

const std::vector<NamedValue<ReshadeMode>>& reshadeModeNames() {
  static const std::vector<NamedValue<ReshadeMode>> names = {
      {"auto", ReshadeMode::Auto, "where shadows, lights or the view changed"},
      {"always", ReshadeMode::Always, "every sample"},
      {"never", ReshadeMode::Never, "keep each sample's own shading"}};
  return names;
}

const std::vector<NamedValue<WindowEnds>>& windowEndsNames() {
  static const std::vector<NamedValue<WindowEnds>> names = {
      {"slide", WindowEnds::Slide, "shift the window inward: every output frame gathers T frames"},
      {"clip", WindowEnds::Clip, "cut the window at the sequence's ends"}};
  return names;
}

const std::vector<NamedValue<TemporalWeight>>& temporalWeightNames() {
  static const std::vector<NamedValue<TemporalWeight>> names = {
      {"box", TemporalWeight::Box, "every frame weight 1"},
      {"tent", TemporalWeight::Tent, "1 - |d| / (T/2 + 1/2)"},
      {"hann", TemporalWeight::Hann, "cos^2(pi d / (T + 1))"},
      {"gaussian", TemporalWeight::Gaussian, "sigma T/4"}};
  return names;
}

const std::vector<NamedValue<HiddenTest>>& hiddenTestNames() {
  static const std::vector<NamedValue<HiddenTest>> names = {
      {"2x2", HiddenTest::Nearest4, "the four t0 samples around the landing position"},
      {"3x3", HiddenTest::Neighbourhood9, "the 3x3 pixels around the landing pixel"}};
  return names;
}

const std::vector<NamedValue<SubpixelStrata>>& subpixelStrataNames() {
  static const std::vector<NamedValue<SubpixelStrata>> names = {
      {"2x2", SubpixelStrata::Quadrants, "quadrants"},
      {"4x4", SubpixelStrata::Fine, "16 cells, empty ones from their quadrant (4x the flow memory)"},
      {"plane", SubpixelStrata::Plane,
       "one cell; each surface's colour a least-squares plane through its samples, taken at the pixel's centre (box "
       "kernel; the wider kernels keep 2x2)"}};
  return names;
}

const std::vector<NamedValue<FlowCoverage>>& flowCoverageNames() {
  static const std::vector<NamedValue<FlowCoverage>> names = {
      {"estimated", FlowCoverage::Estimated, "coverage from weight, front to back, rest in proportion"},
      {"back-fills", FlowCoverage::BackFills, "the same, the rearmost flow takes the rest"},
      {"nearest", FlowCoverage::Nearest, "the nearest flow with samples takes the stratum"}};
  return names;
}

float temporalWeightAt(TemporalWeight weight, float offset, int frames) {
  // Half-width half a frame beyond the outermost frame, so the end frames keep a weight.
  const float half = 0.5f * static_cast<float>(frames) + 0.5f;
  const float d = std::min(std::abs(offset), half);
  switch (weight) {
    case TemporalWeight::Box: return 1.f;
    case TemporalWeight::Tent: return 1.f - d / half;
    case TemporalWeight::Hann: {
      float c = std::cos(static_cast<float>(kPi) * 0.5f * d / half);
      return c * c;
    }
    case TemporalWeight::Gaussian: {
      float sigma = std::max(0.25f * static_cast<float>(frames), 0.5f);
      return std::exp(-0.5f * d * d / (sigma * sigma));
    }
  }
  return 1.f;
}

const std::vector<NamedValue<ShadowMode>>& shadowModeNames() {
  static const std::vector<NamedValue<ShadowMode>> names = {
      {"auto", ShadowMode::Auto, "stored buffers if the sequence has them, else exact rays"},
      {"map", ShadowMode::ShadowMap, "depth maps rasterised by the filter at t0"},
      {"rays", ShadowMode::Rays, "exact shadow rays at t0 (Embree)"},
      {"stored", ShadowMode::Stored, "the shadow buffers written by `render --shadow-buffers`"}};
  return names;
}

ShadowMode resolveShadowMode(ShadowMode shadows, bool sequenceHasShadowBuffers) {
  if (shadows != ShadowMode::Auto) return shadows;
  return sequenceHasShadowBuffers ? ShadowMode::Stored : ShadowMode::Rays;
}

int autoWindow(float fps) {
  if (!(std::isfinite(fps) && fps > 0)) throw Error("--window auto: frame rate " + std::to_string(fps) + " is not positive");
  return std::max(1, static_cast<int>(std::lround(kAutoWindowSeconds * fps)));
}

}  // namespace pixtrace
