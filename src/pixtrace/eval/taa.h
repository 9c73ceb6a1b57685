// A modern temporal anti-aliasing baseline (Karis 2014, FSR2 style) run on the same 1-spp
// jittered G-buffer frames as the pixel-tracing filter, for comparison: reprojection with the
// G-buffer's exact motion (past frames only), history resampling, YCoCg neighbourhood clamping
// and an exponential history. docs/EVAL.md describes it and its known failure modes.
#pragma once

#include <string>

#include "pixtrace/core/image.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// How the reprojected history is bounded by the current frame's 3x3 neighbourhood.
enum class TaaClamp {
  None,      ///< No rectification (ghosting; for diagnosis and tests).
  MinMax,    ///< Clamp to the neighbourhood's YCoCg bounding box (Karis 2014).
  Variance,  ///< Clamp to mean +- gamma * standard deviation in YCoCg (Salvi 2016).
};
/// How the history image is sampled at the reprojected position.
enum class TaaHistoryFilter { Bilinear, CatmullRom };

/// Parses "none" | "minmax" | "variance"; throws Error otherwise.
TaaClamp parseTaaClamp(const std::string& name);
/// Parses "bilinear" | "catmull-rom"; throws Error otherwise.
TaaHistoryFilter parseTaaHistoryFilter(const std::string& name);

/// Parameters of the TAA baseline; the defaults are the typical values of shipped TAA.
struct TaaSettings {
  float alpha = 0.1f;          ///< Weight of the current frame in the exponential history.
  TaaClamp clamp = TaaClamp::MinMax;
  float varianceGamma = 1.0f;  ///< Box half-size in standard deviations for TaaClamp::Variance.
  TaaHistoryFilter historyFilter = TaaHistoryFilter::CatmullRom;
  bool dilateMotion = true;    ///< Use the motion of the nearest surface in the 3x3 neighbourhood (Karis).
};

/// Counters of one processed frame.
struct TaaStats {
  size_t pixels = 0;
  size_t historyRejected = 0;  ///< Pixels reset to the current sample (no history, off-screen, behind camera).
};

/// The TAA state machine: feed frames in display order; each call returns the anti-aliased frame.
class TemporalAntiAliasing {
 public:
  /// `scene` (required; it must outlive the object) gives each surface sample's object-space
  /// point from (object, face, u, v), deformed where the object deforms.
  TemporalAntiAliasing(TaaSettings settings, const Scene* scene);

  /// Processes the next frame with its exact animation state and returns the output: linear RGB,
  /// and alpha the accumulated coverage (each sample 1 on a surface, 0 on the background), kept
  /// in the history and rectified like the colour.
  Image process(const GBufferFrame& frame, const FrameState& state);
  /// Forgets the history (the next frame starts afresh).
  void reset();
  /// Counters of the last processed frame.
  const TaaStats& lastStats() const { return stats_; }

 private:
  TaaSettings settings_;
  const Scene* scene_;
  Image history_;
  FrameState previousState_;
  bool hasHistory_ = false;
  TaaStats stats_;
};

}  // namespace pixtrace
