// manifest.json and geometry.bin of a G-buffer sequence.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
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
// Frame numbers name files frame_%06d.exr and give t = frame / fps; far below int overflow.
constexpr int64_t kMaxFrameNumber = 100'000'000;
constexpr int kMaxSide = 16384;  // pixels per side, as for frames (docs/FORMAT.md)
}  // namespace

namespace {

// Strict readers of manifest values. nlohmann's get<> converts silently (a negative number to
// a huge unsigned one) or with undefined behaviour (1e39 to a float, 1e30 to an integer), so
// every number is checked here first; each failure names the field and its value.
std::string shortText(const json& j) {
  std::string text = j.dump();
  return text.size() > 40 ? text.substr(0, 37) + "..." : text;
}

[[noreturn]] void badField(const std::string& where, const std::string& what) { throw Error(where + ": " + what); }

std::string at(const std::string& where, size_t index) { return where + "[" + std::to_string(index) + "]"; }

const json& member(const json& j, const char* key, const std::string& where) {
  if (!j.is_object()) badField(where, "expected an object, got " + shortText(j));
  auto it = j.find(key);
  if (it == j.end()) badField(where.empty() ? key : where + "." + key, "missing");
  return *it;
}

const json& array(const json& j, const std::string& where) {
  if (!j.is_array()) badField(where, "expected an array, got " + shortText(j));
  return j;
}

float finiteFloat(const json& j, const std::string& where) {
  if (!j.is_number()) badField(where, "expected a number, got " + shortText(j));
  double v = j.get<double>();
  if (!(std::abs(v) <= FLT_MAX)) badField(where, fmt::format("{:g} is not a finite 32-bit number", v));
  return static_cast<float>(v);
}

int64_t integerIn(const json& j, const std::string& where, int64_t low, int64_t high) {
  if (!j.is_number_integer()) badField(where, "expected an integer, got " + shortText(j));
  bool inside = j.is_number_unsigned() ? j.get<uint64_t>() <= uint64_t(high) && int64_t(j.get<uint64_t>()) >= low
                                       : j.get<int64_t>() >= low && j.get<int64_t>() <= high;
  if (!inside)
    badField(where, fmt::format("{} is outside [{}, {}]", shortText(j), low, high));
  return j.is_number_unsigned() ? static_cast<int64_t>(j.get<uint64_t>()) : j.get<int64_t>();
}

uint64_t unsignedInteger(const json& j, const std::string& where) {
  if (!j.is_number_unsigned()) badField(where, "expected a non-negative integer, got " + shortText(j));
  return j.get<uint64_t>();
}

std::string text(const json& j, const std::string& where) {
  if (!j.is_string()) badField(where, "expected a string, got " + shortText(j));
  return j.get<std::string>();
}

bool flag(const json& j, const std::string& where) {
  if (!j.is_boolean()) badField(where, "expected true or false, got " + shortText(j));
  return j.get<bool>();
}

}  // namespace

json mat4ToJson(const Mat4& m) { return json(m.m); }

Mat4 mat4FromJson(const json& j, const std::string& where) {
  Mat4 m;
  if (!j.is_array() || j.size() != 16) badField(where, "a matrix must be an array of 16 numbers, got " + shortText(j));
  for (int i = 0; i < 16; ++i) m.m[i] = finiteFloat(j[i], at(where, i));
  return m;
}

json vec3ToJson(Vec3 v) { return json::array({v.x, v.y, v.z}); }

Vec3 vec3FromJson(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) badField(where, "a vector must be an array of 3 numbers, got " + shortText(j));
  return {finiteFloat(j[0], at(where, 0)), finiteFloat(j[1], at(where, 1)), finiteFloat(j[2], at(where, 2))};
}

static const char* lightKindName(Light::Kind kind) {
  switch (kind) {
    case Light::Kind::Point: return "point";
    case Light::Kind::Spot: return "spot";
    case Light::Kind::Directional: return "directional";
  }
  return "point";
}

static Light::Kind lightKindFromName(const std::string& name, const std::string& where) {
  if (name == "point") return Light::Kind::Point;
  if (name == "spot") return Light::Kind::Spot;
  if (name == "directional") return Light::Kind::Directional;
  badField(where, "unknown light kind '" + name + "'");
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

FrameState frameStateFromJson(const json& j, int width, int height, const std::string& where) {
  FrameState s;
  s.frame = static_cast<int>(integerIn(member(j, "frame", where), where + ".frame", -kMaxFrameNumber, kMaxFrameNumber));
  s.time = finiteFloat(member(j, "time", where), where + ".time");
  std::string cw = where + ".camera";
  const json& c = member(j, "camera", where);
  s.camera.eye = vec3FromJson(member(c, "eye", cw), cw + ".eye");
  s.camera.cameraToWorld = mat4FromJson(member(c, "cameraToWorld", cw), cw + ".cameraToWorld");
  s.camera.worldToCamera = s.camera.cameraToWorld.inverse();
  // The camera is rigid (docs/FORMAT.md): its inverse must undo it, or raster positions are meaningless.
  // The translation column's rounding grows with the camera's distance from the origin.
  Mat4 identity = s.camera.worldToCamera * s.camera.cameraToWorld;
  float scale = 1;
  for (float v : s.camera.cameraToWorld.m) scale = std::max(scale, std::abs(v));
  for (int i = 0; i < 16; ++i)
    if (!(std::abs(identity.m[i] - (i % 5 == 0 ? 1.f : 0.f)) < 1e-3f * (i % 4 == 3 ? scale : 1.f)))
      badField(cw + ".cameraToWorld", "is singular or not rigid (its inverse does not undo it)");
  s.camera.fovYDegrees = finiteFloat(member(c, "fovYDegrees", cw), cw + ".fovYDegrees");
  if (!(s.camera.fovYDegrees > 0 && s.camera.fovYDegrees < 180))
    badField(cw + ".fovYDegrees", fmt::format("{:g} is outside (0, 180)", s.camera.fovYDegrees));
  s.camera.width = width;
  s.camera.height = height;
  const json& objects = array(member(j, "objectToWorld", where), where + ".objectToWorld");
  for (size_t i = 0; i < objects.size(); ++i) s.objectToWorld.push_back(mat4FromJson(objects[i], at(where + ".objectToWorld", i)));
  const json& lights = array(member(j, "lights", where), where + ".lights");
  for (size_t i = 0; i < lights.size(); ++i) {
    const json& l = lights[i];
    std::string lw = at(where + ".lights", i);
    LightState ls;
    ls.kind = lightKindFromName(text(member(l, "kind", lw), lw + ".kind"), lw + ".kind");
    ls.position = vec3FromJson(member(l, "position", lw), lw + ".position");
    ls.direction = vec3FromJson(member(l, "direction", lw), lw + ".direction");
    ls.radiance = vec3FromJson(member(l, "radiance", lw), lw + ".radiance");
    ls.cosInner = finiteFloat(member(l, "cosInner", lw), lw + ".cosInner");
    ls.cosOuter = finiteFloat(member(l, "cosOuter", lw), lw + ".cosOuter");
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

// Copies `count` items of a mesh's `field` from geometry.bin at `offset`. The count is checked
// against the bytes left after the offset (by division: offset + count * size could wrap)
// before anything is allocated.
template <typename T>
void takeBytes(const std::string& blob, uint64_t& offset, std::vector<T>& data, uint64_t count, const std::string& field,
               const std::string& path) {
  if (offset > blob.size() || count > (blob.size() - offset) / sizeof(T))
    throw Error(path, fmt::format("{}: {} items of {} bytes at offset {} run past the end of the file ({} bytes)", field,
                                  count, sizeof(T), offset, blob.size()));
  data.resize(count);
  if (count > 0) std::memcpy(data.data(), blob.data() + offset, count * sizeof(T));
  offset += count * sizeof(T);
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
  array(list, "geometry.meshes");
  for (size_t i = 0; i < list.size(); ++i) {
    const json& entry = list[i];
    std::string where = at("geometry.meshes", i);
    Mesh m;
    m.name = text(member(entry, "name", where), where + ".name");
    uint64_t offset = unsignedInteger(member(entry, "offset", where), where + ".offset");
    uint64_t vertices = unsignedInteger(member(entry, "vertices", where), where + ".vertices");
    uint64_t triangles = unsignedInteger(member(entry, "triangles", where), where + ".triangles");
    if (vertices > kNone) badField(where + ".vertices", fmt::format("{} does not fit a 32-bit vertex index", vertices));
    takeBytes(blob, offset, m.positions, vertices, where + " positions", path);
    if (flag(member(entry, "normals", where), where + ".normals")) takeBytes(blob, offset, m.normals, vertices, where + " normals", path);
    if (flag(member(entry, "uvs", where), where + ".uvs")) takeBytes(blob, offset, m.uvs, vertices, where + " uvs", path);
    takeBytes(blob, offset, m.triangles, triangles, where + " triangles", path);
    for (size_t t = 0; t < m.triangles.size(); ++t)
      for (uint32_t v : m.triangles[t])
        if (v >= vertices)
          throw Error(path, fmt::format("{} triangle {}: vertex index {} out of range ({} vertices)", where, t, v, vertices));
    meshes.push_back(std::move(m));
  }
  return meshes;
}

void checkManifestConsistency(const Manifest& m, const std::string& path) {
  if (m.frames.empty()) throw Error(path, "the sequence lists no frames");
  if (2 * static_cast<size_t>(m.handles) >= m.frames.size())
    throw Error(path, fmt::format("handles: {} at each end of {} frames leave no frame to output", m.handles,
                                  m.frames.size()));
  for (size_t i = 1; i < m.frames.size(); ++i)
    if (m.frames[i] <= m.frames[i - 1])
      throw Error(path, fmt::format("frames[{}].frame: {} is not above the frame before it ({}); frames must increase", i,
                                    m.frames[i], m.frames[i - 1]));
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
              {"trackingEpoch", m.trackingEpoch},
              {"handles", m.handles},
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
    int version = doc.contains("version") && doc["version"].is_number_integer()
                      ? static_cast<int>(integerIn(doc["version"], "version", 0, 1 << 30))
                      : 0;
    if (version != kManifestVersion)
      throw Error(path, "G-buffer format version " + std::to_string(version) + ", but this pixtrace reads version " +
                            std::to_string(kManifestVersion) + " (render the sequence again with this version)");
    m.width = static_cast<int>(integerIn(member(doc, "width", ""), "width", 1, kMaxSide));
    m.height = static_cast<int>(integerIn(member(doc, "height", ""), "height", 1, kMaxSide));
    m.fps = finiteFloat(member(doc, "fps", ""), "fps");
    if (!(m.fps > 0 && m.fps <= 1000)) badField("fps", fmt::format("{:g} is outside (0, 1000]", m.fps));
    m.slots = static_cast<uint32_t>(integerIn(member(doc, "slots", ""), "slots", 1, slotCount(8)));
    const json& stored = array(member(doc, "storedSlots", ""), "storedSlots");
    m.storedSlots.clear();
    for (size_t i = 0; i < stored.size(); ++i) {
      m.storedSlots.push_back(static_cast<uint32_t>(integerIn(stored[i], at("storedSlots", i), 0, m.slots - 1)));
      if (i > 0 && m.storedSlots[i] <= m.storedSlots[i - 1])
        badField(at("storedSlots", i), fmt::format("{} is not above the slot before it (slots must ascend)", m.storedSlots[i]));
    }
    if (m.storedSlots.empty() || m.storedSlots.front() != 0) badField("storedSlots", "must start with slot 0");
    m.jitter = parseNamed(jitterModeNames(), text(member(doc, "jitter", ""), "jitter"), "jitter mode");
    m.seed = unsignedInteger(member(doc, "seed", ""), "seed");
    m.trackingEpoch = doc.contains("trackingEpoch")
                          ? static_cast<int>(integerIn(doc["trackingEpoch"], "trackingEpoch", 0, kMaxTrackingEpoch))
                          : 0;
    m.handles = doc.contains("handles") ? static_cast<int>(integerIn(doc["handles"], "handles", 0, kMaxHandles)) : 0;
    m.shadowMapSize = doc.contains("shadowMapSize") ? static_cast<int>(integerIn(doc["shadowMapSize"], "shadowMapSize", 0, kMaxSide)) : 0;
    m.scene = sceneFromJson(member(doc, "scene", ""), dir, path);
    const std::string& blob = encoded.geometry;
    const json& geometry = member(doc, "geometry", "");
    uint64_t bytes = unsignedInteger(member(geometry, "bytes", "geometry"), "geometry.bytes");
    if (blob.size() != bytes)
      throw Error(geometryPath, fmt::format("{} bytes but the manifest's geometry.bytes is {} (truncated or replaced)",
                                            blob.size(), bytes));
    m.scene.meshes = readGeometry(member(geometry, "meshes", "geometry"), blob, geometryPath);
    const json& frames = array(member(doc, "frames", ""), "frames");
    for (size_t i = 0; i < frames.size(); ++i) {
      m.states.push_back(frameStateFromJson(frames[i], m.width, m.height, at("frames", i)));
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
