#include "pixtrace/scene/scene.h"

#include <cmath>

#include "pixtrace/core/error.h"
#include "pixtrace/scene/modal_beam.h"

namespace pixtrace {

Mat4 RigidAnimation::objectToWorld(float t) const {
  Mat4 keyed;
  if (!keys.empty()) {
    TransformKey k = keys.front();
    if (t >= keys.back().time) {
      k = keys.back();
    } else if (t > keys.front().time) {
      for (size_t i = 1; i < keys.size(); ++i) {
        if (t > keys[i].time) continue;
        const TransformKey& a = keys[i - 1];
        const TransformKey& b = keys[i];
        if (interpolation == Interpolation::Step) { k = a; break; }
        float span = b.time - a.time;
        float s = span > 0 ? (t - a.time) / span : 1.f;
        k.translation = lerp(a.translation, b.translation, s);
        k.scale = lerp(a.scale, b.scale, s);
        k.rotation = slerp(a.rotation, b.rotation, s);
        break;
      }
    }
    keyed = Mat4::trs(k.translation, k.rotation, k.scale);
  }
  if (spinRate == 0) return keyed;
  return keyed * Mat4::rotate(Quat::fromAxisAngle(spinAxis, spinRate * t));
}

Vec3 Deformer::apply(Vec3 p, float t) const {
  if (!active() || kind != Kind::Wave) return p;
  Vec3 dir = normalize(waveDirection);
  float phase = 2.f * kPi * (dot(p, dir) - speed * t) / wavelength;
  return p + normalize(axis) * (amplitude * std::sin(phase));
}

Vec3 Texture::evaluate(Vec2 uv) const {
  switch (kind) {
    case Kind::Constant:
      return colorA;
    case Kind::Checker: {
      int cu = static_cast<int>(std::floor(uv.x * frequency));
      int cv = static_cast<int>(std::floor(uv.y * frequency));
      return ((cu + cv) & 1) ? colorB : colorA;
    }
    case Kind::Stripes: {
      int cu = static_cast<int>(std::floor(uv.x * frequency));
      return (cu & 1) ? colorB : colorA;
    }
    case Kind::Fresnel: {
      float d = uv.x - center;
      float s = 0.5f + 0.5f * std::sin(frequency * d * d);
      return lerp(colorB, colorA, s);
    }
    case Kind::Image: {
      if (!imageRgb || imageWidth <= 0 || imageHeight <= 0) return colorA;
      float fu = uv.x - std::floor(uv.x), fv = uv.y - std::floor(uv.y);
      int x = std::min(imageWidth - 1, static_cast<int>(fu * imageWidth));
      int y = std::min(imageHeight - 1, static_cast<int>(fv * imageHeight));
      const float* p = imageRgb->data() + 3 * (static_cast<size_t>(y) * imageWidth + x);
      return {p[0], p[1], p[2]};
    }
  }
  return colorA;
}

Mat4 CameraState::worldToRaster() const {
  float tanHalf = std::tan(fovYDegrees * kPi / 360.f);
  float aspect = static_cast<float>(width) / static_cast<float>(height);
  Mat4 p;
  p.m = {0.5f * width / (tanHalf * aspect), 0, -0.5f * width, 0,
         0, -0.5f * height / tanHalf, -0.5f * height, 0,
         0, 0, -1, 0,
         0, 0, -1, 0};
  return p * worldToCamera;
}

float CameraState::focalPixels() const {
  return 0.5f * static_cast<float>(height) / std::tan(fovYDegrees * kPi / 360.f);
}

Vec3 CameraState::rayDirection(Vec2 raster) const {
  float f = focalPixels();
  Vec3 dirCam{(raster.x - 0.5f * width) / f, -(raster.y - 0.5f * height) / f, -1.f};
  return normalize(cameraToWorld.vector(dirCam));
}

Vec3 CameraState::project(Vec3 world) const {
  Vec4 h = worldToRaster() * Vec4(world, 1.f);
  if (h.w <= 0) return {0, 0, h.w};
  return {h.x / h.w, h.y / h.w, h.w};
}

bool LightState::operator==(const LightState& o) const {
  return kind == o.kind && position.x == o.position.x && position.y == o.position.y &&
         position.z == o.position.z && direction.x == o.direction.x && direction.y == o.direction.y &&
         direction.z == o.direction.z && radiance.x == o.radiance.x && radiance.y == o.radiance.y &&
         radiance.z == o.radiance.z && cosInner == o.cosInner && cosOuter == o.cosOuter;
}

static Mat4 lookAt(Vec3 eye, Vec3 target, Vec3 up) {
  Vec3 back = normalize(eye - target);  // camera +z points away from the target
  Vec3 right = normalize(cross(up, back));
  if (length(right) == 0) right = {1, 0, 0};
  Vec3 trueUp = cross(back, right);
  Mat4 c;
  c.m = {right.x, trueUp.x, back.x, eye.x,
         right.y, trueUp.y, back.y, eye.y,
         right.z, trueUp.z, back.z, eye.z,
         0, 0, 0, 1};
  return c;
}

FrameState Scene::evaluate(float t, int width, int height, int frame) const {
  FrameState s;
  s.frame = frame;
  s.time = t;
  CameraState& c = s.camera;
  c.eye = camera.eye.at(t, Vec3{0, 1, 5});
  c.cameraToWorld = lookAt(c.eye, camera.target.at(t, Vec3{0, 0, 0}), camera.up);
  c.worldToCamera = c.cameraToWorld.inverse();
  c.fovYDegrees = camera.fovYDegrees.at(t, 45.f);
  c.width = width;
  c.height = height;
  s.objectToWorld.reserve(objects.size());
  for (const Object& o : objects) s.objectToWorld.push_back(o.motion.objectToWorld(t));
  for (const Light& l : lights) {
    LightState ls;
    ls.kind = l.kind;
    ls.position = l.position.at(t, Vec3{0, 5, 0});
    ls.direction = normalize(l.direction.at(t, Vec3{0, -1, 0}));
    ls.radiance = l.color * l.intensity.at(t, 1.f);
    ls.cosInner = std::cos(l.spotInnerDegrees * kPi / 180.f);
    ls.cosOuter = std::cos(l.spotOuterDegrees * kPi / 180.f);
    s.lights.push_back(ls);
  }
  return s;
}

std::vector<Vec3> Scene::objectPositions(uint32_t o, float t) const {
  const Object& obj = objects.at(o);
  std::vector<Vec3> p = meshes.at(obj.mesh).positions;
  if (obj.deformer.kind == Deformer::Kind::ModalBeam && obj.deformer.active()) return obj.deformer.modalBeams->deform(p, t);
  if (obj.deformer.active())
    for (Vec3& v : p) v = obj.deformer.apply(v, t);
  return p;
}

void Scene::validate() const {
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("scene '" + name + "': fps must be positive");
  if (lights.size() > 32) throw Error("scene '" + name + "': at most 32 lights (one shadow bit each)");
  for (const Object& o : objects) {
    if (o.mesh >= meshes.size())
      throw Error("scene '" + name + "': object '" + o.name + "' refers to missing mesh " + std::to_string(o.mesh));
    if (o.material >= materials.size())
      throw Error("scene '" + name + "': object '" + o.name + "' refers to missing material " +
                  std::to_string(o.material));
    if (o.deformer.kind == Deformer::Kind::ModalBeam && o.deformer.active())
      for (const VertexBinding& v : o.deformer.modalBeams->bindings())
        if (size_t(v.first) + v.count > meshes[o.mesh].positions.size())
          throw Error("scene '" + name + "': object '" + o.name + "' binds vertices its mesh does not have");
  }
  for (const Mesh& m : meshes) {
    for (const auto& tri : m.triangles)
      for (uint32_t i : tri)
        if (i >= m.positions.size())
          throw Error("scene '" + name + "': mesh '" + m.name + "' has a triangle index out of range");
    for (const Vec3& p : m.positions)
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
        throw Error("scene '" + name + "': mesh '" + m.name + "' has a non-finite vertex");
    if (!m.normals.empty() && m.normals.size() != m.positions.size())
      throw Error("scene '" + name + "': mesh '" + m.name + "' has a normal count different from its vertex count");
    if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
      throw Error("scene '" + name + "': mesh '" + m.name + "' has a uv count different from its vertex count");
  }
}

}  // namespace pixtrace
