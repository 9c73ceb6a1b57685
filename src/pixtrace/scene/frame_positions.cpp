#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

FramePositions::FramePositions(const Scene& scene, float time) : scene_(&scene), deformed_(scene.objects.size()) {
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].deformer.active()) deformed_[o] = scene.objectPositions(o, time);
}

}  // namespace pixtrace
