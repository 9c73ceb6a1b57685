#include "pixtrace/eval/window_guidance.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "pixtrace/core/error.h"

namespace pixtrace {

double boxWindowGain(double frequencyHz, int windowFrames, double fps) {
  double x = M_PI * frequencyHz / fps;
  double denominator = windowFrames * std::sin(x);
  if (std::abs(denominator) < 1e-12) return 1.0;  // f is a multiple of fps: every frame sees the same phase
  return std::abs(std::sin(windowFrames * x) / denominator);
}

double worstBoxWindowGain(double lowHz, double highHz, int windowFrames, double fps) {
  const int steps = 1000;  // far finer than the gain's ripple period fps / N
  double worst = 0;
  for (int i = 0; i <= steps; ++i)
    worst = std::max(worst, boxWindowGain(lowHz + (highHz - lowHz) * i / steps, windowFrames, fps));
  return worst;
}

}  // namespace pixtrace
