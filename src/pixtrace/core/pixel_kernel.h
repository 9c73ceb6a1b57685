// The pixel reconstruction kernels w(x) of Eq. 2: which pixels a sample at a raster position
// adds to, and with what weight. The filter splats its traced samples with them, and the
// reference renderer its supersamples, so a filtered frame and its reference can share one
// pixel filter (issue 11: the Fresnel experiment against the band-limited truth).
#pragma once

#include <cmath>
#include <utility>
#include <vector>

#include "pixtrace/core/names.h"

namespace pixtrace {

/// The spatial anti-aliasing kernel w(x) of Eq. 2, in pixel units.
enum class FilterKernel { Box, Tent, Gaussian };
/// The names of the kernels, for parsing, printing and help.
const std::vector<NamedValue<FilterKernel>>& filterKernelNames();

/// The kernel footprint of a sample: the pixels it touches and their weights w(x0 - x).
struct KernelFootprint {
  int x0 = 0, y0 = 0, size = 1;  ///< Top-left pixel and side length (1, 2 or 4).
  float wx[4]{}, wy[4]{};        ///< Separable weights per column and row.
  float x = 0, y = 0;            ///< The sample's raster position (picks the quadrant in each pixel).
};
/// Footprint of kernel k for a sample at raster (x, y). Each kernel integrates to 1.
KernelFootprint kernelFootprint(FilterKernel kernel, float x, float y);
/// Pixel rows a kernel can reach from a sample at row coordinate y: [first, last]. Must
/// agree with kernelFootprint's y0 and size; inline because binning calls it per sample.
inline std::pair<int, int> kernelRows(FilterKernel kernel, float y) {
  switch (kernel) {
    case FilterKernel::Box: {
      int row = static_cast<int>(std::floor(y));
      return {row, row};
    }
    case FilterKernel::Tent: {
      int row = static_cast<int>(std::floor(y - 0.5f));
      return {row, row + 1};
    }
    case FilterKernel::Gaussian: {
      int row = static_cast<int>(std::ceil(y - 2.f));  // centres within 1.5 px (3 sigma)
      return {row, row + 3};
    }
  }
  return {0, 0};
}

}  // namespace pixtrace
