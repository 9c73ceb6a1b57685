#include "pixtrace/shade/shading.h"

#include <cmath>

namespace pixtrace {

SurfacePoint surfacePoint(const Scene& scene, uint32_t object, const std::vector<Vec3>& positions,
                          const Mat4& objectToWorld, const Mat4& normalMatrix, uint32_t face, float u, float v) {
  const Object& obj = scene.objects[object];
  const Mesh& mesh = scene.meshes[obj.mesh];
  const auto& tri = mesh.triangles[face];
  float w = 1.f - u - v;
  Vec3 p0 = positions[tri[0]], p1 = positions[tri[1]], p2 = positions[tri[2]];
  Vec3 pObj = p0 * w + p1 * u + p2 * v;
  Vec3 nGeomObj = cross(p1 - p0, p2 - p0);
  Vec3 nObj = nGeomObj;
  // Deformed meshes keep their rest normals only when not deforming; otherwise the face normal is exact.
  if (!mesh.normals.empty() && !obj.deformer.active())
    nObj = mesh.normals[tri[0]] * w + mesh.normals[tri[1]] * u + mesh.normals[tri[2]] * v;
  SurfacePoint sp;
  sp.object = object;
  sp.face = face;
  sp.position = objectToWorld.point(pObj);
  sp.geometricNormal = normalize(normalMatrix.vector(nGeomObj));
  sp.normal = normalize(normalMatrix.vector(nObj));
  if (!mesh.uvs.empty()) sp.uv = mesh.uvs[tri[0]] * w + mesh.uvs[tri[1]] * u + mesh.uvs[tri[2]] * v;
  return sp;
}

LightSample sampleLight(const LightState& light, Vec3 p) {
  LightSample s;
  if (light.kind == Light::Kind::Directional) {
    s.toLight = -light.direction;
    s.radiance = light.radiance;
    return s;
  }
  Vec3 d = light.position - p;
  float dist2 = std::max(dot(d, d), 1e-8f);
  s.distance = std::sqrt(dist2);
  s.toLight = d / s.distance;
  float scale = 1.f / dist2;
  if (light.kind == Light::Kind::Spot) {
    float c = dot(-s.toLight, light.direction);
    float t = (c - light.cosOuter) / std::max(light.cosInner - light.cosOuter, 1e-6f);
    t = std::clamp(t, 0.f, 1.f);
    scale *= t * t * (3.f - 2.f * t);  // smoothstep penumbra of the cone
  }
  s.radiance = light.radiance * scale;
  return s;
}

Vec3 shadeDirect(const Material& material, const SurfacePoint& point, Vec3 eye,
                 const std::vector<LightState>& lights, uint32_t visibleBits) {
  Vec3 albedo = material.diffuse.evaluate(point.uv);
  Vec3 view = normalize(eye - point.position);
  Vec3 n = point.normal;
  // Shade the side facing the viewer, so thin open surfaces (planes) light from both sides.
  if (dot(n, view) < 0) n = -n;
  Vec3 color = material.emission + albedo * material.ambient;
  float diffuseScale = std::max(0.f, 1.f - material.mirror - material.transmission);
  for (size_t i = 0; i < lights.size(); ++i) {
    if (!(visibleBits & (1u << i))) continue;
    LightSample ls = sampleLight(lights[i], point.position);
    float cosTheta = dot(n, ls.toLight);
    if (cosTheta <= 0) continue;
    Vec3 c = albedo * (diffuseScale * cosTheta);
    if (isViewDependent(material)) {
      Vec3 h = normalize(ls.toLight + view);
      float spec = std::pow(std::max(0.f, dot(n, h)), material.shininess);
      c += material.specular * spec;
    }
    color += c * ls.radiance;
  }
  return color;
}

}  // namespace pixtrace
