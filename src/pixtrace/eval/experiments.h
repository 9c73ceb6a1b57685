// Building blocks of the paper's experiments: x-t images of a sequence (Figure 8), the analytic
// box-filtered truth of the moving Fresnel pattern (Section 4), and quality-against-cost tables
// (PSNR against time per frame, the equal-quality supersampling rate N_eq and the speed-up).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "pixtrace/core/image.h"
#include "pixtrace/eval/metrics.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Stacks row `row` of each frame, in order, into an image of width x frames.size() (time down).
/// Throws Error if the frames differ in width or the row is outside them.
Image xtSlice(const std::vector<Image>& frames, int row);
/// The x-t slice of the frames of dir (frame_NNNNNN.exr or .png), optionally limited to the
/// half-open frame-number range [first, end); reads one frame at a time.
Image xtSliceOfDirectory(const std::string& dir, int row, int firstFrame = -1, int endFrame = -1);

/// Mean of sin(k s^2) over s in [s0, s1] (the exact box filter of the Fresnel pattern),
/// by Gauss-Legendre quadrature on panels shorter than a tenth of the local period.
double fresnelBoxAverage(double k, double s0, double s1);

/// The exact pixel-box-filtered image of a `fresnel`-style scene at one instant: object 0 is a
/// flat, screen-parallel plane mesh (object-space y = 0, u linear in x over the mesh's extent)
/// with a Fresnel texture; pixels that miss it get the background. Throws Error otherwise.
/// With bandLimited, where the pattern's local frequency k|s|/pi exceeds the pixel Nyquist
/// rate (half a cycle per pixel) the pattern is replaced by its mean: the truth then holds no
/// detail a pixel grid can represent only as aliasing, so box filtering's leak counts as error.
Image fresnelPlaneTruth(const Scene& scene, const FrameState& state, bool bandLimited = false);

/// One point of a quality-against-cost curve (one method at one setting on one scene).
struct QualityCostPoint {
  std::string scene;
  std::string method;      ///< "1spp", "ss", "shinya93", "filter", "taa", ...
  double parameter = 0;    ///< The method's knob: spp for supersampling, T for the filter.
  double secondsPerFrame = 0;
  double psnr = 0, ssim = 0;
  std::optional<double> flickerChange, flickerBandEnergy;
};

/// A point from a comparison's overall metrics.
QualityCostPoint qualityCostPoint(const std::string& scene, const std::string& method, double parameter,
                                  double secondsPerFrame, const SequenceMetrics& metrics);

/// The points as CSV (header scene,method,parameter,seconds_per_frame,psnr,ssim,flicker_change,
/// flicker_band_energy; empty cells for missing values), e.g. for gnuplot or matplotlib.
std::string qualityCostCsv(const std::vector<QualityCostPoint>& points);
/// The points as a Markdown table for docs/RESULTS.md.
std::string qualityCostMarkdown(const std::vector<QualityCostPoint>& points);
/// Writes qualityCostCsv(points) to path atomically.
void writeQualityCostCsv(const std::string& path, const std::vector<QualityCostPoint>& points);

/// N_eq: the supersampling point with the smallest parameter (spp) whose PSNR is at least
/// targetPsnr, or nothing if none reaches it.
std::optional<QualityCostPoint> equalQualitySupersampling(const std::vector<QualityCostPoint>& supersampling,
                                                          double targetPsnr);
/// The speed-up time(SS at N_eq) / (time of the 1-spp G-buffer render + time of the filter).
double speedUp(const QualityCostPoint& supersamplingAtEqualQuality, double gbufferSecondsPerFrame,
               double filterSecondsPerFrame);

}  // namespace pixtrace
