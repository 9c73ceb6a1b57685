// glTF 2.0 import (tinygltf): triangle meshes, the node hierarchy with one animation clip,
// skins and morph targets as deformers, the first camera and KHR_lights_punctual.
// Internal to the scene stage; use loadScene().
#pragma once

#include <string>

#include "pixtrace/scene/scene.h"
#include "pixtrace/scene/scene_io.h"

namespace pixtrace {

/// Loads a .gltf or .glb file as a Scene playing options.animation; throws Error naming the
/// file on failure and reports every feature it ignores through options.warn.
Scene loadGltfScene(const std::string& path, const SceneLoadOptions& options);

/// True for an image reference of the form "file.glb#image3" (an image inside a glTF file).
bool isGltfImageReference(const std::string& reference);
/// Decodes such a reference into an image texture, texels multiplied by `factor`.
Texture loadGltfImage(const std::string& reference, Vec3 factor);

}  // namespace pixtrace
