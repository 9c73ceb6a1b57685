#include "pixtrace/render/embree_scene.h"

#include <algorithm>
#include <array>
#include <mutex>
#include <string>

#include <cstring>
#include <string>

#include <embree3/rtcore.h>

#include "pixtrace/core/error.h"
#include "pixtrace/shade/shading.h"

namespace pixtrace {

namespace {

// Embree describes each error in words through its callback; the code alone says little.
struct DeviceErrors {
  std::mutex mutex;
  std::string last;
};

void recordDeviceError(void* user, RTCError code, const char* message) {
  auto* errors = static_cast<DeviceErrors*>(user);
  std::lock_guard lock(errors->mutex);
  errors->last = message && *message ? message : "error code " + std::to_string(static_cast<int>(code));
}

void throwOnDeviceError(RTCDevice device, const char* during, DeviceErrors* errors = nullptr) {
  RTCError code = rtcGetDeviceError(device);
  if (code == RTC_ERROR_NONE) return;
  std::string what = "error code " + std::to_string(static_cast<int>(code));
  if (errors) {
    std::lock_guard lock(errors->mutex);
    if (!errors->last.empty()) what = errors->last;
  }
  throw Error(std::string("Embree: ") + what + " during " + during);
}

}  // namespace

struct RayScene::Impl {
  RTCDevice device = nullptr;
  DeviceErrors errors;
  RTCScene top = nullptr;
  std::vector<RTCScene> meshScenes;           ///< Per mesh, for rigid objects (nullptr if unused).
  std::vector<RTCScene> deformScenes;         ///< Per object, for deforming objects (nullptr otherwise).
  std::vector<RTCGeometry> deformGeometries;  ///< The triangle geometry inside each deformScene.
  std::vector<RTCGeometry> instances;         ///< Per object, in the top-level scene.
  std::vector<std::vector<Vec3>> deformedPositions;  ///< Current positions of deforming objects.

  /// A one-geometry scene holding `positions` and the mesh's triangles.
  RTCScene buildTriangleScene(const Mesh& mesh, const std::vector<Vec3>& positions, RTCGeometry* geometryOut,
                              bool dynamic) {
    RTCScene s = rtcNewScene(device);
    if (dynamic) rtcSetSceneFlags(s, RTC_SCENE_FLAG_DYNAMIC);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    if (dynamic) rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
    auto* vertices = static_cast<float*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), positions.size()));
    auto* indices = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                   3 * sizeof(uint32_t), mesh.triangles.size()));
    if (!vertices || !indices) throwOnDeviceError(device, "buffer allocation", &errors);
    // An empty mesh has null data pointers, which memcpy must not get even for zero bytes.
    if (!positions.empty()) std::memcpy(vertices, positions.data(), positions.size() * sizeof(Vec3));
    if (!mesh.triangles.empty())
      std::memcpy(indices, mesh.triangles.data(), mesh.triangles.size() * sizeof(mesh.triangles[0]));
    rtcCommitGeometry(g);
    rtcAttachGeometryByID(s, g, 0);
    if (geometryOut) *geometryOut = g;
    else rtcReleaseGeometry(g);
    rtcCommitScene(s);
    throwOnDeviceError(device, "BVH build", &errors);
    return s;
  }

  ~Impl() {
    for (RTCGeometry g : instances) if (g) rtcReleaseGeometry(g);
    for (RTCGeometry g : deformGeometries) if (g) rtcReleaseGeometry(g);
    for (RTCScene s : deformScenes) if (s) rtcReleaseScene(s);
    for (RTCScene s : meshScenes) if (s) rtcReleaseScene(s);
    if (top) rtcReleaseScene(top);
    if (device) rtcReleaseDevice(device);
  }
};

static_assert(sizeof(Vec3) == 3 * sizeof(float), "Vec3 must be packed for Embree vertex buffers");

RayScene::RayScene(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  Impl& im = *impl_;
  im.device = rtcNewDevice(nullptr);
  if (!im.device) throw Error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  rtcSetDeviceErrorFunction(im.device, recordDeviceError, &im.errors);
  im.top = rtcNewScene(im.device);
  rtcSetSceneFlags(im.top, RTC_SCENE_FLAG_DYNAMIC);
  rtcSetSceneBuildQuality(im.top, RTC_BUILD_QUALITY_LOW);
  size_t objects = scene.objects.size();
  im.meshScenes.assign(scene.meshes.size(), nullptr);
  im.deformScenes.assign(objects, nullptr);
  im.deformGeometries.assign(objects, nullptr);
  im.instances.assign(objects, nullptr);
  im.deformedPositions.resize(objects);
  for (size_t o = 0; o < objects; ++o) {
    const Object& obj = scene.objects[o];
    const Mesh& mesh = scene.meshes[obj.mesh];
    RTCScene blas;
    if (obj.deformer.active()) {
      im.deformedPositions[o] = scene.objectPositions(static_cast<uint32_t>(o), 0);
      blas = im.deformScenes[o] = im.buildTriangleScene(mesh, im.deformedPositions[o], &im.deformGeometries[o], true);
    } else {
      if (!im.meshScenes[obj.mesh]) im.meshScenes[obj.mesh] = im.buildTriangleScene(mesh, mesh.positions, nullptr, false);
      blas = im.meshScenes[obj.mesh];
    }
    RTCGeometry inst = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, blas);
    rtcAttachGeometryByID(im.top, inst, static_cast<unsigned>(o));
    im.instances[o] = inst;
  }
  throwOnDeviceError(im.device, "scene set-up", &im.errors);
}

RayScene::~RayScene() = default;

void RayScene::setFrame(const FrameState& state, const FramePositions* positions) {
  Impl& im = *impl_;
  if (state.objectToWorld.size() != scene_.objects.size())
    throw Error("RayScene::setFrame: frame state has " + std::to_string(state.objectToWorld.size()) +
                " object transforms, the scene has " + std::to_string(scene_.objects.size()) + " objects");
  state_ = state;
  normalMatrices_.resize(state.objectToWorld.size());
  for (size_t o = 0; o < scene_.objects.size(); ++o) {
    if (im.deformGeometries[o]) {
      if (positions) im.deformedPositions[o] = positions->of(static_cast<uint32_t>(o));
      else im.deformedPositions[o] = scene_.objectPositions(static_cast<uint32_t>(o), state.time);
      void* buffer = rtcGetGeometryBufferData(im.deformGeometries[o], RTC_BUFFER_TYPE_VERTEX, 0);
      if (!im.deformedPositions[o].empty()) std::memcpy(buffer, im.deformedPositions[o].data(), im.deformedPositions[o].size() * sizeof(Vec3));
      rtcUpdateGeometryBuffer(im.deformGeometries[o], RTC_BUFFER_TYPE_VERTEX, 0);
      rtcCommitGeometry(im.deformGeometries[o]);
      rtcCommitScene(im.deformScenes[o]);
    }
    const Mat4& m = state.objectToWorld[o];
    float xfm[12];
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) xfm[r * 4 + c] = m(r, c);
    rtcSetGeometryTransform(im.instances[o], 0, RTC_FORMAT_FLOAT3X4_ROW_MAJOR, xfm);
    rtcCommitGeometry(im.instances[o]);
    normalMatrices_[o] = m.inverse().transposed();
  }
  rtcCommitScene(im.top);
  throwOnDeviceError(im.device, "frame update", &im.errors);
}

const std::vector<Vec3>& RayScene::objectPositions(uint32_t o) const {
  return scene_.objects[o].deformer.active() ? impl_->deformedPositions[o] : scene_.meshes[scene_.objects[o].mesh].positions;
}

namespace {

RTCRay makeRay(Vec3 origin, Vec3 direction, float tNear, float tFar) {
  RTCRay ray{};
  ray.org_x = origin.x; ray.org_y = origin.y; ray.org_z = origin.z;
  ray.dir_x = direction.x; ray.dir_y = direction.y; ray.dir_z = direction.z;
  ray.tnear = tNear;
  ray.tfar = tFar;
  ray.mask = 0xFFFFFFFFu;
  ray.time = 0;
  ray.flags = 0;
  return ray;
}

}  // namespace

RayHit RayScene::intersect(Vec3 origin, Vec3 direction, float tNear, float tFar) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh{};
  rh.ray = makeRay(origin, direction, tNear, tFar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->top, &context, &rh);
  return hitOf(rh);
}

void RayScene::intersectFan(Vec3 origin, const Vec3* directions, size_t count, RayHit* hits) const {
  constexpr size_t kStream = 64;  // a pixel's rays at most (validEdgeRayCount)
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  std::array<RTCRayHit, kStream> stream;
  for (size_t first = 0; first < count; first += kStream) {
    const size_t n = std::min(kStream, count - first);
    for (size_t k = 0; k < n; ++k) {
      RTCRayHit& rh = stream[k];
      rh = RTCRayHit{};
      rh.ray = makeRay(origin, directions[first + k], 0, std::numeric_limits<float>::infinity());
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect1M(impl_->top, &context, stream.data(), static_cast<unsigned>(n), sizeof(RTCRayHit));
    for (size_t k = 0; k < n; ++k) hits[first + k] = hitOf(stream[k]);
  }
}

RayHit RayScene::hitOf(const RTCRayHit& rh) const {
  RayHit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.object = rh.hit.instID[0];
  hit.face = rh.hit.primID;
  hit.u = rh.hit.u;
  hit.v = rh.hit.v;
  hit.t = rh.ray.tfar;
  // The face normal from our own vertices (not Embree's Ng) so it follows the mesh winding exactly.
  const auto& tri = scene_.meshes[scene_.objects[hit.object].mesh].triangles[hit.face];
  const std::vector<Vec3>& p = objectPositions(hit.object);
  Vec3 n = cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]]);
  hit.geometricNormal = normalize(normalMatrices_[hit.object].vector(n));
  return hit;
}

bool RayScene::occluded(Vec3 origin, Vec3 direction, float tNear, float tFar) const {
  if (!(tFar > tNear)) return false;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = makeRay(origin, direction, tNear, tFar);
  rtcOccluded1(impl_->top, &context, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf when something is hit
}

uint32_t unshadowedLights(const RayScene& rays, Vec3 p, Vec3 geometricNormal, const std::vector<LightState>& lights) {
  uint32_t bits = 0;
  float eps = rayEpsilon(p);
  for (size_t i = 0; i < lights.size(); ++i) {
    LightSample ls = sampleLight(lights[i], p);
    // Leave the surface on the light's side so the ray does not hit its own face.
    Vec3 n = dot(geometricNormal, ls.toLight) >= 0 ? geometricNormal : -geometricNormal;
    float tFar = std::isinf(ls.distance) ? std::numeric_limits<float>::infinity() : ls.distance - 2 * eps;
    if (!rays.occluded(p + n * eps, ls.toLight, 0, tFar)) bits |= 1u << i;
  }
  return bits;
}

}  // namespace pixtrace
