#include "pixtrace/filter/edge_visibility.h"

#include <cmath>

#include <tbb/parallel_for.h>

#include "pixtrace/core/random.h"
#include "pixtrace/filter/trace.h"

namespace pixtrace {

bool validEdgeRayCount(int n) {
  if (n == 0) return true;
  int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
  return n > 0 && n <= 64 && side * side == n;
}

void EdgeVisibility::cast(const RayScene& rays, const CameraState& camera, int frame, int raysPerPixel,
                          std::vector<uint32_t> pixels) {
  raysPerPixel_ = raysPerPixel;
  pixels_ = std::move(pixels);
  probes_.resize(pixels_.size() * raysPerPixel);
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(raysPerPixel))));
  const Mat4& worldToCamera = camera.worldToCamera;
  tbb::parallel_for(size_t(0), pixels_.size(), [&](size_t n) {
    const uint32_t pixel = pixels_[n];
    const float px = static_cast<float>(pixel % camera.width), py = static_cast<float>(pixel / camera.width);
    for (int k = 0; k < raysPerPixel; ++k) {
      uint64_t h = hashCombine(0xED6Eu, static_cast<uint64_t>(frame), pixel, static_cast<uint64_t>(k));
      float sx = (static_cast<float>(k % side) + toUnitFloat(h)) / side;
      float sy = (static_cast<float>(k / side) + toUnitFloat(mix64(h))) / side;
      Vec3 direction = camera.rayDirection({px + sx, py + sy});
      RayHit hit = rays.intersect(camera.eye, direction);
      EdgeProbe& probe = probes_[n * raysPerPixel + k];
      probe.quadrant = static_cast<uint8_t>((sx < 0.5f ? 0 : 1) + (sy < 0.5f ? 0 : 2));
      if (!hit.hit()) {
        probe.object = kBackgroundObject;
        probe.depth = INFINITY;
        continue;
      }
      probe.object = hit.object;
      probe.depth = -worldToCamera.point(camera.eye + direction * hit.t).z;
    }
  });
}

}  // namespace pixtrace
