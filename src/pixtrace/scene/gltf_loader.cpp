// glTF 2.0 import with tinygltf. The node hierarchy is flattened: every mesh primitive becomes
// one Object whose rigid motion is the node's world transform sampled at the key times of all
// animation channels acting on the node or its ancestors (exact for one animated level; a
// sampled approximation when several nested levels animate at once). STEP channels get an
// extra key just before each step; CUBICSPLINE channels use their key values with linear
// interpolation (the tangents are ignored). Skins and morph targets are ignored (rest pose).
#include "pixtrace/scene/gltf_loader.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include <tiny_gltf.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/image.h"
#include "pixtrace/scene/meshgen.h"

namespace pixtrace {

namespace {

class GltfImporter {
 public:
  GltfImporter(std::string path, const tinygltf::Model& model) : path_(std::move(path)), model_(model) {}

  Scene import();

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error(path_, what); }

  std::vector<float> readFloats(int accessorIndex, int components) const;
  std::vector<uint32_t> readIndices(int accessorIndex) const;
  Material convertMaterial(const tinygltf::Material& m) const;
  Texture convertTexture(int textureIndex, Vec3 factor) const;
  Mesh convertPrimitive(const tinygltf::Primitive& p, const std::string& name) const;

  struct NodeTrs {
    Vec3 translation{0, 0, 0};
    Quat rotation{};
    Vec3 scale{1, 1, 1};
  };
  Mat4 localMatrix(int node, float t) const;
  Mat4 worldMatrix(int node, float t) const;
  std::vector<float> keyTimes(int node) const;
  RigidAnimation sampledMotion(int node) const;
  void importCamera(Scene& scene, int node) const;
  void importLight(Scene& scene, int node, int lightIndex) const;
  void frameSceneBounds(Scene& scene) const;

  std::string path_;
  const tinygltf::Model& model_;
  std::vector<int> parent_;
  /// Every TRS channel of every animation, with its sampler.
  struct Channel {
    const tinygltf::AnimationChannel* channel;
    const tinygltf::AnimationSampler* sampler;
  };
  std::vector<Channel> channels_;
};

size_t componentSize(int componentType) {
  switch (componentType) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return 8;
  }
  return 0;
}

/// One component as a float; integer types are normalised when the accessor says so.
float componentValue(const unsigned char* p, int type, bool normalized) {
  auto read = [p](auto value) { std::memcpy(&value, p, sizeof value); return value; };
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return read(float{});
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: return static_cast<float>(read(double{}));
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: { float v = read(uint8_t{}); return normalized ? v / 255.f : v; }
    case TINYGLTF_COMPONENT_TYPE_BYTE: { float v = read(int8_t{}); return normalized ? std::max(v / 127.f, -1.f) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { float v = read(uint16_t{}); return normalized ? v / 65535.f : v; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { float v = read(int16_t{}); return normalized ? std::max(v / 32767.f, -1.f) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: return static_cast<float>(read(uint32_t{}));
    case TINYGLTF_COMPONENT_TYPE_INT: return static_cast<float>(read(int32_t{}));
  }
  return 0;
}

std::vector<float> GltfImporter::readFloats(int accessorIndex, int components) const {
  if (accessorIndex < 0 || accessorIndex >= static_cast<int>(model_.accessors.size()))
    fail("accessor " + std::to_string(accessorIndex) + " does not exist");
  const tinygltf::Accessor& a = model_.accessors[accessorIndex];
  if (tinygltf::GetNumComponentsInType(a.type) != components)
    fail("accessor " + std::to_string(accessorIndex) + " has " + std::to_string(tinygltf::GetNumComponentsInType(a.type)) +
         " components, expected " + std::to_string(components));
  if (a.sparse.isSparse) fail("accessor " + std::to_string(accessorIndex) + " is sparse (not supported)");
  std::vector<float> out(a.count * components, 0.f);
  if (a.bufferView < 0) return out;  // all zeros, as the spec says
  const tinygltf::BufferView& view = model_.bufferViews.at(a.bufferView);
  const tinygltf::Buffer& buffer = model_.buffers.at(view.buffer);
  size_t size = componentSize(a.componentType);
  size_t stride = view.byteStride ? view.byteStride : size * components;
  size_t start = view.byteOffset + a.byteOffset;
  if (a.count > 0 && start + stride * (a.count - 1) + size * components > buffer.data.size())
    fail("accessor " + std::to_string(accessorIndex) + " reads past the end of its buffer");
  for (size_t i = 0; i < a.count; ++i)
    for (int c = 0; c < components; ++c)
      out[i * components + c] = componentValue(&buffer.data[start + i * stride + c * size], a.componentType, a.normalized);
  return out;
}

std::vector<uint32_t> GltfImporter::readIndices(int accessorIndex) const {
  std::vector<float> values = readFloats(accessorIndex, 1);  // exact for indices below 2^24
  std::vector<uint32_t> out(values.size());
  for (size_t i = 0; i < values.size(); ++i) out[i] = static_cast<uint32_t>(values[i]);
  return out;
}

/// An image texture from decoded glTF image data, with the base-colour factor folded into the texels.
Texture imageTexture(const tinygltf::Image& img, Vec3 factor, const std::string& reference) {
  Texture t;
  t.colorA = factor;
  if (img.image.empty() || img.width <= 0 || img.height <= 0 || img.bits != 8 || img.component < 3) return t;
  auto rgb = std::make_shared<std::vector<float>>(static_cast<size_t>(img.width) * img.height * 3);
  for (size_t i = 0; i < static_cast<size_t>(img.width) * img.height; ++i)
    for (int c = 0; c < 3; ++c)
      (*rgb)[3 * i + c] = srgbToLinear(img.image[i * img.component + c] / 255.f) * factor[c];
  t.kind = Texture::Kind::Image;
  t.imageRgb = rgb;
  t.imageWidth = img.width;
  t.imageHeight = img.height;
  t.imagePath = reference;
  return t;
}

Texture GltfImporter::convertTexture(int textureIndex, Vec3 factor) const {
  Texture t;
  t.colorA = factor;
  if (textureIndex < 0 || textureIndex >= static_cast<int>(model_.textures.size())) return t;
  int source = model_.textures[textureIndex].source;
  if (source < 0 || source >= static_cast<int>(model_.images.size())) return t;
  // "file.glb#image3" lets a serialised scene (the G-buffer manifest) find the texels again.
  std::string reference = std::filesystem::absolute(path_).lexically_normal().string() + "#image" + std::to_string(source);
  return imageTexture(model_.images[source], factor, reference);
}

Material GltfImporter::convertMaterial(const tinygltf::Material& m) const {
  Material out;
  out.name = m.name;
  const auto& pbr = m.pbrMetallicRoughness;
  Vec3 base{static_cast<float>(pbr.baseColorFactor[0]), static_cast<float>(pbr.baseColorFactor[1]),
            static_cast<float>(pbr.baseColorFactor[2])};
  out.diffuse = convertTexture(pbr.baseColorTexture.index, base);
  float metallic = static_cast<float>(pbr.metallicFactor), roughness = static_cast<float>(pbr.roughnessFactor);
  // Whitted approximation of metallic-roughness: smooth metals become mirrors, others get a highlight.
  out.mirror = metallic * std::max(0.f, 1.f - 2.f * roughness);
  out.specular = Vec3(0.04f + 0.5f * (1 - roughness));
  out.shininess = 2.f + 200.f * (1 - roughness) * (1 - roughness);
  if (m.emissiveFactor.size() == 3)
    out.emission = {static_cast<float>(m.emissiveFactor[0]), static_cast<float>(m.emissiveFactor[1]),
                    static_cast<float>(m.emissiveFactor[2])};
  if (auto it = m.extensions.find("KHR_materials_transmission"); it != m.extensions.end()) {
    const tinygltf::Value& factor = it->second.Get("transmissionFactor");
    if (factor.IsNumber()) out.transmission = static_cast<float>(factor.GetNumberAsDouble());
  }
  if (auto it = m.extensions.find("KHR_materials_ior"); it != m.extensions.end()) {
    const tinygltf::Value& ior = it->second.Get("ior");
    if (ior.IsNumber()) out.ior = static_cast<float>(ior.GetNumberAsDouble());
  }
  out.transmission = std::clamp(out.transmission, 0.f, 1.f);
  out.mirror = std::clamp(out.mirror, 0.f, 1.f - out.transmission);
  return out;
}

Mesh GltfImporter::convertPrimitive(const tinygltf::Primitive& p, const std::string& name) const {
  Mesh mesh;
  mesh.name = name;
  auto position = p.attributes.find("POSITION");
  if (position == p.attributes.end()) fail("mesh '" + name + "' has a primitive without POSITION");
  std::vector<float> pos = readFloats(position->second, 3);
  for (size_t i = 0; i < pos.size(); i += 3) mesh.positions.push_back({pos[i], pos[i + 1], pos[i + 2]});
  if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
    std::vector<float> n = readFloats(it->second, 3);
    for (size_t i = 0; i < n.size(); i += 3) mesh.normals.push_back({n[i], n[i + 1], n[i + 2]});
  }
  if (auto it = p.attributes.find("TEXCOORD_0"); it != p.attributes.end()) {
    std::vector<float> t = readFloats(it->second, 2);
    for (size_t i = 0; i < t.size(); i += 2) mesh.uvs.push_back({t[i], t[i + 1]});
  }
  std::vector<uint32_t> indices;
  if (p.indices >= 0) {
    indices = readIndices(p.indices);
  } else {
    indices.resize(mesh.positions.size());
    for (size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<uint32_t>(i);
  }
  for (size_t i = 0; i + 2 < indices.size(); i += 3) {
    std::array<uint32_t, 3> tri{indices[i], indices[i + 1], indices[i + 2]};
    for (uint32_t v : tri)
      if (v >= mesh.positions.size()) fail("mesh '" + name + "' has an index out of range");
    mesh.triangles.push_back(tri);
  }
  if (mesh.normals.size() != mesh.positions.size()) mesh.normals.clear();
  if (mesh.uvs.size() != mesh.positions.size()) mesh.uvs.clear();
  computeVertexNormals(mesh);
  return mesh;
}

Vec3 toVec3(const std::vector<double>& v, Vec3 fallback) {
  return v.size() == 3 ? Vec3{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])} : fallback;
}

/// Evaluates one animation channel's sampler at time t into `trs`.
void applyChannel(const std::vector<float>& times, const std::vector<float>& values, int components,
                  const std::string& interpolation, const std::string& targetPath, float t, Vec3& translation,
                  Quat& rotation, Vec3& scale) {
  if (times.empty()) return;
  bool cubic = interpolation == "CUBICSPLINE";
  // For CUBICSPLINE each key stores (in-tangent, value, out-tangent); we use the value only.
  auto value = [&](size_t k, int c) { return values[(cubic ? 3 * k + 1 : k) * components + c]; };
  size_t k1 = std::upper_bound(times.begin(), times.end(), t) - times.begin();
  size_t k0 = k1 == 0 ? 0 : k1 - 1;
  if (k1 >= times.size()) k1 = times.size() - 1;
  float s = 0;
  if (k1 != k0 && interpolation != "STEP") s = (t - times[k0]) / std::max(times[k1] - times[k0], 1e-12f);
  if (t <= times.front()) { k0 = k1 = 0; s = 0; }
  if (targetPath == "rotation") {
    Quat a{value(k0, 0), value(k0, 1), value(k0, 2), value(k0, 3)};
    Quat b{value(k1, 0), value(k1, 1), value(k1, 2), value(k1, 3)};
    rotation = slerp(a, b, s);
  } else {
    Vec3 a{value(k0, 0), value(k0, 1), value(k0, 2)}, b{value(k1, 0), value(k1, 1), value(k1, 2)};
    (targetPath == "translation" ? translation : scale) = lerp(a, b, s);
  }
}

Mat4 GltfImporter::localMatrix(int nodeIndex, float t) const {
  const tinygltf::Node& node = model_.nodes[nodeIndex];
  if (node.matrix.size() == 16) {  // column-major in glTF
    Mat4 m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = static_cast<float>(node.matrix[c * 4 + r]);
    return m;
  }
  Vec3 translation = toVec3(node.translation, {0, 0, 0}), scale = toVec3(node.scale, {1, 1, 1});
  Quat rotation{};
  if (node.rotation.size() == 4)
    rotation = {static_cast<float>(node.rotation[0]), static_cast<float>(node.rotation[1]),
                static_cast<float>(node.rotation[2]), static_cast<float>(node.rotation[3])};
  for (const Channel& c : channels_) {
    if (c.channel->target_node != nodeIndex) continue;
    int components = c.channel->target_path == "rotation" ? 4 : 3;
    applyChannel(readFloats(c.sampler->input, 1), readFloats(c.sampler->output, components), components,
                 c.sampler->interpolation, c.channel->target_path, t, translation, rotation, scale);
  }
  return Mat4::trs(translation, rotation, scale);
}

Mat4 GltfImporter::worldMatrix(int node, float t) const {
  Mat4 m = localMatrix(node, t);
  for (int p = parent_[node]; p >= 0; p = parent_[p]) m = localMatrix(p, t) * m;
  return m;
}

std::vector<float> GltfImporter::keyTimes(int node) const {
  std::set<float> times;
  std::set<int> chain;
  for (int n = node; n >= 0; n = parent_[n]) chain.insert(n);
  for (const Channel& c : channels_) {
    if (!chain.count(c.channel->target_node)) continue;
    std::vector<float> input = readFloats(c.sampler->input, 1);
    for (size_t k = 0; k < input.size(); ++k) {
      times.insert(input[k]);
      // A key just before each step keeps a STEP channel constant until the step.
      if (c.sampler->interpolation == "STEP" && k + 1 < input.size())
        times.insert(std::max(input[k], input[k + 1] - 1e-4f * std::max(1.f, input[k + 1] - input[k])));
    }
  }
  if (times.empty()) times.insert(0.f);
  return {times.begin(), times.end()};
}

/// Splits an affine similarity matrix into translation, rotation and (signed) scale.
TransformKey decompose(const Mat4& m, float time) {
  TransformKey k;
  k.time = time;
  k.translation = {m(0, 3), m(1, 3), m(2, 3)};
  Vec3 cols[3];
  for (int c = 0; c < 3; ++c) cols[c] = {m(0, c), m(1, c), m(2, c)};
  k.scale = {length(cols[0]), length(cols[1]), length(cols[2])};
  if (dot(cross(cols[0], cols[1]), cols[2]) < 0) k.scale.x = -k.scale.x;  // a mirroring transform
  float r[3][3];
  for (int c = 0; c < 3; ++c) {
    Vec3 axis = k.scale[c] != 0 ? cols[c] / k.scale[c] : Vec3{c == 0 ? 1.f : 0.f, c == 1 ? 1.f : 0.f, c == 2 ? 1.f : 0.f};
    r[0][c] = axis.x; r[1][c] = axis.y; r[2][c] = axis.z;
  }
  float trace = r[0][0] + r[1][1] + r[2][2];
  Quat q;
  if (trace > 0) {
    float s = 0.5f / std::sqrt(trace + 1.f);
    q = {(r[2][1] - r[1][2]) * s, (r[0][2] - r[2][0]) * s, (r[1][0] - r[0][1]) * s, 0.25f / s};
  } else if (r[0][0] > r[1][1] && r[0][0] > r[2][2]) {
    float s = 2.f * std::sqrt(1.f + r[0][0] - r[1][1] - r[2][2]);
    q = {0.25f * s, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s, (r[2][1] - r[1][2]) / s};
  } else if (r[1][1] > r[2][2]) {
    float s = 2.f * std::sqrt(1.f + r[1][1] - r[0][0] - r[2][2]);
    q = {(r[0][1] + r[1][0]) / s, 0.25f * s, (r[1][2] + r[2][1]) / s, (r[0][2] - r[2][0]) / s};
  } else {
    float s = 2.f * std::sqrt(1.f + r[2][2] - r[0][0] - r[1][1]);
    q = {(r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, 0.25f * s, (r[1][0] - r[0][1]) / s};
  }
  float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  k.rotation = {q.x / n, q.y / n, q.z / n, q.w / n};
  return k;
}

RigidAnimation GltfImporter::sampledMotion(int node) const {
  RigidAnimation motion;
  for (float t : keyTimes(node)) motion.keys.push_back(decompose(worldMatrix(node, t), t));
  return motion;
}

void GltfImporter::importCamera(Scene& scene, int node) const {
  const tinygltf::Camera& cam = model_.cameras.at(model_.nodes[node].camera);
  float fov = 45;
  if (cam.type == "perspective" && cam.perspective.yfov > 0) fov = static_cast<float>(cam.perspective.yfov * 180.0 / kPi);
  for (float t : keyTimes(node)) {
    Mat4 w = worldMatrix(node, t);
    Vec3 eye = w.point({0, 0, 0});
    scene.camera.eye.keys.push_back({t, eye});
    scene.camera.target.keys.push_back({t, eye + normalize(w.vector({0, 0, -1}))});
  }
  scene.camera.up = normalize(worldMatrix(node, 0).vector({0, 1, 0}));
  scene.camera.fovYDegrees.keys = {{0.f, fov}};
}

void GltfImporter::importLight(Scene& scene, int node, int lightIndex) const {
  if (lightIndex < 0 || lightIndex >= static_cast<int>(model_.lights.size()))
    fail("node " + std::to_string(node) + " refers to missing light " + std::to_string(lightIndex));
  const tinygltf::Light& gl = model_.lights[lightIndex];
  Light l;
  l.name = gl.name;
  if (gl.type == "directional") l.kind = Light::Kind::Directional;
  else if (gl.type == "spot") l.kind = Light::Kind::Spot;
  else l.kind = Light::Kind::Point;
  l.color = toVec3(gl.color, {1, 1, 1});
  l.intensity.keys = {{0.f, static_cast<float>(gl.intensity)}};
  if (l.kind == Light::Kind::Spot) {
    l.spotInnerDegrees = static_cast<float>(gl.spot.innerConeAngle * 180.0 / kPi);
    l.spotOuterDegrees = static_cast<float>(gl.spot.outerConeAngle * 180.0 / kPi);
  }
  for (float t : keyTimes(node)) {
    Mat4 w = worldMatrix(node, t);
    l.position.keys.push_back({t, w.point({0, 0, 0})});
    l.direction.keys.push_back({t, normalize(w.vector({0, 0, -1}))});
  }
  scene.lights.push_back(l);
}

/// Without a camera in the file, looks at the scene's bounds from the front and above.
void GltfImporter::frameSceneBounds(Scene& scene) const {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (size_t o = 0; o < scene.objects.size(); ++o) {
    Mat4 m = scene.objects[o].motion.objectToWorld(0);
    for (const Vec3& p : scene.meshes[scene.objects[o].mesh].positions) {
      Vec3 w = m.point(p);
      lo = {std::min(lo.x, w.x), std::min(lo.y, w.y), std::min(lo.z, w.z)};
      hi = {std::max(hi.x, w.x), std::max(hi.y, w.y), std::max(hi.z, w.z)};
    }
  }
  if (!(lo.x <= hi.x)) lo = hi = Vec3(0);
  Vec3 center = (lo + hi) * 0.5f;
  float radius = std::max(0.5f * length(hi - lo), 1e-3f);
  scene.camera.eye.keys = {{0.f, center + normalize(Vec3{0.3f, 0.5f, 1.f}) * (radius * 2.8f)}};
  scene.camera.target.keys = {{0.f, center}};
  scene.camera.fovYDegrees.keys = {{0.f, 45.f}};
}

Scene GltfImporter::import() {
  Scene scene;
  scene.name = std::filesystem::path(path_).stem().string();
  scene.fps = 24;
  scene.maxDepth = 3;
  parent_.assign(model_.nodes.size(), -1);
  for (size_t n = 0; n < model_.nodes.size(); ++n)
    for (int c : model_.nodes[n].children) {
      if (c < 0 || c >= static_cast<int>(model_.nodes.size())) fail("node " + std::to_string(n) + " has a missing child");
      parent_[c] = static_cast<int>(n);
    }
  for (const tinygltf::Animation& a : model_.animations)
    for (const tinygltf::AnimationChannel& ch : a.channels) {
      if (ch.target_path == "weights") continue;  // morph weights: not supported, rest pose
      if (ch.sampler < 0 || ch.sampler >= static_cast<int>(a.samplers.size()))
        fail("animation '" + a.name + "' has a channel with a missing sampler");
      if (ch.target_node < 0 || ch.target_node >= static_cast<int>(model_.nodes.size()))
        fail("animation '" + a.name + "' targets a missing node");
      channels_.push_back({&ch, &a.samplers[ch.sampler]});
    }
  for (const tinygltf::Material& m : model_.materials) scene.materials.push_back(convertMaterial(m));
  uint32_t defaultMaterial = static_cast<uint32_t>(scene.materials.size());
  scene.materials.push_back(Material{});
  scene.materials.back().name = "default";

  // Meshes are converted once per glTF mesh and shared by every node that instances them.
  std::map<int, std::vector<std::pair<uint32_t, uint32_t>>> converted;  // glTF mesh -> (mesh, material)
  std::vector<int> roots;
  int sceneIndex = model_.defaultScene >= 0 ? model_.defaultScene : 0;
  if (!model_.scenes.empty()) roots = model_.scenes.at(sceneIndex).nodes;
  else for (size_t n = 0; n < model_.nodes.size(); ++n) if (parent_[n] < 0) roots.push_back(static_cast<int>(n));
  bool haveCamera = false;
  std::function<void(int)> visit = [&](int node) {
    const tinygltf::Node& n = model_.nodes.at(node);
    if (n.mesh >= 0) {
      if (!converted.count(n.mesh)) {
        const tinygltf::Mesh& gm = model_.meshes.at(n.mesh);
        for (size_t p = 0; p < gm.primitives.size(); ++p) {
          const tinygltf::Primitive& prim = gm.primitives[p];
          if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;  // points/lines/strips skipped
          std::string name = (gm.name.empty() ? "mesh" + std::to_string(n.mesh) : gm.name) + "#" + std::to_string(p);
          scene.meshes.push_back(convertPrimitive(prim, name));
          uint32_t material = prim.material >= 0 && prim.material < static_cast<int>(model_.materials.size())
                                  ? static_cast<uint32_t>(prim.material) : defaultMaterial;
          converted[n.mesh].push_back({static_cast<uint32_t>(scene.meshes.size() - 1), material});
        }
      }
      RigidAnimation motion = sampledMotion(node);
      for (const auto& [mesh, material] : converted[n.mesh]) {
        Object o;
        o.name = n.name.empty() ? "node" + std::to_string(node) : n.name;
        o.mesh = mesh;
        o.material = material;
        o.motion = motion;
        scene.objects.push_back(o);
      }
    }
    if (n.camera >= 0 && !haveCamera) {
      importCamera(scene, node);
      haveCamera = true;
    }
    if (auto it = n.extensions.find("KHR_lights_punctual"); it != n.extensions.end()) {
      const tinygltf::Value& light = it->second.Get("light");
      if (light.IsInt()) importLight(scene, node, light.Get<int>());
    }
    for (int c : n.children) visit(c);
  };
  for (int r : roots) visit(r);
  if (scene.objects.empty()) fail("no triangle meshes in the default scene");
  if (!haveCamera) frameSceneBounds(scene);
  if (scene.lights.empty()) {
    // A file without lights gets a light from over the camera's shoulder, so it is not black.
    Light l;
    l.name = "default";
    l.kind = Light::Kind::Directional;
    Vec3 eye = scene.camera.eye.at(0), target = scene.camera.target.at(0);
    l.direction.keys = {{0.f, normalize(target - eye + Vec3{0, -0.5f * length(target - eye), 0})}};
    l.intensity.keys = {{0.f, 1.f}};
    scene.lights.push_back(l);
  }
  float end = 0;
  for (const Object& o : scene.objects)
    if (!o.motion.keys.empty()) end = std::max(end, o.motion.keys.back().time);
  for (const auto& [t, eye] : scene.camera.eye.keys) end = std::max(end, t);
  scene.frameCount = end > 0 ? static_cast<int>(std::ceil(end * scene.fps)) + 1 : 24;
  return scene;
}

/// Parses a .gltf/.glb file; throws Error naming it (tinygltf's message on one line).
tinygltf::Model parseGltf(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  bool binary = std::filesystem::path(path).extension() == ".glb";
  bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                   : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    std::string what = err.empty() ? "cannot be parsed as glTF" : err;
    std::replace(what.begin(), what.end(), '\n', ' ');
    while (!what.empty() && what.back() == ' ') what.pop_back();
    throw Error(path, what);
  }
  return model;
}

}  // namespace

Scene loadGltfScene(const std::string& path) {
  tinygltf::Model model = parseGltf(path);
  return GltfImporter(path, model).import();
}

bool isGltfImageReference(const std::string& reference) {
  size_t hash = reference.rfind("#image");
  if (hash == std::string::npos) return false;
  std::string ext = std::filesystem::path(reference.substr(0, hash)).extension().string();
  return ext == ".glb" || ext == ".gltf";
}

Texture loadGltfImage(const std::string& reference, Vec3 factor) {
  size_t hash = reference.rfind("#image");
  std::string path = reference.substr(0, hash);
  int index = std::atoi(reference.c_str() + hash + 6);
  tinygltf::Model model = parseGltf(path);
  if (index < 0 || index >= static_cast<int>(model.images.size()))
    throw Error(path, "has no image " + std::to_string(index) + " (referenced as " + reference + ")");
  return imageTexture(model.images[index], factor, reference);
}

}  // namespace pixtrace
