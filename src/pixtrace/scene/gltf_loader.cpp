// glTF 2.0 import with tinygltf. The node hierarchy becomes Scene::nodes (parents first) and
// one animation clip becomes Scene::samplers, so Scene::evaluate(t) walks the hierarchy
// exactly at any t with the samplers' own STEP, LINEAR or CUBICSPLINE interpolation. Every
// mesh primitive becomes one Object: rigid ones follow their node; morph targets and skins
// become Deformers (a skinned object's vertices are deformed into world space and its rigid
// motion is the identity, as the spec ignores the skinned node's own transform). Every input
// is bounds-checked without wrap-around before it is read; every ignored feature is reported.
#include "pixtrace/scene/gltf_loader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>

#include <stb_image.h>
#include <tiny_gltf.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/image.h"
#include "pixtrace/scene/meshgen.h"

namespace pixtrace {

namespace {

/// Largest accessor element count accepted (a guard against absurd allocations).
constexpr size_t kMaxAccessorCount = size_t{1} << 28;
/// Marks a primitive that was skipped (not triangles).
constexpr uint32_t kSkippedMesh = std::numeric_limits<uint32_t>::max();
/// Largest image side decoded.
constexpr int kMaxImageSide = 16384;

std::string quoted(const std::string& name) { return name.empty() ? std::string() : " '" + name + "'"; }

class GltfImporter {
 public:
  GltfImporter(std::string path, const tinygltf::Model& model, const SceneLoadOptions& options)
      : path_(std::move(path)), model_(model), options_(options) {}

  Scene import();

 private:
  [[noreturn]] void fail(const std::string& what) const { throw Error(path_, what); }
  /// Queues a notice "<what>" about `where` (a field or an object); each distinct notice
  /// becomes one line "<file>: <what> (<where>, ...)".
  void warn(const std::string& what, const std::string& where = "");
  /// Sends the queued notices (after a successful import, so a failure stays one line).
  void flushNotices() const;

  std::vector<float> readView(int viewIndex, size_t byteOffset, size_t count, int componentType, int components,
                              bool normalized, const std::string& where) const;
  std::vector<float> readFloats(int accessorIndex, int components, const std::string& field) const;
  std::vector<Vec3> readVec3s(int accessorIndex, const std::string& field) const;
  Material convertMaterial(const tinygltf::Material& m, size_t index);
  void warnIgnoredMaterialInputs(const tinygltf::Material& m, const std::string& who);
  Texture convertTexture(int textureIndex, Vec3 factor, const std::string& who);
  Mesh convertPrimitive(const tinygltf::Primitive& p, const std::string& name, const std::string& field);
  std::shared_ptr<const MorphTargets> morphTargets(const tinygltf::Primitive& p, size_t vertices, const std::string& field) const;
  std::shared_ptr<const SkinBinding> skinBinding(int skin, const tinygltf::Primitive& p, size_t vertices,
                                                 const std::string& field) const;

  void buildNodes(Scene& scene);
  void importAnimation(Scene& scene);
  KeyframeSampler convertSampler(const tinygltf::Animation& a, int animation, int sampler, const std::string& path,
                                 size_t weightCount) const;
  void importMeshNode(Scene& scene, int node, uint32_t defaultMaterial);
  void importCamera(Scene& scene, int node) const;
  void importLight(Scene& scene, int node, int lightIndex);
  void warnIgnoredFileFeatures();

  std::string path_;
  const tinygltf::Model& model_;
  const SceneLoadOptions& options_;
  std::vector<int> parent_;       ///< glTF parent of each glTF node.
  std::vector<int> sceneNode_;    ///< Scene::nodes index of each glTF node.
  std::map<int, std::vector<std::pair<uint32_t, uint32_t>>> converted_;  ///< glTF mesh -> (mesh, material).
  /// One ignored feature and where it occurs.
  struct Notice {
    std::string what;
    std::vector<std::string> places;
  };
  std::vector<Notice> notices_;
  float clipDuration_ = 0;
};

void GltfImporter::warn(const std::string& what, const std::string& where) {
  auto it = std::find_if(notices_.begin(), notices_.end(), [&](const Notice& n) { return n.what == what; });
  if (it == notices_.end()) it = notices_.insert(notices_.end(), Notice{what, {}});
  if (!where.empty() && std::find(it->places.begin(), it->places.end(), where) == it->places.end()) it->places.push_back(where);
}

void GltfImporter::flushNotices() const {
  constexpr size_t kPlacesShown = 4;
  for (const Notice& n : notices_) {
    std::string line = path_ + ": " + n.what;
    for (size_t i = 0; i < n.places.size() && i < kPlacesShown; ++i) line += (i ? ", " : " (") + n.places[i];
    if (n.places.size() > kPlacesShown) line += " and " + std::to_string(n.places.size() - kPlacesShown) + " more";
    if (!n.places.empty()) line += ")";
    if (options_.warn) options_.warn(line);
    else std::fprintf(stderr, "%s\n", line.c_str());
  }
}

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

/// Reads `count` elements of `components` values of `componentType` from bufferView `viewIndex`
/// at `byteOffset`. `where` names the field for errors. Every offset and length is checked by
/// subtraction, so no sum can wrap around.
std::vector<float> GltfImporter::readView(int viewIndex, size_t byteOffset, size_t count, int componentType,
                                          int components, bool normalized, const std::string& where) const {
  size_t size = componentSize(componentType);
  if (size == 0) fail(where + ".componentType: unknown type " + std::to_string(componentType));
  if (count > kMaxAccessorCount) fail(where + ".count: " + std::to_string(count) + " is too large");
  if (viewIndex < 0 || viewIndex >= static_cast<int>(model_.bufferViews.size()))
    fail(where + ".bufferView: " + std::to_string(viewIndex) + " does not exist");
  std::string viewWhere = "bufferViews[" + std::to_string(viewIndex) + "]";
  const tinygltf::BufferView& view = model_.bufferViews[viewIndex];
  if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size()))
    fail(viewWhere + ".buffer: " + std::to_string(view.buffer) + " does not exist");
  size_t bufferSize = model_.buffers[view.buffer].data.size();
  if (view.byteOffset > bufferSize)
    fail(viewWhere + ".byteOffset: " + std::to_string(view.byteOffset) + " is past the end of its " +
         std::to_string(bufferSize) + "-byte buffer");
  if (view.byteLength > bufferSize - view.byteOffset)
    fail(viewWhere + ".byteLength: " + std::to_string(view.byteLength) + " at offset " + std::to_string(view.byteOffset) +
         " overruns its " + std::to_string(bufferSize) + "-byte buffer");
  if (byteOffset > view.byteLength)
    fail(where + ".byteOffset: " + std::to_string(byteOffset) + " is past the end of " + viewWhere);
  size_t element = size * components;
  size_t stride = view.byteStride ? view.byteStride : element;
  if (stride < element) fail(viewWhere + ".byteStride: " + std::to_string(stride) + " is smaller than one element");
  size_t available = view.byteLength - byteOffset;
  if (count > 0 && (element > available || (count - 1) > (available - element) / stride))
    fail(where + ".count: " + std::to_string(count) + " elements do not fit in " + viewWhere + " (" +
         std::to_string(view.byteLength) + " bytes)");
  std::vector<float> out(count * components, 0.f);
  const unsigned char* base = model_.buffers[view.buffer].data.data() + view.byteOffset + byteOffset;
  for (size_t i = 0; i < count; ++i)
    for (int c = 0; c < components; ++c)
      out[i * components + c] = componentValue(base + i * stride + c * size, componentType, normalized);
  return out;
}

/// Reads accessor `accessorIndex` as `components` floats per element, sparse substitutions
/// applied. `field` names where the index came from, for errors.
std::vector<float> GltfImporter::readFloats(int accessorIndex, int components, const std::string& field) const {
  if (accessorIndex < 0 || accessorIndex >= static_cast<int>(model_.accessors.size()))
    fail(field + ": accessor " + std::to_string(accessorIndex) + " does not exist");
  std::string where = "accessors[" + std::to_string(accessorIndex) + "]";
  const tinygltf::Accessor& a = model_.accessors[accessorIndex];
  int have = tinygltf::GetNumComponentsInType(a.type);
  if (have != components)
    fail(where + ".type: has " + std::to_string(have) + " components, " + field + " needs " + std::to_string(components));
  if (a.count > kMaxAccessorCount) fail(where + ".count: " + std::to_string(a.count) + " is too large");
  if (componentSize(a.componentType) == 0) fail(where + ".componentType: unknown type " + std::to_string(a.componentType));
  std::vector<float> out = a.bufferView < 0  // all zeros, as the spec says
                               ? std::vector<float>(a.count * components, 0.f)
                               : readView(a.bufferView, a.byteOffset, a.count, a.componentType, components, a.normalized, where);
  if (!a.sparse.isSparse) return out;
  std::string sparse = where + ".sparse";
  if (a.sparse.count < 0 || static_cast<size_t>(a.sparse.count) > a.count)
    fail(sparse + ".count: " + std::to_string(a.sparse.count) + " for " + std::to_string(a.count) + " elements");
  size_t n = static_cast<size_t>(a.sparse.count);
  std::vector<float> indices = readView(a.sparse.indices.bufferView, static_cast<size_t>(std::max(0, a.sparse.indices.byteOffset)), n,
                                        a.sparse.indices.componentType, 1, false, sparse + ".indices");
  std::vector<float> values = readView(a.sparse.values.bufferView, static_cast<size_t>(std::max(0, a.sparse.values.byteOffset)), n,
                                       a.componentType, components, a.normalized, sparse + ".values");
  for (size_t i = 0; i < n; ++i) {
    if (!(indices[i] >= 0 && indices[i] < static_cast<float>(a.count)))
      fail(sparse + ".indices: index " + std::to_string(static_cast<long long>(indices[i])) + " out of range (" +
           std::to_string(a.count) + " elements)");
    std::copy_n(&values[i * components], components, &out[static_cast<size_t>(indices[i]) * components]);
  }
  return out;
}

std::vector<Vec3> GltfImporter::readVec3s(int accessorIndex, const std::string& field) const {
  std::vector<float> f = readFloats(accessorIndex, 3, field);
  std::vector<Vec3> v(f.size() / 3);
  for (size_t i = 0; i < v.size(); ++i) v[i] = {f[3 * i], f[3 * i + 1], f[3 * i + 2]};
  return v;
}

/// An image texture from decoded glTF image data, with the base-colour factor folded into the texels.
Texture imageTexture(const tinygltf::Image& img, Vec3 factor, const std::string& reference) {
  Texture t;
  t.colorA = factor;
  if (img.image.empty() || img.width <= 0 || img.height <= 0 || img.bits != 8 || img.component < 3) return t;
  if (img.image.size() < static_cast<size_t>(img.width) * img.height * img.component) return t;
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

Texture GltfImporter::convertTexture(int textureIndex, Vec3 factor, const std::string& who) {
  Texture t;
  t.colorA = factor;
  if (textureIndex < 0) return t;
  if (textureIndex >= static_cast<int>(model_.textures.size()))
    fail(who + ".baseColorTexture.index: texture " + std::to_string(textureIndex) + " does not exist");
  int source = model_.textures[textureIndex].source;
  if (source < 0 || source >= static_cast<int>(model_.images.size())) {
    warn("base colour texture without a usable image ignored", who);
    return t;
  }
  // "file.glb#image3" lets a serialised scene (the G-buffer manifest) find the texels again.
  std::string reference = std::filesystem::absolute(path_).lexically_normal().string() + "#image" + std::to_string(source);
  t = imageTexture(model_.images[source], factor, reference);
  if (t.kind != Texture::Kind::Image)
    warn("base colour image that is not 8-bit RGB(A) ignored", who + " (image " + std::to_string(source) + ")");
  return t;
}

void GltfImporter::warnIgnoredMaterialInputs(const tinygltf::Material& m, const std::string& who) {
  const auto& pbr = m.pbrMetallicRoughness;
  if (pbr.metallicRoughnessTexture.index >= 0) warn("metallic-roughness texture ignored, factors used", who);
  if (m.normalTexture.index >= 0) warn("normal texture ignored", who);
  if (m.occlusionTexture.index >= 0) warn("occlusion texture ignored", who);
  if (m.emissiveTexture.index >= 0) warn("emissive texture ignored, factor used", who);
  if (pbr.baseColorTexture.index >= 0 && pbr.baseColorTexture.texCoord != 0)
    warn("base colour texture on TEXCOORD_" + std::to_string(pbr.baseColorTexture.texCoord) + " ignored, TEXCOORD_0 used", who);
  if (pbr.baseColorTexture.extensions.count("KHR_texture_transform")) warn("KHR_texture_transform ignored", who);
  if (m.alphaMode != "OPAQUE") warn("alphaMode " + m.alphaMode + " ignored, rendered opaque", who);
  if (pbr.baseColorFactor.size() == 4 && pbr.baseColorFactor[3] < 1) warn("base colour alpha ignored", who);
  for (const auto& [name, value] : m.extensions) {
    if (name == "KHR_materials_ior") continue;
    if (name == "KHR_materials_transmission") {
      if (value.Get("transmissionTexture").IsObject()) warn("KHR_materials_transmission transmissionTexture ignored", who);
      continue;
    }
    warn(name + " ignored", who);
  }
}

Material GltfImporter::convertMaterial(const tinygltf::Material& m, size_t index) {
  std::string who = "materials[" + std::to_string(index) + "]" + quoted(m.name);
  warnIgnoredMaterialInputs(m, who);
  Material out;
  out.name = m.name;
  const auto& pbr = m.pbrMetallicRoughness;
  Vec3 base{1, 1, 1};
  if (pbr.baseColorFactor.size() >= 3)
    base = {static_cast<float>(pbr.baseColorFactor[0]), static_cast<float>(pbr.baseColorFactor[1]),
            static_cast<float>(pbr.baseColorFactor[2])};
  out.diffuse = convertTexture(pbr.baseColorTexture.index, base, who);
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

Mesh GltfImporter::convertPrimitive(const tinygltf::Primitive& p, const std::string& name, const std::string& field) {
  Mesh mesh;
  mesh.name = name;
  auto position = p.attributes.find("POSITION");
  if (position == p.attributes.end()) fail(field + ".attributes: no POSITION");
  mesh.positions = readVec3s(position->second, field + ".attributes.POSITION");
  if (auto it = p.attributes.find("NORMAL"); it != p.attributes.end())
    mesh.normals = readVec3s(it->second, field + ".attributes.NORMAL");
  if (auto it = p.attributes.find("TEXCOORD_0"); it != p.attributes.end()) {
    std::vector<float> t = readFloats(it->second, 2, field + ".attributes.TEXCOORD_0");
    for (size_t i = 0; i < t.size(); i += 2) mesh.uvs.push_back({t[i], t[i + 1]});
  }
  for (const auto& [attribute, accessor] : p.attributes) {
    bool used = attribute == "POSITION" || attribute == "NORMAL" || attribute == "TEXCOORD_0" || attribute == "TANGENT" ||
                attribute.rfind("JOINTS_", 0) == 0 || attribute.rfind("WEIGHTS_", 0) == 0;
    if (!used) warn("attribute " + attribute + " ignored", field);
  }
  std::vector<float> indices;
  if (p.indices >= 0) {
    indices = readFloats(p.indices, 1, field + ".indices");  // exact for indices below 2^24
  } else {
    indices.resize(mesh.positions.size());
    for (size_t i = 0; i < indices.size(); ++i) indices[i] = static_cast<float>(i);
  }
  for (size_t i = 0; i + 2 < indices.size(); i += 3) {
    std::array<uint32_t, 3> tri{};
    for (int k = 0; k < 3; ++k) {
      float v = indices[i + k];
      if (!(v >= 0 && v < static_cast<float>(mesh.positions.size())))
        fail(field + ".indices: index " + std::to_string(static_cast<long long>(v)) + " out of range (" +
             std::to_string(mesh.positions.size()) + " vertices)");
      tri[k] = static_cast<uint32_t>(v);
    }
    mesh.triangles.push_back(tri);
  }
  if (mesh.normals.size() != mesh.positions.size()) mesh.normals.clear();
  if (mesh.uvs.size() != mesh.positions.size()) mesh.uvs.clear();
  computeVertexNormals(mesh);
  return mesh;
}

std::shared_ptr<const MorphTargets> GltfImporter::morphTargets(const tinygltf::Primitive& p, size_t vertices,
                                                               const std::string& field) const {
  if (p.targets.empty()) return nullptr;
  auto targets = std::make_shared<MorphTargets>();
  for (size_t i = 0; i < p.targets.size(); ++i) {
    std::string where = field + ".targets[" + std::to_string(i) + "]";
    auto attribute = [&](const char* name) -> std::vector<Vec3> {
      auto it = p.targets[i].find(name);
      if (it == p.targets[i].end()) return {};
      std::vector<Vec3> d = readVec3s(it->second, where + "." + name);
      if (d.size() != vertices)
        fail(where + "." + name + ": " + std::to_string(d.size()) + " deltas for " + std::to_string(vertices) + " vertices");
      return d;
    };
    std::vector<Vec3> positions = attribute("POSITION");
    if (positions.empty()) positions.assign(vertices, Vec3(0));
    targets->positionDeltas.push_back(std::move(positions));
    targets->normalDeltas.push_back(attribute("NORMAL"));
  }
  return targets;
}

std::shared_ptr<const SkinBinding> GltfImporter::skinBinding(int skinIndex, const tinygltf::Primitive& p, size_t vertices,
                                                             const std::string& field) const {
  std::string where = "skins[" + std::to_string(skinIndex) + "]";
  if (skinIndex >= static_cast<int>(model_.skins.size())) fail(field + ".skin: " + std::to_string(skinIndex) + " does not exist");
  const tinygltf::Skin& gs = model_.skins[skinIndex];
  auto skin = std::make_shared<SkinBinding>();
  for (size_t j = 0; j < gs.joints.size(); ++j) {
    int joint = gs.joints[j];
    if (joint < 0 || joint >= static_cast<int>(model_.nodes.size()))
      fail(where + ".joints[" + std::to_string(j) + "]: node " + std::to_string(joint) + " does not exist");
    skin->jointNodes.push_back(static_cast<uint32_t>(sceneNode_[joint]));
  }
  if (gs.joints.empty()) fail(where + ".joints: empty");
  skin->inverseBindMatrices.assign(gs.joints.size(), Mat4{});
  if (gs.inverseBindMatrices >= 0) {
    std::vector<float> m = readFloats(gs.inverseBindMatrices, 16, where + ".inverseBindMatrices");
    if (m.size() / 16 < gs.joints.size())
      fail(where + ".inverseBindMatrices: " + std::to_string(m.size() / 16) + " matrices for " +
           std::to_string(gs.joints.size()) + " joints");
    for (size_t j = 0; j < gs.joints.size(); ++j)
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) skin->inverseBindMatrices[j](r, c) = m[16 * j + c * 4 + r];  // column-major
  }
  int sets = 0;
  while (p.attributes.count("JOINTS_" + std::to_string(sets)) && p.attributes.count("WEIGHTS_" + std::to_string(sets))) ++sets;
  if (sets == 0) fail(field + ".attributes: a skinned mesh needs JOINTS_0 and WEIGHTS_0");
  skin->influences = static_cast<uint32_t>(4 * sets);
  skin->vertexJoints.assign(vertices * skin->influences, 0);
  skin->vertexWeights.assign(vertices * skin->influences, 0.f);
  for (int s = 0; s < sets; ++s) {
    std::string jn = "JOINTS_" + std::to_string(s), wn = "WEIGHTS_" + std::to_string(s);
    std::vector<float> joints = readFloats(p.attributes.at(jn), 4, field + ".attributes." + jn);
    std::vector<float> weights = readFloats(p.attributes.at(wn), 4, field + ".attributes." + wn);
    if (joints.size() != 4 * vertices || weights.size() != 4 * vertices)
      fail(field + ".attributes." + jn + ": counts differ from POSITION (" + std::to_string(vertices) + ")");
    for (size_t v = 0; v < vertices; ++v)
      for (int k = 0; k < 4; ++k) {
        size_t i = v * skin->influences + 4 * s + k;
        float joint = joints[4 * v + k];
        if (!(joint >= 0 && joint < static_cast<float>(gs.joints.size())))
          fail(field + ".attributes." + jn + ": joint " + std::to_string(static_cast<long long>(joint)) + " out of range (" +
               std::to_string(gs.joints.size()) + " joints)");
        skin->vertexJoints[i] = static_cast<uint32_t>(joint);
        skin->vertexWeights[i] = std::max(0.f, weights[4 * v + k]);
      }
  }
  for (size_t v = 0; v < vertices; ++v) {  // normalise: the spec requires a sum of 1
    float* w = &skin->vertexWeights[v * skin->influences];
    float sum = 0;
    for (uint32_t k = 0; k < skin->influences; ++k) sum += w[k];
    if (sum > 0) for (uint32_t k = 0; k < skin->influences; ++k) w[k] /= sum;
    else w[0] = 1;
  }
  return skin;
}

Vec3 toVec3(const std::vector<double>& v, Vec3 fallback) {
  return v.size() == 3 ? Vec3{static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])} : fallback;
}

/// Orders the glTF nodes parents-first into Scene::nodes; a node with two parents or a cycle is an error.
void GltfImporter::buildNodes(Scene& scene) {
  size_t count = model_.nodes.size();
  parent_.assign(count, -1);
  for (size_t n = 0; n < count; ++n) {
    const auto& children = model_.nodes[n].children;
    for (size_t i = 0; i < children.size(); ++i) {
      int c = children[i];
      std::string where = "nodes[" + std::to_string(n) + "].children[" + std::to_string(i) + "]";
      if (c < 0 || c >= static_cast<int>(count)) fail(where + ": node " + std::to_string(c) + " does not exist");
      if (c == static_cast<int>(n)) fail(where + ": node " + std::to_string(c) + " is its own child (a cycle)");
      if (parent_[c] >= 0)
        fail(where + ": node " + std::to_string(c) + " already has parent " + std::to_string(parent_[c]));
      parent_[c] = static_cast<int>(n);
    }
  }
  sceneNode_.assign(count, -1);
  std::vector<int> stack;
  for (size_t n = count; n-- > 0;)
    if (parent_[n] < 0) stack.push_back(static_cast<int>(n));
  while (!stack.empty()) {
    int n = stack.back();
    stack.pop_back();
    const tinygltf::Node& g = model_.nodes[n];
    sceneNode_[n] = static_cast<int>(scene.nodes.size());
    SceneNode node;
    node.name = g.name;
    node.parent = parent_[n] >= 0 ? sceneNode_[parent_[n]] : -1;
    if (g.matrix.size() == 16) {  // column-major in glTF
      node.useMatrix = true;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) node.matrix(r, c) = static_cast<float>(g.matrix[c * 4 + r]);
    }
    node.translation = toVec3(g.translation, {0, 0, 0});
    node.scale = toVec3(g.scale, {1, 1, 1});
    if (g.rotation.size() == 4) {
      Quat q{static_cast<float>(g.rotation[0]), static_cast<float>(g.rotation[1]), static_cast<float>(g.rotation[2]),
             static_cast<float>(g.rotation[3])};
      float len = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
      if (!(len > 0)) fail("nodes[" + std::to_string(n) + "].rotation: zero quaternion");
      node.rotation = {q.x / len, q.y / len, q.z / len, q.w / len};
    }
    for (double w : g.weights) node.weights.push_back(static_cast<float>(w));
    if (node.weights.empty() && g.mesh >= 0 && g.mesh < static_cast<int>(model_.meshes.size()))
      for (double w : model_.meshes[g.mesh].weights) node.weights.push_back(static_cast<float>(w));
    scene.nodes.push_back(node);
    for (auto c = g.children.rbegin(); c != g.children.rend(); ++c) stack.push_back(*c);
  }
  for (size_t n = 0; n < count; ++n)
    if (sceneNode_[n] < 0)
      fail("nodes[" + std::to_string(n) + "].children: the node hierarchy has a cycle through node " + std::to_string(n));
}

KeyframeSampler GltfImporter::convertSampler(const tinygltf::Animation& a, int animation, int samplerIndex,
                                             const std::string& targetPath, size_t weightCount) const {
  std::string where = "animations[" + std::to_string(animation) + "].samplers[" + std::to_string(samplerIndex) + "]";
  const tinygltf::AnimationSampler& gs = a.samplers[samplerIndex];
  KeyframeSampler s;
  if (gs.interpolation == "STEP") s.interpolation = KeyframeSampler::Interpolation::Step;
  else if (gs.interpolation == "CUBICSPLINE") s.interpolation = KeyframeSampler::Interpolation::CubicSpline;
  else if (gs.interpolation == "LINEAR" || gs.interpolation.empty()) s.interpolation = KeyframeSampler::Interpolation::Linear;
  else fail(where + ".interpolation: unknown value '" + gs.interpolation + "'");
  s.times = readFloats(gs.input, 1, where + ".input");
  for (size_t k = 0; k < s.times.size(); ++k)
    if (!std::isfinite(s.times[k]) || (k > 0 && !(s.times[k] > s.times[k - 1])))
      fail(where + ".input: key time " + std::to_string(s.times[k]) + " at key " + std::to_string(k) +
           " is not finite and increasing");
  if (s.times.empty()) fail(where + ".input: no keys");
  s.components = targetPath == "rotation" ? 4 : targetPath == "weights" ? static_cast<int>(weightCount) : 3;
  if (s.components < 1) fail(where + ": animates the weights of a node without morph targets");
  size_t elements = s.interpolation == KeyframeSampler::Interpolation::CubicSpline ? 3 : 1;
  size_t perKey = elements * (targetPath == "weights" ? weightCount : 1);
  std::vector<float> values = readFloats(gs.output, targetPath == "weights" ? 1 : s.components, where + ".output");
  size_t expected = s.times.size() * perKey * (targetPath == "weights" ? 1 : static_cast<size_t>(s.components));
  if (values.size() != expected)
    fail(where + ".output: " + std::to_string(values.size()) + " values where " + std::to_string(s.times.size()) +
         " keys need " + std::to_string(expected));
  for (float v : values)
    if (!std::isfinite(v)) fail(where + ".output: a value is not finite");
  s.values = std::move(values);
  return s;
}

/// Picks the clip named or numbered by options.animation (default: the first) and attaches its
/// channels to the nodes; other clips do not play.
void GltfImporter::importAnimation(Scene& scene) {
  const auto& clips = model_.animations;
  if (clips.empty()) {
    if (!options_.animation.empty()) fail("--animation " + options_.animation + ": the file has no animations");
    return;
  }
  int chosen = 0;
  if (!options_.animation.empty()) {
    chosen = -1;
    const std::string& want = options_.animation;
    for (size_t i = 0; i < clips.size(); ++i)
      if (clips[i].name == want) chosen = static_cast<int>(i);
    if (chosen < 0 && !want.empty() && std::all_of(want.begin(), want.end(), [](unsigned char c) { return std::isdigit(c) != 0; }) && want.size() < 9)
      if (int index = std::atoi(want.c_str()); index < static_cast<int>(clips.size())) chosen = index;
    if (chosen < 0) {
      std::string names;
      for (size_t i = 0; i < clips.size(); ++i) names += (i ? ", " : "") + std::to_string(i) + quoted(clips[i].name);
      fail("--animation " + want + ": no such clip (the file has " + names + ")");
    }
  }
  const tinygltf::Animation& a = clips[chosen];
  std::map<std::pair<int, std::string>, int> samplerOf;  // (glTF sampler, path) -> Scene::samplers index
  for (size_t c = 0; c < a.channels.size(); ++c) {
    const tinygltf::AnimationChannel& ch = a.channels[c];
    std::string where = "animations[" + std::to_string(chosen) + "].channels[" + std::to_string(c) + "]";
    if (ch.sampler < 0 || ch.sampler >= static_cast<int>(a.samplers.size()))
      fail(where + ".sampler: " + std::to_string(ch.sampler) + " does not exist");
    if (ch.target_node < 0) {
      warn("animation channel without a target node ignored (KHR_animation_pointer?)", where);
      continue;
    }
    if (ch.target_node >= static_cast<int>(model_.nodes.size()))
      fail(where + ".target.node: " + std::to_string(ch.target_node) + " does not exist");
    SceneNode& node = scene.nodes[sceneNode_[ch.target_node]];
    int* slot = ch.target_path == "translation" ? &node.translationSampler
                : ch.target_path == "rotation"  ? &node.rotationSampler
                : ch.target_path == "scale"     ? &node.scaleSampler
                : ch.target_path == "weights"   ? &node.weightsSampler : nullptr;
    if (!slot) {
      warn("animation of '" + ch.target_path + "' ignored", where);
      continue;
    }
    if (node.useMatrix) {
      warn("animation of a node given by a matrix ignored", where);
      continue;
    }
    size_t weightCount = 0;
    if (int mesh = model_.nodes[ch.target_node].mesh; mesh >= 0 && mesh < static_cast<int>(model_.meshes.size()))
      for (const auto& p : model_.meshes[mesh].primitives) weightCount = std::max(weightCount, p.targets.size());
    auto key = std::make_pair(ch.sampler, ch.target_path);
    if (!samplerOf.count(key)) {
      samplerOf[key] = static_cast<int>(scene.samplers.size());
      scene.samplers.push_back(convertSampler(a, chosen, ch.sampler, ch.target_path, weightCount));
    }
    *slot = samplerOf[key];
    clipDuration_ = std::max(clipDuration_, scene.samplers[*slot].endTime());
  }
  if (options_.animation.empty())
    warn("playing animation 0" + quoted(a.name) + " (" + std::to_string(clipDuration_).substr(0, 5) + " s)" +
         (clips.size() > 1 ? "; " + std::to_string(clips.size()) + " clips, --animation NAME|INDEX picks another" : ""));
}

void GltfImporter::importMeshNode(Scene& scene, int node, uint32_t defaultMaterial) {
  const tinygltf::Node& n = model_.nodes[node];
  if (n.mesh >= static_cast<int>(model_.meshes.size()))
    fail("nodes[" + std::to_string(node) + "].mesh: " + std::to_string(n.mesh) + " does not exist");
  const tinygltf::Mesh& gm = model_.meshes[n.mesh];
  std::string meshField = "meshes[" + std::to_string(n.mesh) + "]";
  if (!converted_.count(n.mesh)) {  // converted once, shared by every node that instances it
    auto& list = converted_[n.mesh];
    for (size_t p = 0; p < gm.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = gm.primitives[p];
      std::string field = meshField + ".primitives[" + std::to_string(p) + "]";
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) {
        warn("primitive that is not triangles skipped", field + " (mode " + std::to_string(prim.mode) + ")");
        list.push_back({kSkippedMesh, 0});
        continue;
      }
      std::string name = (gm.name.empty() ? "mesh" + std::to_string(n.mesh) : gm.name) + "#" + std::to_string(p);
      scene.meshes.push_back(convertPrimitive(prim, name, field));
      uint32_t material = prim.material >= 0 && prim.material < static_cast<int>(model_.materials.size())
                              ? static_cast<uint32_t>(prim.material) : defaultMaterial;
      list.push_back({static_cast<uint32_t>(scene.meshes.size() - 1), material});
    }
  }
  const auto& list = converted_[n.mesh];
  for (size_t p = 0; p < list.size(); ++p) {
    auto [mesh, material] = list[p];
    if (mesh == kSkippedMesh) continue;
    const tinygltf::Primitive& prim = gm.primitives[p];
    std::string field = meshField + ".primitives[" + std::to_string(p) + "]";
    size_t vertices = scene.meshes[mesh].positions.size();
    Object o;
    o.name = n.name.empty() ? "node" + std::to_string(node) : n.name;
    o.mesh = mesh;
    o.material = material;
    o.node = sceneNode_[node];
    o.deformer.morph = morphTargets(prim, vertices, field);
    if (o.deformer.morph) {
      o.deformer.kind = Deformer::Kind::Morph;
      o.deformer.weightsNode = sceneNode_[node];
      scene.nodes[o.deformer.weightsNode].weights.resize(o.deformer.morph->positionDeltas.size(), 0.f);
    }
    if (n.skin >= 0) {
      o.deformer.kind = Deformer::Kind::Skin;
      o.deformer.skin = skinBinding(n.skin, prim, vertices, field);
      o.node = -1;  // skinned vertices land in world space; the node's own transform is ignored
    }
    scene.objects.push_back(std::move(o));
  }
}

void GltfImporter::importCamera(Scene& scene, int node) const {
  int index = model_.nodes[node].camera;
  if (index >= static_cast<int>(model_.cameras.size()))
    fail("nodes[" + std::to_string(node) + "].camera: " + std::to_string(index) + " does not exist");
  const tinygltf::Camera& cam = model_.cameras[index];
  float fov = 45;
  if (cam.type == "perspective" && cam.perspective.yfov > 0) fov = static_cast<float>(cam.perspective.yfov * 180.0 / kPi);
  scene.camera.node = sceneNode_[node];
  scene.camera.fovYDegrees.keys = {{0.f, fov}};
}

void GltfImporter::importLight(Scene& scene, int node, int lightIndex) {
  if (lightIndex < 0 || lightIndex >= static_cast<int>(model_.lights.size()))
    fail("nodes[" + std::to_string(node) + "].extensions.KHR_lights_punctual.light: " + std::to_string(lightIndex) +
         " does not exist");
  const tinygltf::Light& gl = model_.lights[lightIndex];
  std::string who = "KHR_lights_punctual.lights[" + std::to_string(lightIndex) + "]" + quoted(gl.name);
  Light l;
  l.name = gl.name;
  if (gl.type == "directional") l.kind = Light::Kind::Directional;
  else if (gl.type == "spot") l.kind = Light::Kind::Spot;
  else l.kind = Light::Kind::Point;
  l.color = toVec3(gl.color, {1, 1, 1});
  l.intensity.keys = {{0.f, static_cast<float>(gl.intensity)}};
  if (gl.range > 0) warn("light range ignored, no cut-off", who);
  if (l.kind == Light::Kind::Spot) {
    l.spotInnerDegrees = static_cast<float>(gl.spot.innerConeAngle * 180.0 / kPi);
    l.spotOuterDegrees = static_cast<float>(gl.spot.outerConeAngle * 180.0 / kPi);
  }
  l.node = sceneNode_[node];
  scene.lights.push_back(l);
}

void GltfImporter::warnIgnoredFileFeatures() {
  static const std::set<std::string> handled = {"KHR_lights_punctual", "KHR_materials_transmission", "KHR_materials_ior",
                                                "KHR_mesh_quantization"};
  for (const std::string& e : model_.extensionsUsed)
    if (!handled.count(e) && e.rfind("KHR_materials_", 0) != 0 && e != "KHR_texture_transform") warn("extension " + e + " ignored");
  if (model_.scenes.size() > 1) warn(std::to_string(model_.scenes.size()) + " scenes: only the default scene is rendered");
  if (model_.cameras.size() > 1) warn(std::to_string(model_.cameras.size()) + " cameras: only the first one found is used");
  for (size_t c = 0; c < model_.cameras.size(); ++c)
    if (model_.cameras[c].type == "orthographic") warn("orthographic projection ignored, perspective used", "cameras[" + std::to_string(c) + "]");
}

Scene GltfImporter::import() {
  Scene scene;
  scene.name = std::filesystem::path(path_).stem().string();
  scene.fps = options_.fps > 0 ? options_.fps : 24;
  if (options_.fps < 0 || !std::isfinite(options_.fps)) fail("--fps must be positive");
  scene.maxDepth = 3;
  warnIgnoredFileFeatures();
  buildNodes(scene);
  importAnimation(scene);
  for (size_t m = 0; m < model_.materials.size(); ++m) scene.materials.push_back(convertMaterial(model_.materials[m], m));
  uint32_t defaultMaterial = static_cast<uint32_t>(scene.materials.size());
  scene.materials.push_back(Material{});
  scene.materials.back().name = "default";

  std::vector<int> roots;
  if (!model_.scenes.empty()) {
    int sceneIndex = model_.defaultScene >= 0 ? model_.defaultScene : 0;
    if (sceneIndex >= static_cast<int>(model_.scenes.size())) fail("scene: " + std::to_string(sceneIndex) + " does not exist");
    roots = model_.scenes[sceneIndex].nodes;
  } else {
    for (size_t n = 0; n < model_.nodes.size(); ++n) if (parent_[n] < 0) roots.push_back(static_cast<int>(n));
  }
  bool haveCamera = false;
  std::vector<int> stack(roots.rbegin(), roots.rend());
  while (!stack.empty()) {  // the hierarchy is a forest (buildNodes checked), so this ends
    int node = stack.back();
    stack.pop_back();
    if (node < 0 || node >= static_cast<int>(model_.nodes.size())) fail("scenes: node " + std::to_string(node) + " does not exist");
    const tinygltf::Node& n = model_.nodes[node];
    if (n.mesh >= 0) importMeshNode(scene, node, defaultMaterial);
    if (n.camera >= 0 && !haveCamera) {
      importCamera(scene, node);
      haveCamera = true;
    }
    if (auto it = n.extensions.find("KHR_lights_punctual"); it != n.extensions.end()) {
      const tinygltf::Value& light = it->second.Get("light");
      if (light.IsInt()) importLight(scene, node, light.Get<int>());
    }
    for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) stack.push_back(*c);
  }
  if (scene.objects.empty()) fail("no triangle meshes in the default scene");
  addDefaultView(scene, !haveCamera);
  // A clip longer than a day of frames is a damaged file (fuzz_gltf: key times of 1e25 s), not a shot.
  constexpr double kMaxFrames = 24.0 * 3600 * 24;
  double frames = clipDuration_ > 0 ? std::ceil(double(clipDuration_) * scene.fps - 1e-3) + 1 : 24;
  if (!(frames <= kMaxFrames))
    throw Error(path_, "the animation lasts " + std::to_string(clipDuration_) + " s, over " +
                           std::to_string(static_cast<long>(kMaxFrames)) + " frames");
  scene.frameCount = static_cast<int>(frames);
  flushNotices();
  return scene;
}

/// True when [bytes, bytes + size) lies inside one of the model's buffers. tinygltf hands an
/// image's bufferView to the loader without checking it against its buffer (fuzz_gltf: a view
/// running past the binary chunk made the PNG check read beyond the heap block).
bool insideABuffer(const tinygltf::Model& model, const unsigned char* bytes, int size) {
  auto at = reinterpret_cast<uintptr_t>(bytes);
  for (const tinygltf::Buffer& buffer : model.buffers) {
    auto begin = reinterpret_cast<uintptr_t>(buffer.data.data());
    if (size >= 0 && at >= begin && at - begin <= buffer.data.size() && static_cast<size_t>(size) <= buffer.data.size() - (at - begin))
      return true;
  }
  return false;
}

/// Decodes an image for tinygltf after checking its header, so stb only sees PNG or JPEG data
/// of a sane size (tinygltf's own loader hands stb anything). `model` is the model being
/// parsed: its buffers are read before its images.
bool loadImageChecked(tinygltf::Image* image, const int index, std::string* err, std::string*, int, int,
                      const unsigned char* bytes, int size, void* model) {
  std::string where = "images[" + std::to_string(index) + "]";
  auto refuse = [&](const std::string& why) {
    if (err) *err += where + ": " + why;
    return false;
  };
  if (!insideABuffer(*static_cast<const tinygltf::Model*>(model), bytes, size))
    return refuse("its bufferView (" + std::to_string(size) + " bytes) runs past its buffer");
  bool png = size >= 8 && std::memcmp(bytes, "\x89PNG\r\n\x1a\n", 8) == 0;
  bool jpeg = size >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF;
  if (!png && !jpeg) return refuse("not a PNG or JPEG image");
  int w = 0, h = 0, n = 0;
  if (!stbi_info_from_memory(bytes, size, &w, &h, &n)) return refuse(std::string("unreadable header (") + stbi_failure_reason() + ")");
  if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide)
    return refuse("size " + std::to_string(w) + "x" + std::to_string(h) + " out of range");
  unsigned char* data = stbi_load_from_memory(bytes, size, &w, &h, &n, 4);
  if (!data) return refuse(std::string("cannot be decoded (") + stbi_failure_reason() + ")");
  image->width = w;
  image->height = h;
  image->component = 4;
  image->bits = 8;
  image->pixel_type = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
  image->image.assign(data, data + static_cast<size_t>(w) * h * 4);
  stbi_image_free(data);
  return true;
}

/// Parses a .gltf/.glb file; throws Error naming it (tinygltf's message on one line).
tinygltf::Model parseGltf(const std::string& path) {
  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  loader.SetImageLoader(loadImageChecked, &model);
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

Scene loadGltfScene(const std::string& path, const SceneLoadOptions& options) {
  tinygltf::Model model = parseGltf(path);
  try {
    return GltfImporter(path, model, options).import();
  } catch (const Error&) {
    throw;
  } catch (const std::out_of_range& e) {
    // An index the checks above did not cover (found by fuzz_gltf): still one clean line.
    throw Error(path, std::string("refers to something the file does not have (") + e.what() + ")");
  }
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
