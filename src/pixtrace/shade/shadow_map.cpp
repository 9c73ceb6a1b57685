#include "pixtrace/shade/shadow_map.h"

#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

#include <tbb/parallel_for.h>

namespace pixtrace {

namespace {

Mat4 lookAlong(Vec3 origin, Vec3 forward, Vec3 upHint) {
  Vec3 back = normalize(-forward);
  if (std::abs(dot(back, normalize(upHint))) > 0.99f) upHint = {1, 0, 0};
  Vec3 right = normalize(cross(upHint, back));
  Vec3 up = cross(back, right);
  Mat4 c;
  c.m = {right.x, up.x, back.x, origin.x, right.y, up.y, back.y, origin.y,
         right.z, up.z, back.z, origin.z, 0, 0, 0, 1};
  return c.inverse();
}

// Depths are positive, so their IEEE bit patterns order like the floats: an integer
// atomic min is an order-independent (hence deterministic) parallel z-buffer.
void atomicMinDepth(float* target, float value) {
  auto* word = reinterpret_cast<std::atomic<uint32_t>*>(target);
  uint32_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  uint32_t current = word->load(std::memory_order_relaxed);
  while (bits < current && !word->compare_exchange_weak(current, bits, std::memory_order_relaxed)) {
  }
}

}  // namespace

ShadowMap::ShadowMap(const Scene& scene, const FrameState& t0, const std::vector<std::vector<Vec3>>& objectPositions,
                     const LightState& light, int size, ShadowMap* storage)
    : size_(size), kind_(light.kind), origin_(light.position) {
  std::vector<Vec3> world;
  std::vector<std::array<uint32_t, 3>> tris;
  Vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (uint32_t o = 0; o < scene.objects.size(); ++o) {
    const Mat4& x = t0.objectToWorld[o];
    uint32_t base = static_cast<uint32_t>(world.size());
    for (Vec3 p : objectPositions[o]) {
      Vec3 w = x.point(p);
      world.push_back(w);
      lo = {std::min(lo.x, w.x), std::min(lo.y, w.y), std::min(lo.z, w.z)};
      hi = {std::max(hi.x, w.x), std::max(hi.y, w.y), std::max(hi.z, w.z)};
    }
    for (const auto& t : scene.meshes[scene.objects[o].mesh].triangles) tris.push_back({t[0] + base, t[1] + base, t[2] + base});
  }
  if (light.kind == Light::Kind::Directional) {
    Vec3 centre = (lo + hi) * 0.5f;
    float radius = std::max(length(hi - lo) * 0.5f, 1e-3f);
    View v;
    v.worldToLight = lookAlong(centre - light.direction * (2 * radius), light.direction, {0, 1, 0});
    v.orthographic = true;
    v.halfExtent = radius;
    views_.push_back(std::move(v));
  } else if (light.kind == Light::Kind::Spot && light.cosOuter > 0.2f) {
    View v;
    v.worldToLight = lookAlong(light.position, light.direction, {0, 1, 0});
    v.halfExtent = std::tan(std::acos(light.cosOuter)) * 1.05f;
    views_.push_back(std::move(v));
  } else {
    const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (Vec3 axis : axes) {
      View v;
      v.worldToLight = lookAlong(light.position, axis, std::abs(axis.y) > 0.5f ? Vec3{0, 0, 1} : Vec3{0, 1, 0});
      v.halfExtent = 1.f;  // 90 degree faces
      views_.push_back(std::move(v));
    }
  }
  for (size_t k = 0; k < views_.size(); ++k) {
    if (storage && k < storage->views_.size()) views_[k].depth = std::move(storage->views_[k].depth);
    rasterise(views_[k], world, tris);
  }
}

ShadowMap::ShadowMap(const LightState& light, int size, std::vector<View> views)
    : size_(size), kind_(light.kind), origin_(light.position), views_(std::move(views)) {}

bool ShadowMap::toTexel(const View& view, Vec3 p, float& tx, float& ty, float& depth) const {
  Vec3 l = view.worldToLight.point(p);
  depth = -l.z;
  if (!view.orthographic && depth <= 1e-5f) return false;
  float sx = view.orthographic ? l.x / view.halfExtent : l.x / (depth * view.halfExtent);
  float sy = view.orthographic ? l.y / view.halfExtent : l.y / (depth * view.halfExtent);
  tx = (sx * 0.5f + 0.5f) * size_;
  ty = (0.5f - sy * 0.5f) * size_;
  return std::abs(sx) <= 1.f && std::abs(sy) <= 1.f;
}

void ShadowMap::rasterise(View& view, const std::vector<Vec3>& world, const std::vector<std::array<uint32_t, 3>>& tris) {
  view.depth.assign(static_cast<size_t>(size_) * size_, std::numeric_limits<float>::infinity());
  std::vector<Vec3> light(world.size());
  for (size_t i = 0; i < world.size(); ++i) light[i] = view.worldToLight.point(world[i]);
  const float near = 1e-3f;
  tbb::parallel_for(size_t(0), tris.size(), [&](size_t f) {
    Vec3 v[3] = {light[tris[f][0]], light[tris[f][1]], light[tris[f][2]]};
    float sx[3], sy[3], d[3];
    for (int k = 0; k < 3; ++k) {
      d[k] = -v[k].z;
      if (!view.orthographic && d[k] < near) return;  // crossing the light plane: skip (rare; conservative)
      float scale = view.orthographic ? view.halfExtent : d[k] * view.halfExtent;
      sx[k] = (v[k].x / scale * 0.5f + 0.5f) * size_;
      sy[k] = (0.5f - v[k].y / scale * 0.5f) * size_;
    }
    float area = (sx[1] - sx[0]) * (sy[2] - sy[0]) - (sx[2] - sx[0]) * (sy[1] - sy[0]);
    if (std::abs(area) < 1e-12f) return;
    int x0 = std::max(0, static_cast<int>(std::floor(std::min({sx[0], sx[1], sx[2]}))));
    int x1 = std::min(size_ - 1, static_cast<int>(std::ceil(std::max({sx[0], sx[1], sx[2]}))));
    int y0 = std::max(0, static_cast<int>(std::floor(std::min({sy[0], sy[1], sy[2]}))));
    int y1 = std::min(size_ - 1, static_cast<int>(std::ceil(std::max({sy[0], sy[1], sy[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        float px = x + 0.5f, py = y + 0.5f;
        float w0 = ((sx[1] - px) * (sy[2] - py) - (sx[2] - px) * (sy[1] - py)) / area;
        float w1 = ((sx[2] - px) * (sy[0] - py) - (sx[0] - px) * (sy[2] - py)) / area;
        float w2 = 1.f - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // Perspective-correct depth: interpolate 1/d in screen space.
        float depth = view.orthographic ? w0 * d[0] + w1 * d[1] + w2 * d[2]
                                        : 1.f / (w0 / d[0] + w1 / d[1] + w2 / d[2]);
        atomicMinDepth(&view.depth[static_cast<size_t>(y) * size_ + x], depth);
      }
  });
}

const ShadowMap::View* ShadowMap::viewFor(Vec3 p) const {
  if (views_.size() == 1) return &views_[0];
  Vec3 d = p - origin_;
  float ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
  if (ax >= ay && ax >= az) return &views_[d.x > 0 ? 0 : 1];
  if (ay >= az) return &views_[d.y > 0 ? 2 : 3];
  return &views_[d.z > 0 ? 4 : 5];
}

float ShadowMap::visibility(Vec3 p, float cosine) const {
  const View* view = viewFor(p);
  float tx, ty, depth;
  if (!toTexel(*view, p, tx, ty, depth)) return 1.f;  // outside the map: nothing there casts a shadow
  // Slope-scaled bias: a texel spans this much depth on a surface tilted away from the light.
  float texelWorld = 2.f * view->halfExtent * (view->orthographic ? 1.f : depth) / size_;
  float bias = 1.5f * texelWorld * std::min(1.f / std::max(cosine, 0.05f), 20.f) + 1e-4f * depth;
  int cx = static_cast<int>(tx), cy = static_cast<int>(ty);
  int lit = 0, taps = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int x = std::clamp(cx + dx, 0, size_ - 1), y = std::clamp(cy + dy, 0, size_ - 1);
      ++taps;
      lit += depth <= view->depth[static_cast<size_t>(y) * size_ + x] + bias;
    }
  return static_cast<float>(lit) / taps;
}

}  // namespace pixtrace
