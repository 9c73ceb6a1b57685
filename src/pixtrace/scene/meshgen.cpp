#include "pixtrace/scene/meshgen.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "pixtrace/core/error.h"
#include "pixtrace/core/files.h"

namespace pixtrace {

namespace {

/// A vertex of a parametric surface.
struct SurfaceVertex {
  Vec3 position;
  Vec3 normal;
  Vec2 uv;
};
using Surface = std::function<SurfaceVertex(float s, float t)>;

/// True when a triangle has (numerically) no area: pole and degenerate-patch triangles are dropped.
bool degenerate(Vec3 a, Vec3 b, Vec3 c) {
  Vec3 e1 = b - a, e2 = c - a;
  float scale = dot(e1, e1) + dot(e2, e2);
  return scale == 0 || length(cross(e1, e2)) <= 1e-7f * scale;
}

/// Appends the (nu+1) x (nv+1) vertex grid of surface(s, t), s,t in [0,1], as triangles whose
/// winding follows cross(dP/ds, dP/dt).
void appendGrid(Mesh& mesh, int nu, int nv, const Surface& surface) {
  uint32_t base = static_cast<uint32_t>(mesh.positions.size());
  for (int j = 0; j <= nv; ++j)
    for (int i = 0; i <= nu; ++i) {
      SurfaceVertex v = surface(static_cast<float>(i) / nu, static_cast<float>(j) / nv);
      mesh.positions.push_back(v.position);
      mesh.normals.push_back(v.normal);
      mesh.uvs.push_back(v.uv);
    }
  auto index = [&](int i, int j) { return base + static_cast<uint32_t>(j * (nu + 1) + i); };
  auto addTriangle = [&](uint32_t a, uint32_t b, uint32_t c) {
    if (!degenerate(mesh.positions[a], mesh.positions[b], mesh.positions[c])) mesh.triangles.push_back({a, b, c});
  };
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      addTriangle(index(i, j), index(i + 1, j), index(i + 1, j + 1));
      addTriangle(index(i, j), index(i + 1, j + 1), index(i, j + 1));
    }
}

/// A flat rectangle through `center` spanned by 2*a and 2*b (normal cross(a, b)).
Surface rectangle(Vec3 center, Vec3 a, Vec3 b, float uvScaleS, float uvScaleT) {
  Vec3 n = normalize(cross(a, b));
  return [=](float s, float t) {
    return SurfaceVertex{center + a * (2 * s - 1) + b * (2 * t - 1), n, {s * uvScaleS, t * uvScaleT}};
  };
}

void requirePositive(float value, const char* what) {
  if (!(value > 0) || !std::isfinite(value)) throw Error(std::string("mesh generator: ") + what + " must be positive");
}

/// Bernstein basis of degree 3 and its derivative at s.
void bernstein3(float s, float b[4], float db[4]) {
  float r = 1 - s;
  b[0] = r * r * r; b[1] = 3 * s * r * r; b[2] = 3 * s * s * r; b[3] = s * s * s;
  db[0] = -3 * r * r; db[1] = 3 * r * r - 6 * s * r; db[2] = 6 * s * r - 3 * s * s; db[3] = 3 * s * s;
}

/// Position and partial derivatives of a bicubic Bezier patch (control points row-major, u = row).
void evaluatePatch(const std::array<Vec3, 16>& cp, float u, float v, Vec3& p, Vec3& du, Vec3& dv) {
  float bu[4], dbu[4], bv[4], dbv[4];
  bernstein3(u, bu, dbu);
  bernstein3(v, bv, dbv);
  p = du = dv = Vec3{0, 0, 0};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      const Vec3& c = cp[i * 4 + j];
      p += c * (bu[i] * bv[j]);
      du += c * (dbu[i] * bv[j]);
      dv += c * (bu[i] * dbv[j]);
    }
}

/// Normal of a patch at (u, v); at collapsed edges (poles) it steps towards the patch centre.
Vec3 patchNormal(const std::array<Vec3, 16>& cp, float u, float v) {
  for (float step : {0.f, 1e-3f, 1e-2f, 5e-2f}) {
    Vec3 p, du, dv;
    evaluatePatch(cp, u + (0.5f - u) * step, v + (0.5f - v) * step, p, du, dv);
    Vec3 n = cross(du, dv);
    if (length(n) > 1e-6f * (dot(du, du) + dot(dv, dv)) && length(n) > 0) return normalize(n);
  }
  return {0, 1, 0};
}

std::vector<std::string> splitOn(const std::string& line, char separator) {
  std::vector<std::string> parts;
  std::stringstream ss(line);
  std::string part;
  while (std::getline(ss, part, separator)) parts.push_back(part);
  return parts;
}

/// Parses a decimal number, throwing Error("<file>: line N: ...") when it is not one.
double parseNumber(const std::string& text, const std::string& path, int line) {
  char* end = nullptr;
  double value = std::strtod(text.c_str(), &end);
  while (end && (*end == ' ' || *end == '\t' || *end == '\r')) ++end;
  if (text.empty() || end == text.c_str() || (end && *end != '\0') || !std::isfinite(value))
    throw Error(path, "line " + std::to_string(line) + ": '" + text + "' is not a number");
  return value;
}

}  // namespace

Mesh makePlane(float sizeX, float sizeZ, int divisions, float uvScale) {
  requirePositive(sizeX, "plane width");
  requirePositive(sizeZ, "plane depth");
  Mesh mesh;
  mesh.name = "plane";
  int n = std::max(1, divisions);
  // s runs along +x and t along -z, so cross(dP/ds, dP/dt) = +y.
  appendGrid(mesh, n, n, [=](float s, float t) {
    return SurfaceVertex{{(s - 0.5f) * sizeX, 0, (0.5f - t) * sizeZ}, {0, 1, 0}, {s * uvScale, t * uvScale}};
  });
  return mesh;
}

Mesh makeBox(Vec3 h) {
  requirePositive(std::min(h.x, std::min(h.y, h.z)), "box half extent");
  Mesh mesh;
  mesh.name = "box";
  struct Face { Vec3 normal, a, b; };
  const Face faces[6] = {{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}, {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
                         {{0, 1, 0}, {1, 0, 0}, {0, 0, -1}}, {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
                         {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {-1, 0, 0}, {0, 1, 0}}};
  for (const Face& f : faces) appendGrid(mesh, 1, 1, rectangle(f.normal * h, f.a * h, f.b * h, 1, 1));
  return mesh;
}

Mesh makeUvSphere(float radius, int rings, int segments) {
  requirePositive(radius, "sphere radius");
  Mesh mesh;
  mesh.name = "sphere";
  rings = std::max(2, rings);
  segments = std::max(3, segments);
  appendGrid(mesh, segments, rings, [=](float s, float t) {
    float phi = 2 * kPi * s, theta = kPi * t;
    // Exact poles keep the pole triangles exactly degenerate, so they are dropped.
    float sinTheta = (t == 0 || t == 1) ? 0.f : std::sin(theta);
    float cosTheta = t == 0 ? 1.f : (t == 1 ? -1.f : std::cos(theta));
    Vec3 n{sinTheta * std::cos(phi), cosTheta, sinTheta * std::sin(phi)};
    return SurfaceVertex{n * radius, n, {s, 1 - t}};
  });
  return mesh;
}

Mesh makeSphereWithTriangles(float radius, long triangles) {
  // A uv sphere with segments = 2 * rings has 4 * rings * (rings - 1) triangles.
  int rings = 2;
  while (4L * rings * (rings - 1) < triangles) ++rings;
  return makeUvSphere(radius, rings, 2 * rings);
}

Mesh makeCylinder(float radius, float height, int segments, bool capped) {
  requirePositive(radius, "cylinder radius");
  requirePositive(height, "cylinder height");
  Mesh mesh;
  mesh.name = capped ? "cylinder" : "tube";
  segments = std::max(3, segments);
  float half = 0.5f * height;
  appendGrid(mesh, segments, 1, [=](float s, float t) {
    float phi = 2 * kPi * s;
    Vec3 n{std::cos(phi), 0, std::sin(phi)};
    return SurfaceVertex{{radius * n.x, height * (0.5f - t), radius * n.z}, n, {s, 1 - t}};
  });
  if (capped) {
    for (float side : {1.f, -1.f}) {
      appendGrid(mesh, segments, 1, [=](float s, float t) {
        float phi = 2 * kPi * s;
        Vec3 p{t * radius * std::cos(phi), side * half, side * t * radius * std::sin(phi)};
        return SurfaceVertex{p, {0, side, 0}, {0.5f + 0.5f * p.x / radius, 0.5f + 0.5f * p.z / radius}};
      });
    }
  }
  return mesh;
}

Mesh loadBezierPatches(const std::string& path, int steps, UpAxis up) {
  std::ifstream in(path);
  if (!in) throw Error(path, "cannot open Bezier patch file");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) lines.push_back(line);
  size_t cursor = 0;
  auto next = [&](const char* what) -> const std::string& {
    if (cursor >= lines.size()) throw Error(path, std::string("truncated: expected ") + what);
    return lines[cursor++];
  };
  int patchCount = static_cast<int>(parseNumber(next("the patch count"), path, 1));
  if (patchCount <= 0) throw Error(path, "line 1: patch count must be positive");
  std::vector<std::array<int, 16>> patches(patchCount);
  for (auto& patch : patches) {
    int lineNo = static_cast<int>(cursor) + 1;
    auto parts = splitOn(next("a patch line"), ',');
    if (parts.size() != 16) throw Error(path, "line " + std::to_string(lineNo) + ": a patch needs 16 indices");
    for (int k = 0; k < 16; ++k) patch[k] = static_cast<int>(parseNumber(parts[k], path, lineNo));
  }
  int vertexCount = static_cast<int>(parseNumber(next("the vertex count"), path, static_cast<int>(cursor)));
  std::vector<Vec3> control;
  for (int k = 0; k < vertexCount; ++k) {
    int lineNo = static_cast<int>(cursor) + 1;
    auto parts = splitOn(next("a control point"), ',');
    if (parts.size() != 3) throw Error(path, "line " + std::to_string(lineNo) + ": a control point needs x,y,z");
    float x = static_cast<float>(parseNumber(parts[0], path, lineNo));
    float y = static_cast<float>(parseNumber(parts[1], path, lineNo));
    float z = static_cast<float>(parseNumber(parts[2], path, lineNo));
    // Z-up to Y-up is a proper rotation about x, so the patch orientation is kept.
    control.push_back(up == UpAxis::Z ? Vec3{x, z, -y} : Vec3{x, y, z});
  }
  Mesh mesh;
  mesh.name = std::filesystem::path(path).filename().string();
  steps = std::max(1, steps);
  for (size_t p = 0; p < patches.size(); ++p) {
    std::array<Vec3, 16> cp;
    for (int k = 0; k < 16; ++k) {
      int index = patches[p][k];
      if (index < 1 || index > vertexCount)
        throw Error(path, "patch " + std::to_string(p + 1) + " refers to control point " + std::to_string(index) +
                              " of " + std::to_string(vertexCount));
      cp[k] = control[index - 1];
    }
    appendGrid(mesh, steps, steps, [&cp](float s, float t) {
      Vec3 pos, du, dv;
      evaluatePatch(cp, s, t, pos, du, dv);
      return SurfaceVertex{pos, patchNormal(cp, s, t), {s, t}};
    });
  }
  return mesh;
}

std::string dataDirectory() {
  namespace fs = std::filesystem;
  auto hasTeapot = [](const fs::path& dir) { return fs::exists(dir / "meshes" / "newell-teapot" / "teapot"); };
  if (const char* env = std::getenv("PIXTRACE_DATA_DIR"); env && *env) return env;
#ifdef PIXTRACE_SOURCE_DIR
  if (fs::path source = fs::path(PIXTRACE_SOURCE_DIR) / "data"; hasTeapot(source)) return source.string();
#endif
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec)
    for (const char* relative : {"data", "../data", "../../data", "../share/pixtrace/data"})
      if (fs::path candidate = exe.parent_path() / relative; hasTeapot(candidate)) return candidate.lexically_normal();
  throw Error("pixtrace data directory not found (looked in $PIXTRACE_DATA_DIR, the source tree's data/ and "
              "next to the executable); set PIXTRACE_DATA_DIR");
}

Mesh makeTeapot(int steps) {
  Mesh mesh = loadBezierPatches(dataDirectory() + "/meshes/newell-teapot/teapot", steps);
  mesh.name = "teapot";
  return mesh;
}

namespace {

/// One property of a PLY element.
struct PlyProperty {
  std::string name, type;
  bool isList = false;
  std::string countType;
};
struct PlyElement {
  std::string name;
  long count = 0;
  std::vector<PlyProperty> properties;
};

size_t plyTypeSize(const std::string& type, const std::string& path) {
  if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
  if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
  if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
    return 4;
  if (type == "double" || type == "float64") return 8;
  throw Error(path, "unknown PLY property type '" + type + "'");
}

/// Reads one binary little-endian value of a PLY type as double.
double readBinary(std::istream& in, const std::string& type, const std::string& path) {
  unsigned char bytes[8] = {};
  size_t size = plyTypeSize(type, path);
  if (!in.read(reinterpret_cast<char*>(bytes), static_cast<std::streamsize>(size))) throw Error(path, "truncated PLY body");
  auto as = [&](auto value) { std::memcpy(&value, bytes, sizeof value); return static_cast<double>(value); };
  if (type == "char" || type == "int8") return as(int8_t{});
  if (type == "uchar" || type == "uint8") return as(uint8_t{});
  if (type == "short" || type == "int16") return as(int16_t{});
  if (type == "ushort" || type == "uint16") return as(uint16_t{});
  if (type == "int" || type == "int32") return as(int32_t{});
  if (type == "uint" || type == "uint32") return as(uint32_t{});
  if (type == "float" || type == "float32") return as(float{});
  return as(double{});
}

}  // namespace

Mesh loadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path, "cannot open PLY file");
  std::string line;
  if (!std::getline(in, line) || line.rfind("ply", 0) != 0) throw Error(path, "not a PLY file (no 'ply' magic)");
  bool binary = false;
  std::vector<PlyElement> elements;
  while (true) {
    if (!std::getline(in, line)) throw Error(path, "PLY header has no end_header");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "end_header") break;
    if (word == "format") {
      std::string format;
      ls >> format;
      if (format == "binary_little_endian") binary = true;
      else if (format != "ascii") throw Error(path, "unsupported PLY format '" + format + "'");
    } else if (word == "element") {
      PlyElement e;
      ls >> e.name >> e.count;
      if (!ls || e.count < 0) throw Error(path, "malformed PLY element line '" + line + "'");
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) throw Error(path, "PLY property before any element");
      PlyProperty p;
      ls >> p.type;
      if (p.type == "list") { p.isList = true; ls >> p.countType >> p.type; }
      ls >> p.name;
      if (!ls) throw Error(path, "malformed PLY property line '" + line + "'");
      elements.back().properties.push_back(p);
    }
  }
  Mesh mesh;
  mesh.name = std::filesystem::path(path).stem().string();
  auto readValue = [&](const std::string& type) -> double {
    if (binary) return readBinary(in, type, path);
    double v;
    if (!(in >> v)) throw Error(path, "truncated or malformed PLY body");
    return v;
  };
  for (const PlyElement& e : elements) {
    for (long k = 0; k < e.count; ++k) {
      Vec3 p, n;
      Vec2 uv;
      bool hasNormal = false, hasUv = false;
      for (const PlyProperty& prop : e.properties) {
        if (prop.isList) {
          long count = static_cast<long>(readValue(prop.countType));
          std::vector<uint32_t> indices;
          for (long c = 0; c < count; ++c) indices.push_back(static_cast<uint32_t>(readValue(prop.type)));
          if (e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index"))
            for (size_t c = 2; c < indices.size(); ++c) mesh.triangles.push_back({indices[0], indices[c - 1], indices[c]});
          continue;
        }
        float v = static_cast<float>(readValue(prop.type));
        if (e.name != "vertex") continue;
        const std::string& name = prop.name;
        if (name == "x") p.x = v; else if (name == "y") p.y = v; else if (name == "z") p.z = v;
        else if (name == "nx") { n.x = v; hasNormal = true; } else if (name == "ny") n.y = v; else if (name == "nz") n.z = v;
        else if (name == "u" || name == "s") { uv.x = v; hasUv = true; } else if (name == "v" || name == "t") uv.y = v;
      }
      if (e.name == "vertex") {
        mesh.positions.push_back(p);
        if (hasNormal) mesh.normals.push_back(n);
        if (hasUv) mesh.uvs.push_back(uv);
      }
    }
  }
  for (const auto& tri : mesh.triangles)
    for (uint32_t i : tri)
      if (i >= mesh.positions.size()) throw Error(path, "face refers to vertex " + std::to_string(i) + " of " +
                                                        std::to_string(mesh.positions.size()));
  if (mesh.triangles.empty()) throw Error(path, "PLY file has no faces");
  if (mesh.normals.size() != mesh.positions.size()) mesh.normals.clear();
  if (mesh.uvs.size() != mesh.positions.size()) mesh.uvs.clear();
  computeVertexNormals(mesh);
  return mesh;
}

void computeVertexNormals(Mesh& mesh) {
  if (mesh.normals.size() == mesh.positions.size()) return;
  mesh.normals.assign(mesh.positions.size(), Vec3{0, 0, 0});
  for (const auto& tri : mesh.triangles) {
    Vec3 n = cross(mesh.positions[tri[1]] - mesh.positions[tri[0]], mesh.positions[tri[2]] - mesh.positions[tri[0]]);
    for (uint32_t i : tri) mesh.normals[i] += n;  // area weighted (|n| = twice the area)
  }
  for (Vec3& n : mesh.normals) n = length(n) > 0 ? normalize(n) : Vec3{0, 1, 0};
}

std::pair<Vec3, Vec3> meshBounds(const Mesh& mesh) {
  Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
  for (const Vec3& p : mesh.positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  return {lo, hi};
}

}  // namespace pixtrace
