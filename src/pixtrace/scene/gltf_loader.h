// glTF 2.0 import (tinygltf): triangle meshes, flattened node hierarchy, TRS animation,
// the first camera and KHR_lights_punctual. Internal to the scene stage; use loadScene().
#pragma once

#include <string>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Loads a .gltf or .glb file as a Scene; throws Error naming the file on failure.
Scene loadGltfScene(const std::string& path);

}  // namespace pixtrace
