// manifest.json and geometry.bin of a G-buffer sequence.
#include <cstring>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/gbuffer/json_state.h"
#include "pixtrace/scene/scene_io.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace pixtrace {

namespace {
// Version 2: compact frames (only producible slots; no stored point, kind, parent, alpha or pixel colour).
constexpr int kManifestVersion = 2;
}  // namespace

json mat4ToJson(const Mat4& m) { return json(m.m); }

Mat4 mat4FromJson(const json& j) {
  Mat4 m;
  if (!j.is_array() || j.size() != 16) throw Error("a matrix must be an array of 16 numbers");
  for (int i = 0; i < 16; ++i) m.m[i] = j.at(i).get<float>();
  return m;
}

json vec3ToJson(Vec3 v) { return json::array({v.x, v.y, v.z}); }

Vec3 vec3FromJson(const json& j) {
  if (!j.is_array() || j.size() != 3) throw Error("a vector must be an array of 3 numbers");
  return {j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>()};
}

static const char* lightKindName(Light::Kind kind) {
  switch (kind) {
    case Light::Kind::Point: return "point";
    case Light::Kind::Spot: return "spot";
    case Light::Kind::Directional: return "directional";
  }
  return "point";
}

static Light::Kind lightKindFromName(const std::string& name) {
  if (name == "point") return Light::Kind::Point;
  if (name == "spot") return Light::Kind::Spot;
  if (name == "directional") return Light::Kind::Directional;
  throw Error("unknown light kind '" + name + "'");
}

json frameStateToJson(const FrameState& s) {
  json objects = json::array();
  for (const Mat4& m : s.objectToWorld) objects.push_back(mat4ToJson(m));
  json lights = json::array();
  for (const LightState& l : s.lights)
    lights.push_back({{"kind", lightKindName(l.kind)}, {"position", vec3ToJson(l.position)},
                      {"direction", vec3ToJson(l.direction)}, {"radiance", vec3ToJson(l.radiance)},
                      {"cosInner", l.cosInner}, {"cosOuter", l.cosOuter}});
  return {{"frame", s.frame},
          {"time", s.time},
          {"camera", {{"eye", vec3ToJson(s.camera.eye)}, {"cameraToWorld", mat4ToJson(s.camera.cameraToWorld)},
                      {"fovYDegrees", s.camera.fovYDegrees}}},
          {"objectToWorld", objects},
          {"lights", lights}};
}

FrameState frameStateFromJson(const json& j, int width, int height) {
  FrameState s;
  s.frame = j.at("frame").get<int>();
  s.time = j.at("time").get<float>();
  const json& c = j.at("camera");
  s.camera.eye = vec3FromJson(c.at("eye"));
  s.camera.cameraToWorld = mat4FromJson(c.at("cameraToWorld"));
  s.camera.worldToCamera = s.camera.cameraToWorld.inverse();
  s.camera.fovYDegrees = c.at("fovYDegrees").get<float>();
  s.camera.width = width;
  s.camera.height = height;
  for (const json& m : j.at("objectToWorld")) s.objectToWorld.push_back(mat4FromJson(m));
  for (const json& l : j.at("lights")) {
    LightState ls;
    ls.kind = lightKindFromName(l.at("kind").get<std::string>());
    ls.position = vec3FromJson(l.at("position"));
    ls.direction = vec3FromJson(l.at("direction"));
    ls.radiance = vec3FromJson(l.at("radiance"));
    ls.cosInner = l.at("cosInner").get<float>();
    ls.cosOuter = l.at("cosOuter").get<float>();
    s.lights.push_back(ls);
  }
  return s;
}

namespace {

// geometry.bin holds, per mesh in order: positions, normals (if any), uvs (if any), triangles.
template <typename T>
void appendBytes(std::string& blob, const std::vector<T>& data) {
  blob.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(T));
}

template <typename T>
void takeBytes(const std::string& blob, size_t& offset, std::vector<T>& data, size_t count, const std::string& path) {
  size_t bytes = count * sizeof(T);
  if (offset + bytes > blob.size()) throw Error(path, "geometry is truncated");
  data.resize(count);
  std::memcpy(data.data(), blob.data() + offset, bytes);
  offset += bytes;
}

json writeGeometry(const std::vector<Mesh>& meshes, std::string& blob) {
  json list = json::array();
  for (const Mesh& m : meshes) {
    list.push_back({{"name", m.name}, {"offset", blob.size()}, {"vertices", m.positions.size()},
                    {"triangles", m.triangles.size()}, {"normals", !m.normals.empty()}, {"uvs", !m.uvs.empty()}});
    appendBytes(blob, m.positions);
    appendBytes(blob, m.normals);
    appendBytes(blob, m.uvs);
    appendBytes(blob, m.triangles);
  }
  return list;
}

std::vector<Mesh> readGeometry(const json& list, const std::string& blob, const std::string& path) {
  std::vector<Mesh> meshes;
  for (const json& entry : list) {
    Mesh m;
    m.name = entry.at("name").get<std::string>();
    size_t offset = entry.at("offset").get<size_t>();
    size_t vertices = entry.at("vertices").get<size_t>();
    takeBytes(blob, offset, m.positions, vertices, path);
    if (entry.at("normals").get<bool>()) takeBytes(blob, offset, m.normals, vertices, path);
    if (entry.at("uvs").get<bool>()) takeBytes(blob, offset, m.uvs, vertices, path);
    takeBytes(blob, offset, m.triangles, entry.at("triangles").get<size_t>(), path);
    meshes.push_back(std::move(m));
  }
  return meshes;
}

void checkManifestConsistency(const Manifest& m, const std::string& path) {
  if (m.width <= 0 || m.height <= 0) throw Error(path, "width and height must be positive");
  if (m.frames.empty()) throw Error(path, "the sequence lists no frames");
  for (size_t i = 1; i < m.frames.size(); ++i)
    if (m.frames[i] <= m.frames[i - 1]) throw Error(path, "frames must be listed in increasing order");
  for (const FrameState& s : m.states) {
    if (s.lights.size() != m.scene.lights.size())
      throw Error(path, "frame " + std::to_string(s.frame) + " has " + std::to_string(s.lights.size()) +
                            " lights but the scene has " + std::to_string(m.scene.lights.size()) +
                            " (the light count must not change between frames)");
    if (s.objectToWorld.size() != m.scene.objects.size())
      throw Error(path, "frame " + std::to_string(s.frame) + " has " + std::to_string(s.objectToWorld.size()) +
                            " object transforms but the scene has " + std::to_string(m.scene.objects.size()));
  }
}

}  // namespace

EncodedManifest encodeManifest(const Manifest& m) {
  std::string blob;
  json geometry = writeGeometry(m.scene.meshes, blob);
  json frames = json::array();
  for (size_t i = 0; i < m.frames.size(); ++i) {
    json entry = frameStateToJson(m.states.at(i));
    entry["file"] = Manifest::frameFileName(m.frames[i]);
    frames.push_back(entry);
  }
  json doc = {{"format", "pixtrace-gbuffer"},
              {"version", kManifestVersion},
              {"width", m.width},
              {"height", m.height},
              {"fps", m.fps},
              {"slots", m.slots},
              {"storedSlots", m.storedSlots},
              {"jitter", nameOf(jitterModeNames(), m.jitter)},
              {"seed", m.seed},
              {"shadowMapSize", m.shadowMapSize},
              {"frames", frames},
              {"geometry", {{"file", "geometry.bin"}, {"bytes", blob.size()}, {"meshes", geometry}}},
              {"scene", sceneToJson(m.scene, false)}};
  return {doc.dump(1), std::move(blob)};
}

void writeManifest(const std::string& dir, const Manifest& m) {
  EncodedManifest encoded = encodeManifest(m);
  writeFileAtomically((fs::path(dir) / "geometry.bin").string(), encoded.geometry);
  writeFileAtomically((fs::path(dir) / "manifest.json").string(), encoded.json);
}

Manifest normalisedManifest(const Manifest& m) {
  EncodedManifest encoded = encodeManifest(m);
  return decodeManifest(encoded, ".", "in-memory manifest");
}

Manifest readManifest(const std::string& dir) {
  std::string path = (fs::path(dir) / "manifest.json").string();
  if (!fs::is_directory(dir)) throw Error(dir, "G-buffer directory does not exist");
  if (!fs::exists(path)) throw Error(path, "missing: not a G-buffer sequence directory");
  EncodedManifest encoded;
  encoded.json = readTextFile(path);
  std::string geometryPath = (fs::path(dir) / "geometry.bin").string();
  encoded.geometry = readTextFile(geometryPath);
  return decodeManifest(encoded, dir, path);
}

Manifest decodeManifest(const EncodedManifest& encoded, const std::string& dir, const std::string& path) {
  Manifest m;
  json doc;
  try {
    doc = json::parse(encoded.json);
  } catch (const json::exception& e) {
    throw Error(path, std::string("malformed JSON (") + e.what() + ")");
  }
  std::string geometryPath = (fs::path(dir) / "geometry.bin").string();
  try {
    if (doc.value("format", "") != "pixtrace-gbuffer") throw Error(path, "not a pixtrace G-buffer manifest");
    int version = doc.value("version", 0);
    if (version != kManifestVersion)
      throw Error(path, "G-buffer format version " + std::to_string(version) + ", but this pixtrace reads version " +
                            std::to_string(kManifestVersion) + " (render the sequence again with this version)");
    m.width = doc.at("width").get<int>();
    m.height = doc.at("height").get<int>();
    m.fps = doc.at("fps").get<float>();
    m.slots = doc.at("slots").get<uint32_t>();
    if (m.slots < 1 || m.slots > slotCount(8)) throw Error(path, "slots out of range: " + std::to_string(m.slots));
    m.storedSlots = doc.at("storedSlots").get<std::vector<uint32_t>>();
    if (m.storedSlots.empty() || m.storedSlots.front() != 0) throw Error(path, "storedSlots must start with slot 0");
    for (size_t i = 0; i < m.storedSlots.size(); ++i)
      if (m.storedSlots[i] >= m.slots || (i > 0 && m.storedSlots[i] <= m.storedSlots[i - 1]))
        throw Error(path, "storedSlots must be ascending slots below " + std::to_string(m.slots));
    m.jitter = parseNamed(jitterModeNames(), doc.at("jitter").get<std::string>(), "jitter mode");
    m.seed = doc.at("seed").get<uint64_t>();
    m.shadowMapSize = doc.value("shadowMapSize", 0);
    if (m.shadowMapSize < 0 || m.shadowMapSize > 16384) throw Error(path, "shadowMapSize out of range");
    m.scene = sceneFromJson(doc.at("scene"), dir, path);
    const std::string& blob = encoded.geometry;
    if (blob.size() != doc.at("geometry").at("bytes").get<size_t>())
      throw Error(geometryPath, "size differs from the manifest (truncated or replaced)");
    m.scene.meshes = readGeometry(doc.at("geometry").at("meshes"), blob, geometryPath);
    for (const json& f : doc.at("frames")) {
      m.states.push_back(frameStateFromJson(f, m.width, m.height));
      m.frames.push_back(m.states.back().frame);
    }
  } catch (const Error& e) {
    std::string what = e.what();
    if (what.rfind(dir, 0) == 0) throw;
    throw Error(path, what);
  } catch (const json::exception& e) {
    throw Error(path, std::string("malformed manifest (") + e.what() + ")");
  }
  checkManifestConsistency(m, path);
  try {
    m.scene.validate();
  } catch (const Error& e) {
    throw Error(path, e.what());
  }
  return m;
}

}  // namespace pixtrace
