#include "pixtrace/filter/trace.h"

#include <cmath>
#include <limits>

#include "pixtrace/filter/relight.h"

namespace pixtrace {

namespace {

// Density correction bounds: beyond these the local linearisation (Eq. 2's dchi/dx) is
// unreliable (grazing views), and a single sample must not dominate a pixel.
constexpr float kMinDensity = 1.f / 16.f;
constexpr float kMaxDensity = 16.f;
// A sample is hidden at t0 when it lies this much (relative) behind every t0 surface near it.
constexpr float kHiddenDepthTolerance = 0.02f;

float uniformScale(const Mat4& m) {
  float det = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) - m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
              m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
  return std::cbrt(std::abs(det));
}

float cube(float x) { return x * x * x; }

Vec3 barycentric(const std::vector<Vec3>& positions, const std::array<uint32_t, 3>& tri, float u, float v) {
  return positions[tri[0]] * (1.f - u - v) + positions[tri[1]] * u + positions[tri[2]] * v;
}

}  // namespace

void TracedSamples::resize(size_t n) {
  for (auto* channel : {&x, &y, &depth, &weight, &r, &g, &b}) channel->resize(n);
  object.resize(n);
  reshaded.resize(n);
}

NodeTracer::NodeTracer(const TraceGeometry& geometry, const LoadedFrame& source, const LoadedFrame& target,
                       const Relighter* relighter, bool useFinalColour)
    : geometry_(geometry), source_(source), target_(target), relighter_(relighter), useFinalColour_(useFinalColour) {
  float f0 = target.state->camera.focalPixels(), ft = source.state->camera.focalPixels();
  focalRatio2_ = (f0 * f0) / (ft * ft);
  for (uint32_t o = 0; o < geometry.scene->objects.size(); ++o) routes_.push_back(makeRoute(o));
}

ObjectRoute NodeTracer::makeRoute(uint32_t object) const {
  const Scene& scene = *geometry_.scene;
  const FrameState& t0 = *target_.state;
  const FrameState& t = *source_.state;
  ObjectRoute route;
  const Mat4& xT0 = t0.objectToWorld[object];
  const Mat4& xT = t.objectToWorld[object];
  route.toRasterT0 = t0.camera.worldToRaster() * xT0;
  route.eyeObjectT0 = xT0.inverse().point(t0.camera.eye);
  route.eyeObjectT = xT.inverse().point(t.camera.eye);
  route.scaleT0 = uniformScale(xT0);
  route.scaleT = uniformScale(xT);
  const Object& obj = scene.objects[object];
  if (obj.deformer.active()) {
    route.positionsT0 = &geometry_.positionsT0[object];
    route.faceNormalsT0 = &geometry_.faceNormalsT0[object];
    route.faceNormalsT = &source_.deformedFaceNormals[object];
  } else {
    route.faceNormalsT0 = route.faceNormalsT = &geometry_.restFaceNormals[obj.mesh];
  }
  if (relighter_) route.changedLights = relighter_->changedLights(t, object);
  return route;
}

TraceOutcome NodeTracer::traceSample(size_t i, TracedSamples& out, bool& reshaded) const {
  const GBufferFrame& g = source_.gbuffer;
  const NodeLayer& node = g.nodes[0];
  const int width = target_.gbuffer.width, height = target_.gbuffer.height;
  uint32_t object = node.objectId[i];
  Vec3 colour = useFinalColour_ ? Vec3{g.r[i], g.g[i], g.b[i]} : Vec3{node.r[i], node.g[i], node.b[i]};
  if (object == kNone) {
    // Misses show the constant background: any position is a valid sample of it, so it stays put.
    out.x[i] = static_cast<float>(i % g.width) + g.sampleX[i];
    out.y[i] = static_cast<float>(i / g.width) + g.sampleY[i];
    out.depth[i] = std::numeric_limits<float>::infinity();
    out.weight[i] = 1.f;
    out.object[i] = kBackgroundObject;
    out.r[i] = colour.x; out.g[i] = colour.y; out.b[i] = colour.z;
    return TraceOutcome::Landed;
  }
  const ObjectRoute& route = routes_[object];
  const auto& tri = geometry_.scene->meshes[geometry_.scene->objects[object].mesh].triangles[node.faceId[i]];
  Vec3 pointT{node.px[i], node.py[i], node.pz[i]};
  Vec3 pointT0 = route.positionsT0 ? barycentric(*route.positionsT0, tri, node.u[i], node.v[i]) : pointT;
  Vec4 h = route.toRasterT0 * Vec4(pointT0, 1.f);
  if (!(h.w > 1e-6f)) return TraceOutcome::Offscreen;
  float x = h.x / h.w, y = h.y / h.w, depth = h.w;
  if (!(x >= 0 && y >= 0 && x < width && y < height)) return TraceOutcome::Offscreen;
  size_t landing = static_cast<size_t>(y) * width + static_cast<size_t>(x);
  if (depth > target_.depthMax3x3[landing] * (1.f + kHiddenDepthTolerance)) return TraceOutcome::Hidden;

  // Which side of the face the camera sees, at t and at t0. A face that turned its back to
  // the camera is hidden at t0 behind its own object (closed meshes; an open surface seen
  // from its other side would be dropped too, which needs the camera to cross its plane).
  uint32_t face = node.faceId[i];
  float facingT0 = dot((*route.faceNormalsT0)[face], pointT0 - route.eyeObjectT0);
  float facingT = dot((*route.faceNormalsT)[face], pointT - route.eyeObjectT);
  if ((facingT0 > 0) != (facingT > 0)) return TraceOutcome::Hidden;

  // Density correction dchi/dx: the image area of a surface patch of unit object-space area
  // is f^2 s^3 |n.(p - c)| / z^3 (s: the transform's uniform scale, z: view depth).
  float zT = node.z[i];
  float areaT0 = cube(route.scaleT0) * std::abs(facingT0) / cube(depth);
  float areaT = cube(route.scaleT) * std::abs(facingT) / cube(zT);
  float density = areaT > 0 ? focalRatio2_ * areaT0 / areaT : 1.f;
  density = std::clamp(std::isfinite(density) ? density : 1.f, kMinDensity, kMaxDensity);

  // t0's own samples were shaded under t0's lighting already.
  if (relighter_ && source_.frame != target_.frame) {
    const NodeLayer& targetNode = target_.gbuffer.nodes[0];
    reshaded = relighter_->needsReshade(object, node.shadowBits[i], route.changedLights, targetNode, landing, width,
                                        height, route.eyeObjectT, route.eyeObjectT0, pointT0);
    if (reshaded) {
      Vec3 local{node.r[i], node.g[i], node.b[i]};
      Vec3 relit = relighter_->shade(object, face, node.u[i], node.v[i]);
      // Keep what the node's children (reflections) added; only its own shading is redone at t0.
      colour = useFinalColour_ ? colour - local * node.weight[i] + relit * node.weight[i] : relit;
    }
  }
  out.x[i] = x;
  out.y[i] = y;
  out.depth[i] = depth;
  out.weight[i] = density;
  out.object[i] = object;
  out.r[i] = colour.x; out.g[i] = colour.y; out.b[i] = colour.z;
  return TraceOutcome::Landed;
}

std::array<uint64_t, 3> NodeTracer::trace(size_t begin, size_t end, TracedSamples& out, uint64_t& reshadedCount) const {
  std::array<uint64_t, 3> counts{0, 0, 0};
  for (size_t i = begin; i < end; ++i) {
    bool reshaded = false;
    TraceOutcome outcome = traceSample(i, out, reshaded);
    if (outcome != TraceOutcome::Landed) out.weight[i] = 0;  // weight 0 marks "not splatted"
    out.reshaded[i] = reshaded;
    reshadedCount += reshaded;
    ++counts[static_cast<int>(outcome)];
  }
  return counts;
}

}  // namespace pixtrace
