// The JSON scene format of docs/SCENES.md: parsing with precise error locations, and serialising
// every field of scene.h so that sceneFromJson(sceneToJson(s)) reproduces s.
#include "pixtrace/scene/scene_io.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <initializer_list>

#include <fmt/format.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/core/image.h"
#include "pixtrace/scene/gltf_loader.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/modal_beam.h"

namespace pixtrace {

using nlohmann::json;

namespace {

bool hasExtension(const std::string& path, std::initializer_list<const char*> extensions);

// ---------------------------------------------------------------------------------------------
// Reading. Every accessor takes the JSON path of the value ("objects[2].motion") so that an
// error says exactly where the problem is: "<file>: objects[2].motion.keys[0].time: expected a number".

class SceneReader {
 public:
  SceneReader(std::string source, std::string baseDir) : source_(std::move(source)), baseDir_(std::move(baseDir)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw Error(source_, where.empty() ? what : where + ": " + what);
  }

  static std::string at(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }
  static std::string at(const std::string& where, size_t index) { return where + "[" + std::to_string(index) + "]"; }

  void requireObject(const json& j, const std::string& where) const {
    if (!j.is_object()) fail(where, "expected an object");
  }
  /// Rejects keys outside `allowed`, so that a misspelt key is an error rather than silently ignored.
  void checkKeys(const json& j, const std::string& where, std::initializer_list<const char*> allowed) const {
    requireObject(j, where);
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::none_of(allowed.begin(), allowed.end(), [&](const char* k) { return it.key() == k; }))
        fail(at(where, it.key()), "unknown key");
  }

  float number(const json& j, const std::string& where) const {
    if (!j.is_number()) fail(where, "expected a number");
    double v = j.get<double>();
    if (!std::isfinite(v)) fail(where, "expected a finite number");
    if (std::abs(v) > kMaxSceneMagnitude)
      fail(where, fmt::format("{:g} exceeds the largest scene magnitude {:g}", v, kMaxSceneMagnitude));
    return static_cast<float>(v);
  }
  int integer(const json& j, const std::string& where) const {
    if (!j.is_number_integer()) fail(where, "expected an integer");
    bool fits = j.is_number_unsigned() ? j.get<uint64_t>() <= uint64_t(INT32_MAX)
                                       : j.get<int64_t>() >= INT32_MIN && j.get<int64_t>() <= INT32_MAX;
    if (!fits) fail(where, j.dump() + " does not fit a 32-bit integer");
    return j.get<int>();
  }
  /// An integer in [low, high]: the generator parameters, whose size bounds the memory a mesh takes.
  int integerIn(const json& parent, const char* key, const std::string& where, int fallback, int low, int high) const {
    int v = integerOr(parent, key, where, fallback);
    if (v < low || v > high) fail(at(where, key), fmt::format("{} is outside [{}, {}]", v, low, high));
    return v;
  }
  std::string string(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "expected a string");
    return j.get<std::string>();
  }
  Vec3 vec3(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 3) fail(where, "expected [x, y, z]");
    return {number(j[0], at(where, 0)), number(j[1], at(where, 1)), number(j[2], at(where, 2))};
  }
  /// A scale is [x, y, z] or one number for a uniform scale.
  Vec3 scale(const json& j, const std::string& where) const {
    return j.is_number() ? Vec3(number(j, where)) : vec3(j, where);
  }
  Quat quat(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 4) fail(where, "expected a quaternion [x, y, z, w]");
    Quat q{number(j[0], at(where, 0)), number(j[1], at(where, 1)), number(j[2], at(where, 2)), number(j[3], at(where, 3))};
    float n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!(n > 0)) fail(where, "quaternion has zero length");
    if (std::abs(n - 1.f) > 1e-6f) q = {q.x / n, q.y / n, q.z / n, q.w / n};
    return q;
  }
  Quat axisAngle(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 4) fail(where, "expected [axis x, axis y, axis z, degrees]");
    Vec3 axis{number(j[0], at(where, 0)), number(j[1], at(where, 1)), number(j[2], at(where, 2))};
    if (!(length(axis) > 0)) fail(where, "rotation axis has zero length");
    return Quat::fromAxisAngle(axis, number(j[3], at(where, 3)) * kPi / 180.f);
  }
  std::vector<float> numbers(const json& j, const std::string& where, size_t multiple) const {
    if (!j.is_array() || j.size() % multiple != 0)
      fail(where, "expected a flat array whose length is a multiple of " + std::to_string(multiple));
    std::vector<float> out(j.size());
    for (size_t i = 0; i < j.size(); ++i) out[i] = number(j[i], at(where, i));
    return out;
  }

  float numberOr(const json& parent, const char* key, const std::string& where, float fallback) const {
    return parent.contains(key) ? number(parent[key], at(where, key)) : fallback;
  }
  int integerOr(const json& parent, const char* key, const std::string& where, int fallback) const {
    return parent.contains(key) ? integer(parent[key], at(where, key)) : fallback;
  }
  Vec3 vec3Or(const json& parent, const char* key, const std::string& where, Vec3 fallback) const {
    return parent.contains(key) ? vec3(parent[key], at(where, key)) : fallback;
  }

  /// A track is a constant value or a list of {"time": t, "value": v} keys in increasing time.
  template <typename T, typename ReadValue>
  Track<T> track(const json& j, const std::string& where, ReadValue readValue) const {
    Track<T> tr;
    bool keyed = j.is_array() && !j.empty() && j[0].is_object();
    if (!keyed) {
      tr.keys.push_back({0.f, readValue(j, where)});
      return tr;
    }
    for (size_t i = 0; i < j.size(); ++i) {
      std::string w = at(where, i);
      checkKeys(j[i], w, {"time", "value"});
      if (!j[i].contains("time") || !j[i].contains("value")) fail(w, "a key needs \"time\" and \"value\"");
      float time = number(j[i]["time"], at(w, "time"));
      if (!tr.keys.empty() && time < tr.keys.back().first) fail(at(w, "time"), "keys must be in increasing time");
      tr.keys.push_back({time, readValue(j[i]["value"], at(w, "value"))});
    }
    return tr;
  }
  Track<Vec3> vec3Track(const json& j, const std::string& where) const {
    return track<Vec3>(j, where, [this](const json& v, const std::string& w) { return vec3(v, w); });
  }
  Track<float> floatTrack(const json& j, const std::string& where) const {
    return track<float>(j, where, [this](const json& v, const std::string& w) { return number(v, w); });
  }

  /// Resolves a file reference relative to the scene file's directory, as an absolute path so
  /// that a serialised copy of the scene (the G-buffer manifest) still finds it.
  std::string resolve(const std::string& file) const {
    std::filesystem::path p(file);
    if (!p.is_absolute() && !baseDir_.empty()) p = std::filesystem::path(baseDir_) / p;
    return std::filesystem::absolute(p).lexically_normal().string();
  }

  /// A mesh file reference, resolved; a device or directory (/dev/zero, a FIFO) would never end.
  std::string regularFile(const json& j, const std::string& where) const {
    std::string file = resolve(string(j, where));
    if (!std::filesystem::is_regular_file(file)) fail(where, "'" + file + "' is not a regular file");
    return file;
  }

  /// An index into `names`, given as an integer or as one of the names.
  uint32_t reference(const json& j, const std::string& where, const std::vector<std::string>& names,
                     bool namesKnown, const char* what) const {
    if (j.is_string()) {
      if (!namesKnown) fail(where, std::string("a ") + what + " given by name needs the \"" + what + "es\" list");
      auto it = std::find(names.begin(), names.end(), j.get<std::string>());
      if (it == names.end()) fail(where, std::string("no ") + what + " named '" + j.get<std::string>() + "'");
      return static_cast<uint32_t>(it - names.begin());
    }
    int index = integer(j, where);
    if (index < 0 || (namesKnown && static_cast<size_t>(index) >= names.size()))
      fail(where, std::string(what) + " index " + std::to_string(index) + " out of range (" +
                      std::to_string(names.size()) + " defined)");
    return static_cast<uint32_t>(index);
  }

  Mesh mesh(const json& j, const std::string& where) const;
  /// The "up" key of a Bezier mesh: "z" (default) or "y".
  UpAxis upAxis(const json& j, const std::string& where) const {
    std::string up = j.contains("up") ? string(j["up"], at(where, "up")) : "z";
    if (up != "z" && up != "y") fail(at(where, "up"), "expected \"y\" or \"z\", got \"" + up + "\"");
    return up == "z" ? UpAxis::Z : UpAxis::Y;
  }
  Texture texture(const json& j, const std::string& where) const;
  Material material(const json& j, const std::string& where) const;
  RigidAnimation motion(const json& j, const std::string& where) const;
  TransformKey transformKey(const json& j, const std::string& where) const;
  Deformer deformer(const json& j, const std::string& where) const;
  std::shared_ptr<const MorphTargets> morphTargets(const json& j, const std::string& where) const;
  std::shared_ptr<const SkinBinding> skinBinding(const json& j, const std::string& where) const;
  KeyframeSampler sampler(const json& j, const std::string& where) const;
  SceneNode node(const json& j, const std::string& where) const;
  std::vector<Vec3> vec3List(const json& j, const std::string& where) const {
    std::vector<float> f = numbers(j, where, 3);
    std::vector<Vec3> v(f.size() / 3);
    for (size_t i = 0; i < v.size(); ++i) v[i] = {f[3 * i], f[3 * i + 1], f[3 * i + 2]};
    return v;
  }
  std::shared_ptr<const ModalBeamModel> modalBeams(const json& j, const std::string& where) const;
  double real(const json& j, const char* key, const std::string& where) const;
  Camera camera(const json& j, const std::string& where) const;
  Light light(const json& j, const std::string& where) const;

 private:
  std::string source_;
  std::string baseDir_;
};

Mesh SceneReader::mesh(const json& j, const std::string& where) const {
  checkKeys(j, where, {"name", "positions", "normals", "uvs", "triangles", "generator", "file", "size", "divisions",
                       "uvScale", "halfExtents", "radius", "rings", "segments", "triangleCount", "height", "steps", "up"});
  Mesh m;
  if (j.contains("generator")) {
    std::string gen = string(j["generator"], at(where, "generator"));
    if (gen != "bezier" && j.contains("up")) fail(at(where, "up"), "applies to the \"bezier\" generator only");
    auto num = [&](const char* key, float fallback) { return numberOr(j, key, where, fallback); };
    // Upper limits keep a generated mesh to a few million triangles (a few hundred MB at most).
    auto whole = [&](const char* key, int fallback, int low, int high) {
      return integerIn(j, key, where, fallback, low, high);
    };
    try {
      if (gen == "plane") {
        Vec3 size = j.contains("size") ? Vec3(0) : Vec3(1, 0, 1);
        if (j.contains("size")) {
          const json& s = j["size"];
          if (!s.is_array() || s.size() != 2) fail(at(where, "size"), "expected [width, depth]");
          size = {number(s[0], at(where, "size[0]")), 0, number(s[1], at(where, "size[1]"))};
        }
        m = makePlane(size.x, size.z, whole("divisions", 1, 1, 1024), num("uvScale", 1));
      } else if (gen == "box") {
        m = makeBox(vec3Or(j, "halfExtents", where, Vec3(0.5f)));
      } else if (gen == "sphere") {
        m = j.contains("triangleCount") ? makeSphereWithTriangles(num("radius", 1), whole("triangleCount", 0, 0, 4'000'000))
                                        : makeUvSphere(num("radius", 1), whole("rings", 16, 0, 1024),
                                                        whole("segments", 32, 0, 2048));
      } else if (gen == "cylinder" || gen == "tube") {
        m = makeCylinder(num("radius", 0.5f), num("height", 1), whole("segments", 32, 0, 65536), gen == "cylinder");
      } else if (gen == "teapot") {
        m = makeTeapot(whole("steps", 8, 1, 64));
      } else if (gen == "bezier") {
        if (!j.contains("file")) fail(where, "generator \"bezier\" needs \"file\"");
        m = loadBezierPatches(regularFile(j["file"], at(where, "file")), whole("steps", 8, 1, 64), upAxis(j, where));
      } else {
        fail(at(where, "generator"), "unknown generator '" + gen + "' (plane, box, sphere, cylinder, tube, teapot, bezier)");
      }
    } catch (const Error& e) {
      if (std::string(e.what()).rfind(source_, 0) == 0) throw;
      fail(where, e.what());
    }
  } else if (j.contains("file")) {
    std::string file = regularFile(j["file"], at(where, "file"));
    if (j.contains("up")) fail(at(where, "up"), "applies to the \"bezier\" generator only");
    if (hasExtension(file, {".ply"})) m = loadPly(file);
    else if (hasExtension(file, {".obj"})) m = loadObj(file);
    else fail(at(where, "file"), "unknown mesh file type (expected .ply or .obj)");
  } else {
    if (!j.contains("positions") || !j.contains("triangles"))
      fail(where, "a mesh needs \"positions\" and \"triangles\", a \"generator\" or a \"file\"");
    std::vector<float> p = numbers(j["positions"], at(where, "positions"), 3);
    for (size_t i = 0; i < p.size(); i += 3) m.positions.push_back({p[i], p[i + 1], p[i + 2]});
    if (j.contains("normals")) {
      std::vector<float> n = numbers(j["normals"], at(where, "normals"), 3);
      for (size_t i = 0; i < n.size(); i += 3) m.normals.push_back({n[i], n[i + 1], n[i + 2]});
    }
    if (j.contains("uvs")) {
      std::vector<float> t = numbers(j["uvs"], at(where, "uvs"), 2);
      for (size_t i = 0; i < t.size(); i += 2) m.uvs.push_back({t[i], t[i + 1]});
    }
    const json& tris = j["triangles"];
    if (!tris.is_array() || tris.size() % 3 != 0)
      fail(at(where, "triangles"), "expected a flat array of vertex indices, three per triangle");
    for (size_t i = 0; i < tris.size(); i += 3) {
      std::array<uint32_t, 3> t{};
      for (int k = 0; k < 3; ++k) {
        int index = integer(tris[i + k], at(at(where, "triangles"), i + k));
        if (index < 0 || static_cast<size_t>(index) >= m.positions.size())
          fail(at(at(where, "triangles"), i + k), "vertex index " + std::to_string(index) + " out of range");
        t[k] = static_cast<uint32_t>(index);
      }
      m.triangles.push_back(t);
    }
  }
  if (j.contains("name")) m.name = string(j["name"], at(where, "name"));
  return m;
}

Texture SceneReader::texture(const json& j, const std::string& where) const {
  Texture t;
  if (j.is_array()) {  // shorthand: a constant colour
    t.colorA = vec3(j, where);
    return t;
  }
  checkKeys(j, where, {"kind", "colorA", "colorB", "frequency", "center", "image"});
  std::string kind = j.contains("kind") ? string(j["kind"], at(where, "kind")) : "constant";
  if (kind == "constant") t.kind = Texture::Kind::Constant;
  else if (kind == "checker") t.kind = Texture::Kind::Checker;
  else if (kind == "stripes") t.kind = Texture::Kind::Stripes;
  else if (kind == "fresnel") t.kind = Texture::Kind::Fresnel;
  else if (kind == "image") t.kind = Texture::Kind::Image;
  else fail(at(where, "kind"), "unknown texture kind '" + kind + "' (constant, checker, stripes, fresnel, image)");
  t.colorA = vec3Or(j, "colorA", where, t.colorA);
  t.colorB = vec3Or(j, "colorB", where, t.colorB);
  t.frequency = numberOr(j, "frequency", where, t.frequency);
  t.center = numberOr(j, "center", where, t.center);
  if (t.kind == Texture::Kind::Image) {
    if (!j.contains("image")) fail(where, "an image texture needs \"image\"");
    t.imagePath = resolve(string(j["image"], at(where, "image")));
    if (isGltfImageReference(t.imagePath)) return loadGltfImage(t.imagePath, t.colorA);
    Image img = readImage(t.imagePath);
    auto rgb = std::make_shared<std::vector<float>>(img.pixelCount() * 3);
    for (size_t i = 0; i < img.pixelCount(); ++i)
      for (int c = 0; c < 3; ++c) (*rgb)[3 * i + c] = img.rgba[4 * i + c];
    t.imageRgb = rgb;
    t.imageWidth = img.width;
    t.imageHeight = img.height;
  }
  return t;
}

Material SceneReader::material(const json& j, const std::string& where) const {
  checkKeys(j, where, {"name", "diffuse", "specular", "shininess", "mirror", "transmission", "ior", "emission", "ambient"});
  Material m;
  if (j.contains("name")) m.name = string(j["name"], at(where, "name"));
  if (j.contains("diffuse")) m.diffuse = texture(j["diffuse"], at(where, "diffuse"));
  m.specular = vec3Or(j, "specular", where, m.specular);
  m.shininess = numberOr(j, "shininess", where, m.shininess);
  m.mirror = numberOr(j, "mirror", where, m.mirror);
  m.transmission = numberOr(j, "transmission", where, m.transmission);
  m.ior = numberOr(j, "ior", where, m.ior);
  m.emission = vec3Or(j, "emission", where, m.emission);
  m.ambient = numberOr(j, "ambient", where, m.ambient);
  if (m.mirror < 0 || m.mirror > 1) fail(at(where, "mirror"), "must be in [0, 1]");
  if (m.transmission < 0 || m.transmission > 1) fail(at(where, "transmission"), "must be in [0, 1]");
  if (m.mirror + m.transmission > 1) fail(where, "mirror + transmission must not exceed 1");
  if (!(m.ior > 0)) fail(at(where, "ior"), "must be positive");
  return m;
}

TransformKey SceneReader::transformKey(const json& j, const std::string& where) const {
  TransformKey k;
  k.time = numberOr(j, "time", where, 0);
  k.translation = vec3Or(j, "translation", where, k.translation);
  if (j.contains("rotation") && j.contains("axisAngle")) fail(where, "give \"rotation\" or \"axisAngle\", not both");
  if (j.contains("rotation")) k.rotation = quat(j["rotation"], at(where, "rotation"));
  if (j.contains("axisAngle")) k.rotation = axisAngle(j["axisAngle"], at(where, "axisAngle"));
  if (j.contains("scale")) k.scale = scale(j["scale"], at(where, "scale"));
  return k;
}

RigidAnimation SceneReader::motion(const json& j, const std::string& where) const {
  checkKeys(j, where, {"interpolation", "keys", "spinAxis", "spinRate"});
  RigidAnimation a;
  if (j.contains("interpolation")) {
    std::string mode = string(j["interpolation"], at(where, "interpolation"));
    if (mode == "linear") a.interpolation = RigidAnimation::Interpolation::Linear;
    else if (mode == "step") a.interpolation = RigidAnimation::Interpolation::Step;
    else fail(at(where, "interpolation"), "expected \"linear\" or \"step\"");
  }
  if (j.contains("keys")) {
    const json& keys = j["keys"];
    if (!keys.is_array()) fail(at(where, "keys"), "expected an array of keys");
    for (size_t i = 0; i < keys.size(); ++i) {
      std::string w = at(at(where, "keys"), i);
      checkKeys(keys[i], w, {"time", "translation", "rotation", "axisAngle", "scale"});
      a.keys.push_back(transformKey(keys[i], w));
      if (i > 0 && a.keys[i].time < a.keys[i - 1].time) fail(at(w, "time"), "keys must be in increasing time");
    }
  }
  a.spinAxis = vec3Or(j, "spinAxis", where, a.spinAxis);
  a.spinRate = numberOr(j, "spinRate", where, a.spinRate);
  if (a.spinRate != 0 && !(length(a.spinAxis) > 0)) fail(at(where, "spinAxis"), "has zero length");
  return a;
}

Deformer SceneReader::deformer(const json& j, const std::string& where) const {
  checkKeys(j, where, {"kind", "axis", "waveDirection", "amplitude", "wavelength", "speed", "targets", "weightsNode",
                       "joints", "inverseBindMatrices", "influences", "vertexJoints", "vertexWeights", "modalBeams"});
  Deformer d;
  std::string kind = j.contains("kind") ? string(j["kind"], at(where, "kind")) : "wave";
  if (kind == "none") d.kind = Deformer::Kind::None;
  else if (kind == "wave") d.kind = Deformer::Kind::Wave;
  else if (kind == "morph") d.kind = Deformer::Kind::Morph;
  else if (kind == "skin") d.kind = Deformer::Kind::Skin;
  else if (kind == "modal-beam") d.kind = Deformer::Kind::ModalBeam;
  else fail(at(where, "kind"), "expected \"none\", \"wave\", \"morph\", \"skin\" or \"modal-beam\"");
  if (d.kind == Deformer::Kind::ModalBeam) {
    if (!j.contains("modalBeams")) fail(where, "a \"modal-beam\" deformer needs \"modalBeams\"");
    d.modalBeams = modalBeams(j["modalBeams"], at(where, "modalBeams"));
    return d;
  }
  d.axis = vec3Or(j, "axis", where, d.axis);
  d.waveDirection = vec3Or(j, "waveDirection", where, d.waveDirection);
  d.amplitude = numberOr(j, "amplitude", where, d.amplitude);
  d.wavelength = numberOr(j, "wavelength", where, d.wavelength);
  d.speed = numberOr(j, "speed", where, d.speed);
  if (!(d.wavelength > 0)) fail(at(where, "wavelength"), "must be positive");
  d.weightsNode = integerOr(j, "weightsNode", where, d.weightsNode);
  if (j.contains("targets")) d.morph = morphTargets(j["targets"], at(where, "targets"));
  if (d.kind == Deformer::Kind::Morph && !d.morph) fail(where, "a \"morph\" deformer needs \"targets\"");
  if (d.kind == Deformer::Kind::Skin) d.skin = skinBinding(j, where);
  return d;
}

std::shared_ptr<const MorphTargets> SceneReader::morphTargets(const json& j, const std::string& where) const {
  if (!j.is_array()) fail(where, "expected an array of {\"positions\", \"normals\"}");
  auto targets = std::make_shared<MorphTargets>();
  for (size_t i = 0; i < j.size(); ++i) {
    std::string w = at(where, i);
    checkKeys(j[i], w, {"positions", "normals"});
    if (!j[i].contains("positions")) fail(w, "a morph target needs \"positions\"");
    targets->positionDeltas.push_back(vec3List(j[i]["positions"], at(w, "positions")));
    targets->normalDeltas.push_back(j[i].contains("normals") ? vec3List(j[i]["normals"], at(w, "normals")) : std::vector<Vec3>{});
  }
  return targets;
}

std::shared_ptr<const SkinBinding> SceneReader::skinBinding(const json& j, const std::string& where) const {
  for (const char* key : {"joints", "inverseBindMatrices", "vertexJoints", "vertexWeights"})
    if (!j.contains(key)) fail(where, std::string("a \"skin\" deformer needs \"") + key + "\"");
  auto skin = std::make_shared<SkinBinding>();
  skin->influences = static_cast<uint32_t>(std::max(1, integerOr(j, "influences", where, 4)));
  for (float f : numbers(j["joints"], at(where, "joints"), 1)) skin->jointNodes.push_back(static_cast<uint32_t>(f));
  std::vector<float> ibm = numbers(j["inverseBindMatrices"], at(where, "inverseBindMatrices"), 16);
  for (size_t i = 0; i < ibm.size(); i += 16) {
    Mat4 m;
    std::copy(ibm.begin() + i, ibm.begin() + i + 16, m.m.begin());
    skin->inverseBindMatrices.push_back(m);
  }
  for (float f : numbers(j["vertexJoints"], at(where, "vertexJoints"), skin->influences))
    skin->vertexJoints.push_back(static_cast<uint32_t>(f));
  skin->vertexWeights = numbers(j["vertexWeights"], at(where, "vertexWeights"), skin->influences);
  return skin;
}

KeyframeSampler SceneReader::sampler(const json& j, const std::string& where) const {
  checkKeys(j, where, {"interpolation", "components", "times", "values"});
  KeyframeSampler s;
  std::string mode = j.contains("interpolation") ? string(j["interpolation"], at(where, "interpolation")) : "linear";
  if (mode == "step") s.interpolation = KeyframeSampler::Interpolation::Step;
  else if (mode == "linear") s.interpolation = KeyframeSampler::Interpolation::Linear;
  else if (mode == "cubicspline") s.interpolation = KeyframeSampler::Interpolation::CubicSpline;
  else fail(at(where, "interpolation"), "expected \"step\", \"linear\" or \"cubicspline\"");
  s.components = integerOr(j, "components", where, 3);
  if (s.components < 1) fail(at(where, "components"), "must be at least 1");
  if (!j.contains("times") || !j.contains("values")) fail(where, "a sampler needs \"times\" and \"values\"");
  s.times = numbers(j["times"], at(where, "times"), 1);
  s.values = numbers(j["values"], at(where, "values"), static_cast<size_t>(s.components));
  return s;
}

SceneNode SceneReader::node(const json& j, const std::string& where) const {
  checkKeys(j, where, {"name", "parent", "matrix", "translation", "rotation", "scale", "weights", "translationSampler",
                       "rotationSampler", "scaleSampler", "weightsSampler"});
  SceneNode n;
  if (j.contains("name")) n.name = string(j["name"], at(where, "name"));
  n.parent = integerOr(j, "parent", where, -1);
  if (j.contains("matrix")) {
    std::vector<float> m = numbers(j["matrix"], at(where, "matrix"), 16);
    if (m.size() != 16) fail(at(where, "matrix"), "expected 16 numbers, row-major");
    n.useMatrix = true;
    std::copy(m.begin(), m.end(), n.matrix.m.begin());
  }
  n.translation = vec3Or(j, "translation", where, n.translation);
  if (j.contains("rotation")) n.rotation = quat(j["rotation"], at(where, "rotation"));
  if (j.contains("scale")) n.scale = scale(j["scale"], at(where, "scale"));
  if (j.contains("weights")) n.weights = numbers(j["weights"], at(where, "weights"), 1);
  n.translationSampler = integerOr(j, "translationSampler", where, -1);
  n.rotationSampler = integerOr(j, "rotationSampler", where, -1);
  n.scaleSampler = integerOr(j, "scaleSampler", where, -1);
  n.weightsSampler = integerOr(j, "weightsSampler", where, -1);
  return n;
}

double SceneReader::real(const json& j, const char* key, const std::string& where) const {
  if (!j.contains(key)) fail(where, std::string("needs \"") + key + "\"");
  if (!j[key].is_number() || !std::isfinite(j[key].get<double>())) fail(at(where, key), "expected a finite number");
  if (std::abs(j[key].get<double>()) > 1e12)  // far beyond any physical beam or wind, still far from overflow
    fail(at(where, key), fmt::format("{:g} exceeds the largest magnitude 1e12", j[key].get<double>()));
  return j[key].get<double>();  // double, so that the manifest reproduces the renderer's beams exactly
}

std::shared_ptr<const ModalBeamModel> SceneReader::modalBeams(const json& j, const std::string& where) const {
  checkKeys(j, where, {"wind", "beams", "bindings"});
  if (!j.contains("wind") || !j.contains("beams") || !j.contains("bindings"))
    fail(where, "needs \"wind\", \"beams\" and \"bindings\"");
  std::string ww = at(where, "wind");
  const json& wj = j["wind"];
  checkKeys(wj, ww, {"direction", "meanSpeed", "surfaceDrag", "crossWindRatio", "airDensity", "components",
                     "minFrequency", "maxFrequency", "seed"});
  WindModel wind;
  wind.direction = vec3Or(wj, "direction", ww, wind.direction);
  for (auto [key, value] : {std::pair{"meanSpeed", &wind.meanSpeed}, {"surfaceDrag", &wind.surfaceDrag},
                            {"crossWindRatio", &wind.crossWindRatio}, {"airDensity", &wind.airDensity},
                            {"minFrequency", &wind.minFrequency}, {"maxFrequency", &wind.maxFrequency}})
    if (wj.contains(key)) *value = real(wj, key, ww);
  wind.components = integerIn(wj, "components", ww, wind.components, 1, 4096);  // one sinusoid pair each
  if (wj.contains("seed")) {
    if (!wj["seed"].is_number_unsigned()) fail(at(ww, "seed"), "expected a non-negative integer");
    wind.seed = wj["seed"].get<uint64_t>();
  }
  std::vector<BeamSpec> beams;
  if (!j["beams"].is_array()) fail(at(where, "beams"), "expected an array");
  for (size_t i = 0; i < j["beams"].size(); ++i) {
    std::string w = at(at(where, "beams"), i);
    const json& bj = j["beams"][i];
    checkKeys(bj, w, {"root", "axis", "length", "flexuralRigidity", "massPerLength", "dampingRatio", "dragWidth",
                      "parent", "parentS"});
    BeamSpec b;
    b.root = vec3Or(bj, "root", w, b.root);
    b.axis = vec3Or(bj, "axis", w, b.axis);
    b.length = real(bj, "length", w);
    b.flexuralRigidity = real(bj, "flexuralRigidity", w);
    b.massPerLength = real(bj, "massPerLength", w);
    b.dampingRatio = bj.contains("dampingRatio") ? real(bj, "dampingRatio", w) : b.dampingRatio;
    b.dragWidth = bj.contains("dragWidth") ? real(bj, "dragWidth", w) : b.dragWidth;
    b.parent = integerOr(bj, "parent", w, -1);
    b.parentS = bj.contains("parentS") ? real(bj, "parentS", w) : 0.0;
    beams.push_back(b);
  }
  std::vector<VertexBinding> bindings;
  const json& list = j["bindings"];
  if (!list.is_array()) fail(at(where, "bindings"), "expected an array of [first, count, beam, rigidAt]");
  for (size_t i = 0; i < list.size(); ++i) {
    std::string w = at(at(where, "bindings"), i);
    const json& e = list[i];
    if (!e.is_array() || e.size() != 4 || !e[0].is_number_unsigned() || !e[1].is_number_unsigned() ||
        !e[2].is_number_unsigned() || !e[3].is_number())
      fail(w, "expected [first, count, beam, rigidAt] (rigidAt < 0: bends with the beam)");
    bindings.push_back({e[0].get<uint32_t>(), e[1].get<uint32_t>(), e[2].get<uint32_t>(), e[3].get<double>()});
  }
  try {
    return std::make_shared<ModalBeamModel>(std::move(beams), wind, std::move(bindings));
  } catch (const Error& e) {
    fail(where, e.what());
  }
}

Camera SceneReader::camera(const json& j, const std::string& where) const {
  checkKeys(j, where, {"eye", "target", "fovY", "up", "node"});
  Camera c;
  c.node = integerOr(j, "node", where, -1);
  if (j.contains("eye")) c.eye = vec3Track(j["eye"], at(where, "eye"));
  if (j.contains("target")) c.target = vec3Track(j["target"], at(where, "target"));
  if (j.contains("fovY")) c.fovYDegrees = floatTrack(j["fovY"], at(where, "fovY"));
  c.up = vec3Or(j, "up", where, c.up);
  for (const auto& [t, fov] : c.fovYDegrees.keys)
    if (!(fov > 0 && fov < 180)) fail(at(where, "fovY"), "field of view must be in (0, 180) degrees");
  if (!(length(c.up) > 0)) fail(at(where, "up"), "has zero length");
  return c;
}

Light SceneReader::light(const json& j, const std::string& where) const {
  checkKeys(j, where, {"name", "kind", "position", "direction", "intensity", "color", "spotInner", "spotOuter", "node"});
  Light l;
  l.node = integerOr(j, "node", where, -1);
  if (j.contains("name")) l.name = string(j["name"], at(where, "name"));
  std::string kind = j.contains("kind") ? string(j["kind"], at(where, "kind")) : "point";
  if (kind == "point") l.kind = Light::Kind::Point;
  else if (kind == "spot") l.kind = Light::Kind::Spot;
  else if (kind == "directional") l.kind = Light::Kind::Directional;
  else fail(at(where, "kind"), "expected \"point\", \"spot\" or \"directional\"");
  if (j.contains("position")) l.position = vec3Track(j["position"], at(where, "position"));
  if (j.contains("direction")) l.direction = vec3Track(j["direction"], at(where, "direction"));
  if (j.contains("intensity")) l.intensity = floatTrack(j["intensity"], at(where, "intensity"));
  l.color = vec3Or(j, "color", where, l.color);
  l.spotInnerDegrees = numberOr(j, "spotInner", where, l.spotInnerDegrees);
  l.spotOuterDegrees = numberOr(j, "spotOuter", where, l.spotOuterDegrees);
  if (l.spotInnerDegrees > l.spotOuterDegrees) fail(at(where, "spotInner"), "must not exceed spotOuter");
  return l;
}

std::vector<std::string> namesOf(const std::vector<Mesh>& v) {
  std::vector<std::string> n;
  for (const auto& x : v) n.push_back(x.name);
  return n;
}
std::vector<std::string> namesOf(const std::vector<Material>& v) {
  std::vector<std::string> n;
  for (const auto& x : v) n.push_back(x.name);
  return n;
}

// ---------------------------------------------------------------------------------------------
// Writing.

json toJson(Vec3 v) { return json::array({v.x, v.y, v.z}); }
json toJson(Quat q) { return json::array({q.x, q.y, q.z, q.w}); }
json toJson(float f) { return f; }

template <typename T>
json trackToJson(const Track<T>& track) {
  json keys = json::array();
  for (const auto& [time, value] : track.keys) keys.push_back({{"time", time}, {"value", toJson(value)}});
  return keys;
}

json textureToJson(const Texture& t) {
  static const char* kinds[] = {"constant", "checker", "stripes", "fresnel", "image"};
  json j{{"kind", kinds[static_cast<int>(t.kind)]}, {"colorA", toJson(t.colorA)}, {"colorB", toJson(t.colorB)},
         {"frequency", t.frequency}, {"center", t.center}};
  if (t.kind == Texture::Kind::Image) j["image"] = t.imagePath;
  return j;
}

json meshToJson(const Mesh& m) {
  json positions = json::array(), normals = json::array(), uvs = json::array(), triangles = json::array();
  for (const Vec3& p : m.positions) positions.insert(positions.end(), {p.x, p.y, p.z});
  for (const Vec3& n : m.normals) normals.insert(normals.end(), {n.x, n.y, n.z});
  for (const Vec2& t : m.uvs) uvs.insert(uvs.end(), {t.x, t.y});
  for (const auto& t : m.triangles) triangles.insert(triangles.end(), {t[0], t[1], t[2]});
  json j{{"name", m.name}, {"positions", positions}, {"triangles", triangles}};
  if (!m.normals.empty()) j["normals"] = normals;
  if (!m.uvs.empty()) j["uvs"] = uvs;
  return j;
}

json modalBeamsToJson(const ModalBeamModel& model) {
  const WindModel& w = model.wind();
  json wind{{"direction", toJson(w.direction)}, {"meanSpeed", w.meanSpeed}, {"surfaceDrag", w.surfaceDrag},
            {"crossWindRatio", w.crossWindRatio}, {"airDensity", w.airDensity}, {"components", w.components},
            {"minFrequency", w.minFrequency}, {"maxFrequency", w.maxFrequency}, {"seed", w.seed}};
  json beams = json::array(), bindings = json::array();
  for (const BeamSpec& b : model.beams())
    beams.push_back({{"root", toJson(b.root)}, {"axis", toJson(b.axis)}, {"length", b.length},
                     {"flexuralRigidity", b.flexuralRigidity}, {"massPerLength", b.massPerLength},
                     {"dampingRatio", b.dampingRatio}, {"dragWidth", b.dragWidth}, {"parent", b.parent},
                     {"parentS", b.parentS}});
  for (const VertexBinding& v : model.bindings()) bindings.push_back({v.first, v.count, v.beam, v.rigidAt});
  return {{"wind", wind}, {"beams", beams}, {"bindings", bindings}};
}

json vec3ListToJson(const std::vector<Vec3>& list) {
  json flat = json::array();
  for (const Vec3& v : list) flat.insert(flat.end(), {v.x, v.y, v.z});
  return flat;
}

const char* deformerKindName(Deformer::Kind kind) {
  switch (kind) {
    case Deformer::Kind::None: return "none";
    case Deformer::Kind::Wave: return "wave";
    case Deformer::Kind::Morph: return "morph";
    case Deformer::Kind::Skin: return "skin";
    case Deformer::Kind::ModalBeam: return "modal-beam";
  }
  return "none";
}

json deformerToJson(const Deformer& d) {
  if (d.kind == Deformer::Kind::ModalBeam && d.modalBeams)
    return {{"kind", "modal-beam"}, {"modalBeams", modalBeamsToJson(*d.modalBeams)}};
  json j{{"kind", deformerKindName(d.kind)}, {"axis", toJson(d.axis)}, {"waveDirection", toJson(d.waveDirection)},
         {"amplitude", d.amplitude}, {"wavelength", d.wavelength}, {"speed", d.speed}};
  if (d.morph) {
    json targets = json::array();
    for (size_t i = 0; i < d.morph->positionDeltas.size(); ++i) {
      json t{{"positions", vec3ListToJson(d.morph->positionDeltas[i])}};
      if (i < d.morph->normalDeltas.size() && !d.morph->normalDeltas[i].empty())
        t["normals"] = vec3ListToJson(d.morph->normalDeltas[i]);
      targets.push_back(t);
    }
    j["targets"] = targets;
    j["weightsNode"] = d.weightsNode;
  }
  if (d.skin) {
    json ibm = json::array();
    for (const Mat4& m : d.skin->inverseBindMatrices)
      for (float e : m.m) ibm.push_back(e);
    j["joints"] = d.skin->jointNodes;
    j["inverseBindMatrices"] = ibm;
    j["influences"] = d.skin->influences;
    j["vertexJoints"] = d.skin->vertexJoints;
    j["vertexWeights"] = d.skin->vertexWeights;
  }
  return j;
}

json samplerToJson(const KeyframeSampler& s) {
  static const char* modes[] = {"step", "linear", "cubicspline"};
  return {{"interpolation", modes[static_cast<int>(s.interpolation)]}, {"components", s.components},
          {"times", s.times}, {"values", s.values}};
}

json nodeToJson(const SceneNode& n) {
  json j{{"name", n.name}, {"parent", n.parent}, {"translation", toJson(n.translation)},
         {"rotation", toJson(n.rotation)}, {"scale", toJson(n.scale)}, {"weights", n.weights},
         {"translationSampler", n.translationSampler}, {"rotationSampler", n.rotationSampler},
         {"scaleSampler", n.scaleSampler}, {"weightsSampler", n.weightsSampler}};
  if (n.useMatrix) j["matrix"] = n.matrix.m;
  return j;
}

json objectToJson(const Object& o) {
  json keys = json::array();
  for (const TransformKey& k : o.motion.keys)
    keys.push_back({{"time", k.time}, {"translation", toJson(k.translation)}, {"rotation", toJson(k.rotation)},
                    {"scale", toJson(k.scale)}});
  json motion{{"interpolation", o.motion.interpolation == RigidAnimation::Interpolation::Step ? "step" : "linear"},
              {"keys", keys}, {"spinAxis", toJson(o.motion.spinAxis)}, {"spinRate", o.motion.spinRate}};
  json j{{"name", o.name}, {"mesh", o.mesh}, {"material", o.material}, {"motion", motion}, {"deformer", deformerToJson(o.deformer)}};
  if (o.node >= 0) j["node"] = o.node;
  return j;
}

json lightToJson(const Light& l) {
  static const char* kinds[] = {"point", "spot", "directional"};
  json j{{"name", l.name}, {"kind", kinds[static_cast<int>(l.kind)]}, {"color", toJson(l.color)},
         {"spotInner", l.spotInnerDegrees}, {"spotOuter", l.spotOuterDegrees}};
  if (!l.position.keys.empty()) j["position"] = trackToJson(l.position);
  if (!l.direction.keys.empty()) j["direction"] = trackToJson(l.direction);
  if (!l.intensity.keys.empty()) j["intensity"] = trackToJson(l.intensity);
  if (l.node >= 0) j["node"] = l.node;
  return j;
}

bool hasExtension(const std::string& path, std::initializer_list<const char*> extensions) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return std::any_of(extensions.begin(), extensions.end(), [&](const char* e) { return ext == e; });
}

/// Re-labels scene-level validation errors with the file they came from.
void validateFrom(const Scene& scene, const std::string& source) {
  try {
    scene.validate();
  } catch (const Error& e) {
    throw Error(source, e.what());
  }
}

}  // namespace

Scene sceneFromJson(const json& j, const std::string& baseDir, const std::string& source) {
  SceneReader r(source, baseDir);
  r.checkKeys(j, "", {"name", "fps", "frameCount", "width", "height", "background", "maxDepth", "meshes", "materials",
                      "objects", "camera", "lights", "nodes", "samplers"});
  Scene s;
  if (j.contains("name")) s.name = r.string(j["name"], "name");
  s.fps = r.numberOr(j, "fps", "", s.fps);
  s.frameCount = r.integerOr(j, "frameCount", "", s.frameCount);
  s.defaultWidth = r.integerOr(j, "width", "", s.defaultWidth);
  s.defaultHeight = r.integerOr(j, "height", "", s.defaultHeight);
  s.background = r.vec3Or(j, "background", "", s.background);
  s.maxDepth = r.integerOr(j, "maxDepth", "", s.maxDepth);
  if (!(s.fps > 0 && s.fps <= 1000)) r.fail("fps", fmt::format("{:g} is outside (0, 1000]", s.fps));
  if (s.frameCount < 1 || s.frameCount > 1'000'000) r.fail("frameCount", fmt::format("{} is outside [1, 1000000]", s.frameCount));
  if (s.defaultWidth < 1 || s.defaultWidth > 16384) r.fail("width", fmt::format("{} is outside [1, 16384]", s.defaultWidth));
  if (s.defaultHeight < 1 || s.defaultHeight > 16384) r.fail("height", fmt::format("{} is outside [1, 16384]", s.defaultHeight));
  if (s.maxDepth < 1 || s.maxDepth > 8) r.fail("maxDepth", fmt::format("{} is outside [1, 8]", s.maxDepth));
  auto list = [&](const char* key) -> const json& {
    static const json empty = json::array();
    if (!j.contains(key)) return empty;
    if (!j[key].is_array()) r.fail(key, "expected an array");
    return j[key];
  };
  bool meshesKnown = j.contains("meshes");
  for (size_t i = 0; i < list("meshes").size(); ++i) s.meshes.push_back(r.mesh(j["meshes"][i], SceneReader::at("meshes", i)));
  for (size_t i = 0; i < list("materials").size(); ++i)
    s.materials.push_back(r.material(j["materials"][i], SceneReader::at("materials", i)));
  if (s.materials.empty()) s.materials.push_back(Material{});
  for (size_t i = 0; i < list("objects").size(); ++i) {
    const json& oj = j["objects"][i];
    std::string w = SceneReader::at("objects", i);
    r.checkKeys(oj, w, {"name", "mesh", "material", "motion", "deformer", "node", "translation", "rotation", "axisAngle", "scale"});
    Object o;
    if (oj.contains("name")) o.name = r.string(oj["name"], SceneReader::at(w, "name"));
    if (!oj.contains("mesh")) r.fail(w, "an object needs \"mesh\"");
    o.mesh = r.reference(oj["mesh"], SceneReader::at(w, "mesh"), namesOf(s.meshes), meshesKnown, "mesh");
    if (oj.contains("material"))
      o.material = r.reference(oj["material"], SceneReader::at(w, "material"), namesOf(s.materials), true, "material");
    if (oj.contains("motion")) o.motion = r.motion(oj["motion"], SceneReader::at(w, "motion"));
    bool placed = oj.contains("translation") || oj.contains("rotation") || oj.contains("axisAngle") || oj.contains("scale");
    if (placed && !o.motion.keys.empty()) r.fail(w, "give a static placement or \"motion\" keys, not both");
    if (placed) o.motion.keys.push_back(r.transformKey(oj, w));
    if (oj.contains("deformer")) o.deformer = r.deformer(oj["deformer"], SceneReader::at(w, "deformer"));
    o.node = r.integerOr(oj, "node", w, -1);
    if (o.node >= 0 && (!o.motion.keys.empty() || o.motion.spinRate != 0))
      r.fail(w, "give \"node\" or a motion/placement, not both");
    s.objects.push_back(std::move(o));
  }
  if (j.contains("camera")) s.camera = r.camera(j["camera"], "camera");
  for (size_t i = 0; i < list("lights").size(); ++i) s.lights.push_back(r.light(j["lights"][i], SceneReader::at("lights", i)));
  for (size_t i = 0; i < list("nodes").size(); ++i) s.nodes.push_back(r.node(j["nodes"][i], SceneReader::at("nodes", i)));
  for (size_t i = 0; i < list("samplers").size(); ++i)
    s.samplers.push_back(r.sampler(j["samplers"][i], SceneReader::at("samplers", i)));
  if (meshesKnown) validateFrom(s, source);
  return s;
}

json sceneToJson(const Scene& s, bool includeMeshData) {
  json j{{"name", s.name}, {"fps", s.fps}, {"frameCount", s.frameCount}, {"width", s.defaultWidth},
         {"height", s.defaultHeight}, {"background", toJson(s.background)}, {"maxDepth", s.maxDepth}};
  if (includeMeshData) {
    json meshes = json::array();
    for (const Mesh& m : s.meshes) meshes.push_back(meshToJson(m));
    j["meshes"] = meshes;
  }
  json materials = json::array();
  for (const Material& m : s.materials)
    materials.push_back({{"name", m.name}, {"diffuse", textureToJson(m.diffuse)}, {"specular", toJson(m.specular)},
                         {"shininess", m.shininess}, {"mirror", m.mirror}, {"transmission", m.transmission},
                         {"ior", m.ior}, {"emission", toJson(m.emission)}, {"ambient", m.ambient}});
  j["materials"] = materials;
  json objects = json::array();
  for (const Object& o : s.objects) objects.push_back(objectToJson(o));
  j["objects"] = objects;
  json camera{{"up", toJson(s.camera.up)}};
  if (s.camera.node >= 0) camera["node"] = s.camera.node;
  if (!s.camera.eye.keys.empty()) camera["eye"] = trackToJson(s.camera.eye);
  if (!s.camera.target.keys.empty()) camera["target"] = trackToJson(s.camera.target);
  if (!s.camera.fovYDegrees.keys.empty()) camera["fovY"] = trackToJson(s.camera.fovYDegrees);
  j["camera"] = camera;
  json lights = json::array();
  for (const Light& l : s.lights) lights.push_back(lightToJson(l));
  j["lights"] = lights;
  if (!s.nodes.empty()) {
    json nodes = json::array(), samplers = json::array();
    for (const SceneNode& n : s.nodes) nodes.push_back(nodeToJson(n));
    for (const KeyframeSampler& k : s.samplers) samplers.push_back(samplerToJson(k));
    j["nodes"] = nodes;
    j["samplers"] = samplers;
  }
  return j;
}

namespace {

/// Changes the frame rate keeping the scene's duration.
void applyFps(Scene& s, float fps, const std::string& source) {
  if (fps == 0) return;
  if (!(fps > 0) || !std::isfinite(fps)) throw Error(source, "--fps must be positive, got " + std::to_string(fps));
  float duration = (s.frameCount - 1) / s.fps;
  s.fps = fps;
  s.frameCount = std::max(1, static_cast<int>(std::ceil(duration * fps - 1e-3f)) + 1);
}

/// A mesh file as a scene: one object with the default material under a default view.
Scene meshScene(Mesh mesh, const std::string& path) {
  Scene s;
  s.name = std::filesystem::path(path).stem().string();
  s.meshes.push_back(std::move(mesh));
  s.materials.push_back(Material{});
  Object o;
  o.name = s.name;
  s.objects.push_back(o);
  addDefaultView(s, true);
  return s;
}

Scene loadJsonScene(const std::string& path) {
  namespace fs = std::filesystem;
  std::string text = readTextFile(path);
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {
    // e.what() is "[json.exception.parse_error.101] parse error at line L, column C: ..."; keep the readable part.
    std::string what = e.what();
    size_t bracket = what.find("] ");
    throw Error(path, "invalid JSON: " + (bracket == std::string::npos ? what : what.substr(bracket + 2)));
  }
  Scene s = sceneFromJson(j, fs::path(path).parent_path().string(), path);
  if (s.name.empty()) s.name = fs::path(path).stem().string();
  return s;
}

}  // namespace

void addDefaultView(Scene& scene, bool frameCamera) {
  FrameState rest = scene.evaluate(0, 1, 1);
  if (frameCamera) {
    Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t o = 0; o < scene.objects.size(); ++o)
      for (const Vec3& p : scene.objectPositions(o, 0)) {
        Vec3 w = rest.objectToWorld[o].point(p);
        lo = {std::min(lo.x, w.x), std::min(lo.y, w.y), std::min(lo.z, w.z)};
        hi = {std::max(hi.x, w.x), std::max(hi.y, w.y), std::max(hi.z, w.z)};
      }
    if (!(lo.x <= hi.x)) lo = hi = Vec3(0);
    Vec3 center = (lo + hi) * 0.5f;
    float radius = std::max(0.5f * length(hi - lo), 1e-3f);
    scene.camera = Camera{};
    scene.camera.eye.keys = {{0.f, center + normalize(Vec3{0.3f, 0.5f, 1.f}) * (radius * 2.8f)}};
    scene.camera.target.keys = {{0.f, center}};
    scene.camera.fovYDegrees.keys = {{0.f, 45.f}};
    rest = scene.evaluate(0, 1, 1);
  }
  if (!scene.lights.empty()) return;
  Light l;
  l.name = "default";
  l.kind = Light::Kind::Directional;
  Vec3 forward = rest.camera.cameraToWorld.vector({0, 0, -1});
  l.direction.keys = {{0.f, normalize(forward + Vec3{0, -0.5f, 0})}};
  l.intensity.keys = {{0.f, 1.f}};
  scene.lights.push_back(l);
}

Scene loadScene(const std::string& nameOrPath, const SceneLoadOptions& options) {
  namespace fs = std::filesystem;
  bool looksLikeFile = hasExtension(nameOrPath, {".json", ".gltf", ".glb", ".obj"}) ||
                       nameOrPath.find('/') != std::string::npos || fs::is_regular_file(nameOrPath);
  Scene s;
  if (!looksLikeFile) {
    s = builtinScene(nameOrPath);
  } else if (!fs::exists(nameOrPath)) {
    throw Error(nameOrPath, "scene file not found");
  } else if (hasExtension(nameOrPath, {".gltf", ".glb"})) {
    s = loadGltfScene(nameOrPath, options);
    validateFrom(s, nameOrPath);
  } else if (hasExtension(nameOrPath, {".json"})) {
    s = loadJsonScene(nameOrPath);
  } else if (hasExtension(nameOrPath, {".obj"})) {
    s = meshScene(loadObj(nameOrPath), nameOrPath);
    validateFrom(s, nameOrPath);
  } else {
    throw Error(nameOrPath, "unknown scene file type (expected .json, .gltf, .glb or .obj)");
  }
  if (!options.animation.empty() && !hasExtension(nameOrPath, {".gltf", ".glb"}))
    throw Error(nameOrPath, "--animation applies to glTF files only");
  if (!hasExtension(nameOrPath, {".gltf", ".glb"})) applyFps(s, options.fps, nameOrPath);  // glTF: the loader's job
  return s;
}

}  // namespace pixtrace
