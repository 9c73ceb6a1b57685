// The JSON scene format (docs/SCENES.md) and the built-in scenes.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Choices made when loading a scene (the CLI's --animation and --fps).
struct SceneLoadOptions {
  /// glTF: the animation clip to play, by name or index; empty plays the first clip.
  std::string animation;
  /// Frames per second; 0 keeps the scene's own (24 for glTF). The sequence length follows.
  float fps = 0;
  /// Receives one line per notice (ignored glTF features, the clip played); empty prints to stderr.
  std::function<void(const std::string&)> warn;
};

/// Loads SCENE as given on the command line: a built-in name, or a path to a .json,
/// .gltf/.glb or .obj file (an OBJ is one object under a default view and light). Throws Error naming the file (or the unknown name) on failure.
Scene loadScene(const std::string& nameOrPath, const SceneLoadOptions& options = {});

/// For files that bring no view: when `frameCamera`, points the camera at the scene's bounds
/// at t = 0 from the front and above; if the scene has no lights, adds a directional light
/// from over the camera's shoulder, so the scene is not black.
void addDefaultView(Scene& scene, bool frameCamera);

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
