// The ray-tree vocabulary of the filter (Section 3.4, Figure 7): which slots are traced on
// their own (the primary hit; its reflection, by beam tracing off a planar mirror or by
// pencil tracing off a curved one; its refraction chain by pencil tracing), which pixels
// take each path, and the colour a subtree adds.
#pragma once

#include <cstdint>

#include "pixtrace/core/math.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/gbuffer/gbuffer.h"

namespace pixtrace {

/// The ray-tree slot traced through a planar mirror (the primary hit's reflection).
constexpr uint32_t kMirrorSlot = 1;
/// The refraction-chain slots below the primary hit start here: 2, 6, 14, ... (refraction of refraction).
constexpr uint32_t kRefractionSlot = 2;
/// The internal reflection: the reflection child of the first refraction node (a ray that
/// entered the glass, reflected off its far side). Its own refraction chain (5, 12, 26, ...)
/// leaves the glass again.
constexpr uint32_t kInternalSlot = 5;
/// Paths traced separately at most: primary, mirror, refraction, internal reflection.
constexpr uint32_t kTracedPaths = 4;
/// The slot each traced path starts at (path 0 is the primary hit).
constexpr uint32_t kTracedPathSlot[kTracedPaths] = {0, kMirrorSlot, kRefractionSlot, kInternalSlot};
/// The internal reflection's index in kTracedPathSlot (the last: traced only when asked).
constexpr uint32_t kInternalPath = 3;
/// The cut-off: a node rides with the traced path whose start slot is its nearest ancestor
/// along the tree (the refraction chains' nodes with their leaf), except that the
/// reflections off a refraction chain other than kInternalSlot (second and later internal
/// reflections) ride with the primary, the glass's surface, whose motion they share. With
/// internal reflections off (FilterSettings::internalReflections), kInternalSlot's subtree
/// rides with the primary too. Measured harmless (< 0.1 dB) where no mirror sees another
/// (mirror, curved-mirror, pond; docs/RESULTS.md, "Every ray-tree node").

/// How many of kTracedPathSlot's paths the filter traces for a ray tree of `slots` slots:
/// 1 without optical paths, up to 3 with them, 4 with internal reflections too.
uint32_t tracedPathCount(const FilterSettings& settings, uint32_t slots);

/// The optical paths pencil tracing follows (Eq. 10-11).
enum class PencilPath : uint8_t {
  Reflection,  ///< Off a curved or deforming mirror (or glass): the primary hit's reflection node without a beam matrix.
  Refraction,  ///< Through glass: the deepest surface node of the primary hit's refraction chain.
  Internal,    ///< Into glass, off its far side and out: the deepest surface node of kInternalSlot's refraction chain.
};
/// How many pencil paths there are.
constexpr size_t kPencilPaths = 3;

/// True when pixel i's reflection node is traced through its mirror's beam matrix.
bool isBeamTraced(const GBufferFrame& frame, size_t i);
/// True when pixel i's primary hit reflects onto a surface (the reflection node exists and hit one).
inline bool reflectionHitsSurface(const GBufferFrame& frame, size_t i) {
  return frame.hasSlot(kMirrorSlot) && frame.nodes[kMirrorSlot].weightAt(i) > 0 && frame.nodes[kMirrorSlot].objectId[i] != kNone;
}
/// The deepest slot along the refraction chain from `start` (start, its refraction child, ...)
/// that hit a surface, or kNone.
uint32_t chainLeaf(const GBufferFrame& frame, size_t i, uint32_t start);
/// The deepest slot along pixel i's refraction chain that hit a surface, or kNone.
inline uint32_t refractionLeaf(const GBufferFrame& frame, size_t i) { return chainLeaf(frame, i, kRefractionSlot); }
/// The leaf of pixel i's internal-reflection path (chainLeaf from kInternalSlot), or kNone.
/// kNone too when the refraction chain ends at kRefractionSlot itself (its ray leaves the
/// glass into the background): the internal reflection is then part of that leaf's subtree.
uint32_t internalLeaf(const GBufferFrame& frame, size_t i);
/// The node pencil tracing follows for pixel i along `path` (a slot that hit a surface), or kNone.
uint32_t pencilLeaf(const GBufferFrame& frame, size_t i, PencilPath path);
/// True when pixel i's refraction chain is pencil-traced (it reaches a surface).
inline bool isPencilTraced(const GBufferFrame& frame, size_t i) { return refractionLeaf(frame, i) != kNone; }
/// True when pixel i's reflection is pencil-traced: a mirror without a beam matrix reflects onto a surface.
inline bool isCurveTraced(const GBufferFrame& frame, size_t i) {
  return pencilLeaf(frame, i, PencilPath::Reflection) != kNone;
}
/// True when pixel i's path at `slot` (kMirrorSlot, kRefractionSlot or kInternalSlot) is traced on its own.
inline bool isTracedSeparately(const GBufferFrame& frame, size_t i, uint32_t slot) {
  if (slot == kInternalSlot) return internalLeaf(frame, i) != kNone;
  if (slot != kMirrorSlot) return isPencilTraced(frame, i);
  // Beam-traced, or else curve-traced (a reflection node that hit a surface), without
  // testing the beam matrix twice.
  return isBeamTraced(frame, i) || reflectionHitsSurface(frame, i);
}
/// Colour the refraction chain from `start` down to `leaf` (its chainLeaf, or kNone) adds to
/// pixel i without the reflections off its nodes: the chain's nodes and the leaf's subtree.
/// Zero when the chain reaches no surface (leaf kNone).
Vec3 chainColour(const GBufferFrame& frame, size_t i, uint32_t start, uint32_t leaf);
/// chainColour of the primary hit's refraction chain (kRefractionSlot).
inline Vec3 refractionChainColour(const GBufferFrame& frame, size_t i) {
  return chainColour(frame, i, kRefractionSlot, refractionLeaf(frame, i));
}
/// Colour the subtree rooted at `slot` adds to pixel i (sum of weight x local radiance).
Vec3 subtreeColour(const GBufferFrame& frame, size_t i, uint32_t slot);
/// True when pixel i's path at `slot` (kMirrorSlot, kRefractionSlot, kInternalSlot) is traced
/// on its own (isTracedSeparately); then `colour` is what it carries: the reflected subtree,
/// or the chain to its leaf. One search of the leaf serves both.
bool tracedPathColour(const GBufferFrame& frame, size_t i, uint32_t slot, Vec3& colour);

/// What happened to the nodes of one traced range of pixels: the counters every tracing path keeps.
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
