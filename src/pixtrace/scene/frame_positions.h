// Object-space vertex positions of every object at one instant (Section 3.3.1): the mesh's
// rest positions for rigid objects, the deformed ones for deforming objects. With a node's
// (object, face, u, v) they give its object-space hit point, which G-buffer frames do not
// store: the renderer and every reader compute it by this one formula, so it is the same bits.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// The point of triangle `tri` of `positions` at barycentric (u, v).
inline Vec3 barycentricPoint(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri, float u, float v) {
  return positions[tri[0]] * (1.f - u - v) + positions[tri[1]] * u + positions[tri[2]] * v;
}

/// The barycentric (u, v) of point p of triangle `tri` of `positions`: barycentricPoint's
/// inverse, to rounding (the least-squares solution in the triangle's plane, clamped to the
/// triangle; (0, 0) on a degenerate one).
inline Vec2 barycentricsOf(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri, Vec3 p) {
  const Vec3 a = positions[tri[0]], e1 = positions[tri[1]] - a, e2 = positions[tri[2]] - a, d = p - a;
  // In double: thin triangles make the system ill-conditioned in float.
  auto dotD = [](Vec3 x, Vec3 y) { return double(x.x) * y.x + double(x.y) * y.y + double(x.z) * y.z; };
  const double d11 = dotD(e1, e1), d12 = dotD(e1, e2), d22 = dotD(e2, e2), d1 = dotD(d, e1), d2 = dotD(d, e2);
  const double det = d11 * d22 - d12 * d12;
  if (!(det > 1e-12 * d11 * d22)) return {0.f, 0.f};  // relative: a sliver's edges are nearly parallel
  const double u = std::max((d22 * d1 - d12 * d2) / det, 0.0), v = std::max((d11 * d2 - d12 * d1) / det, 0.0);
  const double outside = std::max(u + v - 1.0, 0.0) / 2;  // a point rounded past the far edge
  return {static_cast<float>(std::max(u - outside, 0.0)), static_cast<float>(std::max(v - outside, 0.0))};
}

/// Vertex positions of every object of a scene at time t.
class FramePositions {
 public:
  FramePositions() = default;
  /// Evaluates the deforming objects of `scene` at time t; `scene` must outlive this.
  FramePositions(const Scene& scene, float time);
  /// Object o's object-space vertices at the instant.
  const std::vector<Vec3>& of(uint32_t object) const {
    return deformed_[object].empty() ? scene_->meshes[scene_->objects[object].mesh].positions : deformed_[object];
  }
  /// Object-space hit point of face `face` of `object` at barycentric (u, v).
  Vec3 point(uint32_t object, uint32_t face, float u, float v) const {
    return barycentricPoint(of(object), scene_->meshes[scene_->objects[object].mesh].triangles[face], u, v);
  }

 private:
  const Scene* scene_ = nullptr;
  std::vector<std::vector<Vec3>> deformed_;  ///< Per object; empty for rigid ones.
};

}  // namespace pixtrace
