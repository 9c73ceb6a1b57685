// Render stage: ray queries against analytic answers, the G-buffer ray tree, shadow bits,
// jitter stratification, thread-count determinism and reference convergence.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "pixtrace/render/embree_scene.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/shade/shading.h"
#include "pixtrace/scene/meshgen.h"
#include "pixtrace/scene/scene_io.h"

namespace pixtrace {
namespace {

TransformKey at(Vec3 translation, float time = 0) {
  TransformKey k;
  k.time = time;
  k.translation = translation;
  return k;
}

/// A unit sphere at (0,0,-5) and a 4x4 plane at y = -1 (moving to y = -2 at t = 1).
Scene analyticScene() {
  Scene s;
  s.name = "analytic";
  s.meshes = {makeUvSphere(1, 128, 256), makePlane(4, 4, 1, 1)};
  s.materials = {Material{}};
  Object sphere, plane;
  sphere.mesh = 0;
  sphere.motion.keys = {at({0, 0, -5})};
  plane.mesh = 1;
  plane.motion.keys = {at({0, -1, 0}, 0), at({0, -2, 0}, 1)};
  s.objects = {sphere, plane};
  return s;
}

TEST(RayScene, HitsMatchAnalyticGeometry) {
  Scene s = analyticScene();
  RayScene rays(s);
  rays.setFrame(s.evaluate(0, 8, 8));
  RayHit h = rays.intersect({0, 0, 0}, {0, 0, -1});
  ASSERT_TRUE(h.hit());
  EXPECT_EQ(h.object, 0u);
  EXPECT_NEAR(h.t, 4, 2e-3);  // the tessellated sphere lies within 1 - cos(pi/128) of the true one
  EXPECT_NEAR(h.geometricNormal.z, 1, 1e-3);
  // An oblique ray: the analytic distance to the unit sphere.
  Vec3 d = normalize(Vec3{0.1f, 0.05f, -1});
  float b = dot(d, Vec3{0, 0, -5}), c = 25 - 1;
  RayHit o = rays.intersect({0, 0, 0}, d);
  EXPECT_NEAR(o.t, b - std::sqrt(b * b - c), 2e-3);

  RayHit p = rays.intersect({0.3f, 1, 0.7f}, {0, -1, 0});
  ASSERT_TRUE(p.hit());
  EXPECT_EQ(p.object, 1u);
  EXPECT_NEAR(p.t, 2, 1e-5);
  EXPECT_LT(p.face, 2u);
  SurfacePoint sp = surfacePoint(s, 1, rays.objectPositions(1), rays.objectToWorld(1), p.face, p.u, p.v);
  EXPECT_NEAR(sp.position.x, 0.3f, 1e-5); EXPECT_NEAR(sp.position.y, -1, 1e-5); EXPECT_NEAR(sp.position.z, 0.7f, 1e-5);
  EXPECT_NEAR(sp.uv.x, 0.3f / 4 + 0.5f, 1e-5);  // makePlane's uv: s along +x, t along -z
  EXPECT_NEAR(sp.uv.y, 0.5f - 0.7f / 4, 1e-5);
  EXPECT_NEAR(std::abs(p.geometricNormal.y), 1, 1e-6);

  EXPECT_FALSE(rays.intersect({3, 0, 0}, {0, 0, -1}).hit());
  EXPECT_TRUE(rays.occluded({0, 0, 0}, {0, 0, -1}, 0, 10));
  EXPECT_FALSE(rays.occluded({0, 0, 0}, {0, 0, -1}, 0, 3.9f));

  rays.setFrame(s.evaluate(1, 8, 8));  // the plane has moved down by one unit
  EXPECT_NEAR(rays.intersect({0.3f, 1, 0.7f}, {0, -1, 0}).t, 3, 1e-5);
}

TEST(RayScene, DeformingObjectFollowsItsDeformer) {
  Scene s;
  s.meshes = {makePlane(4, 4, 64, 1)};
  s.materials = {Material{}};
  Object o;
  o.deformer.kind = Deformer::Kind::Wave;
  o.deformer.amplitude = 0.3f;
  o.deformer.wavelength = 2;
  o.deformer.speed = 1;
  s.objects = {o};
  RayScene rays(s);
  for (float t : {0.f, 0.4f, 1.1f}) {
    rays.setFrame(s.evaluate(t, 8, 8));
    float expected = o.deformer.apply({0.5f, 0, 0}, t).y;
    RayHit h = rays.intersect({0.5f, 2, 0}, {0, -1, 0});
    ASSERT_TRUE(h.hit());
    EXPECT_NEAR(2 - h.t, expected, 2e-3) << "t = " << t;  // 64 divisions: chord error below 2e-3
  }
}

/// A ground plane, a box hovering over its centre, one light straight above and one low to the side.
Scene shadowScene() {
  Scene s;
  s.name = "shadow-test";
  s.meshes = {makePlane(8, 8, 1, 1), makeBox(Vec3(0.5f))};
  s.materials = {Material{}};
  Object ground, blocker;
  ground.mesh = 0;
  blocker.mesh = 1;
  blocker.motion.keys = {at({0, 1, 0})};
  s.objects = {ground, blocker};
  Light above, side;
  above.position.keys = {{0.f, {0, 4, 0}}};
  above.intensity.keys = {{0.f, 16.f}};
  side.position.keys = {{0.f, {4, 2, 0}}};
  side.intensity.keys = {{0.f, 36.f}};
  s.lights = {above, side};
  s.camera.eye.keys = {{0.f, {0, 8, 6}}};
  s.camera.target.keys = {{0.f, {0, 0, 0}}};
  s.maxDepth = 1;
  return s;
}

/// The G-buffer pixel whose (unjittered) sample sees world point p.
size_t pixelOf(const FrameState& state, Vec3 p) {
  Vec3 r = state.camera.project(p);
  return static_cast<size_t>(std::floor(r.y)) * state.camera.width + static_cast<size_t>(std::floor(r.x));
}

TEST(Renderer, ShadowBitsOfPointsKnownShadowedAndLit) {
  Scene s = shadowScene();
  Renderer renderer(s);
  FrameState state = renderer.frameState(0, 64, 64);
  GBufferFrame f = renderer.renderGBuffer(state, JitterMode::None, 1);
  const NodeLayer& primary = f.nodes[0];
  // Straight under the box: hidden from the light above, seen by the low light at the side.
  size_t under = pixelOf(state, {0, 0, 0.45f});
  ASSERT_EQ(primary.objectId[under], 0u);
  EXPECT_EQ(primary.shadowBits[under], 0b10u);
  // Far from the box on the light side: both lights visible.
  size_t open = pixelOf(state, {2.5f, 0, 2.0f});
  ASSERT_EQ(primary.objectId[open], 0u);
  EXPECT_EQ(primary.shadowBits[open], 0b11u);
  // Behind the box as seen from the side light: only the light above.
  size_t behind = pixelOf(state, {-1.0f, 0, 0});
  ASSERT_EQ(primary.objectId[behind], 0u);
  EXPECT_EQ(primary.shadowBits[behind], 0b01u);
  EXPECT_GT(f.pixelColour(open).x, f.pixelColour(under).x);
  // Shading is the shared luminance function with exactly those bits.
  SurfacePoint sp = surfacePoint(s, 0, s.meshes[0].positions, state.objectToWorld[0], primary.faceId[open],
                                 primary.u[open], primary.v[open]);
  Vec3 expected = shadeDirect(s.materials[0], sp, state.camera.eye, state.lights, primary.shadowBits[open]);
  EXPECT_FLOAT_EQ(primary.r[open], expected.x);
}

TEST(Renderer, PrimaryNodesReprojectToTheirSamples) {
  Scene s = builtinScene("checker");
  Renderer renderer(s);
  FrameState state = renderer.frameState(5, 48, 40);
  GBufferFrame f = renderer.renderGBuffer(state, JitterMode::Halton, 3);
  ASSERT_EQ(f.nodes.size(), 1u);
  const NodeLayer& n = f.nodes[0];
  size_t hits = 0, misses = 0;
  for (int y = 0; y < f.height; ++y)
    for (int x = 0; x < f.width; ++x) {
      size_t i = static_cast<size_t>(y) * f.width + x;
      EXPECT_GE(f.sampleX[i], 0); EXPECT_LT(f.sampleX[i], 1);
      if (!n.present(i)) {
        ++misses;
        EXPECT_TRUE(std::isinf(n.z[i]));
        EXPECT_FLOAT_EQ(f.pixelColour(i).x, s.background.x);
        continue;
      }
      ++hits;
      // The object-space point, moved by X(t) and projected by S, lands on the jittered sample.
      Vec3 world = state.objectToWorld[n.objectId[i]].point(FramePositions(s, state.time).point(n.objectId[i], n.faceId[i], n.u[i], n.v[i]));
      Vec3 r = state.camera.project(world);
      EXPECT_NEAR(r.x, x + f.sampleX[i], 2e-3);
      EXPECT_NEAR(r.y, y + f.sampleY[i], 2e-3);
      EXPECT_NEAR(r.z, n.z[i], 1e-3 * n.z[i]);
      EXPECT_FLOAT_EQ(n.weightAt(i), 1);
      EXPECT_FLOAT_EQ(f.pixelColour(i).x, n.r[i]);  // depth 1: the pixel is the primary node
    }
  EXPECT_GT(hits, 0u);
  EXPECT_GT(misses, 0u);
}

TEST(Renderer, MirrorNodesCarryTheBeamMatrix) {
  Scene s = builtinScene("mirror");
  Renderer renderer(s);
  FrameState state = renderer.frameState(10, 48, 48);
  GBufferFrame f = renderer.renderGBuffer(state, JitterMode::Random, 7);
  ASSERT_EQ(f.nodes.size(), 7u);
  ASSERT_EQ(f.matrices.size(), 1u);
  const OpticalMatrix& m = f.matrices[0];
  EXPECT_EQ(m.kind, OpticalMatrix::Kind::Mirror);
  EXPECT_EQ(m.objectId, 0u);
  EXPECT_EQ(m.matrix, mirrorMatrix({0, 1, 0}, 0));  // the floor mirror is the plane y = 0
  size_t checked = 0;
  const NodeLayer &primary = f.nodes[0], &reflected = f.nodes[1];
  for (size_t i = 0; i < f.pixelCount(); ++i) {
    if (primary.objectId[i] != 0 || !reflected.present(i)) continue;
    EXPECT_FLOAT_EQ(reflected.weight[i], s.materials[0].mirror);
    EXPECT_EQ(reflected.matrixId[i], 0u);
    // Eq. 9: the mirror image M x of the reflected hit projects onto this pixel's sample.
    Vec3 world = state.objectToWorld[reflected.objectId[i]].point(
        FramePositions(s, state.time).point(reflected.objectId[i], reflected.faceId[i], reflected.u[i], reflected.v[i]));
    Vec3 r = state.camera.project(m.matrix.point(world));
    EXPECT_NEAR(r.x, i % f.width + f.sampleX[i], 5e-3);
    EXPECT_NEAR(r.y, i / f.width + f.sampleY[i], 5e-3);
    float colour = primary.r[i] * primary.weightAt(i) + reflected.r[i] * reflected.weight[i];
    for (uint32_t slot = 2; slot < 7; ++slot)
      if (f.hasSlot(slot) && f.nodes[slot].weight[i] > 0) colour += f.nodes[slot].r[i] * f.nodes[slot].weight[i];
    EXPECT_NEAR(f.pixelColour(i).x, colour, 1e-5);
    ++checked;
  }
  EXPECT_GT(checked, 100u);
}

TEST(Renderer, GlassRefractsIntoTheRefractionSlot) {
  Scene s = builtinScene("glass");
  Renderer renderer(s);
  FrameState state = renderer.frameState(0, 40, 40);
  GBufferFrame f = renderer.renderGBuffer(state, JitterMode::None, 1);
  uint32_t glass = 2;
  size_t centre = pixelOf(state, state.objectToWorld[glass].point({0, 0, 0}));  // a near-axial ray
  ASSERT_EQ(f.nodes[0].objectId[centre], glass);
  const NodeLayer& inside = f.nodes[refractionSlot(0)];
  EXPECT_EQ(inside.objectId[centre], glass) << "the refracted ray meets the sphere's back";
  EXPECT_EQ(nodeKindOf(refractionSlot(0)), NodeKind::Refraction);
  EXPECT_FLOAT_EQ(inside.weight[centre], 0.9f);
  EXPECT_NEAR(inside.z[centre], 1.6f, 0.05f) << "a near-axial chord is the diameter";
  const NodeLayer& out = f.nodes[refractionSlot(refractionSlot(0))];
  EXPECT_EQ(out.objectId[centre], 0u) << "and leaves towards the backdrop";
  EXPECT_NEAR(out.weight[centre], 0.81f, 1e-6);
  EXPECT_EQ(nodeKindOf(reflectionSlot(0)), NodeKind::Reflection);
  EXPECT_EQ(f.nodes[reflectionSlot(0)].matrixId[centre], kNone) << "a sphere is not a planar mirror";
}

TEST(Jitter, HaltonIsStratifiedOverFramesAndDecorrelatedOverPixels) {
  for (int p = 0; p < 50; ++p) {
    int px = p * 7, py = p * 13 + 1;
    int quarters[4] = {}, thirds[3] = {};
    for (int f = 0; f < 16; ++f) {
      Vec2 o = jitterOffset(JitterMode::Halton, 42, f, px, py);
      ASSERT_GE(o.x, 0); ASSERT_LT(o.x, 1); ASSERT_GE(o.y, 0); ASSERT_LT(o.y, 1);
      quarters[static_cast<int>(o.x * 4)]++;
      if (f < 9) thirds[static_cast<int>(o.y * 3)]++;
    }
    for (int q : quarters) EXPECT_EQ(q, 4) << "16 frames: 4 per quarter in x";
    for (int t : thirds) EXPECT_EQ(t, 3) << "9 frames: 3 per third in y";
  }
  // Before the per-pixel rotation, 12 frames hit each of the 4 x 3 strata exactly once.
  int cells[12] = {};
  for (int f = 0; f < 12; ++f) {
    Vec2 h = haltonPoint(f);
    cells[static_cast<int>(h.x * 4) + 4 * static_cast<int>(h.y * 3)]++;
  }
  for (int c : cells) EXPECT_EQ(c, 1);
  Vec2 a = jitterOffset(JitterMode::Halton, 42, 0, 10, 10), b = jitterOffset(JitterMode::Halton, 42, 0, 11, 10);
  EXPECT_GT(std::abs(a.x - b.x) + std::abs(a.y - b.y), 1e-3) << "neighbours must differ";
  Vec2 c = jitterOffset(JitterMode::None, 42, 5, 3, 3);
  EXPECT_EQ(c.x, 0.5f); EXPECT_EQ(c.y, 0.5f);
  // Random jitter is not stratified: over many pixels some quarter gets far from 4 of 16.
  int worst = 0;
  for (int p = 0; p < 50; ++p) {
    int q[4] = {};
    for (int f = 0; f < 16; ++f) q[static_cast<int>(jitterOffset(JitterMode::Random, 42, f, p, 0).x * 4)]++;
    for (int k : q) worst = std::max(worst, std::abs(k - 4));
  }
  EXPECT_GE(worst, 2);
}

bool sameFrame(const GBufferFrame& a, const GBufferFrame& b) {
  auto same = [](const auto& x, const auto& y) {
    // Unstored slots are empty vectors: memcmp must not see their null data pointers.
    return x.size() == y.size() && (x.empty() || std::memcmp(x.data(), y.data(), x.size() * sizeof(x[0])) == 0);
  };
  if (!same(a.r, b.r) || !same(a.g, b.g) || !same(a.b, b.b) || !same(a.sampleX, b.sampleX)) return false;
  if (a.nodes.size() != b.nodes.size() || a.matrices.size() != b.matrices.size()) return false;
  for (size_t s = 0; s < a.nodes.size(); ++s) {
    const NodeLayer &x = a.nodes[s], &y = b.nodes[s];
    if (!same(x.r, y.r) || !same(x.z, y.z) || !same(x.objectId, y.objectId) || !same(x.faceId, y.faceId) ||
        !same(x.u, y.u) || !same(x.v, y.v) || !same(x.shadowBits, y.shadowBits) ||
        !same(x.weight, y.weight) || !same(x.matrixId, y.matrixId))
      return false;
  }
  return true;
}

TEST(Renderer, BitIdenticalWhateverTheThreadCount) {
  for (const char* name : {"checker", "mirror", "wave-flag"}) {
    Scene s = builtinScene(name);
    auto render = [&](int threads) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      Renderer renderer(s);  // built under the limit too, so the BVH build is covered
      return renderer.renderGBuffer(renderer.frameState(7, 40, 36), JitterMode::Halton, 11);
    };
    GBufferFrame one = render(1), two = render(2);
    EXPECT_TRUE(sameFrame(one, two)) << name;
    GBufferFrame otherSeed = [&] {
      Renderer renderer(s);
      return renderer.renderGBuffer(renderer.frameState(7, 40, 36), JitterMode::Halton, 12);
    }();
    EXPECT_FALSE(sameFrame(one, otherSeed)) << "the seed must matter";
  }
}

double rmse(const Image& a, const Image& b) {
  double sum = 0;
  for (size_t i = 0; i < a.pixelCount(); ++i)
    for (int c = 0; c < 3; ++c) sum += std::pow(a.rgba[4 * i + c] - b.rgba[4 * i + c], 2);
  return std::sqrt(sum / (3.0 * a.pixelCount()));
}

TEST(Renderer, ReferenceConvergesAsSamplesGrow) {
  Scene s = builtinScene("checker");
  Renderer renderer(s);
  FrameState state = renderer.frameState(3, 48, 48);
  double previous = INFINITY;
  for (int n : {1, 4, 16}) {
    // Independent seeds, so the 4N render is not a superset of the N render.
    double error = rmse(renderer.renderReference(state, n, 100 + n), renderer.renderReference(state, 4 * n, 200 + n));
    EXPECT_LT(error, 0.8 * previous) << "N = " << n;
    previous = error;
  }
  EXPECT_GT(previous, 0) << "the images must differ at all";
  // Every sample traces at least its primary ray.
  RenderStats stats;
  Image ref = renderer.renderReference(state, 16, 5, &stats);
  EXPECT_GE(stats.rays, 16u * 48 * 48);
}

// Sum of |differences| between horizontally neighbouring pixels: how much an image changes across pixels.
double horizontalVariation(const Image& image) {
  double sum = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x + 1 < image.width; ++x)
      for (int c = 0; c < 3; ++c)
        sum += std::abs(image.rgba[4 * (static_cast<size_t>(y) * image.width + x + 1) + c] -
                        image.rgba[4 * (static_cast<size_t>(y) * image.width + x) + c]);
  return sum;
}

TEST(Renderer, AKernelReferenceWeighsTheNeighboursSamplesInWhateverTheThreadCount) {
  // The Fresnel pattern lies far above the pixel rate: a box per pixel aliases it into
  // pixel-to-pixel noise, a tent (2x2 pixels) averages each sample into its neighbours too
  // and smooths that away. Each tile splats into its own sums, added in tile order.
  Scene s = builtinScene("fresnel");
  auto render = [&](FilterKernel kernel, int threads) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    Renderer renderer(s);
    return renderer.renderReference(renderer.frameState(5, 40, 36), 16, 7, nullptr, kernel);
  };
  const Image box = render(FilterKernel::Box, 2), tent = render(FilterKernel::Tent, 2);
  EXPECT_EQ(render(FilterKernel::Tent, 1).rgba, tent.rgba) << "tile sums must be added in one order";
  EXPECT_EQ(render(FilterKernel::Gaussian, 1).rgba, render(FilterKernel::Gaussian, 2).rgba);
  EXPECT_LT(horizontalVariation(tent), 0.7 * horizontalVariation(box));  // measured 0.58
  // Normalised per pixel by the weight that reached it: the mean brightness stays.
  double boxMean = 0, tentMean = 0;
  for (size_t i = 0; i < box.pixelCount(); ++i) {
    boxMean += box.rgba[4 * i];
    tentMean += tent.rgba[4 * i];
  }
  EXPECT_NEAR(tentMean / boxMean, 1.0, 0.02);
}

}  // namespace
}  // namespace pixtrace
