// Pencil tracing (Section 3.3.2, Eq. 10-11): finding where, at t0, an object point seen
// through a refracting object appears on the screen.
//
// The system matrix is estimated from the sampled rays of t0 itself, as the paper allows:
// t0's G-buffer gives, for each pixel's sample position, the world point its refracted
// ray reaches. Differences to neighbouring samples give the local linear map (the inverse
// of the paraxial system matrix R of Eq. 10), and Eq. 11's confirm-and-repeat iteration
// finds the sample position whose refracted ray reaches the traced point.
#pragma once

#include <cstdint>
#include <vector>

#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

/// What t0's refracted rays reach, per pixel, and the search over it.
class PencilMap {
 public:
  PencilMap() = default;
  /// Builds the map from frame t0, its state and its objects' vertex positions.
  PencilMap(const GBufferFrame& frame, const FrameState& state, const FramePositions& positions);
  /// True if pixel i's primary hit refracts onto a surface.
  bool refracts(size_t i) const { return leafObject_[i] != kNone; }
  /// Searches, from raster position `start`, the sample position whose refracted ray
  /// (through `glass`) reaches world point `target` on `object`. Returns false when the
  /// iteration does not settle within 0.5 pixel, or settles on another surface (the
  /// point is hidden or not visible through the glass at t0).
  bool project(Vec3 target, uint32_t glass, uint32_t object, float startX, float startY, float& x, float& y) const;

 private:
  bool localMap(int px, int py, uint32_t glass, uint32_t object, Vec3 jacobian[2]) const;
  bool matches(int px, int py, uint32_t glass, uint32_t object) const;

  int width_ = 0, height_ = 0;
  std::vector<Vec3> reached_;          ///< World point of the leaf hit, per pixel.
  std::vector<float> sampleX_, sampleY_;  ///< Raster position of each pixel's sample.
  std::vector<uint32_t> glassObject_;  ///< The primary (refracting) object, per pixel.
  std::vector<uint32_t> leafObject_;   ///< The object at the leaf, or kNone.
};

}  // namespace pixtrace
