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

/// What barycentricsOf needs of a triangle alone, computed once per face: u and v as linear
/// functions of p - a, the dual vectors of its edges (in double: thin triangles make the
/// system ill-conditioned in float); zero on a degenerate triangle.
struct BarycentricDual {
  double u[3] = {0, 0, 0}, v[3] = {0, 0, 0};
  bool degenerate = true;  ///< (0, 0) for every point, as barycentricsOf answers a degenerate triangle.
};

/// The dual of triangle `tri` of `positions`.
inline BarycentricDual barycentricDual(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri) {
  const Vec3 a = positions[tri[0]], e1 = positions[tri[1]] - a, e2 = positions[tri[2]] - a;
  const double x1[3] = {e1.x, e1.y, e1.z}, x2[3] = {e2.x, e2.y, e2.z};
  const double d11 = x1[0] * x1[0] + x1[1] * x1[1] + x1[2] * x1[2], d12 = x1[0] * x2[0] + x1[1] * x2[1] + x1[2] * x2[2],
               d22 = x2[0] * x2[0] + x2[1] * x2[1] + x2[2] * x2[2];
  const double det = d11 * d22 - d12 * d12;
  BarycentricDual dual;
  if (!(det > 1e-12 * d11 * d22)) return dual;  // relative: a sliver's edges are nearly parallel
  dual.degenerate = false;
  for (int k = 0; k < 3; ++k) {
    dual.u[k] = (d22 * x1[k] - d12 * x2[k]) / det;
    dual.v[k] = (d11 * x2[k] - d12 * x1[k]) / det;
  }
  return dual;
}

/// The barycentric (u, v) of point p of triangle `tri` of `positions`, whose dual is `dual`:
/// barycentricPoint's inverse, to rounding (the least-squares solution in the triangle's
/// plane, clamped to the triangle; (0, 0) on a degenerate one).
inline Vec2 barycentricsOf(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri,
                           const BarycentricDual& dual, Vec3 p) {
  if (dual.degenerate) return {0.f, 0.f};
  const Vec3 d = p - positions[tri[0]];
  const double u = std::max(dual.u[0] * d.x + dual.u[1] * d.y + dual.u[2] * d.z, 0.0),
               v = std::max(dual.v[0] * d.x + dual.v[1] * d.y + dual.v[2] * d.z, 0.0);
  const double outside = std::max(u + v - 1.0, 0.0) / 2;  // a point rounded past the far edge
  return {static_cast<float>(std::max(u - outside, 0.0)), static_cast<float>(std::max(v - outside, 0.0))};
}

/// barycentricsOf with the dual computed on the spot.
inline Vec2 barycentricsOf(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri, Vec3 p) {
  return barycentricsOf(positions, tri, barycentricDual(positions, tri), p);
}

/// The dual of every face of `mesh`, from its rest positions.
std::vector<BarycentricDual> restBarycentricDuals(const Mesh& mesh);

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
