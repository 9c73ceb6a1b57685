// Wavefront OBJ meshes through tinyobjloader: faces triangulated, corners sharing a
// (position, normal, uv) triple welded into one vertex, every index range-checked.
#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <tuple>

#include <tiny_obj_loader.h>

#include "pixtrace/core/error.h"
#include "pixtrace/scene/meshgen.h"

namespace pixtrace {

namespace {

/// Checks a corner's index into an attribute array of `count` entries of `what`.
void checkIndex(int index, size_t count, const std::string& path, const char* what, bool optional) {
  if (optional && index < 0) return;
  if (index < 0 || static_cast<size_t>(index) >= count)
    throw Error(path, std::string("face refers to ") + what + " " + std::to_string(index + 1) + " of " + std::to_string(count));
}

}  // namespace

Mesh loadObj(const std::string& path) {
  tinyobj::ObjReader reader;
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.mtl_search_path = "";
  if (!reader.ParseFromFile(path, config)) {
    std::string what = reader.Error().empty() ? "cannot be read as OBJ" : reader.Error();
    while (!what.empty() && (what.back() == '\n' || what.back() == ' ')) what.pop_back();
    std::replace(what.begin(), what.end(), '\n', ' ');
    throw Error(path, what);
  }
  const tinyobj::attrib_t& a = reader.GetAttrib();
  size_t positions = a.vertices.size() / 3, normals = a.normals.size() / 3, uvs = a.texcoords.size() / 2;
  Mesh mesh;
  mesh.name = std::filesystem::path(path).filename().string();
  std::map<std::tuple<int, int, int>, uint32_t> welded;
  bool allNormals = true, allUvs = true;
  for (const tinyobj::shape_t& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    for (size_t i = 0; i + 2 < indices.size(); i += 3) {
      std::array<uint32_t, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        const tinyobj::index_t& c = indices[i + k];
        checkIndex(c.vertex_index, positions, path, "vertex", false);
        checkIndex(c.normal_index, normals, path, "normal", true);
        checkIndex(c.texcoord_index, uvs, path, "texture coordinate", true);
        auto key = std::make_tuple(c.vertex_index, c.normal_index, c.texcoord_index);
        auto [it, inserted] = welded.try_emplace(key, static_cast<uint32_t>(mesh.positions.size()));
        if (inserted) {
          const float* p = &a.vertices[3 * c.vertex_index];
          mesh.positions.push_back({p[0], p[1], p[2]});
          allNormals &= c.normal_index >= 0;
          allUvs &= c.texcoord_index >= 0;
          const float* n = c.normal_index >= 0 ? &a.normals[3 * c.normal_index] : nullptr;
          const float* t = c.texcoord_index >= 0 ? &a.texcoords[2 * c.texcoord_index] : nullptr;
          mesh.normals.push_back(n ? Vec3{n[0], n[1], n[2]} : Vec3{0, 0, 0});
          mesh.uvs.push_back(t ? Vec2{t[0], t[1]} : Vec2{0, 0});
        }
        tri[k] = it->second;
      }
      mesh.triangles.push_back(tri);
    }
  }
  if (mesh.triangles.empty()) throw Error(path, "has no faces");
  if (!allNormals) mesh.normals.clear();
  if (!allUvs) mesh.uvs.clear();
  computeVertexNormals(mesh);
  return mesh;
}

}  // namespace pixtrace
