// The flicker-threshold stimulus of the paper's Appendix: I(x,y;t) = I0 + m sin(2 pi f t) I1
// from two seeded white-noise patterns, written as frames and as a self-contained HTML page
// on which a person adjusts m until the flicker is just noticeable.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pixtrace/core/image.h"

namespace pixtrace {

/// Parameters of the stimulus (the Appendix used 256x256 pixels at 60 Hz).
struct FlickerStimulusSettings {
  double frequencyHz = 4;   ///< f: flicker frequency.
  double amplitude = 0.1;   ///< m: modulation depth in display (sRGB code value / 255) units.
  int frames = 60;          ///< N frames written.
  double fps = 60;          ///< Frame rate at which frame n is at time t = n / fps.
  int size = 256;           ///< Pattern width and height in pixels.
  uint64_t seed = 1;        ///< Seed of the two noise patterns.
};

/// Largest m for which I0 + m sin(.) I1 stays inside the displayable range [0, 1].
constexpr double kMaxFlickerAmplitude = 0.25;

/// Throws Error naming the offending option when the settings cannot make a valid stimulus.
void validateFlickerStimulus(const FlickerStimulusSettings& settings);

/// The two white-noise patterns, in display values: I0 uniform in [0.25, 0.75], I1 uniform in [-1, 1].
struct FlickerPatterns {
  int size = 0;
  std::vector<float> base;        ///< I0, row-major.
  std::vector<float> modulation;  ///< I1, row-major.
};
/// The patterns for a seed; the same seed always gives the same patterns.
FlickerPatterns makeFlickerPatterns(int size, uint64_t seed);

/// The modulation m sin(2 pi f n / fps) of frame n.
double flickerModulation(const FlickerStimulusSettings& settings, int frame);
/// Frame n as a linear image whose sRGB encoding is the display value I0 + modulation I1 (grey).
Image flickerStimulusFrame(const FlickerPatterns& patterns, double modulation);

/// Writes frame_NNNNNN.png and .exr for every frame plus stimulus.json into dir (each atomically);
/// onFrame (if set) is called after each frame.
void writeFlickerStimulus(const FlickerStimulusSettings& settings, const std::string& dir,
                          const std::function<void()>& onFrame = {});

/// A self-contained page (no network) that animates the field at the display's refresh rate with
/// sliders for m and f and records the just-noticeable thresholds as CSV.
std::string flickerStimulusHtml(const FlickerPatterns& patterns, const FlickerStimulusSettings& settings);
/// Writes that page as dir/index.html (atomically) and returns its path.
std::string writeFlickerStimulusPage(const FlickerStimulusSettings& settings, const std::string& dir);

}  // namespace pixtrace
