// The ray-tree vocabulary of the filter (Section 3.4, Figure 7): which slots are traced on
// their own (the primary hit; its reflection, by beam tracing off a planar mirror or by
// pencil tracing off a curved one; its refraction chain by pencil tracing), which pixels
// take each path, and the colour a subtree adds.
#pragma once

#include <cstdint>

#include "pixtrace/core/math.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// The ray-tree slot traced through a planar mirror (the primary hit's reflection).
constexpr uint32_t kMirrorSlot = 1;
/// The refraction-chain slots below the primary hit start here: 2, 6, 14, ... (refraction of refraction).
constexpr uint32_t kRefractionSlot = 2;
/// Slots traced separately at most: primary, mirror, refraction. This is a cut-off at depth 1:
/// every node below the primary's reflection rides with it, the refraction chain's nodes ride
/// with its leaf, and the reflections off the chain (internal reflections) ride with the
/// primary, the glass's surface, whose motion they share. Measured harmless (< 0.1 dB) where
/// no mirror sees another (mirror, curved-mirror, pond), not on glass (docs/RESULTS.md,
/// "Every ray-tree node").
constexpr uint32_t kTracedSlots = 3;

/// The optical paths pencil tracing follows (Eq. 10-11).
enum class PencilPath : uint8_t {
  Reflection,  ///< Off a curved or deforming mirror (or glass): the primary hit's reflection node without a beam matrix.
  Refraction,  ///< Through glass: the deepest surface node of the primary hit's refraction chain.
};

/// True when pixel i's reflection node is traced through its mirror's beam matrix.
bool isBeamTraced(const GBufferFrame& frame, size_t i);
/// True when pixel i's primary hit reflects onto a surface (the reflection node exists and hit one).
inline bool reflectionHitsSurface(const GBufferFrame& frame, size_t i) {
  return frame.hasSlot(kMirrorSlot) && frame.nodes[kMirrorSlot].weight[i] > 0 && frame.nodes[kMirrorSlot].objectId[i] != kNone;
}
/// The deepest slot along pixel i's refraction chain that hit a surface, or kNone.
uint32_t refractionLeaf(const GBufferFrame& frame, size_t i);
/// The node pencil tracing follows for pixel i along `path` (a slot that hit a surface), or kNone.
uint32_t pencilLeaf(const GBufferFrame& frame, size_t i, PencilPath path);
/// True when pixel i's refraction chain is pencil-traced (it reaches a surface).
inline bool isPencilTraced(const GBufferFrame& frame, size_t i) { return refractionLeaf(frame, i) != kNone; }
/// True when pixel i's reflection is pencil-traced: a mirror without a beam matrix reflects onto a surface.
inline bool isCurveTraced(const GBufferFrame& frame, size_t i) {
  return pencilLeaf(frame, i, PencilPath::Reflection) != kNone;
}
/// True when pixel i's subtree at `slot` (kMirrorSlot or kRefractionSlot) is traced on its own.
inline bool isTracedSeparately(const GBufferFrame& frame, size_t i, uint32_t slot) {
  if (slot != kMirrorSlot) return isPencilTraced(frame, i);
  // Beam-traced, or else curve-traced (a reflection node that hit a surface), without
  // testing the beam matrix twice.
  return isBeamTraced(frame, i) || reflectionHitsSurface(frame, i);
}
/// Colour pixel i's refraction chain adds without the reflections off its nodes (internal
/// reflections): the chain's nodes and the leaf's subtree. Zero when the chain reaches no surface.
Vec3 refractionChainColour(const GBufferFrame& frame, size_t i);
/// Colour the subtree rooted at `slot` adds to pixel i (sum of weight x local radiance).
Vec3 subtreeColour(const GBufferFrame& frame, size_t i, uint32_t slot);

/// What happened to the nodes of one traced chunk: the counters every tracing path keeps.
struct TraceCounts {
  uint64_t landed = 0;     ///< Landed on screen and visible: splatted.
  uint64_t offscreen = 0;  ///< Left the screen (or the mirror) at t0.
  uint64_t hidden = 0;     ///< Hidden at t0 (depth, facing, or no pencil solution).
  uint64_t absent = 0;     ///< No node in this slot for the pixel.
  uint64_t reshaded = 0;   ///< Re-shaded with t0's lighting.
  /// Nodes traced: every node that existed.
  uint64_t traced() const { return landed + offscreen + hidden; }
  TraceCounts& operator+=(const TraceCounts& o) {
    landed += o.landed; offscreen += o.offscreen; hidden += o.hidden; absent += o.absent; reshaded += o.reshaded;
    return *this;
  }
};

}  // namespace pixtrace
