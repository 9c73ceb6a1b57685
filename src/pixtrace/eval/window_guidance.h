// Choosing the pixel-tracing filter's window T from the frame rate (paper, Section 4): the
// filter is a temporal low-pass with cut-off about 1/T, and flicker is most visible at
// 3-8 Hz and hardly at 0.5-1 Hz, so T of one to two seconds pushes the residual aliasing
// flicker below the sensitive band. Reasoning and numbers: docs/EVAL.md.
#pragma once

namespace pixtrace {

/// The span of animation, in seconds, that `--window auto` covers (the paper's lower bound).
constexpr double kAutoWindowSeconds = 1.0;

/// The window T in frames for `--window auto`: round(kAutoWindowSeconds * fps), at least 1.
/// Throws Error if fps is not a positive finite number.
int autoWindow(float fps);

/// Magnitude |H(f)| of an N-frame box (moving) average at frequency f for frames at fps:
/// |sin(pi f N / fps) / (N sin(pi f / fps))| (1 at f = 0; the residual-flicker transmission).
double boxWindowGain(double frequencyHz, int windowFrames, double fps);

/// The largest box-window gain over the band [lowHz, highHz] (sampled finely), i.e. how much
/// flicker in the sensitive band survives an N-frame window.
double worstBoxWindowGain(double lowHz, double highHz, int windowFrames, double fps);

}  // namespace pixtrace
