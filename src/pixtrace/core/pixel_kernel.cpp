#include "pixtrace/core/pixel_kernel.h"

#include "pixtrace/core/math.h"

namespace pixtrace {

const std::vector<NamedValue<FilterKernel>>& filterKernelNames() {
  static const std::vector<NamedValue<FilterKernel>> names = {
      {"box", FilterKernel::Box, "one pixel, weight 1"},
      {"tent", FilterKernel::Tent, "2x2 pixels, bilinear"},
      {"gaussian", FilterKernel::Gaussian, "4x4 pixels, sigma 0.5 pixel"}};
  return names;
}

namespace {
constexpr float kGaussianSigma = 0.5f;   // pixels
constexpr float kGaussianRadius = 1.5f;  // 3 sigma

float gaussian1D(float d) {
  return std::exp(-d * d / (2 * kGaussianSigma * kGaussianSigma)) / (std::sqrt(2 * kPi) * kGaussianSigma);
}
}  // namespace

KernelFootprint kernelFootprint(FilterKernel kernel, float x, float y) {
  KernelFootprint f;
  f.x = x;
  f.y = y;
  switch (kernel) {
    case FilterKernel::Box:
      f.x0 = static_cast<int>(std::floor(x));
      f.y0 = static_cast<int>(std::floor(y));
      f.size = 1;
      f.wx[0] = f.wy[0] = 1.f;
      break;
    case FilterKernel::Tent: {
      // Pixel centres within one pixel of the sample; weights 1 - |d| sum to 1 per axis.
      f.x0 = static_cast<int>(std::floor(x - 0.5f));
      f.y0 = static_cast<int>(std::floor(y - 0.5f));
      f.size = 2;
      float fx = x - 0.5f - f.x0, fy = y - 0.5f - f.y0;
      f.wx[0] = 1 - fx; f.wx[1] = fx;
      f.wy[0] = 1 - fy; f.wy[1] = fy;
      break;
    }
    case FilterKernel::Gaussian: {
      f.x0 = static_cast<int>(std::ceil(x - 0.5f - kGaussianRadius));
      f.y0 = static_cast<int>(std::ceil(y - 0.5f - kGaussianRadius));
      f.size = 4;
      // Sampled at unit spacing a sigma = 0.5 Gaussian sums to 1 +- 1.4%, depending on
      // the sub-pixel position; normalising each axis keeps every sample's mass exactly 1,
      // which the coverage estimate relies on.
      float sx = 0, sy = 0;
      for (int k = 0; k < 4; ++k) {
        sx += f.wx[k] = gaussian1D(f.x0 + k + 0.5f - x);
        sy += f.wy[k] = gaussian1D(f.y0 + k + 0.5f - y);
      }
      for (int k = 0; k < 4; ++k) {
        f.wx[k] /= sx;
        f.wy[k] /= sy;
      }
      break;
    }
  }
  return f;
}

}  // namespace pixtrace
