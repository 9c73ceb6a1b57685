// Node animation and data-driven deformation: glTF 2.0 samplers (STEP, LINEAR, CUBICSPLINE),
// the node hierarchy evaluated exactly at any t, morph targets and linear-blend skinning.
#include <algorithm>
#include <cmath>

#include "pixtrace/scene/modal_beam.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

namespace {

/// The key interval [k, k + 1] holding t and the fraction s in it; k + 1 == k outside the keys.
struct KeySpan {
  size_t k0 = 0, k1 = 0;
  float s = 0, duration = 0;
};

KeySpan findSpan(const std::vector<float>& times, float t) {
  KeySpan span;
  if (times.empty() || t <= times.front()) return span;
  if (t >= times.back()) {
    span.k0 = span.k1 = times.size() - 1;
    return span;
  }
  span.k1 = static_cast<size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin());
  span.k0 = span.k1 - 1;
  span.duration = times[span.k1] - times[span.k0];
  span.s = span.duration > 0 ? (t - times[span.k0]) / span.duration : 0.f;
  return span;
}

}  // namespace

void KeyframeSampler::evaluate(float t, float* out) const {
  const int n = components;
  if (times.empty()) {
    std::fill(out, out + n, 0.f);
    return;
  }
  KeySpan sp = findSpan(times, t);
  bool cubic = interpolation == Interpolation::CubicSpline;
  // Element e of key k: for CUBICSPLINE e = 0 in-tangent, 1 value, 2 out-tangent.
  auto at = [&](size_t k, int e, int c) { return values[(cubic ? 3 * k + e : k) * n + c]; };
  int valueElement = cubic ? 1 : 0;
  if (sp.k0 == sp.k1 || interpolation == Interpolation::Step) {
    for (int c = 0; c < n; ++c) out[c] = at(sp.k0, valueElement, c);
    return;
  }
  float s = sp.s;
  if (!cubic) {
    for (int c = 0; c < n; ++c) out[c] = at(sp.k0, 0, c) + (at(sp.k1, 0, c) - at(sp.k0, 0, c)) * s;
    return;
  }
  // Cubic Hermite spline with tangents scaled by the key interval (glTF 2.0, Appendix C).
  float s2 = s * s, s3 = s2 * s, td = sp.duration;
  float h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  for (int c = 0; c < n; ++c)
    out[c] = h00 * at(sp.k0, 1, c) + h10 * td * at(sp.k0, 2, c) + h01 * at(sp.k1, 1, c) + h11 * td * at(sp.k1, 0, c);
}

Quat KeyframeSampler::rotation(float t) const {
  auto normalized = [](Quat q) {
    float len = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    return len > 0 ? Quat{q.x / len, q.y / len, q.z / len, q.w / len} : Quat{};
  };
  if (interpolation == Interpolation::Linear && components == 4) {
    KeySpan sp = findSpan(times, t);
    auto key = [&](size_t k) { return Quat{values[4 * k], values[4 * k + 1], values[4 * k + 2], values[4 * k + 3]}; };
    if (times.empty()) return {};
    if (sp.k0 == sp.k1) return normalized(key(sp.k0));
    return slerp(normalized(key(sp.k0)), normalized(key(sp.k1)), sp.s);
  }
  float v[4] = {0, 0, 0, 1};
  if (components == 4) evaluate(t, v);
  return normalized({v[0], v[1], v[2], v[3]});
}

std::vector<Mat4> Scene::nodeWorldMatrices(float t) const {
  std::vector<Mat4> world(nodes.size());
  auto vec3At = [&](int sampler, Vec3 rest) {
    if (sampler < 0) return rest;
    float v[3];
    samplers[sampler].evaluate(t, v);
    return Vec3{v[0], v[1], v[2]};
  };
  for (size_t n = 0; n < nodes.size(); ++n) {
    const SceneNode& node = nodes[n];
    Mat4 local = node.matrix;
    if (!node.useMatrix) {
      Quat r = node.rotationSampler >= 0 ? samplers[node.rotationSampler].rotation(t) : node.rotation;
      local = Mat4::trs(vec3At(node.translationSampler, node.translation), r, vec3At(node.scaleSampler, node.scale));
    }
    world[n] = node.parent >= 0 ? world[node.parent] * local : local;  // parents come first
  }
  return world;
}

std::vector<float> Scene::nodeWeights(int n, float t) const {
  const SceneNode& node = nodes.at(n);
  std::vector<float> w = node.weights;
  if (node.weightsSampler >= 0) {
    const KeyframeSampler& s = samplers[node.weightsSampler];
    w.assign(s.components, 0.f);
    s.evaluate(t, w.data());
  }
  return w;
}

float Scene::animationEndTime() const {
  float end = 0;
  for (const KeyframeSampler& s : samplers) end = std::max(end, s.endTime());
  return end;
}

namespace {

/// rest + sum_i w_i * deltas[i], for the targets that have deltas.
std::vector<Vec3> blendTargets(std::vector<Vec3> rest, const std::vector<std::vector<Vec3>>& deltas,
                               const std::vector<float>& weights) {
  for (size_t i = 0; i < deltas.size() && i < weights.size(); ++i) {
    if (weights[i] == 0 || deltas[i].size() != rest.size()) continue;
    for (size_t v = 0; v < rest.size(); ++v) rest[v] += deltas[i][v] * weights[i];
  }
  return rest;
}

/// Per joint: world(joint) * inverseBind.
std::vector<Mat4> jointMatrices(const SkinBinding& skin, const std::vector<Mat4>& world) {
  std::vector<Mat4> m(skin.jointNodes.size());
  for (size_t j = 0; j < m.size(); ++j) m[j] = world[skin.jointNodes[j]] * skin.inverseBindMatrices[j];
  return m;
}

/// The weighted sum of joint matrices acting on vertex v.
Mat4 blendedMatrix(const SkinBinding& skin, const std::vector<Mat4>& joints, size_t v) {
  Mat4 sum;
  sum.m.fill(0.f);
  for (uint32_t k = 0; k < skin.influences; ++k) {
    size_t i = v * skin.influences + k;
    float w = skin.vertexWeights[i];
    if (w == 0) continue;
    const Mat4& j = joints[skin.vertexJoints[i]];
    for (int e = 0; e < 16; ++e) sum.m[e] += w * j.m[e];
  }
  return sum;
}

}  // namespace

std::vector<Vec3> Scene::objectPositions(uint32_t o, float t) const {
  const Object& obj = objects.at(o);
  const Deformer& d = obj.deformer;
  std::vector<Vec3> p = meshes.at(obj.mesh).positions;
  if (!d.active()) return p;
  switch (d.kind) {
    case Deformer::Kind::None: break;
    case Deformer::Kind::Wave:
      for (Vec3& v : p) v = d.apply(v, t);
      break;
    case Deformer::Kind::ModalBeam:
      return d.modalBeams->deform(p, t);
    case Deformer::Kind::Morph:
    case Deformer::Kind::Skin: {
      if (d.morph && d.weightsNode >= 0) p = blendTargets(std::move(p), d.morph->positionDeltas, nodeWeights(d.weightsNode, t));
      if (d.kind != Deformer::Kind::Skin) break;
      std::vector<Mat4> joints = jointMatrices(*d.skin, nodeWorldMatrices(t));
      for (size_t v = 0; v < p.size(); ++v) p[v] = blendedMatrix(*d.skin, joints, v).point(p[v]);
      break;
    }
  }
  return p;
}

std::vector<Vec3> Scene::objectNormals(uint32_t o, float t) const {
  const Object& obj = objects.at(o);
  const Deformer& d = obj.deformer;
  std::vector<Vec3> n = meshes.at(obj.mesh).normals;
  if (n.empty() || !d.active() || d.kind == Deformer::Kind::Wave || d.kind == Deformer::Kind::ModalBeam) return n;
  if (d.morph && d.weightsNode >= 0) n = blendTargets(std::move(n), d.morph->normalDeltas, nodeWeights(d.weightsNode, t));
  if (d.kind == Deformer::Kind::Skin) {
    std::vector<Mat4> joints = jointMatrices(*d.skin, nodeWorldMatrices(t));
    for (size_t v = 0; v < n.size(); ++v) n[v] = blendedMatrix(*d.skin, joints, v).normal(n[v]);
  } else {
    for (Vec3& v : n) v = normalize(v);
  }
  return n;
}

}  // namespace pixtrace
