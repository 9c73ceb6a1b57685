#include "pixtrace/scene/scene.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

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

// 1 for an odd check index floor(x), 0 for an even one, for any finite x (an int cast
// overflows for large frequencies); the same parity as (int)floor(x) & 1 where that exists.
static int checkParity(float x) { return std::fabs(std::fmod(static_cast<double>(std::floor(x)), 2.0)) == 1.0; }

Vec3 Texture::evaluate(Vec2 uv) const {
  switch (kind) {
    case Kind::Constant:
      return colorA;
    case Kind::Checker: {
      return (checkParity(uv.x * frequency) ^ checkParity(uv.y * frequency)) ? colorB : colorA;
    }
    case Kind::Stripes: {
      return checkParity(uv.x * frequency) ? colorB : colorA;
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

Vec3 CameraState::rayDirection(Vec2 raster) const { return PrimaryRays(*this).direction(raster); }

PrimaryRays::PrimaryRays(const CameraState& camera)
    : cameraToWorld_(camera.cameraToWorld), focal_(camera.focalPixels()), halfWidth_(0.5f * camera.width),
      halfHeight_(0.5f * camera.height) {}

Vec3 PrimaryRays::direction(Vec2 raster) const {
  Vec3 dirCam{(raster.x - halfWidth_) / focal_, -(raster.y - halfHeight_) / focal_, -1.f};
  return normalize(cameraToWorld_.vector(dirCam));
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
  if (length(back) == 0) back = {0, 0, 1};  // eye on the target: look down -z rather than divide by zero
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

namespace {

// Checks a scene field by field; every failure names the field and the value it holds.
class SceneChecker {
 public:
  explicit SceneChecker(const Scene& scene) : scene_(scene) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error("scene '" + scene_.name + "': " + where + ": " + what);
  }
  static std::string at(const std::string& where, size_t index) { return where + "[" + std::to_string(index) + "]"; }

  void number(double v, const std::string& where) const {
    if (!std::isfinite(v) || std::abs(v) > kMaxSceneMagnitude)
      fail(where, fmt::format("{:g} is not a finite number of magnitude at most {:g}", v, kMaxSceneMagnitude));
  }
  void range(double v, double low, double high, const std::string& where) const {
    if (!(v >= low && v <= high)) fail(where, fmt::format("{:g} is outside [{:g}, {:g}]", v, low, high));
  }
  void vec(Vec3 v, const std::string& where) const {
    number(v.x, where + ".x");
    number(v.y, where + ".y");
    number(v.z, where + ".z");
  }
  template <typename T, typename Check>
  void track(const Track<T>& t, const std::string& where, Check check) const {
    for (size_t i = 0; i < t.keys.size(); ++i) {
      number(t.keys[i].first, at(where, i) + ".time");
      check(t.keys[i].second, at(where, i) + ".value");
    }
  }
  void vecTrack(const Track<Vec3>& t, const std::string& where) const {
    track(t, where, [&](Vec3 v, const std::string& w) { vec(v, w); });
  }
  void floatTrack(const Track<float>& t, const std::string& where) const {
    track(t, where, [&](float v, const std::string& w) { number(v, w); });
  }

  void texture(const Texture& t, const std::string& where) const {
    vec(t.colorA, where + ".colorA");
    vec(t.colorB, where + ".colorB");
    number(t.frequency, where + ".frequency");
    number(t.center, where + ".center");
    if (t.imageRgb && t.imageRgb->size() != 3 * size_t(std::max(t.imageWidth, 0)) * size_t(std::max(t.imageHeight, 0)))
      fail(where + ".image", fmt::format("{} texels for a {}x{} image", t.imageRgb->size() / 3, t.imageWidth, t.imageHeight));
  }
  void material(const Material& m, const std::string& where) const {
    texture(m.diffuse, where + ".diffuse");
    vec(m.specular, where + ".specular");
    vec(m.emission, where + ".emission");
    number(m.shininess, where + ".shininess");
    number(m.ior, where + ".ior");
    number(m.ambient, where + ".ambient");
    range(m.mirror, 0, 1, where + ".mirror");
    range(m.transmission, 0, 1, where + ".transmission");
  }
  void object(const Object& o, const std::string& where) const {
    for (size_t k = 0; k < o.motion.keys.size(); ++k) {
      const TransformKey& key = o.motion.keys[k];
      std::string w = at(where + ".motion.keys", k);
      number(key.time, w + ".time");
      vec(key.translation, w + ".translation");
      vec(key.scale, w + ".scale");
      for (float q : {key.rotation.x, key.rotation.y, key.rotation.z, key.rotation.w}) number(q, w + ".rotation");
    }
    vec(o.motion.spinAxis, where + ".motion.spinAxis");
    number(o.motion.spinRate, where + ".motion.spinRate");
    const Deformer& d = o.deformer;
    vec(d.axis, where + ".deformer.axis");
    vec(d.waveDirection, where + ".deformer.waveDirection");
    number(d.amplitude, where + ".deformer.amplitude");
    number(d.speed, where + ".deformer.speed");
    number(d.wavelength, where + ".deformer.wavelength");
    if (d.kind == Deformer::Kind::Wave && d.active() && !(d.wavelength > 0))
      fail(where + ".deformer.wavelength", fmt::format("{:g} must be positive", d.wavelength));
  }
  void mesh(const Mesh& m, const std::string& where) const {
    for (size_t i = 0; i < m.positions.size(); ++i) vec(m.positions[i], at(where + ".positions", i));
    for (size_t i = 0; i < m.normals.size(); ++i)
      for (float c : {m.normals[i].x, m.normals[i].y, m.normals[i].z})
        if (!std::isfinite(c)) fail(at(where + ".normals", i), fmt::format("{:g} is not finite", c));
    for (size_t i = 0; i < m.uvs.size(); ++i) {
      number(m.uvs[i].x, at(where + ".uvs", i) + ".u");
      number(m.uvs[i].y, at(where + ".uvs", i) + ".v");
    }
    if (!m.normals.empty() && m.normals.size() != m.positions.size())
      fail(where + ".normals", fmt::format("{} normals for {} vertices", m.normals.size(), m.positions.size()));
    if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
      fail(where + ".uvs", fmt::format("{} uvs for {} vertices", m.uvs.size(), m.positions.size()));
    for (size_t t = 0; t < m.triangles.size(); ++t)
      for (uint32_t i : m.triangles[t])
        if (i >= m.positions.size())
          fail(at(where + ".triangles", t), fmt::format("vertex index {} out of range ({} vertices)", i, m.positions.size()));
  }

 private:
  const Scene& scene_;
};

}  // namespace

void Scene::validate() const {
  SceneChecker check(*this);
  if (!(fps > 0 && fps <= 1000)) check.fail("fps", fmt::format("{:g} is outside (0, 1000]", fps));
  check.range(defaultWidth, 1, 16384, "width");
  check.range(defaultHeight, 1, 16384, "height");
  check.range(maxDepth, 1, 8, "maxDepth");
  check.vec(background, "background");
  if (lights.size() > 32) check.fail("lights", fmt::format("{} lights, at most 32 (one shadow bit each)", lights.size()));
  for (size_t i = 0; i < meshes.size(); ++i) check.mesh(meshes[i], "meshes[" + std::to_string(i) + "] '" + meshes[i].name + "'");
  for (size_t i = 0; i < materials.size(); ++i) check.material(materials[i], SceneChecker::at("materials", i));
  for (size_t i = 0; i < objects.size(); ++i) {
    const Object& o = objects[i];
    std::string where = SceneChecker::at("objects", i);
    if (o.mesh >= meshes.size()) check.fail(where + ".mesh", fmt::format("mesh {} is missing ({} meshes)", o.mesh, meshes.size()));
    if (o.material >= materials.size())
      check.fail(where + ".material", fmt::format("material {} is missing ({} materials)", o.material, materials.size()));
    check.object(o, where);
    if (o.deformer.kind == Deformer::Kind::ModalBeam && o.deformer.active())
      for (const VertexBinding& v : o.deformer.modalBeams->bindings())
        if (size_t(v.first) + v.count > meshes[o.mesh].positions.size())
          check.fail(where + ".deformer.modalBeams.bindings",
                     fmt::format("binds vertices {}..{} but mesh '{}' has {}", v.first, size_t(v.first) + v.count,
                                 meshes[o.mesh].name, meshes[o.mesh].positions.size()));
  }
  validateAnimation();
  for (const Mesh& m : meshes) {
    if (!m.normals.empty() && m.normals.size() != m.positions.size())
      throw Error("scene '" + name + "': mesh '" + m.name + "' has a normal count different from its vertex count");
    if (!m.uvs.empty() && m.uvs.size() != m.positions.size())
      throw Error("scene '" + name + "': mesh '" + m.name + "' has a uv count different from its vertex count");
  }
  check.vecTrack(camera.eye, "camera.eye");
  check.vecTrack(camera.target, "camera.target");
  check.floatTrack(camera.fovYDegrees, "camera.fovY");
  for (const auto& [t, fov] : camera.fovYDegrees.keys)
    if (!(fov > 0 && fov < 180)) check.fail("camera.fovY", fmt::format("{:g} degrees is outside (0, 180)", fov));
  check.vec(camera.up, "camera.up");
  for (size_t i = 0; i < lights.size(); ++i) {
    const Light& l = lights[i];
    std::string where = SceneChecker::at("lights", i);
    check.vecTrack(l.position, where + ".position");
    check.vecTrack(l.direction, where + ".direction");
    check.floatTrack(l.intensity, where + ".intensity");
    check.vec(l.color, where + ".color");
    check.number(l.spotInnerDegrees, where + ".spotInner");
    check.number(l.spotOuterDegrees, where + ".spotOuter");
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
