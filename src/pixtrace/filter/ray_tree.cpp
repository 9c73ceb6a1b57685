#include "pixtrace/filter/ray_tree.h"

namespace pixtrace {

bool isBeamTraced(const GBufferFrame& frame, size_t i) {
  if (!frame.hasSlot(kMirrorSlot)) return false;
  const NodeLayer& node = frame.nodes[kMirrorSlot];
  uint32_t m = node.matrixId[i];
  return node.weight[i] > 0 && m < frame.matrices.size() && frame.matrices[m].kind == OpticalMatrix::Kind::Mirror;
}

uint32_t refractionLeaf(const GBufferFrame& frame, size_t i) {
  uint32_t leaf = kNone;
  for (uint32_t slot = kRefractionSlot; frame.hasSlot(slot); slot = refractionSlot(slot)) {
    const NodeLayer& node = frame.nodes[slot];
    if (node.weight[i] <= 0 || node.objectId[i] == kNone) break;
    leaf = slot;
  }
  return leaf;
}

uint32_t pencilLeaf(const GBufferFrame& frame, size_t i, PencilPath path) {
  if (path == PencilPath::Refraction) return refractionLeaf(frame, i);
  return reflectionHitsSurface(frame, i) && !isBeamTraced(frame, i) ? kMirrorSlot : kNone;
}

Vec3 subtreeColour(const GBufferFrame& frame, size_t i, uint32_t slot) {
  if (!frame.hasSlot(slot)) return {0, 0, 0};
  const NodeLayer& node = frame.nodes[slot];
  if (!(node.weight[i] > 0)) return {0, 0, 0};  // an absent node has no children either
  Vec3 sum = Vec3{node.r[i], node.g[i], node.b[i]} * node.weight[i];
  return sum + subtreeColour(frame, i, reflectionSlot(slot)) + subtreeColour(frame, i, refractionSlot(slot));
}

}  // namespace pixtrace

namespace pixtrace {

Vec3 refractionChainColour(const GBufferFrame& frame, size_t i) {
  uint32_t leaf = refractionLeaf(frame, i);
  if (leaf == kNone) return {0, 0, 0};
  Vec3 sum = subtreeColour(frame, i, leaf);
  for (uint32_t slot = kRefractionSlot; slot != leaf; slot = refractionSlot(slot)) {
    const NodeLayer& node = frame.nodes[slot];
    sum = sum + Vec3{node.r[i], node.g[i], node.b[i]} * node.weight[i];
  }
  return sum;
}

}  // namespace pixtrace
