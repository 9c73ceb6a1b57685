// Choosing the pixel-tracing filter's window T from the frame rate (paper, Section 4): the
// filter is a temporal low-pass with cut-off about 1/T, and flicker is most visible at
// 3-8 Hz and hardly at 0.5-1 Hz, so T of one to two seconds pushes the residual aliasing
// flicker below the sensitive band. Reasoning and numbers: docs/EVAL.md.
#pragma once

#include "pixtrace/filter/settings.h"  // autoWindow, the rule this guidance justifies

namespace pixtrace {

/// Magnitude |H(f)| of an N-frame box (moving) average at frequency f for frames at fps:
/// |sin(pi f N / fps) / (N sin(pi f / fps))| (1 at f = 0; the residual-flicker transmission).
double boxWindowGain(double frequencyHz, int windowFrames, double fps);

/// The largest box-window gain over the band [lowHz, highHz] (sampled finely), i.e. how much
/// flicker in the sensitive band survives an N-frame window.
double worstBoxWindowGain(double lowHz, double highHz, int windowFrames, double fps);

}  // namespace pixtrace
