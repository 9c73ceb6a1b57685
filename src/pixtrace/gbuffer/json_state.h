// JSON forms of the per-frame animation state recorded in a G-buffer manifest.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// A matrix as 16 numbers, row-major.
nlohmann::json mat4ToJson(const Mat4& m);
/// Inverse of mat4ToJson; throws Error naming `where` unless it is 16 finite 32-bit numbers.
Mat4 mat4FromJson(const nlohmann::json& j, const std::string& where = "matrix");
/// A vector as [x, y, z].
nlohmann::json vec3ToJson(Vec3 v);
/// Inverse of vec3ToJson; throws Error naming `where` unless it is 3 finite 32-bit numbers.
Vec3 vec3FromJson(const nlohmann::json& j, const std::string& where = "vector");
/// The camera, object transforms and light states of one frame.
nlohmann::json frameStateToJson(const FrameState& state);
/// Inverse of frameStateToJson (width/height come from the manifest); throws Error naming
/// the field (under `where`, e.g. "frames[3]") and its value on anything malformed.
FrameState frameStateFromJson(const nlohmann::json& j, int width, int height, const std::string& where = "frame");

}  // namespace pixtrace
