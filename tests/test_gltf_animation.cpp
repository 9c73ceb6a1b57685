// glTF animation as deformation: skinned and morphed vertex positions, the node hierarchy and
// CUBICSPLINE samplers, each checked against an evaluation written here from the glTF 2.0
// spec (reading the file's raw accessors with tinygltf, not through the loader); clip choice
// and frame counts; and the loader's clean failures on malformed files.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include "pixtrace/core/error.h"
#include "pixtrace/scene/scene_io.h"
#include "support/test_support.h"

namespace pixtrace {
namespace {

using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// An independent reference evaluator: double precision, straight from the spec's formulas.

struct D3 { double x = 0, y = 0, z = 0; };
struct DQ { double x = 0, y = 0, z = 0, w = 1; };
using DM = std::array<double, 16>;  // row-major

DM identity() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }
DM mul(const DM& a, const DM& b) {
  DM r{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) r[i * 4 + j] += a[i * 4 + k] * b[k * 4 + j];
  return r;
}
D3 transformPoint(const DM& m, D3 p) {
  return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
          m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
}
DM trsMatrix(D3 t, DQ q, D3 s) {
  double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  q = {q.x / n, q.y / n, q.z / n, q.w / n};
  DM r = {1 - 2 * (q.y * q.y + q.z * q.z), 2 * (q.x * q.y - q.w * q.z), 2 * (q.x * q.z + q.w * q.y), t.x,
          2 * (q.x * q.y + q.w * q.z), 1 - 2 * (q.x * q.x + q.z * q.z), 2 * (q.y * q.z - q.w * q.x), t.y,
          2 * (q.x * q.z - q.w * q.y), 2 * (q.y * q.z + q.w * q.x), 1 - 2 * (q.x * q.x + q.y * q.y), t.z,
          0, 0, 0, 1};
  for (int row = 0; row < 3; ++row) { r[row * 4] *= s.x; r[row * 4 + 1] *= s.y; r[row * 4 + 2] *= s.z; }
  return r;
}
DQ slerpD(DQ a, DQ b, double t) {
  double d = a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
  if (d < 0) { b = {-b.x, -b.y, -b.z, -b.w}; d = -d; }
  double wa = 1 - t, wb = t;
  if (d < 0.9999999) {
    double th = std::acos(d);
    wa = std::sin((1 - t) * th) / std::sin(th);
    wb = std::sin(t * th) / std::sin(th);
  }
  DQ q{wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z, wa * a.w + wb * b.w};
  double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
  return {q.x / n, q.y / n, q.z / n, q.w / n};
}

/// The raw glTF file, read by tinygltf, with accessors decoded naively (float or unsigned ints).
struct RawGltf {
  tinygltf::Model model;
  explicit RawGltf(const std::string& path) {
    tinygltf::TinyGLTF loader;
    std::string err, warn;
    bool ok = path.size() > 4 && path.substr(path.size() - 4) == ".glb"
                  ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                  : loader.LoadASCIIFromFile(&model, &err, &warn, path);
    EXPECT_TRUE(ok) << err;
  }
  std::vector<double> values(int accessor) const {
    const auto& a = model.accessors.at(accessor);
    const auto& v = model.bufferViews.at(a.bufferView);
    int n = tinygltf::GetNumComponentsInType(a.type);
    int size = tinygltf::GetComponentSizeInBytes(a.componentType);
    size_t stride = v.byteStride ? v.byteStride : static_cast<size_t>(n * size);
    const unsigned char* base = model.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset;
    std::vector<double> out;
    for (size_t i = 0; i < a.count; ++i)
      for (int c = 0; c < n; ++c) {
        const unsigned char* p = base + i * stride + c * size;
        if (a.componentType == TINYGLTF_COMPONENT_TYPE_FLOAT) { float f; std::memcpy(&f, p, 4); out.push_back(f); }
        else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) { uint16_t u; std::memcpy(&u, p, 2); out.push_back(u); }
        else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) out.push_back(*p);
        else ADD_FAILURE() << "component type " << a.componentType << " not handled by the test";
      }
    return out;
  }
  /// Sampler output at time t (LINEAR or CUBICSPLINE, spec Appendix C), `n` components, no normalisation.
  std::vector<double> sample(const tinygltf::AnimationSampler& s, double t, int n) const {
    std::vector<double> in = values(s.input), out = values(s.output);
    bool cubic = s.interpolation == "CUBICSPLINE";
    auto v = [&](size_t k, int e, int c) { return out[((cubic ? 3 * k + e : k)) * n + c]; };
    int val = cubic ? 1 : 0;
    std::vector<double> r(n);
    size_t k = 0;
    while (k + 1 < in.size() && in[k + 1] <= t) ++k;
    if (t <= in.front() || k + 1 >= in.size()) {
      size_t key = t <= in.front() ? 0 : in.size() - 1;
      for (int c = 0; c < n; ++c) r[c] = v(key, val, c);
      return r;
    }
    double td = in[k + 1] - in[k], u = (t - in[k]) / td;
    for (int c = 0; c < n; ++c) {
      if (s.interpolation == "STEP") r[c] = v(k, 0, c);
      else if (!cubic) r[c] = v(k, 0, c) * (1 - u) + v(k + 1, 0, c) * u;
      else
        r[c] = (2 * u * u * u - 3 * u * u + 1) * v(k, 1, c) + (u * u * u - 2 * u * u + u) * td * v(k, 2, c) +
               (-2 * u * u * u + 3 * u * u) * v(k + 1, 1, c) + (u * u * u - u * u) * td * v(k + 1, 0, c);
    }
    return r;
  }
  /// Local transform of node n at time t under animation `anim`.
  DM local(int n, double t, int anim) const {
    const auto& node = model.nodes[n];
    if (node.matrix.size() == 16) {
      DM m;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) m[r * 4 + c] = node.matrix[c * 4 + r];
      return m;
    }
    D3 tr = node.translation.size() == 3 ? D3{node.translation[0], node.translation[1], node.translation[2]} : D3{};
    D3 sc = node.scale.size() == 3 ? D3{node.scale[0], node.scale[1], node.scale[2]} : D3{1, 1, 1};
    DQ q = node.rotation.size() == 4 ? DQ{node.rotation[0], node.rotation[1], node.rotation[2], node.rotation[3]} : DQ{};
    if (anim >= 0)
      for (const auto& ch : model.animations[anim].channels) {
        if (ch.target_node != n) continue;
        const auto& s = model.animations[anim].samplers[ch.sampler];
        if (ch.target_path == "rotation") {
          if (s.interpolation == "LINEAR") {  // slerp between the two keys
            std::vector<double> in = values(s.input), out = values(s.output);
            size_t k = 0;
            while (k + 1 < in.size() && in[k + 1] <= t) ++k;
            auto key = [&](size_t i) { return DQ{out[4 * i], out[4 * i + 1], out[4 * i + 2], out[4 * i + 3]}; };
            q = k + 1 >= in.size() || t <= in.front() ? key(t <= in.front() ? 0 : k) : slerpD(key(k), key(k + 1), (t - in[k]) / (in[k + 1] - in[k]));
          } else {
            auto r = sample(s, t, 4);
            q = {r[0], r[1], r[2], r[3]};
          }
        } else if (ch.target_path == "translation" || ch.target_path == "scale") {
          auto r = sample(s, t, 3);
          (ch.target_path == "translation" ? tr : sc) = {r[0], r[1], r[2]};
        }
      }
    return trsMatrix(tr, q, sc);
  }
  int parentOf(int n) const {
    for (size_t p = 0; p < model.nodes.size(); ++p)
      for (int c : model.nodes[p].children) if (c == n) return static_cast<int>(p);
    return -1;
  }
  DM world(int n, double t, int anim) const {
    DM m = local(n, t, anim);
    for (int p = parentOf(n); p >= 0; p = parentOf(p)) m = mul(local(p, t, anim), m);
    return m;
  }
  /// Skinned world position of vertex v of primitive 0 of the mesh on node `meshNode` (spec, Skins).
  D3 skinned(int meshNode, size_t v, double t) const {
    const auto& prim = model.meshes[model.nodes[meshNode].mesh].primitives[0];
    const auto& skin = model.skins[model.nodes[meshNode].skin];
    std::vector<double> pos = values(prim.attributes.at("POSITION")), joints = values(prim.attributes.at("JOINTS_0")),
                        weights = values(prim.attributes.at("WEIGHTS_0")), ibm = values(skin.inverseBindMatrices);
    D3 p{pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]}, sum{};
    for (int k = 0; k < 4; ++k) {
      double w = weights[4 * v + k];
      if (w == 0) continue;
      int j = static_cast<int>(joints[4 * v + k]);
      DM inv;
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) inv[r * 4 + c] = ibm[16 * j + c * 4 + r];
      D3 q = transformPoint(mul(world(skin.joints[j], t, 0), inv), p);
      sum = {sum.x + w * q.x, sum.y + w * q.y, sum.z + w * q.z};
    }
    return sum;
  }
};

double gap(Vec3 a, D3 b) { return std::sqrt((a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z)); }

/// Largest extent of the rest mesh: the "model size" tolerances are relative to.
float modelSize(const Scene& s, uint32_t o) {
  Vec3 lo(1e30f), hi(-1e30f);
  for (Vec3 p : s.meshes[s.objects[o].mesh].positions) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  return std::max(hi.x - lo.x, std::max(hi.y - lo.y, hi.z - lo.z));
}

Scene quietLoad(const std::string& path, SceneLoadOptions options = {}) {
  options.warn = [](const std::string&) {};
  return loadScene(path, options);
}

/// World position of every vertex of object o at time t.
std::vector<Vec3> worldPositions(const Scene& s, uint32_t o, float t) {
  Mat4 m = s.evaluate(t, 8, 8).objectToWorld[o];
  std::vector<Vec3> p = s.objectPositions(o, t);
  for (Vec3& v : p) v = m.point(v);
  return p;
}

// ---------------------------------------------------------------------------------------------

TEST(GltfSkin, SimpleSkinMatchesTheHandDerivedBend) {
  Scene s = quietLoad(test::sharedData("gltf/SimpleSkin/SimpleSkin.gltf"));
  ASSERT_EQ(s.objects.size(), 1u);
  ASSERT_EQ(s.objects[0].deformer.kind, Deformer::Kind::Skin);
  // Vertex i sits at (+-0.5, 0.5 * (i / 2)); joint 1 pivots about (0, 1) by the file's rotation
  // about z, with weight w1 = (i / 2) / 4 (0, .25, .5, .75, 1), and joint 0 stays put.
  double keyAngle = 2 * std::atan2(0.383, 0.924);  // key 1 (t = 0.5 s), and 90 degrees at keys 2-3
  struct Case { float t; double angle; };
  for (Case c : {Case{0.25f, keyAngle / 2}, Case{0.5f, keyAngle}, Case{1.25f, kPi / 2}, Case{0.f, 0.}}) {
    std::vector<Vec3> p = worldPositions(s, 0, c.t);
    ASSERT_EQ(p.size(), 10u);
    for (size_t i = 0; i < 10; ++i) {
      double x = (i % 2) ? 0.5 : -0.5, y = 0.5 * (i / 2), w1 = (i / 2) / 4.0;
      double rx = std::cos(c.angle) * x - std::sin(c.angle) * (y - 1), ry = std::sin(c.angle) * x + std::cos(c.angle) * (y - 1) + 1;
      D3 expected{(1 - w1) * x + w1 * rx, (1 - w1) * y + w1 * ry, 0};
      EXPECT_LT(gap(p[i], expected), 1e-4 * 2) << "vertex " << i << " at t = " << c.t;
    }
  }
}

TEST(GltfSkin, RiggedSimpleMatchesTheSpecFormula) {
  std::string path = test::sharedData("gltf/RiggedSimple/RiggedSimple.glb");
  if (!test::haveSharedData("gltf/RiggedSimple/RiggedSimple.glb")) GTEST_SKIP() << "no RiggedSimple";
  Scene s = quietLoad(path);
  RawGltf raw(path);
  ASSERT_EQ(s.objects.size(), 1u);
  int meshNode = 2;  // "Cylinder"
  ASSERT_EQ(raw.model.nodes[meshNode].skin, 0);
  float size = modelSize(s, 0);
  double worst = 0;
  bool moved = false;
  for (float t : {0.f, 0.4f, 1.1f, 2.3f, 3.9f}) {
    std::vector<Vec3> p = worldPositions(s, 0, t);
    for (size_t v = 0; v < p.size(); v += 7) {
      D3 e = raw.skinned(meshNode, v, t);
      worst = std::max(worst, gap(p[v], e));
      if (t > 0 && gap(worldPositions(s, 0, 0)[v], e) > 0.05 * size) moved = true;
    }
  }
  EXPECT_LT(worst, 1e-4 * size);
  EXPECT_TRUE(moved) << "the animation should bend the cylinder";
}

TEST(GltfSkin, CesiumManWalksAsTheSpecFormulaSays) {
  // 19 joints under nested animated levels: checks the hierarchy is evaluated exactly at t.
  const char* file = "gltf/CesiumMan/CesiumMan.glb";
  if (!test::haveSharedData(file)) GTEST_SKIP() << "../shared/data has no CesiumMan";
  Scene s = quietLoad(test::sharedData(file));
  RawGltf raw(test::sharedData(file));
  int meshNode = -1;
  for (size_t n = 0; n < raw.model.nodes.size(); ++n) if (raw.model.nodes[n].skin >= 0) meshNode = static_cast<int>(n);
  ASSERT_GE(meshNode, 0);
  float size = modelSize(s, 0);
  for (float t : {0.1f, 0.77f, 1.43f}) {
    std::vector<Vec3> p = worldPositions(s, 0, t);
    for (size_t v = 0; v < p.size(); v += 97) ASSERT_LT(gap(p[v], raw.skinned(meshNode, v, t)), 1e-4 * size) << "vertex " << v << " t " << t;
  }
}

TEST(GltfMorph, AnimatedMorphCubeBlendsTargetsByTheSampledWeights) {
  std::string path = test::sharedData("gltf/AnimatedMorphCube/AnimatedMorphCube.glb");
  if (!test::haveSharedData("gltf/AnimatedMorphCube/AnimatedMorphCube.glb")) GTEST_SKIP() << "no AnimatedMorphCube";
  Scene s = quietLoad(path);
  RawGltf raw(path);
  ASSERT_EQ(s.objects[0].deformer.kind, Deformer::Kind::Morph);
  const auto& prim = raw.model.meshes[0].primitives[0];
  const auto& sampler = raw.model.animations[0].samplers[raw.model.animations[0].channels[0].sampler];
  std::vector<double> rest = raw.values(prim.attributes.at("POSITION"));
  std::vector<double> restN = raw.values(prim.attributes.at("NORMAL"));
  float size = modelSize(s, 0);
  for (float t : {0.f, 0.3f, 1.f, 1.7f, 2.2f}) {
    std::vector<double> w = raw.sample(sampler, t, 2);
    std::vector<Vec3> p = s.objectPositions(0, t), n = s.objectNormals(0, t);
    for (size_t v = 0; v < p.size(); ++v) {
      D3 e{rest[3 * v], rest[3 * v + 1], rest[3 * v + 2]}, en{restN[3 * v], restN[3 * v + 1], restN[3 * v + 2]};
      for (int k = 0; k < 2; ++k) {
        std::vector<double> d = raw.values(prim.targets[k].at("POSITION")), dn = raw.values(prim.targets[k].at("NORMAL"));
        e = {e.x + w[k] * d[3 * v], e.y + w[k] * d[3 * v + 1], e.z + w[k] * d[3 * v + 2]};
        en = {en.x + w[k] * dn[3 * v], en.y + w[k] * dn[3 * v + 1], en.z + w[k] * dn[3 * v + 2]};
      }
      ASSERT_LT(gap(p[v], e), 1e-4 * size) << "vertex " << v << " t " << t;
      double len = std::sqrt(en.x * en.x + en.y * en.y + en.z * en.z);
      ASSERT_LT(gap(n[v], {en.x / len, en.y / len, en.z / len}), 1e-4) << "normal " << v << " t " << t;
    }
  }
}

TEST(GltfMorph, MorphPrimitivesTestUsesDefaultWeights) {
  std::string path = test::sharedData("gltf/MorphPrimitivesTest/MorphPrimitivesTest.glb");
  if (!test::haveSharedData("gltf/MorphPrimitivesTest/MorphPrimitivesTest.glb")) GTEST_SKIP() << "no MorphPrimitivesTest";
  Scene s = quietLoad(path);
  RawGltf raw(path);
  // Its mesh has default weights (no animation): positions = rest + sum w_i * delta_i for every primitive.
  int meshNode = -1;
  for (size_t n = 0; n < raw.model.nodes.size(); ++n) if (raw.model.nodes[n].mesh >= 0) meshNode = static_cast<int>(n);
  ASSERT_GE(meshNode, 0);
  const auto& mesh = raw.model.meshes[raw.model.nodes[meshNode].mesh];
  std::vector<double> w(mesh.weights.begin(), mesh.weights.end());
  if (!raw.model.nodes[meshNode].weights.empty()) w.assign(raw.model.nodes[meshNode].weights.begin(), raw.model.nodes[meshNode].weights.end());
  ASSERT_EQ(s.objects.size(), mesh.primitives.size());
  for (size_t o = 0; o < s.objects.size(); ++o) {
    const auto& prim = mesh.primitives[o];
    std::vector<double> rest = raw.values(prim.attributes.at("POSITION"));
    std::vector<Vec3> p = s.objectPositions(static_cast<uint32_t>(o), 0.5f);
    for (size_t v = 0; v < p.size(); ++v) {
      D3 e{rest[3 * v], rest[3 * v + 1], rest[3 * v + 2]};
      for (size_t k = 0; k < prim.targets.size() && k < w.size(); ++k) {
        std::vector<double> d = raw.values(prim.targets[k].at("POSITION"));
        e = {e.x + w[k] * d[3 * v], e.y + w[k] * d[3 * v + 1], e.z + w[k] * d[3 * v + 2]};
      }
      ASSERT_LT(gap(p[v], e), 1e-4 * modelSize(s, static_cast<uint32_t>(o))) << "primitive " << o << " vertex " << v;
    }
  }
}

TEST(GltfAnimation, InterpolationTestClipsFollowTheirSamplersExactly) {
  std::string path = test::sharedData("gltf/InterpolationTest/InterpolationTest.glb");
  RawGltf raw(path);
  int checkedCubic = 0;
  for (size_t a = 0; a < raw.model.animations.size(); ++a) {
    const auto& clip = raw.model.animations[a];
    Scene s = quietLoad(path, {.animation = std::to_string(a)});
    int node = clip.channels[0].target_node;
    checkedCubic += clip.samplers[clip.channels[0].sampler].interpolation == "CUBICSPLINE";
    // The object on that node: the only one that moves in this clip.
    int object = -1;
    for (size_t o = 0; o < s.objects.size(); ++o)
      if (s.nodes[s.objects[o].node].name == raw.model.nodes[node].name) object = static_cast<int>(o);
    ASSERT_GE(object, 0) << clip.name;
    float end = s.animationEndTime();
    for (int i = 0; i <= 20; ++i) {
      float t = end * i / 20.f + 0.013f;
      Mat4 got = s.evaluate(t, 8, 8).objectToWorld[object];
      DM want = raw.world(node, t, static_cast<int>(a));
      for (int e = 0; e < 12; ++e) ASSERT_NEAR(got.m[e], want[e], 1e-4) << clip.name << " t " << t << " element " << e;
    }
    // Every other object is motionless in this clip: the clips do not all play at once.
    for (size_t o = 0; o < s.objects.size(); ++o)
      if (static_cast<int>(o) != object) EXPECT_EQ(s.evaluate(0, 8, 8).objectToWorld[o], s.evaluate(end * 0.5f, 8, 8).objectToWorld[o]);
  }
  EXPECT_EQ(checkedCubic, 3) << "InterpolationTest has three CUBICSPLINE clips";
}

TEST(GltfAnimation, ClipChoiceAndFrameCountFromDurationAndFps) {
  std::string path = test::sharedData("gltf/InterpolationTest/InterpolationTest.glb");
  std::vector<std::string> notices;
  Scene first = loadScene(path, {.warn = [&](const std::string& l) { notices.push_back(l); }});
  ASSERT_EQ(notices.size(), 1u);
  EXPECT_NE(notices[0].find("playing animation 0 'Step Scale'"), std::string::npos) << notices[0];
  EXPECT_EQ(notices[0].rfind(path + ": ", 0), 0u);
  Scene byName = quietLoad(path, {.animation = "CubicSpline Rotation", .fps = 30});
  float duration = byName.animationEndTime();
  EXPECT_GT(duration, 0);
  EXPECT_EQ(byName.fps, 30);
  EXPECT_EQ(byName.frameCount, static_cast<int>(std::ceil(duration * 30 - 1e-3)) + 1);
  EXPECT_EQ(first.frameCount, static_cast<int>(std::ceil(first.animationEndTime() * 24 - 1e-3)) + 1);
  std::string what;
  try { quietLoad(path, {.animation = "Walk"}); } catch (const Error& e) { what = e.what(); }
  EXPECT_NE(what.find("--animation Walk: no such clip"), std::string::npos) << what;
  EXPECT_NE(what.find("'CubicSpline Rotation'"), std::string::npos) << what;
}

TEST(GltfAnimation, DeformersAndNodesSurviveSerialisation) {
  for (const char* file : {"gltf/SimpleSkin/SimpleSkin.gltf", "gltf/InterpolationTest/InterpolationTest.glb"}) {
    Scene s = quietLoad(test::sharedData(file));
    Scene back = sceneFromJson(sceneToJson(s, true), "", "copy.json");
    ASSERT_EQ(back.nodes.size(), s.nodes.size());
    for (float t : {0.f, 0.3f, 0.77f, 1.4f}) {
      FrameState a = s.evaluate(t, 16, 16), b = back.evaluate(t, 16, 16);
      EXPECT_EQ(a.objectToWorld, b.objectToWorld) << file;
      EXPECT_EQ(a.camera.cameraToWorld, b.camera.cameraToWorld) << file;
      for (uint32_t o = 0; o < s.objects.size(); ++o) {
        std::vector<Vec3> p = s.objectPositions(o, t), q = back.objectPositions(o, t);
        ASSERT_EQ(p.size(), q.size());
        for (size_t v = 0; v < p.size(); ++v) ASSERT_EQ(gap(p[v], {q[v].x, q[v].y, q[v].z}), 0) << file;
      }
    }
  }
}

TEST(GltfAnimation, RenderTakesAnimationAndFps) {
  std::string path = test::sharedData("gltf/InterpolationTest/InterpolationTest.glb");
  std::string out = test::scratchDir("cli") + "/seq";
  auto r = test::runCli("render '" + path + "' --animation 'CubicSpline Rotation' --fps 10 --width 8 --height 8 --quiet --out " + out);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(r.output.find("playing animation"), std::string::npos) << "a chosen clip needs no notice: " << r.output;
  json m = json::parse(std::ifstream(out + "/manifest.json"));
  EXPECT_EQ(m["fps"].get<float>(), 10.f);
  Scene s = quietLoad(path, {.animation = "CubicSpline Rotation", .fps = 10});
  EXPECT_EQ(m["frames"].size(), static_cast<size_t>(s.frameCount));
  test::expectCleanFailure("render checker --animation 2 --frames 0:1 --width 8 --height 8 --quiet --out " + out,
                           {"--animation applies to glTF files only"});
  Scene builtin = loadScene("checker", {.fps = 48});
  Scene normal = loadScene("checker");
  EXPECT_EQ(builtin.frameCount, static_cast<int>(std::ceil((normal.frameCount - 1) / normal.fps * 48 - 1e-3)) + 1);
}

TEST(SceneJsonNodes, DocumentedHierarchyExampleEvaluatesExactly) {
  // The example of docs/SCENES.md: a root turning 90 degrees about z by a cubic spline with zero tangents.
  json j = json::parse(R"({
    "meshes": [{"generator": "box"}],
    "objects": [{"mesh": 0, "node": 1}],
    "camera": {"node": 1, "fovY": 40},
    "nodes": [{"name": "root", "parent": -1, "translation": [0, 1, 0], "rotationSampler": 0},
              {"name": "arm", "parent": 0, "matrix": [1,0,0,0, 0,1,0,1, 0,0,1,0, 0,0,0,1]}],
    "samplers": [{"interpolation": "cubicspline", "components": 4, "times": [0, 1],
                  "values": [0,0,0,0, 0,0,0,1, 0,0,0,0,  0,0,0,0, 0,0,0.7071,0.7071, 0,0,0,0]}]})");
  Scene s = sceneFromJson(j, "", "doc.json");
  for (float t : {0.f, 0.25f, 0.5f, 1.f}) {
    double u = t, h = -2 * u * u * u + 3 * u * u;  // Hermite weight of the second key (zero tangents)
    double qz = h * 0.7071, qw = (1 - h) + h * 0.7071, n = std::hypot(qz, qw), angle = 2 * std::atan2(qz / n, qw / n);
    // The arm's origin: root translation + R(angle) (0, 1, 0).
    Vec3 origin = s.evaluate(t, 8, 8).objectToWorld[0].point({0, 0, 0});
    EXPECT_NEAR(origin.x, -std::sin(angle), 1e-5) << t;
    EXPECT_NEAR(origin.y, 1 + std::cos(angle), 1e-5) << t;
    EXPECT_NEAR(s.evaluate(t, 8, 8).camera.eye.x, origin.x, 1e-6);
  }
}

// ---------------------------------------------------------------------------------------------
// Malformed files: one error line naming the file, the field and the value; exit code 1.

/// SimpleSkin.gltf as JSON, to be broken by each test and written to a scratch file.
json simpleSkin() {
  std::ifstream in(test::sharedData("gltf/SimpleSkin/SimpleSkin.gltf"));
  return json::parse(in);
}

std::string writeGltf(const json& j, const std::string& name) {
  std::string path = test::scratchDir("broken") + "/" + name + ".gltf";
  std::ofstream(path) << j.dump(1);
  return path;
}

std::string renderArgs(const std::string& path) {
  return "render '" + path + "' --frames 0:1 --width 8 --height 8 --quiet --out '" + path + "-out'";
}

TEST(GltfAnimation, IgnoredFeaturesAreNamedOncePerFile) {
  json j = simpleSkin();
  j["materials"] = json::array({{{"name", "skin"}, {"normalTexture", {{"index", 0}}}, {"alphaMode", "BLEND"},
                                 {"extensions", {{"KHR_materials_volume", {{"thicknessFactor", 1}}}}}},
                                {{"name", "other"}, {"extensions", {{"KHR_materials_volume", json::object()}}}}});
  j["textures"] = json::array({json::object()});
  j["extensionsUsed"] = json::array({"KHR_materials_volume", "EXT_mesh_gpu_instancing"});
  j["meshes"][0]["primitives"][0]["material"] = 0;
  j["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = 1;  // any VEC3 accessor will not do, but it is never read
  std::string path = writeGltf(j, "features");
  std::vector<std::string> notices;
  loadScene(path, {.warn = [&](const std::string& l) { notices.push_back(l); }});
  std::string all;
  for (const std::string& n : notices) {
    EXPECT_EQ(n.rfind(path + ": ", 0), 0u) << n;
    all += n + "\n";
  }
  // One line per feature, naming where it occurs.
  for (const char* expected : {": normal texture ignored (materials[0] 'skin')\n", ": alphaMode BLEND ignored, rendered opaque (materials[0] 'skin')\n",
                               ": KHR_materials_volume ignored (materials[0] 'skin', materials[1] 'other')\n",
                               ": extension EXT_mesh_gpu_instancing ignored\n",
                               ": attribute TEXCOORD_1 ignored (meshes[0].primitives[0])\n", ": playing animation 0"})
    EXPECT_NE(all.find(expected), std::string::npos) << "missing '" << expected << "' in:\n" << all;
  EXPECT_EQ(notices.size(), 6u) << all;
}

TEST(GltfAnimation, SparseAccessorSubstitutesItsElements) {
  json j = simpleSkin();
  // A buffer holding one uint16 index (9, padded to 4 bytes) and one VEC3 (7, 8, 9).
  j["buffers"].push_back({{"uri", "data:application/octet-stream;base64,CQAAAAAA4EAAAABBAAAQQQ=="}, {"byteLength", 16}});
  int buffer = static_cast<int>(j["buffers"].size()) - 1, views = static_cast<int>(j["bufferViews"].size());
  j["bufferViews"].push_back({{"buffer", buffer}, {"byteOffset", 0}, {"byteLength", 4}});
  j["bufferViews"].push_back({{"buffer", buffer}, {"byteOffset", 4}, {"byteLength", 12}});
  j["accessors"][1]["sparse"] = {{"count", 1},
                                 {"indices", {{"bufferView", views}, {"componentType", 5123}}},
                                 {"values", {{"bufferView", views + 1}}}};
  Scene s = quietLoad(writeGltf(j, "sparse"));
  const std::vector<Vec3>& p = s.meshes[0].positions;
  EXPECT_EQ(p[9].x, 7); EXPECT_EQ(p[9].y, 8); EXPECT_EQ(p[9].z, 9);
  EXPECT_EQ(p[8].x, -0.5f); EXPECT_EQ(p[8].y, 2);  // the others keep their dense values
  j["accessors"][1]["sparse"]["count"] = 11;       // more substitutions than elements
  std::string path = writeGltf(j, "sparse-count");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "accessors[1].sparse.count", "11"});
}

TEST(GltfAnimation, LightOnAnAnimatedNodeFollowsItExactly) {
  json j = simpleSkin();
  // A point light one unit along x from joint 1, which turns about z around (0, 1, 0).
  j["nodes"].push_back({{"translation", {1, 0, 0}}, {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
  j["nodes"][2]["children"] = json::array({3});
  j["extensions"] = {{"KHR_lights_punctual", {{"lights", json::array({{{"type", "point"}, {"intensity", 5}}})}}}};
  j["extensionsUsed"] = json::array({"KHR_lights_punctual"});
  Scene s = quietLoad(writeGltf(j, "light"));
  ASSERT_EQ(s.lights.size(), 1u);
  Vec3 at0 = s.evaluate(0, 8, 8).lights[0].position, at90 = s.evaluate(1.25f, 8, 8).lights[0].position;
  EXPECT_NEAR(at0.x, 1, 1e-5); EXPECT_NEAR(at0.y, 1, 1e-5);
  EXPECT_NEAR(at90.x, 0, 1e-3); EXPECT_NEAR(at90.y, 2, 1e-3);  // the file's 90-degree key is (0, 0, .707, .707)
  EXPECT_FLOAT_EQ(s.evaluate(0, 8, 8).lights[0].radiance.x, 5);
}

TEST(GltfHardening, BufferViewOverflowIsCleanFailure) {
  json j = simpleSkin();
  j["bufferViews"][1]["byteOffset"] = uint64_t{18446744073709551600u};  // offset + length would wrap around
  std::string path = writeGltf(j, "view-offset");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "bufferViews[1].byteOffset", "18446744073709551600"});
  j = simpleSkin();
  j["bufferViews"][1]["byteOffset"] = 16;
  j["bufferViews"][1]["byteLength"] = 4294967295u;
  path = writeGltf(j, "view-length");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "bufferViews[1]", "4294967295"});
}

TEST(GltfHardening, HugeAccessorCountIsCleanFailure) {
  json j = simpleSkin();
  j["accessors"][1]["count"] = uint64_t{4611686018427387904u};  // 2^62 elements of 12 bytes
  std::string path = writeGltf(j, "count");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "accessors[1].count", "4611686018427387904"});
  j["accessors"][1]["count"] = 1000;  // small enough to allocate, too many for its bufferView
  path = writeGltf(j, "count-fit");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "accessors[1].count", "1000"});
}

TEST(GltfHardening, SamplerOutputShorterThanInputIsCleanFailure) {
  json j = simpleSkin();
  j["accessors"][6]["count"] = 5;  // 12 key times, 5 rotations
  std::string path = writeGltf(j, "sampler");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "animations[0].samplers[0].output", "20 values"});
}

TEST(GltfHardening, NodeCycleIsCleanFailure) {
  json j = simpleSkin();
  j["nodes"][2]["children"] = json::array({1});  // 1 -> 2 -> 1
  std::string path = writeGltf(j, "cycle");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "nodes[", "cycle"});
}

TEST(GltfHardening, CorruptImageIsCleanFailure) {
  json j = simpleSkin();
  // A PNG signature followed by a header claiming 2^31 x 2^31 pixels and garbage.
  static const char header[] = "\0\0\0\x0dIHDR\x80\0\0\0\x80\0\0\0\x08\x06\0\0\0garbage";
  std::string png = "\x89PNG\r\n\x1a\n" + std::string(header, sizeof header - 1);  // embedded NULs: not strlen
  static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string encoded;
  for (size_t i = 0; i < png.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(png[i]) << 16;
    if (i + 1 < png.size()) v |= static_cast<uint8_t>(png[i + 1]) << 8;
    if (i + 2 < png.size()) v |= static_cast<uint8_t>(png[i + 2]);
    encoded += b64[(v >> 18) & 63];
    encoded += b64[(v >> 12) & 63];
    encoded += i + 1 < png.size() ? b64[(v >> 6) & 63] : '=';
    encoded += i + 2 < png.size() ? b64[v & 63] : '=';
  }
  j["images"] = json::array({{{"uri", "data:image/png;base64," + encoded}}});
  j["textures"] = json::array({{{"source", 0}}});
  j["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", {{"index", 0}}}}}}});
  j["meshes"][0]["primitives"][0]["material"] = 0;
  std::string path = writeGltf(j, "image");
  test::expectCleanFailure(renderArgs(path), {path + ": ", "images[0]"});
}

}  // namespace
}  // namespace pixtrace
