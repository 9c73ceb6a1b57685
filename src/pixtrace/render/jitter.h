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

/// The R2 point of index `frame`: the Kronecker sequence of the plastic number g, frame x
/// (1/g, 1/g^2) mod 1, starting at (0.5, 0.5).
inline Vec2 r2Point(int frame) {
  constexpr double g = 1.32471795724474602596, a1 = 1.0 / g, a2 = 1.0 / (g * g);
  double i = static_cast<double>(static_cast<uint32_t>(frame));
  double x = 0.5 + i * a1, y = 0.5 + i * a2;
  return {static_cast<float>(x - std::floor(x)), static_cast<float>(y - std::floor(y))};
}

/// Reverses the bits of v (the base-2 radical inverse as a 32-bit fraction).
inline uint32_t reverseBits(uint32_t v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0F0F0F0Fu) | ((v & 0x0F0F0F0Fu) << 4);
  v = ((v >> 8) & 0x00FF00FFu) | ((v & 0x00FF00FFu) << 8);
  return (v >> 16) | (v << 16);
}

/// Nested uniform (Owen) scrambling of a 32-bit fraction: each of its 24 leading bits flips
/// on a hash of the seed and the bits above it, so the scramble keeps the net structure.
inline uint32_t owenScramble(uint32_t v, uint64_t seed) {
  uint32_t out = v;
  for (int bit = 31; bit >= 8; --bit) {
    uint32_t above = bit == 31 ? 0u : v >> (bit + 1);
    out ^= static_cast<uint32_t>(hashCombine(seed, static_cast<uint64_t>(bit), above) & 1u) << bit;
  }
  return out;
}

/// The Owen-scrambled 2-D Sobol point of index `frame` (its aligned windows of 2^m points are
/// (0, m, 2)-nets); `seed` picks the scramble.
inline Vec2 sobolPoint(int frame, uint64_t seed) {
  uint32_t i = static_cast<uint32_t>(frame), y = 0;
  // The second Sobol dimension: its generator matrix is Pascal's triangle mod 2.
  for (uint32_t v = 1u << 31, k = i; k; k >>= 1, v ^= v >> 1)
    if (k & 1u) y ^= v;
  // 24 bits: exact in a float, and below 1.
  return {static_cast<float>(owenScramble(reverseBits(i), hashCombine(seed, 0x50B0u)) >> 8) * 0x1p-24f,
          static_cast<float>(owenScramble(y, hashCombine(seed, 0x50B1u)) >> 8) * 0x1p-24f};
}

/// A rank-1 lattice walked as a rational Kronecker sequence: frame x (a, b) / n mod 1, period n.
/// Any n consecutive frames are the whole lattice, and shorter runs are spread over it.
inline Vec2 latticePoint(int frame, uint32_t n, uint32_t a, uint32_t b) {
  // Unsigned wrap-around keeps frame mod n right for negative frames too (n divides 2^32).
  uint32_t i = static_cast<uint32_t>(frame) % n;
  return {static_cast<float>(i * a % n) / n, static_cast<float>(i * b % n) / n};
}

/// lattice16: frame x (7, 3) / 16, the 16-point lattice with generator 5 (one point in each of
/// the 4x4 strata, the 16 columns and the 16 rows, under any shift); of the steps that walk
/// that lattice, (7, 3) spreads the runs of 8 frames best (offline search, docs/RESULTS.md).
inline Vec2 lattice16Point(int frame) { return latticePoint(frame, 16, 7, 3); }

/// lattice64: frame x (15, 27) / 64, the generator found best over runs of 8, 16, 24 and 32
/// (offline search, docs/RESULTS.md): runs of 16, 24 and 32 frames spread better than Halton's.
inline Vec2 lattice64Point(int frame) { return latticePoint(frame, 64, 15, 27); }

/// The frame's point of the sequence a surface-tracked mode walks, before rotation and shift.
inline Vec2 trackedSequencePoint(JitterMode mode, uint64_t seed, int frame) {
  switch (mode) {
    case JitterMode::R2: return r2Point(frame);
    case JitterMode::Sobol: return sobolPoint(frame, seed);
    case JitterMode::Lattice16: return lattice16Point(frame);
    case JitterMode::Lattice64: return lattice64Point(frame);
    default: return haltonPoint(frame);
  }
}

/// Frames per tracking epoch of the surface-tracked modes. Frame f's points are placed where
/// its epoch's anchor frame saw the surface, so a window's points are one shifted run only
/// while the view changes little between the anchor and the window: a camera that pans or
/// dollies scales and shears the anchor's pixel grid more the further apart they are. Frame 0
/// as the one anchor lost 2-3 dB against 16-spp supersampling by frame 44 on checker; epochs
/// of 32 frames (twice the default window: most windows fall in one or two epochs) kept every
/// frame within 0.3-1.0 dB of it (docs/RESULTS.md, "Tracking epochs").
constexpr int kTrackingEpochFrames = 32;
/// The anchor frame of frame `frame` in tracking epochs of `epochFrames` frames: the epoch's
/// middle frame; frame 0 for every frame if `epochFrames` is 0 (one epoch, the first frame).
inline int trackingAnchorFrame(int frame, int epochFrames) {
  if (epochFrames <= 0) return 0;
  const int k = epochFrames;
  const int epoch = frame >= 0 ? frame / k : -((k - 1 - frame) / k);
  return epoch * k + k / 2;
}

/// Whether the mode shifts its points by the screen motion of the surface (needs the tracker).
inline bool tracksSurfaces(JitterMode mode) {
  return mode == JitterMode::Tracked || mode == JitterMode::R2 || mode == JitterMode::Sobol ||
         mode == JitterMode::Lattice16 || mode == JitterMode::Lattice64 || mode == JitterMode::TrackedPrimary;
}

/// Whether a surface-tracked mode follows, in a pixel whose centre sees a planar mirror, the
/// surface the mirror reflects there (its image carries most of such a pixel's colour and is
/// filtered as a path of its own) rather than the mirror itself.
inline bool tracksReflections(JitterMode mode) { return tracksSurfaces(mode) && mode != JitterMode::TrackedPrimary; }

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
/// point shifted by `surfaceShift`, the raster motion of the surface the pixel centre sees
/// since its epoch's anchor frame (trackingAnchorFrame): the samples then sit at Halton
/// positions on the moving surface, so the ones the filter gathers into a pixel of t0 from T
/// frames are T consecutive Halton points under one common shift (stratified), where a
/// per-pixel rotation would change with the source pixel as the surface moves and leave them
/// random; in a planar mirror the surface is the one reflected there (tracksReflections). r2, sobol, lattice16, lattice64: as tracked, with the
/// points of trackedSequencePoint in place of Halton's. tracked-primary: as tracked, following
/// the mirror itself in mirror pixels.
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
    case JitterMode::Tracked:
    case JitterMode::R2:
    case JitterMode::Sobol:
    case JitterMode::Lattice16:
    case JitterMode::Lattice64:
    case JitterMode::TrackedPrimary: {
      // One rotation for the whole sequence (from the seed alone) keeps the stratification.
      Vec2 h = trackedSequencePoint(mode, seed, frame), r = pixelRotation(seed, -1, -1);
      return {wrapUnit(h.x + r.x + surfaceShift.x), wrapUnit(h.y + r.y + surfaceShift.y)};
    }
  }
  return {0.5f, 0.5f};
}

}  // namespace pixtrace
