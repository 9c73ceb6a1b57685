#include "pixtrace/filter/primary_hits.h"

#include <algorithm>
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

PrimaryStorage primaryStorageFor(bool storesSecondarySlots, const Scene& scene) {
  PrimaryStorage storage;
  storage.offsets = !storesSecondarySlots;
  storage.uv = storage.offsets && std::none_of(scene.objects.begin(), scene.objects.end(),
                                                [](const Object& o) { return o.deformer.active(); });
  return storage;
}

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
  const uint32_t *ids = node.objectId.data(), *faces = node.faceId.data();
  float *hitX = hits.x.data(), *hitY = hits.y.data(), *hitZ = hits.z.data(), *hitArea = hits.area.data();
  tbb::parallel_for(tbb::blocked_range<size_t>(0, pixels, 4096), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i != r.end();) {
      // A run of pixels of one object (most of a row): its vertices, faces, normals and view
      // are looked up once, not per pixel through the scene.
      const uint32_t object = ids[i];
      size_t end = i + 1;
      while (end != r.end() && ids[end] == object) ++end;
      if (object < views.size()) {
        const std::vector<Vec3>& vertices = positions.of(object);
        const auto& triangles = scene.meshes[scene.objects[object].mesh].triangles;
        const std::vector<Vec3>& normals = *faceNormals[object];
        const ObjectView view = views[object];
        for (; i != end; ++i) {
          const Vec3 p = barycentricPoint(vertices, triangles[faces[i]], u[i], v[i]);
          const float area = signedArea(view, normals[faces[i]], p);
          hitX[i] = p.x, hitY[i] = p.y, hitZ[i] = p.z, hitArea[i] = area;
        }
        continue;
      }
      for (; i != end; ++i) {
        // A miss keeps its raster position, as the tracers would sum it; anything else 0.
        const bool miss = object == kNone;
        const float x = miss ? static_cast<float>(i % width) + offsetX[i] : 0.f;
        const float y = miss ? static_cast<float>(i / width) + offsetY[i] : 0.f;
        hitX[i] = x, hitY[i] = y, hitZ[i] = 0.f, hitArea[i] = 0.f;
      }
    }
  });
}

}  // namespace pixtrace
