#include "pixtrace/filter/relight.h"

#include <cmath>

#include "pixtrace/render/shading.h"

namespace pixtrace {

namespace {
// A view direction change larger than this (about 0.5 degree) moves a highlight visibly.
constexpr float kViewChangeCosine = 0.99996f;
}  // namespace

ShadowMapSet::ShadowMapSet(const Scene& scene, const FrameState& t0, const std::vector<std::vector<Vec3>>& objectPositions,
                           int size)
    : t0_(t0) {
  for (const LightState& light : t0.lights) maps_.emplace_back(scene, t0, objectPositions, light, size);
}

uint32_t ShadowMapSet::visibleLights(Vec3 p, Vec3 n) const {
  uint32_t bits = 0;
  for (size_t i = 0; i < maps_.size(); ++i) {
    Vec3 toLight = sampleLight(t0_.lights[i], p).toLight;
    if (maps_[i].visibility(p, std::abs(dot(n, toLight))) >= 0.5f) bits |= 1u << i;
  }
  return bits;
}

Relighter::Relighter(const Scene& scene, const FrameState& t0, const std::vector<std::vector<Vec3>>& positionsT0,
                     ReshadeMode mode, ShadowQuery shadows)
    : scene_(scene), t0_(t0), positionsT0_(positionsT0), mode_(mode), shadows_(std::move(shadows)) {}

uint32_t Relighter::changedLights(const FrameState& t) const {
  uint32_t mask = 0;
  for (size_t i = 0; i < t0_.lights.size(); ++i)
    if (!(t.lights[i] == t0_.lights[i])) mask |= 1u << i;
  return mask;
}

bool Relighter::needsReshade(const FrameState& t, uint32_t object, uint32_t shadowBits, const NodeLayer& t0Primary,
                             size_t landing, int width, int height, Vec3 eyeObjectT, Vec3 eyeObjectT0,
                             Vec3 pointObject) const {
  if (mode_ == ReshadeMode::Always) return true;
  if (mode_ == ReshadeMode::Never) return false;
  // The flow's shadow bits: t0's own sample at the landing pixel, or the nearest one of the
  // same object in the 3x3 neighbourhood (the landing pixel may belong to another flow).
  bool found = false;
  uint32_t reference = 0;
  int lx = static_cast<int>(landing % width), ly = static_cast<int>(landing / width);
  for (int ring = 0; ring <= 1 && !found; ++ring)
    for (int dy = -ring; dy <= ring && !found; ++dy)
      for (int dx = -ring; dx <= ring && !found; ++dx) {
        int x = lx + dx, y = ly + dy;
        if (x < 0 || y < 0 || x >= width || y >= height) continue;
        size_t j = static_cast<size_t>(y) * width + x;
        if (t0Primary.objectId[j] == object) {
          reference = t0Primary.shadowBits[j];
          found = true;
        }
      }
  if (!found || reference != shadowBits) return true;
  if (changedLights(t) & (shadowBits | reference)) return true;
  const Material& material = scene_.materials[scene_.objects[object].material];
  if (isViewDependent(material)) {
    Vec3 before = normalize(eyeObjectT - pointObject), after = normalize(eyeObjectT0 - pointObject);
    if (dot(before, after) < kViewChangeCosine) return true;
  }
  return false;
}

Vec3 Relighter::shade(uint32_t object, uint32_t face, float u, float v) const {
  SurfacePoint sp = surfacePoint(scene_, object, positionsT0_[object], t0_.objectToWorld[object], face, u, v);
  uint32_t visible = shadows_(sp.position, sp.geometricNormal);
  const Material& material = scene_.materials[scene_.objects[object].material];
  return shadeDirect(material, sp, t0_.camera.eye, t0_.lights, visible);
}

}  // namespace pixtrace
