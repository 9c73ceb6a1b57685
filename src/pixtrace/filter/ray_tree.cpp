#include "pixtrace/filter/ray_tree.h"

#include <algorithm>

namespace pixtrace {

uint32_t tracedPathCount(const FilterSettings& settings, uint32_t slots) {
  if (!settings.opticalPaths || slots <= kMirrorSlot) return 1;
  if (settings.internalReflections && slots > kInternalSlot) return kInternalPath + 1;
  return std::min<uint32_t>(slots, 3);
}

bool isBeamTraced(const GBufferFrame& frame, size_t i) {
  if (!frame.hasSlot(kMirrorSlot)) return false;
  const NodeLayer& node = frame.nodes[kMirrorSlot];
  uint32_t m = node.matrixId[i];
  return node.weightAt(i) > 0 && m < frame.matrices.size() && frame.matrices[m].kind == OpticalMatrix::Kind::Mirror;
}

uint32_t chainLeaf(const GBufferFrame& frame, size_t i, uint32_t start) {
  uint32_t leaf = kNone;
  for (uint32_t slot = start; frame.hasSlot(slot); slot = refractionSlot(slot)) {
    const NodeLayer& node = frame.nodes[slot];
    if (node.weightAt(i) <= 0 || node.objectId[i] == kNone) break;
    leaf = slot;
  }
  return leaf;
}

uint32_t internalLeaf(const GBufferFrame& frame, size_t i) {
  uint32_t refraction = refractionLeaf(frame, i);
  if (refraction == kNone || refraction == kRefractionSlot) return kNone;
  return chainLeaf(frame, i, kInternalSlot);
}

uint32_t pencilLeaf(const GBufferFrame& frame, size_t i, PencilPath path) {
  if (path == PencilPath::Refraction) return refractionLeaf(frame, i);
  if (path == PencilPath::Internal) return internalLeaf(frame, i);
  return reflectionHitsSurface(frame, i) && !isBeamTraced(frame, i) ? kMirrorSlot : kNone;
}

Vec3 subtreeColour(const GBufferFrame& frame, size_t i, uint32_t slot) {
  if (!frame.hasSlot(slot)) return {0, 0, 0};
  const NodeLayer& node = frame.nodes[slot];
  const float weight = node.weightAt(i);
  if (!(weight > 0)) return {0, 0, 0};  // an absent node has no children either
  Vec3 sum = Vec3{node.r[i], node.g[i], node.b[i]} * weight;
  return sum + subtreeColour(frame, i, reflectionSlot(slot)) + subtreeColour(frame, i, refractionSlot(slot));
}

}  // namespace pixtrace

namespace pixtrace {

Vec3 chainColour(const GBufferFrame& frame, size_t i, uint32_t start, uint32_t leaf) {
  if (leaf == kNone) return {0, 0, 0};
  Vec3 sum = subtreeColour(frame, i, leaf);
  for (uint32_t slot = start; slot != leaf; slot = refractionSlot(slot)) {
    const NodeLayer& node = frame.nodes[slot];
    sum = sum + Vec3{node.r[i], node.g[i], node.b[i]} * node.weightAt(i);
  }
  return sum;
}

bool tracedPathColour(const GBufferFrame& frame, size_t i, uint32_t slot, Vec3& colour) {
  if (slot == kMirrorSlot) {
    if (!isTracedSeparately(frame, i, slot)) return false;
    colour = subtreeColour(frame, i, slot);
    return true;
  }
  uint32_t leaf = slot == kInternalSlot ? internalLeaf(frame, i) : chainLeaf(frame, i, slot);
  if (leaf == kNone) return false;
  colour = chainColour(frame, i, slot, leaf);
  return true;
}

}  // namespace pixtrace
