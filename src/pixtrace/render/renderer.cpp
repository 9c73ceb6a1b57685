#include "pixtrace/render/renderer.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <optional>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/random.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/shade/shading.h"

namespace pixtrace {

namespace {

constexpr int kTileSize = 16;
/// Children whose weight in the pixel falls below this are not traced (they cannot show).
constexpr float kMinWeight = 1e-4f;

/// Mirrors reflecting at least this much have the tracker follow their image: below it the
/// surface's own shading (a glossy textured floor, a glass pane) may carry most of the colour.
constexpr float kFollowedMirrorWeight = 0.5f;

/// One node of a pixel's ray tree while it is being traced.
struct TreeNode {
  bool reached = false;
  Vec3 local;  ///< Local radiance (background for a miss).
  float alpha = 0;
  float z = kMissDepth;
  uint32_t object = kNone, face = 0;
  float u = 0, v = 0;
  uint32_t shadowBits = 0;
  NodeKind kind = NodeKind::Primary;
  uint32_t parent = kNone;
  float weight = 0;
  uint32_t matrixId = kNone;
};

/// A ray about to be traced into slot `slot` of the tree.
struct PendingRay {
  uint32_t slot;
  Vec3 origin, direction;
  Vec3 parentPoint;  ///< Where the ray leaves from (the eye for the primary ray), for z and shading.
  NodeKind kind;
  float weight;
  int depth;         ///< 1 for the primary ray.
  uint32_t matrixId;
};

/// The two normals of a hit as a ray arriving along unit direction d sees them: the face
/// normal turned against the ray, and the shading normal turned to the same side.
struct FacingNormals {
  Vec3 geometric, shading;
  bool entering;  ///< The ray arrives on the side the face normal points to.
};

FacingNormals facingNormals(Vec3 d, const SurfacePoint& sp) {
  bool entering = dot(d, sp.geometricNormal) < 0;
  Vec3 ng = entering ? sp.geometricNormal : -sp.geometricNormal;
  return {ng, dot(sp.normal, ng) >= 0 ? sp.normal : -sp.normal, entering};
}

/// The mirror ray leaving hit sp for a ray arriving along unit direction d (origin, direction).
std::pair<Vec3, Vec3> reflectedRay(Vec3 d, const SurfacePoint& sp, const FacingNormals& f) {
  Vec3 reflected = reflect(d, f.shading);
  if (dot(reflected, f.geometric) <= 0) reflected = reflect(d, f.geometric);  // shading normal bent it below the surface
  return {sp.position + f.geometric * rayEpsilon(sp.position), reflected};
}

/// Traces the Whitted ray tree of one camera sample at the RayScene's current frame.
class TreeTracer {
 public:
  TreeTracer(const Scene& scene, const RayScene& rays, const std::vector<uint32_t>& mirrorMatrixOfObject)
      : scene_(scene), rays_(rays), state_(rays.state()), primaryRays_(state_.camera),
        mirrorMatrixOf_(mirrorMatrixOfObject) {}

  /// Fills `nodes` (one per slot) for the sample at raster position `raster`; returns the pixel colour.
  Vec3 traceSample(Vec2 raster, std::vector<TreeNode>& nodes, uint64_t& rayCount) const {
    for (TreeNode& n : nodes) n.reached = false;
    const CameraState& cam = state_.camera;
    trace({0, cam.eye, primaryRays_.direction(raster), cam.eye, NodeKind::Primary, 1.f, 1, kNone}, nodes, rayCount);
    Vec3 color{0, 0, 0};
    for (const TreeNode& n : nodes)
      if (n.reached) color += n.local * n.weight;
    return color;
  }

 private:
  void trace(const PendingRay& ray, std::vector<TreeNode>& nodes, uint64_t& rayCount) const {
    ++rayCount;
    TreeNode& node = nodes[ray.slot];
    node.reached = true;
    node.kind = ray.kind;
    node.parent = parentSlot(ray.slot);
    node.weight = ray.weight;
    node.matrixId = ray.matrixId;
    RayHit hit = rays_.intersect(ray.origin, ray.direction);
    if (!hit.hit()) {
      node.local = scene_.background;
      node.alpha = 0;
      node.z = kMissDepth;
      node.object = kNone;
      node.shadowBits = 0;
      return;
    }
    const Object& obj = scene_.objects[hit.object];
    const Material& material = scene_.materials[obj.material];
    const std::vector<Vec3>& positions = rays_.objectPositions(hit.object);
    SurfacePoint sp = surfacePoint(scene_, hit.object, positions, rays_.objectToWorld(hit.object),
                                   rays_.normalMatrix(hit.object), hit.face, hit.u, hit.v);
    node.object = hit.object;
    node.face = hit.face;
    node.u = hit.u;
    node.v = hit.v;
    node.alpha = 1;
    node.z = ray.slot == 0 ? -state_.camera.worldToCamera.point(sp.position).z : length(sp.position - ray.parentPoint);
    node.shadowBits = shadowBits(sp, rayCount);
    node.local = shadeDirect(material, sp, ray.parentPoint, state_.lights, node.shadowBits);
    if (ray.depth < scene_.maxDepth) spawnChildren(ray, sp, material, nodes, rayCount);
  }

  /// Bit i set when nothing blocks the segment from the point to light i.
  uint32_t shadowBits(const SurfacePoint& sp, uint64_t& rayCount) const {
    rayCount += state_.lights.size();
    return unshadowedLights(rays_, sp.position, sp.geometricNormal, state_.lights);
  }

  /// Mirror reflection and Snell refraction (total internal reflection goes to the reflection child).
  void spawnChildren(const PendingRay& ray, const SurfacePoint& sp, const Material& material,
                     std::vector<TreeNode>& nodes, uint64_t& rayCount) const {
    Vec3 d = normalize(ray.direction);
    FacingNormals facing = facingNormals(d, sp);
    Vec3 ng = facing.geometric, n = facing.shading;
    float eps = rayEpsilon(sp.position);
    float reflectance = material.mirror;
    if (material.transmission > 0) {
      float eta = facing.entering ? 1.f / material.ior : material.ior;
      float cosIn = std::clamp(-dot(d, n), 0.f, 1.f);
      float k = 1.f - eta * eta * (1.f - cosIn * cosIn);
      if (k < 0) {
        reflectance += material.transmission;  // total internal reflection
      } else if (ray.weight * material.transmission >= kMinWeight) {
        Vec3 refracted = normalize(d * eta + n * (eta * cosIn - std::sqrt(k)));
        trace({refractionSlot(ray.slot), sp.position - ng * eps, refracted, sp.position, NodeKind::Refraction,
               ray.weight * material.transmission, ray.depth + 1, kNone},
              nodes, rayCount);
      }
    }
    if (reflectance > 0 && ray.weight * reflectance >= kMinWeight) {
      auto [origin, reflected] = reflectedRay(d, sp, facing);
      uint32_t matrixId = material.mirror > 0 ? mirrorMatrixOf_[sp.object] : kNone;
      trace({reflectionSlot(ray.slot), origin, reflected, sp.position, NodeKind::Reflection,
             ray.weight * reflectance, ray.depth + 1, matrixId},
            nodes, rayCount);
    }
  }

  const Scene& scene_;
  const RayScene& rays_;
  const FrameState& state_;
  const PrimaryRays primaryRays_;
  const std::vector<uint32_t>& mirrorMatrixOf_;
};

/// Runs perTile(x0, y0, x1, y1, rays) over 16x16 tiles in parallel; returns the rays counted.
template <typename PerTile>
uint64_t forEachTile(int width, int height, PerTile&& perTile) {
  int tilesX = (width + kTileSize - 1) / kTileSize, tilesY = (height + kTileSize - 1) / kTileSize;
  std::atomic<uint64_t> total{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, tilesX * tilesY), [&](const tbb::blocked_range<int>& range) {
    uint64_t rays = 0;
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      int x0 = (tile % tilesX) * kTileSize, y0 = (tile / tilesX) * kTileSize;
      perTile(x0, y0, std::min(x0 + kTileSize, width), std::min(y0 + kTileSize, height), rays);
    }
    total += rays;
  });
  return total.load();
}

/// Stratified sample s of n in a pixel: n is split into cols x rows jittered strata with
/// cols * rows = n as square as n allows (8 = 4x2, 32 = 8x4), so every count is stratified,
/// not only squares. A prime n degenerates to n x 1 strips.
Vec2 referenceOffset(uint64_t seed, int frame, int px, int py, int s, int n) {
  uint64_t h = hashCombine(seed, static_cast<uint64_t>(frame), static_cast<uint64_t>(px), static_cast<uint64_t>(py),
                           static_cast<uint64_t>(s));
  Vec2 r{toUnitFloat(h), toUnitFloat(mix64(h))};
  int rows = static_cast<int>(std::floor(std::sqrt(static_cast<double>(n))));
  while (n % rows != 0) --rows;
  int cols = n / rows;
  return {((s % cols) + r.x) / cols, ((s / cols) + r.y) / rows};
}

class Stopwatch {
 public:
  double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count(); }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

/// The plane of a mesh if every face lies in it.
Renderer::Plane planeOf(const Mesh& mesh) {
  Renderer::Plane plane;
  if (mesh.triangles.empty()) return plane;
  Vec3 sum{0, 0, 0};
  for (const auto& t : mesh.triangles)
    sum += cross(mesh.positions[t[1]] - mesh.positions[t[0]], mesh.positions[t[2]] - mesh.positions[t[0]]);
  if (!(length(sum) > 0)) return plane;
  Vec3 n = normalize(sum);
  float d = dot(n, mesh.positions[mesh.triangles[0][0]]);
  auto [lo, hi] = std::pair{mesh.positions.front(), mesh.positions.front()};
  for (const Vec3& p : mesh.positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  float tolerance = 1e-5f * std::max(1e-6f, length(hi - lo));
  for (const auto& t : mesh.triangles)
    for (uint32_t i : t)
      if (std::abs(dot(n, mesh.positions[i]) - d) > tolerance) return plane;
  plane.planar = true;
  plane.normal = n;
  plane.offset = d;
  return plane;
}

}  // namespace

/// The largest step (pixels per axis) the tracked jitter's second-order placement takes
/// (checker over 96 frames with a second ray at the sample: a cap of 0.1 px +0.18 dB, 0.25 px
/// +0.21, none +0.21).
constexpr float kMaxTrackingCorrection = 0.25f;

/// Where a tracking epoch's anchor frame saw the surface a pixel centre sees now
/// (tracksSurfaces, trackingAnchorFrame). Built once per image size and epoch: the anchor
/// depends on the frame alone, whatever frames a render (or a farm shard) covers, so every
/// shard of a sequence jitters alike. In a pixel whose centre sees a
/// beam-traced mirror (reflecting at least kFollowedMirrorWeight) the surface followed is the
/// one in the mirror: most of such a pixel's colour is the reflected image, which the filter
/// gathers as a path of its own, so that is where the samples must sit at fixed positions.
class Renderer::SurfaceTracker {
 public:
  SurfaceTracker(const Renderer& renderer, int width, int height, int anchorFrame)
      : scene_(renderer.scene_), rays_(renderer.rays_),
        reference_(scene_.evaluate(scene_.frameTime(anchorFrame), width, height, anchorFrame)),
        referencePositions_(scene_, reference_.time), referenceToRaster_(reference_.camera.worldToRaster()) {
    for (uint32_t o = 0; o < scene_.objects.size(); ++o)
      if (renderer.beamTraced(o) && scene_.materials[scene_.objects[o].material].mirror >= kFollowedMirrorWeight)
        referenceMirror_.emplace_back(worldMirrorMatrix(renderer.meshPlanes_[scene_.objects[o].mesh], reference_.objectToWorld[o]));
      else
        referenceMirror_.emplace_back();
  }

  /// The jitter offsets of the pixels [x0, x1) x [y0, y1) of the ray scene's current frame,
  /// row by row: the mode's point shifted by the raster motion, since the anchor, of the
  /// surface the pixel centre sees (jitterOffset), then by the motion's gradient across the
  /// pixel times the point's distance from the centre. The first shift puts the sample where
  /// the anchor saw its lattice point to first order in that gradient, the second to second
  /// order (+0.2 dB on checker over 96 frames, docs/RESULTS.md "Tracking at the sample"). The
  /// gradient is the difference of the neighbours' shifts on the same surface, inside the
  /// tile, so it costs no ray and does not depend on the thread count.
  void offsets(JitterMode mode, uint64_t seed, int frame, int x0, int y0, int x1, int y1, bool followReflections,
               uint64_t& rayCount, std::vector<Vec2>& out) const {
    const int w = x1 - x0, h = y1 - y0;
    std::vector<std::optional<Seen>> seen;
    centres(x0, y0, x1, y1, followReflections, rayCount, seen);
    out.resize(seen.size());
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const size_t i = static_cast<size_t>(y - y0) * w + (x - x0);
        const std::optional<Seen>& centre = seen[i];
        const Vec2 first = jitterOffset(mode, seed, frame, x, y, centre ? centre->shift : Vec2{0, 0});
        out[i] = first;
        // Reflected images stay first order: across the image of a curved object in a mirror the
        // motion bends too fast for neighbours' differences (the tube in the mirror scene).
        if (!centre || centre->mirror != kNone) continue;
        auto at = [&](int dx, int dy) -> const Seen* {
          const int u = x - x0 + dx, v = y - y0 + dy;
          if (u < 0 || v < 0 || u >= w || v >= h) return nullptr;
          const std::optional<Seen>& s = seen[static_cast<size_t>(v) * w + u];
          return s && s->sameSurface(*centre) ? &*s : nullptr;
        };
        const Vec2 alongX = gradient(*centre, at(-1, 0), at(1, 0)), alongY = gradient(*centre, at(0, -1), at(0, 1));
        const Vec2 correction = alongX * (first.x - 0.5f) + alongY * (first.y - 0.5f);
        // A smooth motion changes by hundredths of a pixel across one; a step of more than a
        // quarter means the surface bends away there (a curved image's rim), where it overshoots.
        if (std::abs(correction.x) <= kMaxTrackingCorrection && std::abs(correction.y) <= kMaxTrackingCorrection)
          out[i] = {wrapUnit(first.x + correction.x), wrapUnit(first.y + correction.y)};
      }
  }

  int width() const { return reference_.camera.width; }
  int height() const { return reference_.camera.height; }
  int anchorFrame() const { return reference_.frame; }

 private:
  /// The same (face, u, v) at the anchor frame: the exact animation, deformers included.
  Vec3 thenPoint(const RayHit& hit) const {
    return reference_.objectToWorld[hit.object].point(referencePositions_.point(hit.object, hit.face, hit.u, hit.v));
  }

  /// Raster position `at` minus the anchor's raster position of world point `then`; none behind its camera.
  std::optional<Vec2> shiftTo(Vec2 at, Vec3 then) const {
    Vec4 raster = referenceToRaster_ * Vec4(then, 1.f);
    if (!(raster.w > 1e-6f)) return std::nullopt;
    return Vec2{at.x - raster.x / raster.w, at.y - raster.y / raster.w};
  }

  /// What the ray through a raster position sees: its surface (the one a followed mirror
  /// reflects there, and that mirror), and the surface point's raster shift since the anchor
  /// frame (the position minus where the anchor saw the point, or its image in the mirror).
  struct Seen {
    Vec2 shift;
    uint32_t object;
    uint32_t mirror = kNone;
    bool sameSurface(const Seen& other) const { return object == other.object && mirror == other.mirror; }
  };

  /// The change of the shift per pixel along one axis from the neighbours' shifts (central
  /// where both are on the centre's surface, else one-sided; zero with neither).
  static Vec2 gradient(const Seen& centre, const Seen* before, const Seen* after) {
    if (before && after) return (after->shift - before->shift) * 0.5f;
    if (after) return after->shift - centre.shift;
    if (before) return centre.shift - before->shift;
    return {0, 0};
  }

  /// What the mirror hit `mirror` shows: the reflected ray's hit placed at the anchor frame
  /// and mirrored through its plane of the mirror (where the anchor saw its image). None when
  /// the reflected ray misses or the point lies behind the anchor's camera (the primary shift is kept).
  std::optional<Seen> reflectedShift(Vec2 centre, Vec3 d, const RayHit& mirror, uint64_t& rayCount) const {
    SurfacePoint sp = surfacePoint(scene_, mirror.object, rays_.objectPositions(mirror.object),
                                   rays_.objectToWorld(mirror.object), rays_.normalMatrix(mirror.object), mirror.face,
                                   mirror.u, mirror.v);
    auto [origin, reflected] = reflectedRay(d, sp, facingNormals(d, sp));
    ++rayCount;
    RayHit hit = rays_.intersect(origin, reflected);
    if (!hit.hit()) return std::nullopt;
    std::optional<Vec2> shift = shiftTo(centre, referenceMirror_[mirror.object]->point(thenPoint(hit)));
    if (!shift) return std::nullopt;
    return Seen{*shift, hit.object, mirror.object};
  }

  /// What the ray through `raster` in the current frame sees (with `followReflections`, in a
  /// beam-traced mirror: the point it reflects); none for a miss or a point behind the anchor's camera.
  std::optional<Seen> seenAt(const PrimaryRays& primaryRays, Vec2 raster, bool followReflections,
                             uint64_t& rayCount) const {
    const CameraState& camera = rays_.state().camera;
    Vec3 direction = primaryRays.direction(raster);
    ++rayCount;
    RayHit hit = rays_.intersect(camera.eye, direction);
    if (!hit.hit()) return std::nullopt;
    if (followReflections && referenceMirror_[hit.object])
      if (auto reflected = reflectedShift(raster, normalize(direction), hit, rayCount)) return reflected;
    std::optional<Vec2> shift = shiftTo(raster, thenPoint(hit));
    if (!shift) return std::nullopt;
    return Seen{*shift, hit.object};
  }

  /// Pixels between the tracking rays: every kTrackingStride-th column and row of a tile (and
  /// its last ones) get a ray, the pixels between take the blend of their corners' shifts.
  static constexpr int kTrackingStride = 2;

  /// What every pixel centre of the tile [x0, x1) x [y0, y1) sees, row by row (`seen`). Rays
  /// go through the pixels of every kTrackingStride-th row and column and of the tile's last;
  /// a pixel among four of them that see one surface directly takes the bilinear blend of
  /// their shifts (a surface's motion is smooth across a few pixels: the blend misses the
  /// ray's shift by far less than the lattice's spacing), a pixel among four misses is a
  /// miss, any other pixel casts a ray of its own. A third of the rays on a 16x16 tile where
  /// the surface is smooth; an object thinner than the stride between rays can go unseen.
  void centres(int x0, int y0, int x1, int y1, bool followReflections, uint64_t& rayCount,
               std::vector<std::optional<Seen>>& seen) const {
    const int w = x1 - x0, h = y1 - y0;
    seen.assign(static_cast<size_t>(w) * h, std::nullopt);
    const PrimaryRays primaryRays(rays_.state().camera);
    auto traced = [](int k, int n) { return k % kTrackingStride == 0 || k == n - 1; };
    auto cast = [&](int u, int v) {
      seen[static_cast<size_t>(v) * w + u] =
          seenAt(primaryRays, {x0 + u + 0.5f, y0 + v + 0.5f}, followReflections, rayCount);
    };
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u)
        if (traced(u, w) && traced(v, h)) cast(u, v);
    auto below = [](int k) { return k - k % kTrackingStride; };
    auto above = [&](int k, int n) { return std::min(below(k) + kTrackingStride, n - 1); };
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        if (traced(u, w) && traced(v, h)) continue;
        const int ua = traced(u, w) ? u : below(u), ub = traced(u, w) ? u : above(u, w);
        const int va = traced(v, h) ? v : below(v), vb = traced(v, h) ? v : above(v, h);
        const std::optional<Seen>* corner[4] = {&seen[static_cast<size_t>(va) * w + ua], &seen[static_cast<size_t>(va) * w + ub],
                                                &seen[static_cast<size_t>(vb) * w + ua], &seen[static_cast<size_t>(vb) * w + ub]};
        bool blend = true, misses = true;
        for (const auto* c : corner) {
          misses = misses && !c->has_value();
          blend = blend && c->has_value() && (*c)->mirror == kNone && (*c)->sameSurface(**corner[0]);
        }
        if (misses) continue;  // among four misses (the sky): a miss, no shift
        if (!blend) {
          cast(u, v);
          continue;
        }
        const float tx = ub > ua ? static_cast<float>(u - ua) / static_cast<float>(ub - ua) : 0.f;
        const float ty = vb > va ? static_cast<float>(v - va) / static_cast<float>(vb - va) : 0.f;
        const Vec2 top = (*corner[0])->shift * (1 - tx) + (*corner[1])->shift * tx;
        const Vec2 bottom = (*corner[2])->shift * (1 - tx) + (*corner[3])->shift * tx;
        seen[static_cast<size_t>(v) * w + u] = Seen{top * (1 - ty) + bottom * ty, (*corner[0])->object, kNone};
      }
  }

  const Scene& scene_;
  const RayScene& rays_;
  FrameState reference_;
  FramePositions referencePositions_;
  Mat4 referenceToRaster_;
  std::vector<std::optional<Mat4>> referenceMirror_;  ///< Per object: the anchor's mirror matrix, if beam-traced.
};

const Renderer::SurfaceTracker& Renderer::surfaceTracker(int width, int height, int frame) {
  const int anchor = trackingAnchorFrame(frame, trackingEpoch_);
  if (!tracker_ || tracker_->width() != width || tracker_->height() != height || tracker_->anchorFrame() != anchor)
    tracker_ = std::make_unique<SurfaceTracker>(*this, width, height, anchor);
  return *tracker_;
}

Renderer::~Renderer() = default;

bool Renderer::beamTraced(uint32_t o) const {
  const Object& obj = scene_.objects[o];
  return scene_.materials[obj.material].mirror > 0 && meshPlanes_[obj.mesh].planar && !obj.deformer.active();
}

Mat4 worldMirrorMatrix(const Renderer::Plane& meshPlane, const Mat4& objectToWorld) {
  Vec3 n = objectToWorld.normal(meshPlane.normal);
  Vec3 pointOnPlane = objectToWorld.point(meshPlane.normal * meshPlane.offset);
  return mirrorMatrix(n, dot(n, pointOnPlane));
}

Renderer::Renderer(const Scene& scene) : scene_(scene), rays_(scene) {
  if (scene.maxDepth < 1 || scene.maxDepth > 8) throw Error("scene '" + scene.name + "': maxDepth must be in [1, 8]");
  for (const Mesh& m : scene.meshes) meshPlanes_.push_back(planeOf(m));
  storedSlots_ = producibleSlots(scene);
}

FrameState Renderer::frameState(int frame, int width, int height) const {
  if (width < 1 || height < 1) throw Error("image size must be positive, got " + std::to_string(width) + "x" + std::to_string(height));
  return scene_.evaluate(scene_.frameTime(frame), width, height, frame);
}

void Renderer::setFrame(const FrameState& state, const FramePositions* positions) { rays_.setFrame(state, positions); }

GBufferFrame Renderer::renderGBuffer(const FrameState& state, JitterMode jitter, uint64_t seed, RenderStats* stats) {
  GBufferFrame frame;
  renderGBuffer(state, jitter, seed, frame, stats);
  return frame;
}

void Renderer::renderGBuffer(const FrameState& state, JitterMode jitter, uint64_t seed, GBufferFrame& frame,
                             RenderStats* stats) {
  Stopwatch clock;
  setFrame(state);
  int width = state.camera.width, height = state.camera.height;
  uint32_t slots = slotCount(scene_.maxDepth);
  frame.allocate(width, height, slots, storedSlots_);
  // One beam matrix per planar mirror object per frame, referenced by its reflection nodes.
  std::vector<uint32_t> mirrorMatrixOf(scene_.objects.size(), kNone);
  for (uint32_t o = 0; o < scene_.objects.size(); ++o) {
    if (!beamTraced(o)) continue;
    mirrorMatrixOf[o] = static_cast<uint32_t>(frame.matrices.size());
    const Mat4 mirror = worldMirrorMatrix(meshPlanes_[scene_.objects[o].mesh], state.objectToWorld[o]);
    frame.matrices.push_back({OpticalMatrix::Kind::Mirror, mirror, o});
  }
  TreeTracer tracer(scene_, rays_, mirrorMatrixOf);
  const SurfaceTracker* tracker = tracksSurfaces(jitter) ? &surfaceTracker(width, height, state.frame) : nullptr;
  const bool followReflections = tracksReflections(jitter);
  uint64_t rays = forEachTile(width, height, [&](int x0, int y0, int x1, int y1, uint64_t& tileRays) {
    std::vector<TreeNode> nodes(slots);
    std::vector<Vec2> tracked;
    if (tracker) tracker->offsets(jitter, seed, state.frame, x0, y0, x1, y1, followReflections, tileRays, tracked);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        size_t i = static_cast<size_t>(y) * width + x;
        Vec2 offset = tracker ? tracked[static_cast<size_t>(y - y0) * (x1 - x0) + (x - x0)]
                              : jitterOffset(jitter, seed, state.frame, x, y);
        tracer.traceSample({x + offset.x, y + offset.y}, nodes, tileRays);
        frame.sampleX[i] = offset.x;
        frame.sampleY[i] = offset.y;
        for (uint32_t s = 0; s < slots; ++s) {
          const TreeNode& n = nodes[s];
          if (!n.reached) continue;
          if (!frame.hasSlot(s)) throw Error("renderer: slot " + std::to_string(s) + " reached but not producible");
          NodeLayer& L = frame.nodes[s];
          L.r[i] = n.local.x; L.g[i] = n.local.y; L.b[i] = n.local.z;
          L.z[i] = n.z;
          L.objectId[i] = n.object;
          L.faceId[i] = n.face;
          L.u[i] = n.u; L.v[i] = n.v;
          L.shadowBits[i] = n.shadowBits;
          if (!L.weight.empty()) L.weight[i] = n.weight;  // slot 0 holds none: its weight is 1
          if (holdsMatrixIds(s)) L.matrixId[i] = n.matrixId;
        }
      }
  });
  frame.derivePixelColour();
  if (stats) *stats = {rays, clock.seconds()};
}

bool Renderer::positionedAt(const FrameState& state) const {
  return state.objectToWorld.size() == scene_.objects.size() && rays_.positionedAt(state);
}

namespace {

/// Where frame + 1 will see every surface point and direction, for the motion AOV.
struct NextFrame {
  FrameState state;
  FramePositions positions;
  Mat4 worldToRaster;
};

/// Raster displacement from `from` to the homogeneous raster point `to`, with +Y up as Nuke and
/// Blender read motion; zero when `to` is behind the camera (no screen position to move to).
Vec2 screenMotion(Vec2 from, Vec4 to) {
  if (!(to.w > 1e-6f)) return {0, 0};
  return {to.x / to.w - from.x, -(to.y / to.w - from.y)};
}

/// The AOVs of pixel i of a frame rendered at `state` (the ray scene stands there).
class AovPixels {
 public:
  AovPixels(const Scene& scene, const RayScene& rays, const FrameState& state, GBufferFrame& frame)
      : scene_(scene), rays_(rays), state_(state), frame_(frame), worldToRaster_(state.camera.worldToRaster()),
        next_(nextFrame()) {}

  void fill(size_t i, Vec2 sample) const {
    const NodeLayer& primary = frame_.nodes[0];
    AovLayer& aovs = frame_.aovs;
    Vec2 motion;
    if (!primary.present(i)) {  // a direction at infinity: only the camera's rotation moves it
      aovs.depth[i] = kAovMissDepth;
      motion = screenMotion(sample, next_.worldToRaster * Vec4(state_.camera.rayDirection(sample), 0.f));
    } else {
      uint32_t o = primary.objectId[i], face = primary.faceId[i];
      SurfacePoint sp = surfacePoint(scene_, o, rays_.objectPositions(o), rays_.objectToWorld(o), rays_.normalMatrix(o),
                                     face, primary.u[i], primary.v[i]);
      Vec3 albedo = scene_.materials[scene_.objects[o].material].diffuse.evaluate(sp.uv);
      Vec3 normal = dot(sp.normal, state_.camera.eye - sp.position) >= 0 ? sp.normal : -sp.normal;
      aovs.albedoR[i] = albedo.x; aovs.albedoG[i] = albedo.y; aovs.albedoB[i] = albedo.z;
      aovs.normalX[i] = normal.x; aovs.normalY[i] = normal.y; aovs.normalZ[i] = normal.z;
      aovs.depth[i] = primary.z[i];
      // Both ends from the same (face, u, v), so the displacement carries no ray-hit rounding.
      Vec4 now = worldToRaster_ * Vec4(sp.position, 1.f);
      Vec3 later = next_.state.objectToWorld[o].point(next_.positions.point(o, face, primary.u[i], primary.v[i]));
      if (now.w > 1e-6f) motion = screenMotion({now.x / now.w, now.y / now.w}, next_.worldToRaster * Vec4(later, 1.f));
    }
    aovs.motionX[i] = motion.x;
    aovs.motionY[i] = motion.y;
  }

 private:
  NextFrame nextFrame() const {
    const int f = state_.frame + 1;
    FrameState next = scene_.evaluate(scene_.frameTime(f), frame_.width, frame_.height, f);
    return {next, FramePositions(scene_, next.time), next.camera.worldToRaster()};
  }

  const Scene& scene_;
  const RayScene& rays_;
  const FrameState& state_;
  GBufferFrame& frame_;
  Mat4 worldToRaster_;
  NextFrame next_;
};

}  // namespace

void Renderer::renderAovs(const FrameState& state, GBufferFrame& frame) {
  if (frame.nodes.empty() || frame.nodes[0].objectId.size() != frame.pixelCount())
    throw Error("renderAovs: the frame has no primary node layer");
  if (!positionedAt(state)) setFrame(state);
  frame.aovs.resize(frame.pixelCount());
  const AovPixels pixels(scene_, rays_, state, frame);
  tbb::parallel_for(0, frame.height, [&](int y) {
    for (int x = 0; x < frame.width; ++x) {
      size_t i = static_cast<size_t>(y) * frame.width + x;
      pixels.fill(i, {x + frame.sampleX[i], y + frame.sampleY[i]});
    }
  });
}

namespace {

// Pixel (x, y) of a reference frame: the box-filtered mean of `spp` stratified samples, and
// as alpha the fraction of them whose primary ray hit a surface.
Vec4 referencePixel(const TreeTracer& tracer, std::vector<TreeNode>& nodes, uint64_t seed, int frame, int x, int y,
                    int spp, uint64_t& rays) {
  Vec3 sum{0, 0, 0};
  float hits = 0;
  for (int s = 0; s < spp; ++s) {
    Vec2 offset = referenceOffset(seed, frame, x, y, s, spp);
    sum += tracer.traceSample({x + offset.x, y + offset.y}, nodes, rays);
    hits += nodes[0].alpha;
  }
  Vec3 mean = sum / static_cast<float>(spp);
  return {mean.x, mean.y, mean.z, hits / static_cast<float>(spp)};
}

}  // namespace

namespace {

/// A kernel-filtered reference in the making: per tile, the weighted sums its samples splat
/// into its pixels and an apron around them; added into the image tile by tile in order, so
/// the sums do not depend on the thread count.
class KernelSplats {
 public:
  // Pixels a kernel reaches beyond the sample's own (the Gaussian's 4x4 footprint: 2).
  static constexpr int kApron = 2;

  KernelSplats(int width, int height)
      : width_(width), height_(height), tilesX_((width + kTileSize - 1) / kTileSize),
        tiles_(static_cast<size_t>(tilesX_) * ((height + kTileSize - 1) / kTileSize)) {}

  /// Adds colour c (alpha a) of a sample at raster (x, y), traced for the tile at (x0, y0).
  void add(int x0, int y0, FilterKernel kernel, float x, float y, Vec3 c, float a) {
    std::vector<float>& sums = tile(x0, y0);
    if (sums.empty()) sums.assign(static_cast<size_t>(kSide * kSide) * 5, 0.f);
    const KernelFootprint f = kernelFootprint(kernel, x, y);
    for (int j = 0; j < f.size; ++j)
      for (int i = 0; i < f.size; ++i) {
        const float w = f.wx[i] * f.wy[j];
        float* cell = &sums[5 * static_cast<size_t>((f.y0 + j - y0 + kApron) * kSide + (f.x0 + i - x0 + kApron))];
        cell[0] += w * c.x; cell[1] += w * c.y; cell[2] += w * c.z; cell[3] += w * a; cell[4] += w;
      }
  }
  /// The image: every tile's sums added in tile order, each pixel divided by its weight.
  Image resolve() const {
    std::vector<float> total(static_cast<size_t>(width_) * height_ * 5, 0.f);
    for (size_t t = 0; t < tiles_.size(); ++t) {
      if (tiles_[t].empty()) continue;
      const int x0 = static_cast<int>(t % tilesX_) * kTileSize, y0 = static_cast<int>(t / tilesX_) * kTileSize;
      for (int v = 0; v < kSide; ++v)
        for (int u = 0; u < kSide; ++u) {
          const int x = x0 + u - kApron, y = y0 + v - kApron;
          if (x < 0 || y < 0 || x >= width_ || y >= height_) continue;
          const float* cell = &tiles_[t][5 * static_cast<size_t>(v * kSide + u)];
          float* into = &total[5 * (static_cast<size_t>(y) * width_ + x)];
          for (int k = 0; k < 5; ++k) into[k] += cell[k];
        }
    }
    Image image(width_, height_);
    for (int y = 0; y < height_; ++y)
      for (int x = 0; x < width_; ++x) {
        const float* p = &total[5 * (static_cast<size_t>(y) * width_ + x)];
        const float w = p[4] > 0 ? p[4] : 1.f;
        image.set(x, y, {p[0] / w, p[1] / w, p[2] / w}, p[3] / w);
      }
    return image;
  }

 private:
  static constexpr int kSide = kTileSize + 2 * kApron;
  std::vector<float>& tile(int x0, int y0) { return tiles_[static_cast<size_t>(y0 / kTileSize) * tilesX_ + x0 / kTileSize]; }
  int width_, height_, tilesX_;
  std::vector<std::vector<float>> tiles_;
};

}  // namespace

Image Renderer::renderReference(const FrameState& state, int spp, uint64_t seed, RenderStats* stats,
                                FilterKernel kernel) {
  if (spp < 1) throw Error("--spp must be at least 1, got " + std::to_string(spp));
  Stopwatch clock;
  setFrame(state);
  int width = state.camera.width, height = state.camera.height;
  std::vector<uint32_t> noMatrices(scene_.objects.size(), kNone);
  TreeTracer tracer(scene_, rays_, noMatrices);
  uint32_t slots = slotCount(scene_.maxDepth);
  if (kernel != FilterKernel::Box) {
    KernelSplats splats(width, height);
    uint64_t rays = forEachTile(width, height, [&](int x0, int y0, int x1, int y1, uint64_t& tileRays) {
      std::vector<TreeNode> nodes(slots);
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x)
          for (int s = 0; s < spp; ++s) {
            Vec2 offset = referenceOffset(seed, state.frame, x, y, s, spp);
            Vec3 c = tracer.traceSample({x + offset.x, y + offset.y}, nodes, tileRays);
            splats.add(x0, y0, kernel, x + offset.x, y + offset.y, c, nodes[0].alpha);
          }
    });
    if (stats) *stats = {rays, clock.seconds()};
    return splats.resolve();
  }
  Image image(width, height);
  uint64_t rays = forEachTile(width, height, [&](int x0, int y0, int x1, int y1, uint64_t& tileRays) {
    std::vector<TreeNode> nodes(slots);
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        Vec4 p = referencePixel(tracer, nodes, seed, state.frame, x, y, spp, tileRays);
        image.set(x, y, {p.x, p.y, p.z}, p.w);
      }
  });
  if (stats) *stats = {rays, clock.seconds()};
  return image;
}

std::vector<Vec4> Renderer::renderReferencePixels(const FrameState& state, const std::vector<uint32_t>& pixels,
                                                  const std::vector<int>& spp, uint64_t seed, RenderStats* stats) {
  if (spp.size() != pixels.size()) throw Error("renderReferencePixels: one sample count per pixel is needed");
  Stopwatch clock;
  if (!positionedAt(state)) setFrame(state);
  std::vector<Vec4> out(pixels.size());
  std::vector<uint32_t> noMatrices(scene_.objects.size(), kNone);
  TreeTracer tracer(scene_, rays_, noMatrices);
  uint32_t slots = slotCount(scene_.maxDepth);
  const uint32_t width = static_cast<uint32_t>(state.camera.width);
  std::atomic<uint64_t> rays{0};
  constexpr size_t kPixelsPerTask = 64;
  tbb::parallel_for(size_t(0), (pixels.size() + kPixelsPerTask - 1) / kPixelsPerTask, [&](size_t task) {
    std::vector<TreeNode> nodes(slots);
    uint64_t taskRays = 0;
    for (size_t k = task * kPixelsPerTask; k < std::min(pixels.size(), (task + 1) * kPixelsPerTask); ++k)
      out[k] = referencePixel(tracer, nodes, seed, state.frame, static_cast<int>(pixels[k] % width),
                              static_cast<int>(pixels[k] / width), std::max(spp[k], 1), taskRays);
    rays += taskRays;
  });
  if (stats) *stats = {rays.load(), clock.seconds()};
  return out;
}

}  // namespace pixtrace
