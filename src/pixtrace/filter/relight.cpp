#include "pixtrace/filter/relight.h"

#include "pixtrace/core/error.h"

#include <cmath>

#include "pixtrace/shade/shading.h"

namespace pixtrace {

namespace {
// A light whose direction, seen from the object, turns by more than about 0.5 degree
// changes the object's shading enough to re-shade.
constexpr float kLightMoveRadians = 0.0087f;
constexpr float kLightMoveCosine = 0.99996f;  // cos(kLightMoveRadians)
}  // namespace

ShadowMapSet::ShadowMapSet(const FrameState& t0, std::vector<ShadowMap> maps) : t0_(t0), maps_(std::move(maps)) {}

uint32_t ShadowMapSet::visibleLights(Vec3 p, Vec3 n) const {
  uint32_t bits = 0;
  for (size_t i = 0; i < maps_.size(); ++i) {
    Vec3 toLight = sampleLight(t0_.lights[i], p).toLight;
    if (maps_[i].visibility(p, std::abs(dot(n, toLight))) >= 0.5f) bits |= 1u << i;
  }
  return bits;
}

Relighter::Relighter(const Scene& scene, const FrameState& t0, const FramePositions& positionsT0,
                     ReshadeMode mode, ShadowQuery shadows)
    : scene_(scene), t0_(t0), positionsT0_(positionsT0), mode_(mode), shadows_(std::move(shadows)) {
  if (mode == ReshadeMode::Never) throw Error("Relighter: ReshadeMode::Never re-shades nothing; make no relighter");
  for (const Mat4& m : t0.objectToWorld) normalMatricesT0_.push_back(m.inverse().transposed());
  for (const Object& o : scene.objects) viewDependent_.push_back(isViewDependent(scene.materials[o.material]));
}

uint32_t Relighter::changedLights(const FrameState& t, uint32_t object) const {
  if (mode_ != ReshadeMode::Auto) return 0;
  const Object& obj = scene_.objects[object];
  uint32_t all = t0_.lights.size() >= 32 ? ~0u : (1u << t0_.lights.size()) - 1;
  if (obj.deformer.active()) return all;  // normals change with the deformation
  Mat4 toObjectT = t.objectToWorld[object].inverse(), toObjectT0 = t0_.objectToWorld[object].inverse();
  uint32_t mask = 0;
  for (size_t i = 0; i < t0_.lights.size(); ++i) {
    const LightState& a = t.lights[i];
    const LightState& b = t0_.lights[i];
    bool changed = !(a.radiance.x == b.radiance.x && a.radiance.y == b.radiance.y && a.radiance.z == b.radiance.z &&
                     a.cosInner == b.cosInner && a.cosOuter == b.cosOuter);
    Vec3 dirA = normalize(toObjectT.vector(a.direction)), dirB = normalize(toObjectT0.vector(b.direction));
    if (a.kind != Light::Kind::Point) changed |= dot(dirA, dirB) < kLightMoveCosine;
    if (a.kind != Light::Kind::Directional) {
      Vec3 posA = toObjectT.point(a.position), posB = toObjectT0.point(b.position);
      // Relative to the light's distance from the object: the angle its rays turn by.
      changed |= length(posA - posB) > kLightMoveRadians * std::max(length(posB), 1e-3f);
    }
    if (changed) mask |= 1u << i;
  }
  return mask;
}

namespace {

// True when t0's nodes of `object` around `landing` (nodeAt(j): t0's node layer to compare
// at pixel j, or null) leave a doubt: none of them is there, or one has other shadow bits.
// Near a shadow boundary at t0 the landing pixel alone cannot vouch for the exact position.
template <typename NodeAt>
bool shadowsDisagreeAround(uint32_t object, uint32_t shadowBits, const GBufferFrame& t0, size_t landing, NodeAt nodeAt) {
  const int width = t0.width, height = t0.height;
  int lx = static_cast<int>(landing % width), ly = static_cast<int>(landing / width);
  bool found = false;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int x = lx + dx, y = ly + dy;
      if (x < 0 || y < 0 || x >= width || y >= height) continue;
      size_t j = static_cast<size_t>(y) * width + x;
      const NodeLayer* nodes = nodeAt(j);
      if (!nodes || nodes->objectId[j] != object) continue;
      if (nodes->shadowBits[j] != shadowBits) return true;
      found = true;
    }
  return !found;
}

}  // namespace

ReshadeNeed Relighter::needsReshade(uint32_t object, uint32_t shadowBits, uint32_t changedLights, const LoadedFrame& t0,
                                    uint32_t slot, size_t landing, Vec3 eyeObjectT, Vec3 eyeObjectT0,
                                    Vec3 pointObject) const {
  if (mode_ == ReshadeMode::Always) return ReshadeNeed::Shadows;
  // The flow's shadow bits are t0's own samples of the same object at and around the
  // landing pixel. Re-shade unless all of them agree with the sample's bits.
  // Common case, precomputed per t0 pixel: the same object, with these bits all around.
  if (t0.uniformShadows[slot][landing] != shadowKey(object, shadowBits)) {
    const NodeLayer& nodes = t0.gbuffer.nodes[slot];
    if (nodes.objectId[landing] == object) return ReshadeNeed::Shadows;  // other bits, or a boundary near
    if (shadowsDisagreeAround(object, shadowBits, t0.gbuffer, landing, [&](size_t) { return &nodes; }))
      return ReshadeNeed::Shadows;
  }
  return lightingChanged(object, shadowBits, changedLights, eyeObjectT, eyeObjectT0, pointObject);
}

ReshadeNeed Relighter::needsReshadeAlong(PencilPath path, uint32_t object, uint32_t shadowBits,
                                         uint32_t changedLights, const LoadedFrame& t0, size_t landing,
                                         Vec3 eyeObjectT, Vec3 eyeObjectT0, Vec3 pointObject) const {
  if (mode_ == ReshadeMode::Always) return ReshadeNeed::Shadows;
  const GBufferFrame& g = t0.gbuffer;
  auto leafLayer = [&](size_t j) -> const NodeLayer* {
    uint32_t leaf = pencilLeaf(g, j, path);
    return leaf == kNone ? nullptr : &g.nodes[leaf];
  };
  if (shadowsDisagreeAround(object, shadowBits, g, landing, leafLayer)) return ReshadeNeed::Shadows;
  return lightingChanged(object, shadowBits, changedLights, eyeObjectT, eyeObjectT0, pointObject);
}

ReshadeNeed Relighter::lightingChanged(uint32_t object, uint32_t shadowBits, uint32_t changedLights, Vec3 eyeObjectT,
                                       Vec3 eyeObjectT0, Vec3 pointObject) const {
  if (changedLights & shadowBits) return ReshadeNeed::Lighting;
  if (viewDependent_[object]) {
    Vec3 before = normalize(eyeObjectT - pointObject), after = normalize(eyeObjectT0 - pointObject);
    if (dot(before, after) < kViewChangeCosine) return ReshadeNeed::Lighting;
  }
  return ReshadeNeed::None;
}

Vec3 Relighter::shade(uint32_t object, uint32_t face, float u, float v, Vec3 eye, ReshadeNeed need,
                      uint32_t shadowBits) const {
  SurfacePoint sp =
      surfacePoint(scene_, object, positionsT0_.of(object), t0_.objectToWorld[object], normalMatricesT0_[object], face, u, v);
  uint32_t visible = need == ReshadeNeed::Lighting ? shadowBits : shadows_(sp.position, sp.geometricNormal);
  const Material& material = scene_.materials[scene_.objects[object].material];
  return shadeDirect(material, sp, eye, t0_.lights, visible);
}

}  // namespace pixtrace
