// Exact coverage at moving edges (issue 11, item 5). Where samples of several surfaces land
// in one pixel of t0, the flows' coverage is estimated from how many samples each surface
// left there, and a surface occluded in some frames of the window leaves fewer: the pixel's
// mix of foreground and background is biased, and the bias does not shrink with T. Casting a
// few primary visibility rays at t0 through those pixels only (no shading, no secondary
// rays) gives each surface's exact share; the colours still come from the traced samples.
// This goes beyond the paper, which estimates coverage from the flows alone (Section 2).
// The same holds in planar mirrors: where the reflected image's flows hold several objects,
// rays cast through the mirror (castThroughMirrors) give each reflected surface its share.
#pragma once

#include <cstdint>
#include <vector>

#include "pixtrace/render/embree_scene.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// What one visibility ray at t0 saw.
struct EdgeProbe {
  uint32_t object;  ///< The hit object, or kBackgroundObject (flows.h) for a miss.
  float depth;      ///< View depth of the hit (as traced primary samples carry), +inf for a miss.
  uint8_t quadrant; ///< The 2x2 quadrant of the pixel the ray passed through.
};

/// Most visibility rays per pixel (validEdgeRayCount).
constexpr int kMaxEdgeRays = 64;

/// Visibility rays cast at t0 through a set of pixels.
class EdgeVisibility {
 public:
  /// Casts `raysPerPixel` (a square: 1, 4, 9, ... 64) jittered stratified rays through each
  /// pixel index in `pixels` from `camera`, with `rays` standing at t0. Deterministic: the
  /// jitter hashes (t0, pixel, ray).
  void cast(const RayScene& rays, const CameraState& camera, int frame, int raysPerPixel,
            std::vector<uint32_t> pixels);
  /// The same through planar mirrors: a ray that hits an object with `planarMirror[object]`
  /// set is reflected there, and its probe is what the reflected ray saw, at the virtual depth
  /// (along the ray, through the mirror) that the beam-traced reflected samples carry; a ray
  /// that hits anything else probes nothing (object kNone).
  void castThroughMirrors(const RayScene& rays, const CameraState& camera, int frame, int raysPerPixel,
                          std::vector<uint32_t> pixels, const std::vector<uint8_t>& planarMirror);
  /// The pixels cast through, ascending.
  const std::vector<uint32_t>& pixels() const { return pixels_; }
  /// The rays of the n-th pixel of pixels().
  const EdgeProbe* probes(size_t n) const { return &probes_[n * raysPerPixel_]; }
  /// Rays per pixel of the last cast.
  int raysPerPixel() const { return raysPerPixel_; }
  /// Rays cast by the last cast.
  size_t rayCount() const { return probes_.size(); }

 private:
  /// Casts the stratified rays of every pixel; `probe(directions, count, probes)` fills the
  /// object and depth of a pixel's `count` probes from its rays' directions (from the eye).
  template <class Probe>
  void castEach(const CameraState& camera, int frame, int raysPerPixel, std::vector<uint32_t> pixels, Probe&& probe);

  int raysPerPixel_ = 0;
  std::vector<uint32_t> pixels_;
  std::vector<EdgeProbe> probes_;
};

/// True if n rays per pixel make a square grid the filter accepts (0 = off, up to 64).
bool validEdgeRayCount(int n);

}  // namespace pixtrace
