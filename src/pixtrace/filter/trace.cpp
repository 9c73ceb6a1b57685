#include "pixtrace/filter/trace.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pixtrace/filter/relight.h"

namespace pixtrace {

namespace {

float cube(float x) { return x * x * x; }

}  // namespace

TraceGeometry TraceGeometry::of(const Scene& scene) {
  TraceGeometry geometry;
  geometry.scene = &scene;
  geometry.restFaceNormals = pixtrace::restFaceNormals(scene);
  for (const Mesh& mesh : scene.meshes) geometry.restFaceDuals.push_back(restBarycentricDuals(mesh));
  return geometry;
}

NodeTracer::NodeTracer(const TraceGeometry& geometry, const LoadedFrame& source, const LoadedFrame& target,
                       const Relighter* relighter, uint32_t slot, uint32_t tracedPaths, HiddenTest hiddenTest)
    : geometry_(geometry), source_(source), target_(target), relighter_(relighter), slot_(slot),
      tracedPaths_(tracedPaths), hiddenTest_(hiddenTest) {
  float f0 = target.state->camera.focalPixels(), ft = source.state->camera.focalPixels();
  focalRatio2_ = (f0 * f0) / (ft * ft);
  const size_t objects = geometry.scene->objects.size();
  // Primary and pencil-traced nodes start from the object's own motion.
  for (uint32_t o = 0; o < objects; ++o) routes_.push_back(makeRoute(o, Mat4{}, Mat4{}, kNone));
  prepareSimd();
  if (slot != kMirrorSlot) return;
  // A mirror's beam matrix at t0 follows its rigid motion: M(t0) = Xm(t0) Xm(t)^-1 M(t) Xm(t) Xm(t0)^-1.
  for (const OpticalMatrix& m : source.gbuffer.matrices) {
    mirrorRoutes_.emplace_back();
    if (m.kind != OpticalMatrix::Kind::Mirror || m.objectId >= objects) continue;
    const Mat4& mirrorT = source.state->objectToWorld[m.objectId];
    const Mat4& mirrorT0 = target.state->objectToWorld[m.objectId];
    Mat4 opticalT0 = mirrorT0 * mirrorT.inverse() * m.matrix * mirrorT * mirrorT0.inverse();
    for (uint32_t o = 0; o < objects; ++o) mirrorRoutes_.back().push_back(makeRoute(o, m.matrix, opticalT0, m.objectId));
  }
}

ObjectRoute NodeTracer::makeRoute(uint32_t object, const Mat4& opticalT, const Mat4& opticalT0, uint32_t mirror) const {
  const Scene& scene = *geometry_.scene;
  const FrameState& t0 = *target_.state;
  const FrameState& t = *source_.state;
  ObjectRoute route;
  Mat4 xT0 = opticalT0 * t0.objectToWorld[object];
  Mat4 xT = opticalT * t.objectToWorld[object];
  route.toRasterT0 = t0.camera.worldToRaster() * xT0;
  route.viewT0 = objectView(t0.camera, xT0);
  route.viewT = objectView(t.camera, xT);
  route.eyeWorldT0 = opticalT0.point(t0.camera.eye);
  route.worldToObjectT = t.objectToWorld[object].inverse();
  route.worldToObjectT0 = t0.objectToWorld[object].inverse();
  route.mirror = mirror;
  const Object& obj = scene.objects[object];
  route.positionsT = &source_.positions.of(object);
  if (obj.deformer.active()) {
    route.positionsT0 = &geometry_.positionsT0->of(object);
    route.faceNormalsT0 = &geometry_.faceNormalsT0[object];
    route.faceNormalsT = &source_.deformedFaceNormals[object];
  } else {
    route.faceNormalsT0 = route.faceNormalsT = &geometry_.restFaceNormals[obj.mesh];
  }
  if (relighter_) route.changedLights = relighter_->changedLights(t, object);
  return route;
}

const ObjectRoute* NodeTracer::routeFor(size_t i, uint32_t object) const {
  if (slot_ != kMirrorSlot) return &routes_[object];
  uint32_t m = source_.gbuffer.nodes[slot_].matrixId[i];
  if (m >= mirrorRoutes_.size() || mirrorRoutes_[m].empty()) return nullptr;
  return &mirrorRoutes_[m][object];
}

bool NodeTracer::mirrorVisibleAt(uint32_t mirror, size_t landing) const {
  // The reflected image exists only where the mirror is, at t0: at or next to the landing pixel.
  const GBufferFrame& g = target_.gbuffer;
  int lx = static_cast<int>(landing % g.width), ly = static_cast<int>(landing / g.width);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int x = lx + dx, y = ly + dy;
      if (x >= 0 && y >= 0 && x < g.width && y < g.height && g.nodes[0].objectId[static_cast<size_t>(y) * g.width + x] == mirror)
        return true;
    }
  return false;
}

[[gnu::always_inline]] inline float NodeTracer::hidingDepth(float x, float y, size_t landing) const {
  // Mirrored nodes compare virtual depths: slot 1's maxima hold those.
  if (hiddenTest_ == HiddenTest::Neighbourhood9) return target_.depthMax3x3[slot_][landing];
  const int width = target_.gbuffer.width, height = target_.gbuffer.height;
  int ix = std::clamp(static_cast<int>(std::floor(x - 0.5f)), 0, width - 1);
  int iy = std::clamp(static_cast<int>(std::floor(y - 0.5f)), 0, height - 1);
  return target_.depthMax2x2[slot_][static_cast<size_t>(iy) * width + ix];
}

Vec3 NodeTracer::pathColour(size_t i) const {
  const GBufferFrame& g = source_.gbuffer;
  if (slot_ != 0) return subtreeColour(g, i, slot_);
  Vec3 colour = g.pixelColour(i);
  // What the paths traced on their own carry is theirs; the rest (the cut-off, ray_tree.h) stays here.
  for (uint32_t path = 1; path < tracedPaths_; ++path)
    if (Vec3 carried; tracedPathColour(g, i, kTracedPathSlot[path], carried)) colour = colour - carried;
  return colour;
}

TraceOutcome NodeTracer::tracePencil(size_t i, PencilPath path, TracedSample& out, bool& reshaded) const {
  const GBufferFrame& g = source_.gbuffer;
  uint32_t leaf = pencilLeaf(g, i, path);
  if (leaf == kNone) return TraceOutcome::Absent;
  const NodeLayer& node = g.nodes[leaf];
  uint32_t object = node.objectId[i], surface = g.nodes[0].objectId[i];
  Vec3 point = target_.positions.point(object, node.faceId[i], node.u[i], node.v[i]);
  Vec3 world = target_.state->objectToWorld[object].point(point);
  // Temporal coherence: the search starts where the sample was in its own frame.
  float startX = static_cast<float>(i % g.width) + g.sampleX[i], startY = static_cast<float>(i / g.width) + g.sampleY[i];
  PencilHit hit;
  if (!target_.pencil.project(path, world, surface, object, startX, startY, hit)) return TraceOutcome::Hidden;
  // Density (Eq. 2): the pencil's image area at t0 over its area at t, from the two frames'
  // local maps (world area per square pixel is the inverse of that image area).
  float areaT = source_.pencil.pixelArea(path, i);
  float density = areaT > 0 && hit.pixelArea > 0 ? areaT / hit.pixelArea : 1.f;
  Vec3 colour = slot_ == kMirrorSlot ? subtreeColour(g, i, slot_) : chainColour(g, i, slot_, leaf);
  if (relighter_ && source_.frame != target_.frame) {
    size_t landing = static_cast<size_t>(hit.y) * g.width + static_cast<size_t>(hit.x);
    reshaded = reshadeLeaf(i, leaf, path, point, landing, colour);
  }
  out.x = hit.x;
  out.y = hit.y;
  out.depth = length(world - target_.state->camera.eye);  // orders flows of the reflected or refracted image
  out.weight = std::clamp(std::isfinite(density) ? density : 1.f, kMinDensity, kMaxDensity);
  out.object = object;
  out.r = colour.x; out.g = colour.y; out.b = colour.z;
  return TraceOutcome::Landed;
}

bool NodeTracer::reshadeLeaf(size_t i, uint32_t leaf, PencilPath path, Vec3 pointT0, size_t landing, Vec3& colour) const {
  // The leaf is lit from where its ray leaves: the parent node's point (the mirror's or the
  // glass's surface), carried by its own object's motion like the leaf's point.
  const GBufferFrame& g = source_.gbuffer;
  const NodeLayer& node = g.nodes[leaf];
  const NodeLayer& parent = g.nodes[parentSlot(leaf)];
  uint32_t object = node.objectId[i], from = parent.objectId[i];
  if (from == kNone) return false;
  Vec3 eyeWorldT = source_.state->objectToWorld[from].point(
      source_.positions.point(from, parent.faceId[i], parent.u[i], parent.v[i]));
  Vec3 eyeWorldT0 = target_.state->objectToWorld[from].point(
      target_.positions.point(from, parent.faceId[i], parent.u[i], parent.v[i]));
  Vec3 eyeObjectT = routes_[object].worldToObjectT.point(eyeWorldT);
  Vec3 eyeObjectT0 = routes_[object].worldToObjectT0.point(eyeWorldT0);
  const ReshadeNeed need = relighter_->needsReshadeAlong(path, object, node.shadowBits[i], routes_[object].changedLights,
                                                         target_, landing, eyeObjectT, eyeObjectT0, pointT0);
  if (need == ReshadeNeed::None) return false;
  // Keep what the leaf's children and the nodes above it added; only its own shading is redone at t0.
  Vec3 local{node.r[i], node.g[i], node.b[i]};
  Vec3 relit = relighter_->shade(object, node.faceId[i], node.u[i], node.v[i], eyeWorldT0, need, node.shadowBits[i]);
  colour = colour + (relit - local) * node.weightAt(i);
  return true;
}

Vec2 NodeTracer::surfaceUv(size_t i, uint32_t object, Vec3 pointT0) const {
  const NodeLayer& node = source_.gbuffer.nodes[slot_];
  if (!node.u.empty()) return {node.u[i], node.v[i]};
  // A loaded frame of a sequence where no object deforms gave slot 0's (u, v) to its hit points (FrameWindow):
  // the point at t0 is the point at rest, on the face's rest vertices.
  const Mesh& mesh = geometry_.scene->meshes[geometry_.scene->objects[object].mesh];
  const uint32_t face = node.faceId[i];
  return barycentricsOf(mesh.positions, mesh.triangles[face],
                        geometry_.restFaceDuals[geometry_.scene->objects[object].mesh][face], pointT0);
}

bool NodeTracer::reshadeNode(size_t i, uint32_t object, const ObjectRoute& route, size_t landing, Vec3 pointT0,
                             Vec3& colour) const {
  // t0's own samples were shaded under t0's lighting already.
  if (!relighter_ || source_.frame == target_.frame) return false;
  const NodeLayer& node = source_.gbuffer.nodes[slot_];
  const ReshadeNeed need = relighter_->needsReshade(object, node.shadowBits[i], route.changedLights, target_, slot_,
                                                    landing, route.viewT.eye, route.viewT0.eye, pointT0);
  if (need == ReshadeNeed::None) return false;
  // Keep what the node's children added; only its own shading is redone at t0.
  Vec3 local{node.r[i], node.g[i], node.b[i]};
  const Vec2 uv = surfaceUv(i, object, pointT0);
  Vec3 relit = relighter_->shade(object, node.faceId[i], uv.x, uv.y, route.eyeWorldT0, need, node.shadowBits[i]);
  colour = colour + (relit - local) * node.weightAt(i);
  return true;
}

TraceOutcome NodeTracer::traceSample(size_t i, TracedSample& out, bool& reshaded) const {
  const GBufferFrame& g = source_.gbuffer;
  if (slot_ == kRefractionSlot) return tracePencil(i, PencilPath::Refraction, out, reshaded);
  if (slot_ == kInternalSlot) return tracePencil(i, PencilPath::Internal, out, reshaded);
  const NodeLayer& node = g.nodes[slot_];
  if (slot_ != 0 && !isBeamTraced(g, i)) return tracePencil(i, PencilPath::Reflection, out, reshaded);  // the mirror slot
  const int width = target_.gbuffer.width, height = target_.gbuffer.height;
  uint32_t object = node.objectId[i];
  Vec3 colour = nodeColour(i);
  if (object == kNone) {
    // Misses show the constant background: any position is a valid sample of it, so it stays
    // put. Slot 0's position is in PrimaryHits (frames of slot 0 alone hold no offsets).
    if (slot_ == 0) {
      const Vec2 raster = source_.primary.missRaster(i);
      out.x = raster.x;
      out.y = raster.y;
    } else {
      out.x = static_cast<float>(i % g.width) + g.sampleX[i];
      out.y = static_cast<float>(i / g.width) + g.sampleY[i];
    }
    size_t own = i;  // same raster position in t0
    if (slot_ != 0 && !mirrorVisibleAt(g.nodes[0].objectId[i], own)) return TraceOutcome::Offscreen;
    // Where every t0 sample around is a surface, the background is hidden there at t0.
    if (std::isfinite(hidingDepth(out.x, out.y, own))) return TraceOutcome::Hidden;
    out.depth = std::numeric_limits<float>::infinity();
    out.weight = 1.f;
    out.object = kBackgroundObject;
    out.r = colour.x; out.g = colour.y; out.b = colour.z;
    return TraceOutcome::Landed;
  }
  const ObjectRoute* route = routeFor(i, object);
  if (!route) return TraceOutcome::Absent;
  const uint32_t face = node.faceId[i];
  const auto& tri = geometry_.scene->meshes[geometry_.scene->objects[object].mesh].triangles[face];
  // Slot 0's point and image area at t are the frame's own (PrimaryHits); the mirror slot's
  // depend on the mirror, so they are worked out here by the same formula.
  Vec3 pointT;
  float signedAreaT;
  if (slot_ == 0) {
    pointT = source_.primary.point(i);
    signedAreaT = source_.primary.area[i];
  } else {
    pointT = barycentricPoint(*route->positionsT, tri, node.u[i], node.v[i]);
    signedAreaT = signedImageArea(route->viewT, (*route->faceNormalsT)[face], pointT);
  }
  Vec3 pointT0 = route->positionsT0 ? barycentricPoint(*route->positionsT0, tri, node.u[i], node.v[i]) : pointT;
  // Only the X, Y and W rows of S O X matter (W is the view depth).
  const Mat4& m = route->toRasterT0;
  float depth = m(3, 0) * pointT0.x + m(3, 1) * pointT0.y + m(3, 2) * pointT0.z + m(3, 3);
  if (!(depth > 1e-6f)) return TraceOutcome::Offscreen;
  float inverseDepth = 1.f / depth;
  float x = (m(0, 0) * pointT0.x + m(0, 1) * pointT0.y + m(0, 2) * pointT0.z + m(0, 3)) * inverseDepth;
  float y = (m(1, 0) * pointT0.x + m(1, 1) * pointT0.y + m(1, 2) * pointT0.z + m(1, 3)) * inverseDepth;
  if (!(x >= 0 && y >= 0 && x < width && y < height)) return TraceOutcome::Offscreen;
  size_t landing = static_cast<size_t>(y) * width + static_cast<size_t>(x);
  if (route->mirror != kNone && !mirrorVisibleAt(route->mirror, landing)) return TraceOutcome::Offscreen;
  if (depth > hidingDepth(x, y, landing) * (1.f + kHiddenDepthTolerance)) return TraceOutcome::Hidden;

  // Which side of the face the camera sees, at t and at t0. A face that turned its back to
  // the camera is hidden at t0 behind its own object (closed meshes; an open surface seen
  // from its other side would be dropped too, which needs the camera to cross its plane).
  float facingT0 = dot((*route->faceNormalsT0)[face], pointT0 - route->viewT0.eye);
  if ((facingT0 > 0) != facesPositive(signedAreaT)) return TraceOutcome::Hidden;

  // Density correction dchi/dx: the image area of a surface patch of unit object-space area
  // is f^2 s^3 |n.(p - c)| / z^3 (s: the transform's uniform scale, z: view depth).
  float areaT0 = cube(route->viewT0.scale) * std::abs(facingT0) * cube(inverseDepth);
  float areaT = imageArea(signedAreaT);
  float density = areaT > 0 ? focalRatio2_ * areaT0 / areaT : 1.f;
  density = std::clamp(std::isfinite(density) ? density : 1.f, kMinDensity, kMaxDensity);

  reshaded = reshadeNode(i, object, *route, landing, pointT0, colour);
  out.x = x;
  out.y = y;
  out.depth = depth;
  out.weight = density;
  out.object = object;
  out.r = colour.x; out.g = colour.y; out.b = colour.z;
  return TraceOutcome::Landed;
}

}  // namespace pixtrace
