#include "pixtrace/eval/masks.h"

#include "pixtrace/filter/ray_tree.h"

namespace pixtrace {

namespace {

// Selects pixels where `test(centre, neighbour)` holds for some pixel of the 3x3 neighbourhood.
template <typename Test>
PixelMask neighbourhoodMask(const GBufferFrame& frame, Test&& test) {
  PixelMask mask{frame.width, frame.height, std::vector<unsigned char>(frame.pixelCount(), 0)};
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      size_t centre = static_cast<size_t>(y) * frame.width + x;
      for (int dy = -1; dy <= 1 && !mask.selected[centre]; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          int xx = x + dx, yy = y + dy;
          if (xx < 0 || yy < 0 || xx >= frame.width || yy >= frame.height) continue;
          if (test(centre, static_cast<size_t>(yy) * frame.width + xx)) {
            mask.selected[centre] = 1;
            break;
          }
        }
    }
  return mask;
}

}  // namespace

PixelMask silhouetteMask(const GBufferFrame& frame) {
  const auto& id = frame.nodes[0].objectId;
  return neighbourhoodMask(frame, [&](size_t c, size_t n) { return id[c] != id[n]; });
}

PixelMask shadowMask(const GBufferFrame& frame, uint32_t lightCount) {
  const NodeLayer& primary = frame.nodes[0];
  uint32_t allLit = lightCount >= 32 ? ~0u : (1u << lightCount) - 1;
  return neighbourhoodMask(frame, [&](size_t, size_t n) {
    return primary.objectId[n] != kNone && (primary.shadowBits[n] & allLit) != allLit;
  });
}

PixelMask reflectionMask(const GBufferFrame& frame, uint32_t object) {
  if (!frame.hasSlot(kMirrorSlot)) return PixelMask{frame.width, frame.height, std::vector<unsigned char>(frame.pixelCount(), 0)};
  const auto& id = frame.nodes[kMirrorSlot].objectId;
  return neighbourhoodMask(frame, [&](size_t, size_t n) { return id[n] == object; });
}

Image maskImage(const PixelMask& mask) {
  Image image(mask.width, mask.height);
  for (size_t i = 0; i < image.pixelCount(); ++i) {
    float v = mask.selected[i] ? 1.f : 0.f;
    image.set(static_cast<int>(i % mask.width), static_cast<int>(i / mask.width), {v, v, v});
  }
  return image;
}

}  // namespace pixtrace
