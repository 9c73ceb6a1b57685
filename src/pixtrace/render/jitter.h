// Per-frame sub-pixel jitter of the single G-buffer sample (Section 3.1: jittering breaks
// the correlation between object motion and sampling).
#pragma once

#include <cmath>
#include <cstdint>

#include "pixtrace/core/random.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// The Halton (2, 3) point of index `frame`, before any per-pixel rotation.
inline Vec2 haltonPoint(int frame) {
  uint32_t i = static_cast<uint32_t>(frame);
  return {radicalInverse(i, 2), radicalInverse(i, 3)};
}

/// The per-pixel Cranley-Patterson rotation of the Halton sequence: a hash of (seed, px, py).
inline Vec2 pixelRotation(uint64_t seed, int px, int py) {
  uint64_t h = hashCombine(seed, 0x4A17u, static_cast<uint64_t>(px), static_cast<uint64_t>(py));
  return {toUnitFloat(h), toUnitFloat(mix64(h))};
}

/// Keeps a value in [0, 1): frac, and guards the float rounding of 1 - tiny up to 1.
inline float wrapUnit(float v) {
  float f = v - std::floor(v);
  return f < 1.f ? f : 0.f;
}

/// The sample offset inside pixel (px, py) for frame `frame`, in [0,1)^2.
/// none: the pixel centre. random: hashed uniform per (seed, frame, pixel). halton: the
/// Halton (2,3) point of the frame index, rotated per pixel, so each pixel's offsets are
/// stratified over frames while neighbouring pixels are decorrelated. tracked: the Halton
/// point shifted by `surfaceShift`, the raster motion since frame 0 of the surface the pixel
/// centre sees: the samples then sit at Halton positions on the moving surface, so the ones
/// the filter gathers into a pixel of t0 from T frames are T consecutive Halton points under
/// one common shift (stratified), where a per-pixel rotation would change with the source
/// pixel as the surface moves and leave them random.
inline Vec2 jitterOffset(JitterMode mode, uint64_t seed, int frame, int px, int py, Vec2 surfaceShift = {0, 0}) {
  switch (mode) {
    case JitterMode::None:
      return {0.5f, 0.5f};
    case JitterMode::Random: {
      uint64_t h = hashCombine(seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(px), static_cast<uint64_t>(py));
      return {toUnitFloat(h), toUnitFloat(mix64(h))};
    }
    case JitterMode::Halton: {
      Vec2 h = haltonPoint(frame), r = pixelRotation(seed, px, py);
      return {wrapUnit(h.x + r.x), wrapUnit(h.y + r.y)};
    }
    case JitterMode::Tracked: {
      // One rotation for the whole sequence (from the seed alone) keeps the stratification.
      Vec2 h = haltonPoint(frame), r = pixelRotation(seed, -1, -1);
      return {wrapUnit(h.x + r.x + surfaceShift.x), wrapUnit(h.y + r.y + surfaceShift.y)};
    }
  }
  return {0.5f, 0.5f};
}

}  // namespace pixtrace
