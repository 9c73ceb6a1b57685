// JSON forms of the per-frame animation state recorded in a G-buffer manifest.
#pragma once

#include <nlohmann/json.hpp>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// A matrix as 16 numbers, row-major.
nlohmann::json mat4ToJson(const Mat4& m);
/// Inverse of mat4ToJson; throws nlohmann::json exceptions on malformed input.
Mat4 mat4FromJson(const nlohmann::json& j);
/// A vector as [x, y, z].
nlohmann::json vec3ToJson(Vec3 v);
/// Inverse of vec3ToJson.
Vec3 vec3FromJson(const nlohmann::json& j);
/// The camera, object transforms and light states of one frame.
nlohmann::json frameStateToJson(const FrameState& state);
/// Inverse of frameStateToJson (width/height come from the manifest).
FrameState frameStateFromJson(const nlohmann::json& j, int width, int height);

}  // namespace pixtrace
