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

/// A node's world matrix with its scale removed: a rigid camera or light frame.
static Mat4 rigidFrame(const Mat4& world) {
  Mat4 f = world;
  for (int c = 0; c < 3; ++c) {
    Vec3 axis = normalize(Vec3{world(0, c), world(1, c), world(2, c)});
    f(0, c) = axis.x; f(1, c) = axis.y; f(2, c) = axis.z;
  }
  return f;
}

FrameState Scene::evaluate(float t, int width, int height, int frame) const {
  FrameState s;
  s.frame = frame;
  s.time = t;
  std::vector<Mat4> nodeWorld = nodes.empty() ? std::vector<Mat4>{} : nodeWorldMatrices(t);
  CameraState& c = s.camera;
  if (camera.node >= 0) {
    c.cameraToWorld = rigidFrame(nodeWorld[camera.node]);
    c.eye = c.cameraToWorld.point({0, 0, 0});
  } else {
    c.eye = camera.eye.at(t, Vec3{0, 1, 5});
    c.cameraToWorld = lookAt(c.eye, camera.target.at(t, Vec3{0, 0, 0}), camera.up);
  }
  c.worldToCamera = c.cameraToWorld.inverse();
  c.fovYDegrees = camera.fovYDegrees.at(t, 45.f);
  c.width = width;
  c.height = height;
  s.objectToWorld.reserve(objects.size());
  for (const Object& o : objects) s.objectToWorld.push_back(o.node >= 0 ? nodeWorld[o.node] : o.motion.objectToWorld(t));
  for (const Light& l : lights) {
    LightState ls;
    ls.kind = l.kind;
    if (l.node >= 0) {
      Mat4 frame = rigidFrame(nodeWorld[l.node]);
      ls.position = frame.point({0, 0, 0});
      ls.direction = normalize(frame.vector({0, 0, -1}));
    } else {
      ls.position = l.position.at(t, Vec3{0, 5, 0});
      ls.direction = normalize(l.direction.at(t, Vec3{0, -1, 0}));
    }
    ls.radiance = l.color * l.intensity.at(t, 1.f);
    ls.cosInner = std::cos(l.spotInnerDegrees * kPi / 180.f);
    ls.cosOuter = std::cos(l.spotOuterDegrees * kPi / 180.f);
    s.lights.push_back(ls);
  }
  return s;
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
  validateAnimation();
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

void Scene::validateAnimation() const {
  auto fail = [&](const std::string& what) { throw Error("scene '" + name + "': " + what); };
  auto checkNode = [&](int n, const std::string& who) {
    if (n < -1 || n >= static_cast<int>(nodes.size())) fail(who + " refers to missing node " + std::to_string(n));
  };
  auto checkSampler = [&](int s, int components, const std::string& who) {
    if (s < 0) return;
    if (s >= static_cast<int>(samplers.size())) fail(who + " refers to missing sampler " + std::to_string(s));
    if (components > 0 && samplers[s].components != components)
      fail(who + " needs a sampler of " + std::to_string(components) + " components, sampler " + std::to_string(s) +
           " has " + std::to_string(samplers[s].components));
  };
  for (size_t i = 0; i < samplers.size(); ++i) {
    const KeyframeSampler& s = samplers[i];
    size_t perKey = static_cast<size_t>(s.components) * (s.interpolation == KeyframeSampler::Interpolation::CubicSpline ? 3 : 1);
    if (s.components < 1 || s.values.size() != perKey * s.times.size())
      fail("sampler " + std::to_string(i) + " has " + std::to_string(s.values.size()) + " values for " +
           std::to_string(s.times.size()) + " keys of " + std::to_string(s.components) + " components");
    for (size_t k = 1; k < s.times.size(); ++k)
      if (!(s.times[k] >= s.times[k - 1])) fail("sampler " + std::to_string(i) + " key times decrease");
  }
  for (size_t n = 0; n < nodes.size(); ++n) {
    const SceneNode& node = nodes[n];
    std::string who = "node " + std::to_string(n);
    if (node.parent >= static_cast<int>(n) || node.parent < -1) fail(who + " must come after its parent " + std::to_string(node.parent));
    checkSampler(node.translationSampler, 3, who);
    checkSampler(node.rotationSampler, 4, who);
    checkSampler(node.scaleSampler, 3, who);
    checkSampler(node.weightsSampler, 0, who);
  }
  checkNode(camera.node, "the camera");
  for (const Light& l : lights) checkNode(l.node, "light '" + l.name + "'");
  for (const Object& o : objects) {
    std::string who = "object '" + o.name + "'";
    checkNode(o.node, who);
    const Deformer& d = o.deformer;
    size_t vertices = o.mesh < meshes.size() ? meshes[o.mesh].positions.size() : 0;
    if (d.morph) {
      checkNode(d.weightsNode, who + " (morph weights)");
      for (const auto& t : d.morph->positionDeltas)
        if (t.size() != vertices) fail(who + " has a morph target whose vertex count differs from its mesh");
      for (const auto& t : d.morph->normalDeltas)
        if (!t.empty() && t.size() != vertices) fail(who + " has a morph target whose normal count differs from its mesh");
    }
    if (d.kind == Deformer::Kind::Skin) {
      if (!d.skin) fail(who + " is skinned but has no skin");
      const SkinBinding& s = *d.skin;
      if (s.inverseBindMatrices.size() != s.jointNodes.size()) fail(who + " has a skin with one inverse bind matrix per joint missing");
      for (uint32_t j : s.jointNodes) checkNode(static_cast<int>(j), who + " (skin joint)");
      if (s.vertexJoints.size() != vertices * s.influences || s.vertexWeights.size() != vertices * s.influences)
        fail(who + " has skin weights for a different vertex count than its mesh");
      for (uint32_t j : s.vertexJoints)
        if (j >= s.jointNodes.size()) fail(who + " has a vertex bound to missing joint " + std::to_string(j));
    }
  }
}

}  // namespace pixtrace
