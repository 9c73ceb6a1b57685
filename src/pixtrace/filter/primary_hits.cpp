#include "pixtrace/filter/primary_hits.h"

#include <cmath>
#include <stdexcept>

#include <tbb/parallel_for.h>

#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

namespace {

float uniformScale(const Mat4& m) {
  float det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
              m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
  return std::cbrt(std::abs(det));
}

float cube(float x) { return x * x * x; }

}  // namespace

ObjectView objectView(const CameraState& camera, const Mat4& opticalObjectToWorld) {
  const Mat4 toRaster = camera.worldToRaster() * opticalObjectToWorld;
  return {{toRaster(3, 0), toRaster(3, 1), toRaster(3, 2), toRaster(3, 3)},
          opticalObjectToWorld.inverse().point(camera.eye),
          uniformScale(opticalObjectToWorld)};
}

namespace {

// signedImageArea, inlined into derivePrimaryHits' loop over every pixel of every frame read,
// where a call per pixel took as long as the arithmetic (the first window's profile).
[[gnu::always_inline]] inline float signedArea(const ObjectView& view, Vec3 n, Vec3 p) {
  const float facing = dot(n, p - view.eye);
  const Vec4& row = view.depthRow;
  const float z = row.x * p.x + row.y * p.y + row.z * p.z + row.w;
  const float area = cube(view.scale) * std::abs(facing) / cube(z);
  return std::copysign(area > 0 ? area : 0.f, facing > 0 ? 1.f : -1.f);
}

}  // namespace

float signedImageArea(const ObjectView& view, Vec3 n, Vec3 p) { return signedArea(view, n, p); }

void derivePrimaryHits(const Scene& scene, const GBufferFrame& g, const FrameState& state,
                       const FramePositions& positions, const std::vector<const std::vector<Vec3>*>& faceNormals,
                       PrimaryHits& hits, PrimaryStorage storage) {
  const size_t pixels = g.pixelCount();
  if ((storage.offsets && (hits.x.size() != pixels || hits.y.size() != pixels)) ||
      (storage.uv && (hits.z.size() != pixels || hits.area.size() != pixels)))
    throw std::logic_error("derivePrimaryHits: the hits do not hold the frame's channels they should");
  for (auto* channel : {&hits.x, &hits.y, &hits.z, &hits.area}) channel->resize(pixels);
  const NodeLayer& node = g.nodes[0];
  const float* offsetX = storage.offsets ? hits.x.data() : g.sampleX.data();
  const float* offsetY = storage.offsets ? hits.y.data() : g.sampleY.data();
  const float* u = storage.uv ? hits.z.data() : node.u.data();
  const float* v = storage.uv ? hits.area.data() : node.v.data();
  std::vector<ObjectView> views;
  for (uint32_t o = 0; o < scene.objects.size(); ++o) views.push_back(objectView(state.camera, state.objectToWorld[o]));
  const size_t width = static_cast<size_t>(g.width);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end(); ++i) {
      const uint32_t object = node.objectId[i];
      Vec3 p{0, 0, 0};
      float area = 0;
      if (object < views.size()) {
        const uint32_t face = node.faceId[i];
        p = positions.point(object, face, u[i], v[i]);
        area = signedArea(views[object], (*faceNormals[object])[face], p);
      } else if (object == kNone) {  // the raster position, as the tracers would sum it
        p.x = static_cast<float>(i % width) + offsetX[i];
        p.y = static_cast<float>(i / width) + offsetY[i];
      }
      hits.x[i] = p.x;
      hits.y[i] = p.y;
      hits.z[i] = p.z;
      hits.area[i] = area;
    }
  });
}

}  // namespace pixtrace
