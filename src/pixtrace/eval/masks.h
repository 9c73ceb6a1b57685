// Pixel masks taken from a G-buffer frame, for measuring error where it matters:
// around silhouettes (the occluding flows) and inside shadows (re-shading).
#pragma once

#include "pixtrace/eval/metrics.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// Pixels whose 3x3 neighbourhood holds more than one primary object id (misses included).
PixelMask silhouetteMask(const GBufferFrame& frame);

/// Pixels whose primary hit, or a primary hit in their 3x3 neighbourhood, is shadowed
/// from at least one light (a shadow bit cleared): the shadow and its boundary.
PixelMask shadowMask(const GBufferFrame& frame, uint32_t lightCount);

/// Pixels whose 3x3 neighbourhood shows `object` in a mirror: the reflected node of a primary
/// hit (ray-tree slot 1) hit it. Empty of pixels when the frame stores no reflections.
PixelMask reflectionMask(const GBufferFrame& frame, uint32_t object);

/// A mask as a black-and-white image (white = selected), for `pixtrace eval --mask`.
Image maskImage(const PixelMask& mask);

}  // namespace pixtrace
