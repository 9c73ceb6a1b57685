// The G-buffer: one jittered sample per pixel, with the full ray tree of that sample.
// In memory it is structure-of-arrays so the filter streams it; on disk it is one
// OpenEXR file per frame plus a JSON manifest (docs/FORMAT.md).
#pragma once

#include <cassert>
#include <cstdint>
#include <string>
#include <vector>

#include "pixtrace/core/names.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// Marks "no object" (a miss) in objectId, and "none" in parent and matrixId.
constexpr uint32_t kNone = 0xFFFFFFFFu;

/// How a ray-tree node was reached.
enum class NodeKind : uint32_t { Primary = 0, Reflection = 1, Refraction = 2 };

/// Ray-tree slot layout: slot 0 is the primary hit; slot s has its reflection child at
/// 2s+1 and refraction child at 2s+2 (a binary heap), so a depth limit d uses 2^d - 1 slots.
inline uint32_t reflectionSlot(uint32_t slot) { return 2 * slot + 1; }
inline uint32_t refractionSlot(uint32_t slot) { return 2 * slot + 2; }
inline uint32_t parentSlot(uint32_t slot) { return slot == 0 ? kNone : (slot - 1) / 2; }
inline uint32_t slotCount(int maxDepth) { return (1u << maxDepth) - 1u; }

/// How a node in slot `slot` was reached: the heap layout fixes it.
inline NodeKind nodeKindOf(uint32_t slot) {
  return slot == 0 ? NodeKind::Primary : slot % 2 == 1 ? NodeKind::Reflection : NodeKind::Refraction;
}

/// True for the slots whose nodes may reference a beam matrix: the reflections (odd slots).
inline bool holdsMatrixIds(uint32_t slot) { return slot % 2 == 1; }

/// One ray-tree node slot for every pixel of a frame (Section 3.4, Figure 7). Only what
/// cannot be derived is kept: the object-space hit point follows from (object, face, u, v)
/// and the mesh at the frame's time, the node's kind and parent from its slot.
struct NodeLayer {
  std::vector<float> r, g, b;        ///< The node's own (local) shaded radiance (the background on a miss).
  std::vector<float> z;              ///< Primary: view depth. Secondary: ray length from the parent hit.
  std::vector<uint32_t> objectId;    ///< Scene object index, or kNone for a miss/absent node.
  std::vector<uint32_t> faceId;      ///< Triangle index within the object's mesh.
  std::vector<float> u, v;           ///< Barycentric surface parameter on the face (Eq. 8's s).
  std::vector<uint32_t> shadowBits;  ///< Bit i set when light i is visible (unshadowed) at the hit.
  /// The node's weight in the pixel colour (product of reflectances); 0 when absent. Empty
  /// in slot 0, whose node is always reached with weight 1 (weightAt): 4 bytes per pixel of
  /// every frame in memory that no file stores either (issue 8).
  std::vector<float> weight;
  /// Beam/system matrix reference (FrameMatrices), or kNone. Held in reflection slots only
  /// (holdsMatrixIds): no other node references a matrix, so elsewhere it stays empty.
  std::vector<uint32_t> matrixId;

  /// Sizes every channel for n pixels and marks every node absent (slot 0 holds no weight: it is always reached).
  void resize(size_t n, uint32_t slot);
  /// The weight of pixel i's node: 1 where no weight is held (slot 0). Only for stored slots
  /// (GBufferFrame::hasSlot): an unstored one holds no weight either.
  float weightAt(size_t i) const {
    assert(!objectId.empty());
    return weight.empty() ? 1.f : weight[i];
  }
  /// True when the node hit a surface for pixel i.
  bool present(size_t i) const { return objectId[i] != kNone; }
};

/// A beam (mirror) matrix or a paraxial system matrix referenced by NodeLayer::matrixId.
struct OpticalMatrix {
  enum class Kind : uint32_t { Mirror = 0, System = 1 };
  Kind kind = Kind::Mirror;
  Mat4 matrix;              ///< Mirror: world-space reflection M (Eq. 9). System: packed 4x4 T.
  uint32_t objectId = kNone;  ///< The reflecting/refracting object.
};

/// Which ray-tree slots a scene can fill: the primary, reflections below surfaces that
/// mirror or refract (total internal reflection), refractions below surfaces that transmit.
/// Slots no material can reach are neither stored nor allocated.
std::vector<uint32_t> producibleSlots(const Scene& scene);

/// AOV Z of a primary ray that hit nothing: finite, because compositors do arithmetic on
/// depth (Blender's convention, 10^10); the filter's node0.Z keeps +inf (docs/FORMAT.md).
constexpr float kAovMissDepth = 1e10f;

/// Optional per-pixel outputs of the primary sample for other programs (OIDN, compositors):
/// channels `albedo.R/G/B`, `N.X/Y/Z`, `Z`, `forward.u/v` (docs/FORMAT.md, "AOV channels").
/// The filter never reads them; they are empty unless the sequence was rendered with --aovs.
struct AovLayer {
  std::vector<float> albedoR, albedoG, albedoB;  ///< Diffuse colour at the primary hit, linear; 0 on a miss.
  std::vector<float> normalX, normalY, normalZ;  ///< World-space unit shading normal facing the camera; 0 on a miss.
  std::vector<float> depth;                      ///< View depth (node0.Z) on a hit, kAovMissDepth on a miss.
  std::vector<float> motionX, motionY;           ///< Screen displacement of the sample to frame + 1 (Nuke's forward.u/v), in pixels, +X right, +Y up.

  /// Sizes every AOV channel for n pixels, zero-filled.
  void resize(size_t n);
  /// Drops every AOV channel (a frame without AOVs).
  void clear();
  /// True when the frame carries AOVs.
  bool present() const { return !depth.empty(); }
};

/// One frame of the G-buffer sequence.
struct GBufferFrame {
  int width = 0, height = 0;
  /// Final pixel colour (sum of weighted nodes, in slot order), linear; derived, and held only
  /// where several slots are stored: a frame of slot 0 alone leaves them empty, its colour is
  /// node 0's (pixelColour), and saves 12 bytes per pixel of every frame in memory (issue 8).
  std::vector<float> r, g, b;
  std::vector<float> sampleX, sampleY;  ///< Sample offset within its pixel, in [0,1).
  std::vector<NodeLayer> nodes;      ///< Ray-tree slots (see reflectionSlot/refractionSlot); unstored ones are empty.
  std::vector<OpticalMatrix> matrices;  ///< Beam/system matrices of this frame.
  AovLayer aovs;                     ///< Optional AOVs (empty unless rendered with them).

  size_t pixelCount() const { return static_cast<size_t>(width) * static_cast<size_t>(height); }
  /// The final colour of pixel i: r, g, b; for a frame of slot 0 alone, the one term of the
  /// sum (0 + weight x node 0's colour), the bits derivePixelColour would store.
  Vec3 pixelColour(size_t i) const {
    if (!r.empty()) return {r[i], g[i], b[i]};
    const NodeLayer& node = nodes[0];
    const float w = node.weightAt(i);
    return {0.f + node.r[i] * w, 0.f + node.g[i] * w, 0.f + node.b[i] * w};
  }
  /// True when slot s is stored (allocated) in this frame.
  bool hasSlot(uint32_t s) const { return s < nodes.size() && !nodes[s].objectId.empty(); }
  /// Allocates a width x height frame of a tree with `slots` slots, of which `stored` are
  /// allocated, every node absent, no AOVs. Reuses the storage it already has.
  void allocate(int w, int h, uint32_t slots, const std::vector<uint32_t>& stored);
  /// Recomputes r, g, b from the nodes: the sum over slots of weight x local radiance, in
  /// slot order; empties them for a frame of slot 0 alone (pixelColour). The renderer and the
  /// reader both call it, so the colour is the same bits.
  void derivePixelColour();
  /// The stored slots, ascending.
  std::vector<uint32_t> storedSlots() const;
};

/// How the per-frame sub-pixel jitter was chosen.
enum class JitterMode { None, Random, Halton, Tracked, R2, Sobol, Lattice16, Lattice64, TrackedPrimary };
/// The names of the jitter modes, for parsing, printing and help.
const std::vector<NamedValue<JitterMode>>& jitterModeNames();

/// The longest tracking epoch a manifest may record (frames; Manifest::trackingEpoch).
constexpr int kMaxTrackingEpoch = 1 << 20;
/// The most handle frames a manifest may record at each end (Manifest::handles).
constexpr int kMaxHandles = 1 << 12;

/// What a G-buffer sequence directory records besides the per-frame EXR files.
struct Manifest {
  int width = 0, height = 0;
  float fps = 24;
  uint32_t slots = 1;                 ///< Slots of the ray tree (2^maxDepth - 1).
  std::vector<uint32_t> storedSlots{0};  ///< The slots every frame stores (producibleSlots of the scene).
  JitterMode jitter = JitterMode::Halton;
  uint64_t seed = 0;
  /// Frames per tracking epoch of the surface-tracked jitter modes (render/jitter.h); 0 = one
  /// epoch anchored at frame 0, as every sequence written before the field was.
  int trackingEpoch = 0;
  int shadowMapSize = 0;              ///< Texels per side of stored shadow buffers; 0 = none stored.
  std::vector<int> frames;            ///< Frame numbers present, ascending (handles may be negative).
  /// Frames at each end of `frames` rendered only so that the windows of the frames between
  /// are whole (a shot's handles): they are gathered but never output. 0 = none.
  int handles = 0;
  std::vector<FrameState> states;     ///< Exact animation state of each listed frame.
  Scene scene;                        ///< Meshes, materials, objects and lights (for L_t and Eq. 8).

  /// File name of frame f inside the directory ("frame_000012.exr").
  static std::string frameFileName(int frame);
  /// Index into frames/states of frame f, or -1.
  int indexOf(int frame) const;
  /// True if frame f is listed and not a handle: a frame the filter outputs.
  bool isOutputFrame(int frame) const;
  /// The frames the filter outputs: `frames` without the handles, ascending.
  std::vector<int> outputFrames() const;
};

}  // namespace pixtrace
