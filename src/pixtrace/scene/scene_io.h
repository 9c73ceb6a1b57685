// The JSON scene format (docs/SCENES.md) and the built-in scenes.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Loads SCENE as given on the command line: a built-in name, or a path to a .json or
/// .gltf/.glb file. Throws Error naming the file (or the unknown name) on failure.
Scene loadScene(const std::string& nameOrPath);

/// Parses a scene from JSON. Relative file references resolve against baseDir.
/// `source` names the file in error messages.
Scene sceneFromJson(const nlohmann::json& json, const std::string& baseDir, const std::string& source);

/// Serialises a scene. With includeMeshData false the "meshes" key is omitted (the
/// G-buffer manifest stores geometry in geometry.bin instead).
nlohmann::json sceneToJson(const Scene& scene, bool includeMeshData = true);

/// Names and one-line descriptions of the built-in scenes.
struct BuiltinSceneInfo {
  std::string name;
  std::string description;
};
std::vector<BuiltinSceneInfo> builtinScenes();
/// Builds a built-in scene by name; throws Error listing the known names if unknown.
Scene builtinScene(const std::string& name);

}  // namespace pixtrace
