// Pencil tracing (Section 3.3.2, Eq. 10-11): finding where, at t0, an object point seen
// through a curved mirror or a refracting object appears on the screen.
//
// The system matrix is estimated from the sampled rays of t0 itself, as the paper allows:
// t0's G-buffer gives, for each pixel's sample position, the world point its reflected or
// refracted ray reaches. Differences to neighbouring samples give the local linear map (the
// inverse of the paraxial system matrix R of Eq. 10), and Eq. 11's confirm-and-repeat
// iteration finds the sample position whose ray reaches the traced point. The same map's
// determinant gives the pencil's area ratio, the density term of Eq. 2 for these nodes.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

/// Where a pencil-traced node lands at t0, and the surface area one square pixel sees there.
struct PencilHit {
  float x = 0, y = 0;     ///< Raster position at t0.
  float pixelArea = 0;    ///< World area of the reached surface per square pixel (0: unknown).
};

/// What a frame's reflected and refracted rays reach, per pixel, and the search over it.
class PencilMap {
 public:
  PencilMap() = default;
  /// Builds the maps of every pencil path some pixel of `frame` takes (paths no pixel takes
  /// stay empty); PencilPath::Internal only with `internal` (the filter traces it).
  PencilMap(const GBufferFrame& frame, const FrameState& state, const FramePositions& positions, bool internal);
  /// True if pixel i's primary hit sends a ray along `path` onto a surface.
  bool reaches(PencilPath path, size_t i) const {
    const PathMap& p = paths_[index(path)];
    return !p.leafObject.empty() && p.leafObject[i] != kNone;
  }
  /// Searches, from raster position `start`, the sample position whose ray along `path`
  /// (leaving `surface`, the mirror or glass) reaches world point `target` on `object`.
  /// Returns false when the iteration does not settle within 0.5 pixel, or settles on
  /// another surface (the point is hidden or not visible through that surface at t0).
  bool project(PencilPath path, Vec3 target, uint32_t surface, uint32_t object, float startX, float startY,
               PencilHit& hit) const;
  /// World area of the reached surface per square pixel at pixel i of this frame (0: unknown).
  float pixelArea(PencilPath path, size_t i) const;

 private:
  /// One path's data: the reached world point and the two objects that identify the path.
  struct PathMap {
    std::vector<Vec3> reached;
    std::vector<uint32_t> surfaceObject;  ///< The primary (reflecting or refracting) object.
    std::vector<uint32_t> leafObject;     ///< The object at the path's end, or kNone.
  };
  static size_t index(PencilPath path) { return static_cast<size_t>(path); }
  bool localMap(const PathMap& p, int px, int py, uint32_t surface, uint32_t object, Vec3 jacobian[2]) const;
  bool matches(const PathMap& p, int px, int py, uint32_t surface, uint32_t object) const;

  int width_ = 0, height_ = 0;
  std::vector<float> sampleX_, sampleY_;  ///< Raster position of each pixel's sample.
  std::array<PathMap, kPencilPaths> paths_;
};

}  // namespace pixtrace
