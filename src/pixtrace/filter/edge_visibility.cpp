#include "pixtrace/filter/edge_visibility.h"

#include <array>
#include <cmath>

#include <tbb/parallel_for.h>

#include "pixtrace/core/random.h"
#include "pixtrace/filter/trace.h"

namespace pixtrace {

bool validEdgeRayCount(int n) {
  if (n == 0) return true;
  int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(n))));
  return n > 0 && n <= kMaxEdgeRays && side * side == n;
}

template <class Probe>
void EdgeVisibility::castEach(const CameraState& camera, int frame, int raysPerPixel, std::vector<uint32_t> pixels,
                              Probe&& probe) {
  raysPerPixel_ = raysPerPixel;
  pixels_ = std::move(pixels);
  probes_.resize(pixels_.size() * raysPerPixel);
  const int side = static_cast<int>(std::lround(std::sqrt(static_cast<double>(raysPerPixel))));
  const PrimaryRays primaryRays(camera);
  tbb::parallel_for(size_t(0), pixels_.size(), [&](size_t n) {
    const uint32_t pixel = pixels_[n];
    const float px = static_cast<float>(pixel % camera.width), py = static_cast<float>(pixel / camera.width);
    std::array<Vec3, kMaxEdgeRays> directions;
    EdgeProbe* probes = &probes_[n * raysPerPixel];
    for (int k = 0; k < raysPerPixel; ++k) {
      uint64_t h = hashCombine(0xED6Eu, static_cast<uint64_t>(frame), pixel, static_cast<uint64_t>(k));
      float sx = (static_cast<float>(k % side) + toUnitFloat(h)) / side;
      float sy = (static_cast<float>(k / side) + toUnitFloat(mix64(h))) / side;
      probes[k].quadrant = static_cast<uint8_t>((sx < 0.5f ? 0 : 1) + (sy < 0.5f ? 0 : 2));
      directions[k] = primaryRays.direction({px + sx, py + sy});
    }
    probe(directions.data(), raysPerPixel, probes);
  });
}

void EdgeVisibility::cast(const RayScene& rays, const CameraState& camera, int frame, int raysPerPixel,
                          std::vector<uint32_t> pixels) {
  const Mat4& worldToCamera = camera.worldToCamera;
  castEach(camera, frame, raysPerPixel, std::move(pixels), [&](const Vec3* directions, int count, EdgeProbe* probes) {
    // A pixel's rays leave the eye together: Embree traces them as one coherent stream.
    std::array<RayHit, kMaxEdgeRays> hits;
    rays.intersectFan(camera.eye, directions, static_cast<size_t>(count), hits.data());
    for (int k = 0; k < count; ++k) {
      const RayHit& hit = hits[k];
      probes[k].object = hit.hit() ? hit.object : kBackgroundObject;
      probes[k].depth = hit.hit() ? -worldToCamera.point(camera.eye + directions[k] * hit.t).z : INFINITY;
    }
  });
}

void EdgeVisibility::castThroughMirrors(const RayScene& rays, const CameraState& camera, int frame, int raysPerPixel,
                                        std::vector<uint32_t> pixels, const std::vector<uint8_t>& planarMirror) {
  const Mat4& worldToCamera = camera.worldToCamera;
  castEach(camera, frame, raysPerPixel, std::move(pixels), [&](const Vec3* directions, int count, EdgeProbe* probes) {
    std::array<RayHit, kMaxEdgeRays> mirrors;
    rays.intersectFan(camera.eye, directions, static_cast<size_t>(count), mirrors.data());
    for (int k = 0; k < count; ++k) {
      EdgeProbe& probe = probes[k];
      const RayHit& mirror = mirrors[k];
      const Vec3 direction = directions[k];
      probe.object = kNone;
      probe.depth = INFINITY;
      if (!mirror.hit() || mirror.object >= planarMirror.size() || !planarMirror[mirror.object]) continue;
      Vec3 point = camera.eye + direction * mirror.t;
      Vec3 normal = dot(direction, mirror.geometricNormal) < 0 ? mirror.geometricNormal : -mirror.geometricNormal;
      // A reflection keeps the direction's length, so the reflected ray's t continues the
      // primary one's: the virtual point lies at eye + direction (t1 + t2).
      Vec3 reflected = reflect(direction, normal);
      RayHit seen = rays.intersect(point + normal * rayEpsilon(point), reflected);
      probe.object = seen.hit() ? seen.object : kBackgroundObject;
      probe.depth = seen.hit() ? -worldToCamera.point(camera.eye + direction * (mirror.t + seen.t)).z : INFINITY;
    }
  });
}

}  // namespace pixtrace
