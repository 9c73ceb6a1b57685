#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

std::vector<BarycentricDual> restBarycentricDuals(const Mesh& mesh) {
  std::vector<BarycentricDual> duals;
  duals.reserve(mesh.triangles.size());
  for (const auto& tri : mesh.triangles) duals.push_back(barycentricDual(mesh.positions, tri));
  return duals;
}

FramePositions::FramePositions(const Scene& scene, float time) : scene_(&scene), deformed_(scene.objects.size()) {
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].deformer.active()) deformed_[o] = scene.objectPositions(o, time);
}

}  // namespace pixtrace
