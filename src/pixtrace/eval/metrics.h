// Image and sequence quality metrics: PSNR, SSIM and two temporal flicker measures.
// Every metric works on display values: linear RGB is clamped to [0,1] and sRGB-encoded
// first, because that is what a viewer sees and what flicker perception responds to.
// Definitions and normalisations: docs/EVAL.md.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pixtrace/core/image.h"

namespace pixtrace {

/// A per-pixel selection of the pixels a metric averages over (all pixels when empty).
struct PixelMask {
  int width = 0, height = 0;
  std::vector<unsigned char> selected;  ///< 1 = pixel counts; row-major.

  bool empty() const { return selected.empty(); }
  /// True when pixel i counts (always true for an empty mask).
  bool counts(size_t i) const { return selected.empty() || selected[i] != 0; }
  /// Number of pixels that count in an image of n pixels.
  size_t countSelected(size_t n) const;
};

/// A mask from an image: a pixel counts when its red channel is at least 0.5 (white = in).
PixelMask maskFromImage(const Image& image);

/// One colour plane of display values (sRGB-encoded, in [0,1]), row-major.
struct Plane {
  int width = 0, height = 0;
  std::vector<float> values;
};

/// The sRGB-encoded, clamped red, green and blue planes of a linear image.
std::vector<Plane> srgbPlanes(const Image& image);
/// Rec. 709 luma Y' = 0.2126 R' + 0.7152 G' + 0.0722 B' of the sRGB-encoded, clamped image.
Plane srgbLuma(const Image& image);

/// Throws Error("<name>: ...") naming the first pixel whose RGB is NaN or infinite.
void requireFinite(const Image& image, const std::string& name);

/// Mean squared error over R'G'B' (sRGB-encoded, clamped) and the selected pixels.
double meanSquaredErrorSrgb(const Image& out, const Image& ref, const PixelMask& mask = {});
/// PSNR in dB for a peak value of 1 from an MSE; +infinity when mse is 0.
double psnrFromMse(double mse);
/// PSNR in dB of out against ref on sRGB-encoded, clamped RGB (peak 1).
double psnrSrgb(const Image& out, const Image& ref, const PixelMask& mask = {});

/// Parameters of SSIM (Wang, Bovik, Sheikh, Simoncelli 2004), defaults as in the paper.
struct SsimParameters {
  int radius = 5;        ///< Window is (2 radius + 1)^2 = 11x11.
  double sigma = 1.5;    ///< Gaussian window standard deviation in pixels.
  double k1 = 0.01, k2 = 0.03;  ///< C1 = (k1 L)^2, C2 = (k2 L)^2 with dynamic range L = 1.
};

/// The per-pixel SSIM map of two planes: the index of the Gaussian window centred on each
/// pixel; at the borders the window is cut to the image and renormalised.
Plane ssimMap(const Plane& a, const Plane& b, const SsimParameters& parameters = {});
/// Mean SSIM on sRGB luma Y' over the selected pixels (window centres).
double ssimSrgbLuma(const Image& out, const Image& ref, const PixelMask& mask = {},
                    const SsimParameters& parameters = {});

/// The temporal flicker measures of an error sequence e_t = Y'(out_t) - Y'(ref_t).
struct FlickerMeasures {
  /// Mean over t >= 1 and selected pixels of |e_t - e_(t-1)|; empty for fewer than 2 frames.
  std::optional<double> meanAbsoluteChange;
  /// Mean over selected pixels of the one-sided power of e_t in 3 <= f <= 8 Hz, normalised so
  /// that summing all bins gives the mean of e_t^2 (Parseval); empty for fewer than 2 frames.
  std::optional<double> bandEnergy;
  std::vector<std::optional<double>> perFrameChange;  ///< mean |e_t - e_(t-1)| per frame; frame 0 has none.
  std::vector<double> bandFrequencies;  ///< Centre frequencies (Hz) of the DFT bins that were summed.
};

/// The band in which the paper's Figure 9 finds flicker most visible.
struct FlickerBand {
  double lowHz = 3, highHz = 8;
};

/// Accumulates the flicker measures frame by frame with memory for one frame plus the band's
/// DFT bins per pixel, so long sequences need not be held in memory.
class FlickerAccumulator {
 public:
  /// For frameCount error frames of width x height sampled at fps frames per second.
  FlickerAccumulator(int width, int height, int frameCount, double fps, PixelMask mask = {},
                     FlickerBand band = {});
  /// Adds the next error frame (luma differences, width x height values).
  void add(const std::vector<float>& error);
  /// The measures over the frames added so far (all frameCount must have been added).
  FlickerMeasures finish() const;

 private:
  int width_, height_, frameCount_;
  double fps_;
  PixelMask mask_;
  std::vector<int> bins_;            ///< DFT bin indices k with f_k in the band.
  std::vector<double> binScale_;     ///< One-sided power normalisation of each bin.
  std::vector<double> re_, im_;      ///< Per pixel, per bin DFT accumulators.
  std::vector<float> previous_;
  int added_ = 0;
  double changeSum_ = 0;
  std::vector<std::optional<double>> perFrameChange_;
};

/// Metrics of one frame pair.
struct FrameMetrics {
  int frame = 0;
  double mse = 0;     ///< On sRGB-encoded RGB.
  double psnr = 0;    ///< dB; +infinity for identical frames.
  double ssim = 0;    ///< Mean SSIM on sRGB luma.
  std::optional<double> flickerChange;  ///< mean |e_t - e_(t-1)|; none for the first frame.
};

/// Metrics of a whole comparison, per frame and overall.
struct SequenceMetrics {
  std::vector<FrameMetrics> frames;
  int width = 0, height = 0;
  size_t maskedPixels = 0;   ///< Pixels averaged over per frame.
  double fps = 0;            ///< Frame rate used for the flicker band.
  std::string fpsSource;     ///< Where fps came from: "--fps", a manifest path, or "default".
  bool framesConsecutive = true;  ///< False when frame numbers have gaps (flicker then spans them).
  double meanMse = 0;
  double psnr = 0;           ///< PSNR of the mean MSE over all frames (finite unless all identical).
  double meanPsnr = 0;       ///< Mean of per-frame PSNR (+infinity if any frame is identical).
  double meanSsim = 0;
  FlickerMeasures flicker;
};

/// Options of a sequence comparison.
struct CompareOptions {
  std::optional<Image> mask;        ///< Mask image (must match the frame size).
  std::string maskName;             ///< File name of the mask, for error messages.
  int firstFrame = -1, endFrame = -1;  ///< Half-open frame-number range; -1 = unbounded.
  std::optional<double> fps;        ///< Frame rate; default: a manifest.json "fps" beside the frames, else 24.
};

/// The frame numbers of dir's frame_NNNNNN.exr files (frame_NNNNNN.png if there is no EXR), ascending.
std::vector<int> listFrameNumbers(const std::string& dir);
/// Path of frame f inside a directory listed by listFrameNumbers (EXR preferred).
std::string frameImagePath(const std::string& dir, int frame);

/// Compares two single images; throws Error naming the file on size mismatch or NaN.
SequenceMetrics compareImageFiles(const std::string& outPath, const std::string& refPath,
                              const CompareOptions& options);
/// Compares two directories of frames matched by frame number (per-frame and overall, flicker
/// at options.fps); throws Error naming the file or directory on any mismatch.
/// onFrame (if set) is called after each frame, for progress reporting.
SequenceMetrics compareSequences(const std::string& outDir, const std::string& refDir,
                                 const CompareOptions& options,
                                 const std::function<void()>& onFrame = {});

}  // namespace pixtrace
