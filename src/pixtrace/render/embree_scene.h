// Ray queries against a Scene at one instant, on Embree 3. One bottom-level BVH per mesh
// (built once and shared by every object that instances it), one per deforming object
// (refitted every frame from Scene::objectPositions), and a top-level scene of instances
// whose transforms are the objects' X(t). The renderer and the filter (exact shadow rays at
// t0) both use it.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/scene/scene.h"

struct RTCRayHit;

namespace pixtrace {

/// The closest hit of a ray: which face of which object, where on it, and how far.
struct RayHit {
  uint32_t object = kNone;  ///< Scene object index, kNone for a miss.
  uint32_t face = 0;        ///< Triangle index in the object's mesh.
  float u = 0, v = 0;       ///< Barycentrics: p = (1-u-v) p0 + u p1 + v p2.
  float t = std::numeric_limits<float>::infinity();  ///< Ray parameter of the hit (direction need not be unit).
  Vec3 geometricNormal;     ///< World-space unit face normal, following the mesh winding.
  bool hit() const { return object != kNone; }
};

/// An Embree device and scene kept in step with a Scene's animation.
class RayScene {
 public:
  /// Builds the static bottom-level BVHs; `scene` must outlive this object.
  explicit RayScene(const Scene& scene);
  ~RayScene();
  RayScene(const RayScene&) = delete;
  RayScene& operator=(const RayScene&) = delete;

  /// Moves every instance to `state` (and re-deforms deforming objects at state.time, or
  /// takes their vertices from `positions` when the caller has them at that time already).
  /// Call before queries; queries are thread safe between two calls.
  void setFrame(const FrameState& state, const FramePositions* positions = nullptr);

  /// The closest hit along origin + t * direction for t in [tNear, tFar].
  RayHit intersect(Vec3 origin, Vec3 direction, float tNear = 0,
                   float tFar = std::numeric_limits<float>::infinity()) const;
  /// The closest hits of `count` rays from one origin (directions[k], t in [0, inf)) into
  /// hits[k], as intersect() would give them one by one. Embree traces them as a coherent
  /// stream, in packets: for rays that start together and fan out a little (a pixel's rays).
  void intersectFan(Vec3 origin, const Vec3* directions, size_t count, RayHit* hits) const;
  /// True if anything blocks origin + t * direction for t in [tNear, tFar].
  bool occluded(Vec3 origin, Vec3 direction, float tNear, float tFar) const;

  /// The object-space vertex positions of object o at the current frame (deformed if deforming).
  const std::vector<Vec3>& objectPositions(uint32_t o) const;
  /// Object-to-world matrix of object o at the current frame.
  const Mat4& objectToWorld(uint32_t o) const { return state_.objectToWorld[o]; }
  /// Its normal matrix (objectToWorld^-1)^T.
  const Mat4& normalMatrix(uint32_t o) const { return normalMatrices_[o]; }
  /// The state set by the last setFrame().
  const FrameState& state() const { return state_; }
  /// True when the last setFrame() was `s` (same frame, time and transforms): setting it again would change nothing.
  bool positionedAt(const FrameState& s) const {
    return state_.objectToWorld.size() == s.objectToWorld.size() && !s.objectToWorld.empty() && state_.frame == s.frame &&
           state_.time == s.time && state_.objectToWorld == s.objectToWorld;
  }
  /// The scene this was built for.
  const Scene& scene() const { return scene_; }

 private:
  /// What Embree's answer `rh` says, with the face normal from the scene's own vertices.
  RayHit hitOf(const RTCRayHit& rh) const;

  struct Impl;
  const Scene& scene_;
  FrameState state_;
  std::vector<Mat4> normalMatrices_;  ///< (X(t)^-1)^T per object, for hit normals.
  std::unique_ptr<Impl> impl_;
};

/// Bit i set when nothing blocks the segment from surface point p (world geometric normal n)
/// to light i: the shadow bits of Section 3.4, shared by the renderer and the filter's
/// exact shadow rays at t0.
uint32_t unshadowedLights(const RayScene& rays, Vec3 p, Vec3 geometricNormal, const std::vector<LightState>& lights);

/// A small offset that moves a ray origin off the surface it starts on, scaled to the
/// magnitude of the point so it stays above float rounding far from the origin.
inline float rayEpsilon(Vec3 p) {
  return 1e-4f * std::max(1.f, std::max(std::abs(p.x), std::max(std::abs(p.y), std::abs(p.z))));
}

}  // namespace pixtrace
