// The scene model: meshes, materials, animated and deforming objects, a node hierarchy with
// its keyframe samplers, camera and lights.
// A Scene is pure data; Scene::evaluate(t) gives the exact state at continuous time t.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pixtrace/core/math.h"

namespace pixtrace {

/// Largest magnitude of any scene number (coordinates, scales, intensities, frequencies):
/// products of them stay finite and every ray stays inside the range Embree accepts.
constexpr double kMaxSceneMagnitude = 1e6;

/// A triangle mesh in object space. Normals and uvs are per vertex (may be empty).
struct Mesh {
  std::string name;
  std::vector<Vec3> positions;
  std::vector<Vec3> normals;
  std::vector<Vec2> uvs;
  std::vector<std::array<uint32_t, 3>> triangles;
};

/// A value keyed over time, linearly interpolated and held constant outside its keys.
template <typename T>
struct Track {
  std::vector<std::pair<float, T>> keys;  ///< (time in seconds, value), sorted by time.

  /// The value at time t; a track with no keys yields `fallback`.
  T at(float t, T fallback = T{}) const;
};

/// One keyframe of a rigid transform.
struct TransformKey {
  float time = 0;
  Vec3 translation{0, 0, 0};
  Quat rotation{};
  Vec3 scale{1, 1, 1};
};

/// A rigid (similarity) animation X(t): keyframed TRS plus an optional procedural spin.
struct RigidAnimation {
  enum class Interpolation { Linear, Step };
  std::vector<TransformKey> keys;  ///< Sorted by time; translation/scale lerp, rotation slerp.
  Interpolation interpolation = Interpolation::Linear;
  Vec3 spinAxis{0, 1, 0};          ///< Procedural rotation axis (object space, applied first).
  float spinRate = 0;              ///< Radians per second; 0 disables the spin.

  /// Object-to-world matrix at time t.
  Mat4 objectToWorld(float t) const;
};

class ModalBeamModel;

/// Keyframes of a vector of `components` floats, interpolated as a glTF 2.0 animation sampler.
struct KeyframeSampler {
  enum class Interpolation { Step, Linear, CubicSpline };
  Interpolation interpolation = Interpolation::Linear;  ///< As glTF's STEP, LINEAR, CUBICSPLINE.
  int components = 3;          ///< Floats per key value (4 for a rotation, the target count for weights).
  std::vector<float> times;    ///< Key times in seconds, increasing.
  /// components floats per key; CUBICSPLINE stores (in-tangent, value, out-tangent) per key.
  std::vector<float> values;

  /// Writes the `components` floats at time t to `out` (held constant outside the keys).
  void evaluate(float t, float* out) const;
  /// The value at time t as a rotation: LINEAR slerps, CUBICSPLINE is normalised after.
  Quat rotation(float t) const;
  /// Time of the last key (0 without keys).
  float endTime() const { return times.empty() ? 0.f : times.back(); }
};

/// One node of a transform hierarchy (a glTF node): rest TRS or matrix, optional animated
/// TRS and morph weights. Parents precede their children in Scene::nodes.
struct SceneNode {
  std::string name;                ///< The glTF node's name (may be empty).
  int parent = -1;                 ///< Index into Scene::nodes, smaller than this node's; -1 for a root.
  bool useMatrix = false;          ///< The local transform is `matrix` (never animated).
  Mat4 matrix;                     ///< Row-major local matrix, when useMatrix.
  Vec3 translation{0, 0, 0};       ///< Rest local translation, rotation and scale (T R S).
  Quat rotation{};
  Vec3 scale{1, 1, 1};
  std::vector<float> weights;      ///< Rest morph-target weights.
  int translationSampler = -1;     ///< Indices into Scene::samplers; -1 keeps the rest value.
  int rotationSampler = -1;
  int scaleSampler = -1;
  int weightsSampler = -1;
};

/// Morph targets of one mesh: per-target, per-vertex displacements blended by node weights.
struct MorphTargets {
  std::vector<std::vector<Vec3>> positionDeltas;  ///< [target][vertex].
  std::vector<std::vector<Vec3>> normalDeltas;    ///< [target][vertex]; an inner list may be empty.
};

/// Linear-blend skinning of one mesh: v' = sum_k w_k (world(joint_k) * inverseBind_k) v.
struct SkinBinding {
  std::vector<uint32_t> jointNodes;         ///< Scene node of each joint.
  std::vector<Mat4> inverseBindMatrices;    ///< One per joint.
  uint32_t influences = 4;                  ///< Influences per vertex (4 per JOINTS_n/WEIGHTS_n set).
  std::vector<uint32_t> vertexJoints;       ///< [vertex * influences + k]: index into jointNodes.
  std::vector<float> vertexWeights;         ///< Same layout; each vertex's weights sum to 1.
};

/// A deformation sigma(s, t) of object-space vertices (Section 3.3.1, Eq. 8). Kinds:
/// Wave is procedural and pointwise (apply()); Morph blends morph targets by the weights of
/// `weightsNode`; ModalBeam bends wind-driven beams (modal_beam.h); Skin applies optional morph targets, then linear-blend skinning (its result
/// is in world space, so a skinned object's rigid motion is the identity). A new kind adds an
/// enum value, its data, and a case in Scene::objectPositions (and the JSON reader/writer).
struct Deformer {
  enum class Kind { None, Wave, Morph, Skin, ModalBeam };
  Kind kind = Kind::None;
  Vec3 axis{0, 1, 0};       ///< Displacement direction.
  Vec3 waveDirection{1, 0, 0};  ///< Direction along which the wave travels.
  float amplitude = 0;
  float wavelength = 1;
  float speed = 0;          ///< Wave phase speed in object units per second.
  std::shared_ptr<const MorphTargets> morph;  ///< Morph (and Skin with targets): the targets.
  int weightsNode = -1;     ///< Morph/Skin with targets: the node whose weights blend them.
  std::shared_ptr<const SkinBinding> skin;    ///< Skin: joints and per-vertex influences.
  std::shared_ptr<const ModalBeamModel> modalBeams;  ///< ModalBeam: wind-driven beams (modal_beam.h).

  /// Displaced object-space position of the rest position p at time t (pointwise kinds).
  Vec3 apply(Vec3 p, float t) const;
  /// True if the deformation changes the mesh at all.
  bool active() const {
    switch (kind) {
      case Kind::None: return false;
      case Kind::Wave: return amplitude != 0;
      case Kind::Morph: return morph && !morph->positionDeltas.empty();
      case Kind::Skin: return skin != nullptr;
      case Kind::ModalBeam: return modalBeams != nullptr;
    }
    return false;
  }
};

/// A surface texture, evaluated analytically (procedural) or by lookup (image).
struct Texture {
  enum class Kind { Constant, Checker, Stripes, Fresnel, Image };
  Kind kind = Kind::Constant;
  Vec3 colorA{0.8f, 0.8f, 0.8f};
  Vec3 colorB{0.1f, 0.1f, 0.1f};
  float frequency = 8;       ///< Checks/stripes per uv unit; for Fresnel, k in sin(k (u - u0)^2).
  float center = 0.5f;       ///< Fresnel pattern centre u0 in uv units.
  std::string imagePath;     ///< Image textures: file the image came from.
  std::shared_ptr<const std::vector<float>> imageRgb;  ///< Image textures: linear RGB texels.
  int imageWidth = 0, imageHeight = 0;

  /// Colour at texture coordinate uv (point sampled; aliasing is what the filter removes).
  Vec3 evaluate(Vec2 uv) const;
};

/// A Whitted material: textured diffuse, Blinn-Phong specular, mirror and transmission.
struct Material {
  std::string name;
  Texture diffuse;
  Vec3 specular{0, 0, 0};
  float shininess = 32;
  float mirror = 0;         ///< Mirror reflectance in [0,1].
  float transmission = 0;   ///< Transmittance in [0,1].
  float ior = 1.5f;         ///< Index of refraction for transmission.
  Vec3 emission{0, 0, 0};
  float ambient = 0.05f;    ///< Fraction of the diffuse colour added regardless of lights.
};

/// A renderable object: a mesh instance with a material, rigid motion and optional deformation.
struct Object {
  std::string name;
  uint32_t mesh = 0;
  uint32_t material = 0;
  RigidAnimation motion;
  Deformer deformer;
  int node = -1;  ///< When >= 0, X(t) is the world transform of Scene::nodes[node] (motion unused).
};

/// A pinhole camera with animated pose and vertical field of view.
struct Camera {
  Track<Vec3> eye;
  Track<Vec3> target;
  Track<float> fovYDegrees;
  Vec3 up{0, 1, 0};
  int node = -1;  ///< When >= 0, the pose is Scene::nodes[node]'s world transform (looking down -z).
};

/// A point, spot or directional light with animated position and intensity.
struct Light {
  enum class Kind { Point, Spot, Directional };
  std::string name;
  Kind kind = Kind::Point;
  Track<Vec3> position;      ///< Point and spot lights.
  Track<Vec3> direction;     ///< Spot and directional lights: direction the light travels.
  Track<float> intensity;
  Vec3 color{1, 1, 1};
  float spotInnerDegrees = 20, spotOuterDegrees = 30;
  int node = -1;  ///< When >= 0, position and direction (-z) follow Scene::nodes[node].
};

/// The evaluated camera of one instant, with the projections used by renderer and filter.
struct CameraState {
  Vec3 eye;
  Mat4 cameraToWorld;   ///< Camera looks down -z, +y up.
  Mat4 worldToCamera;
  float fovYDegrees = 45;
  int width = 0, height = 0;

  /// Homogeneous world-to-raster matrix S: (X, Y, Z, W) with pixel = (X/W, Y/W), W = view depth.
  Mat4 worldToRaster() const;
  /// Primary ray direction (world, normalised) through raster position (x, y); origin is `eye`.
  Vec3 rayDirection(Vec2 raster) const;
  /// Raster position and view depth of a world point: (x, y, depth). depth <= 0 is behind.
  Vec3 project(Vec3 world) const;
  /// Focal length in pixels (raster units per unit of tan angle).
  float focalPixels() const;
};

/// Primary ray directions of one camera state, its focal length computed once: the same
/// bits as CameraState::rayDirection without a tangent per ray (5% of a 720p run's profile).
class PrimaryRays {
 public:
  explicit PrimaryRays(const CameraState& camera);
  /// Normalised world direction of the ray through raster position (x, y). Out of line, so
  /// every caller gets the bits of one compiled copy whatever its file's floating-point flags.
  Vec3 direction(Vec2 raster) const;

 private:
  Mat4 cameraToWorld_;
  float focal_, halfWidth_, halfHeight_;
};

/// The evaluated state of a light at one instant.
struct LightState {
  Light::Kind kind = Light::Kind::Point;
  Vec3 position{0, 0, 0};
  Vec3 direction{0, -1, 0};   ///< Normalised; direction the light travels.
  Vec3 radiance{1, 1, 1};     ///< colour * intensity.
  float cosInner = 1, cosOuter = 1;
  bool operator==(const LightState& o) const;
};

/// Everything that varies with time, evaluated exactly at one instant.
struct FrameState {
  int frame = 0;
  float time = 0;
  CameraState camera;
  std::vector<Mat4> objectToWorld;   ///< One per scene object.
  std::vector<LightState> lights;    ///< One per scene light.
};

/// A complete animated scene.
struct Scene {
  std::string name;
  float fps = 24;
  int frameCount = 48;            ///< Default sequence length.
  int defaultWidth = 256, defaultHeight = 256;
  Vec3 background{0.05f, 0.05f, 0.08f};
  int maxDepth = 3;               ///< Ray-tree depth limit (1 = primary rays only).
  std::vector<Mesh> meshes;
  std::vector<Material> materials;
  std::vector<Object> objects;
  Camera camera;
  std::vector<Light> lights;
  std::vector<SceneNode> nodes;            ///< A transform hierarchy (glTF), parents first.
  std::vector<KeyframeSampler> samplers;   ///< The animation of `nodes`.

  /// Time of frame f: t = f / fps.
  float frameTime(int frame) const { return static_cast<float>(frame) / fps; }
  /// State at continuous time t for an image of width x height pixels.
  FrameState evaluate(float t, int width, int height, int frame = 0) const;
  /// Object-space vertex positions of object `o` at time t (deformed if it has a deformer).
  std::vector<Vec3> objectPositions(uint32_t o, float t) const;
  /// Object-space vertex normals of object `o` at time t (morph NORMAL deltas, skinned normals);
  /// empty if its mesh has none.
  std::vector<Vec3> objectNormals(uint32_t o, float t) const;
  /// World transforms of every node at time t, evaluated exactly through the hierarchy.
  std::vector<Mat4> nodeWorldMatrices(float t) const;
  /// Morph-target weights of node n at time t.
  std::vector<float> nodeWeights(int n, float t) const;
  /// The latest key time over all samplers (0 for a scene without node animation).
  float animationEndTime() const;
  /// Throws pixtrace::Error naming the field and its value if an index is out of range or a
  /// value is not finite or outside its range (magnitudes up to kMaxSceneMagnitude).
  void validate() const;
  /// The part of validate() about nodes, samplers and deformer data.
  void validateAnimation() const;
};

}  // namespace pixtrace

#include "pixtrace/scene/scene_inl.h"
