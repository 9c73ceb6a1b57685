// The luminance function L_t (Section 3.2, Eq. 6-7): local shading of a surface point from
// its parameters under one instant's lights. Renderer and filter share it, so a sample
// re-shaded by the filter at t0 matches what the renderer would have produced at t0.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// A shading point reconstructed from (object, face, u, v).
struct SurfacePoint {
  Vec3 position;         ///< World space.
  Vec3 normal;           ///< World-space shading normal (interpolated), unit length.
  Vec3 geometricNormal;  ///< World-space face normal, unit length.
  Vec2 uv;               ///< Texture coordinates.
  uint32_t object = 0, face = 0;
};

/// Builds the surface point of face `face` at barycentric (u, v) of `object`, whose
/// object-space vertex positions are `positions` (deformed for the instant, if deforming).
/// `normalMatrix` is (objectToWorld^-1)^T, which hot loops compute once per object.
SurfacePoint surfacePoint(const Scene& scene, uint32_t object, const std::vector<Vec3>& positions,
                          const Mat4& objectToWorld, const Mat4& normalMatrix, uint32_t face, float u, float v);
/// The same, computing the normal matrix (for one-off use).
inline SurfacePoint surfacePoint(const Scene& scene, uint32_t object, const std::vector<Vec3>& positions,
                                 const Mat4& objectToWorld, uint32_t face, float u, float v) {
  return surfacePoint(scene, object, positions, objectToWorld, objectToWorld.inverse().transposed(), face, u, v);
}

/// Where a light is as seen from a point.
struct LightSample {
  Vec3 toLight;           ///< Unit direction from the point towards the light.
  float distance = std::numeric_limits<float>::infinity();  ///< Infinite for directional lights.
  Vec3 radiance;          ///< Incident radiance scale (intensity, falloff and spot cone applied).
};
/// Samples light `light` from world point p.
LightSample sampleLight(const LightState& light, Vec3 p);

/// Local direct shading: emission + ambient + sum over lights whose bit is set in
/// visibleBits of (diffuse + Blinn-Phong specular). `eye` is the viewer (or parent hit).
Vec3 shadeDirect(const Material& material, const SurfacePoint& point, Vec3 eye,
                 const std::vector<LightState>& lights, uint32_t visibleBits);

/// True if the material's shading depends on the view direction (specular highlight).
inline bool isViewDependent(const Material& m) { return m.specular.x + m.specular.y + m.specular.z > 0; }

}  // namespace pixtrace
