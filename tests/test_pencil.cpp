// Pencil tracing's local map (Section 3.3.2, Eq. 10-11) against an analytic answer: a
// reflection that reaches a plane at a known scale. The map must find the sample position
// that reaches a given point, report the plane's world area per square pixel (the density
// term of Eq. 2 for pencil-traced nodes), and refuse points on other surfaces.
#include <gtest/gtest.h>

#include "pixtrace/filter/pencil.h"
#include "pixtrace/filter/ray_tree.h"

using namespace pixtrace;

namespace {

constexpr int kSize = 16;
constexpr float kWorldPerPixel = 0.5f;  // the reflected plane's world units per pixel
constexpr float kPlaneSide = 1000.f;    // the plane's triangle legs (barycentric u, v scale)
constexpr uint32_t kMirror = 0, kPlane = 1;

Scene twoObjectScene() {
  Scene s;
  Mesh triangle;
  triangle.positions = {{0, 0, 0}, {kPlaneSide, 0, 0}, {0, kPlaneSide, 0}};
  triangle.triangles = {{0, 1, 2}};
  s.meshes = {triangle};
  s.materials.resize(1);
  s.objects.resize(2);  // the mirror and the plane share the mesh; both at rest
  return s;
}

// Every pixel's primary hit is the mirror; its reflection node (no beam matrix) reaches
// the plane at kWorldPerPixel times the sample's raster position.
GBufferFrame curvedReflection() {
  GBufferFrame g;
  g.allocate(kSize, kSize, 3, {0, 1});
  for (size_t i = 0; i < g.pixelCount(); ++i) {
    g.sampleX[i] = 0.25f + 0.5f * ((i * 7) % 5) / 5.f;  // jittered, as the renderer's samples are
    g.sampleY[i] = 0.25f + 0.5f * ((i * 3) % 7) / 7.f;
    float x = static_cast<float>(i % kSize) + g.sampleX[i], y = static_cast<float>(i / kSize) + g.sampleY[i];
    g.nodes[0].objectId[i] = kMirror;
    NodeLayer& r = g.nodes[kMirrorSlot];
    r.objectId[i] = kPlane;
    r.faceId[i] = 0;
    r.weight[i] = 0.5f;
    r.u[i] = kWorldPerPixel * x / kPlaneSide;
    r.v[i] = kWorldPerPixel * y / kPlaneSide;
  }
  return g;
}

FrameState restState(const Scene& scene) {
  FrameState state;
  state.objectToWorld.assign(scene.objects.size(), Mat4{});
  return state;
}

}  // namespace

TEST(Pencil, FindsTheSamplePositionThatReachesAPoint) {
  Scene scene = twoObjectScene();
  GBufferFrame g = curvedReflection();
  PencilMap map(g, restState(scene), FramePositions(scene, 0), true);
  ASSERT_TRUE(isCurveTraced(g, 5 * kSize + 5));
  PencilHit hit;
  Vec3 target{kWorldPerPixel * 10.3f, kWorldPerPixel * 7.6f, 0};
  ASSERT_TRUE(map.project(PencilPath::Reflection, target, kMirror, kPlane, 6.2f, 4.9f, hit));
  EXPECT_NEAR(hit.x, 10.3f, 1e-3f);
  EXPECT_NEAR(hit.y, 7.6f, 1e-3f);
}

TEST(Pencil, PixelAreaIsTheReachedSurfacesAreaPerSquarePixel) {
  Scene scene = twoObjectScene();
  GBufferFrame g = curvedReflection();
  PencilMap map(g, restState(scene), FramePositions(scene, 0), true);
  const float expected = kWorldPerPixel * kWorldPerPixel;
  EXPECT_NEAR(map.pixelArea(PencilPath::Reflection, 8 * kSize + 3), expected, 1e-3f * expected);
  PencilHit hit;
  ASSERT_TRUE(map.project(PencilPath::Reflection, {4.f, 4.f, 0}, kMirror, kPlane, 8.f, 8.f, hit));
  EXPECT_NEAR(hit.pixelArea, expected, 1e-3f * expected);
}

TEST(Pencil, RefusesPointsOnAnotherSurfaceOrAPathNoPixelTakes) {
  Scene scene = twoObjectScene();
  GBufferFrame g = curvedReflection();
  PencilMap map(g, restState(scene), FramePositions(scene, 0), true);
  PencilHit hit;
  EXPECT_FALSE(map.project(PencilPath::Reflection, {4.f, 4.f, 0}, kMirror, kMirror, 8.f, 8.f, hit));
  EXPECT_FALSE(map.reaches(PencilPath::Refraction, 0));
  EXPECT_FALSE(map.project(PencilPath::Refraction, {4.f, 4.f, 0}, kMirror, kPlane, 8.f, 8.f, hit));
}

TEST(Pencil, BeamTracedReflectionsAreNotPencilTraced) {
  GBufferFrame g = curvedReflection();
  g.matrices.push_back({OpticalMatrix::Kind::Mirror, Mat4{}, kMirror});
  g.nodes[kMirrorSlot].matrixId[0] = 0;
  EXPECT_TRUE(isBeamTraced(g, 0));
  EXPECT_FALSE(isCurveTraced(g, 0));
  EXPECT_TRUE(isCurveTraced(g, 1));
  EXPECT_TRUE(isTracedSeparately(g, 0, kMirrorSlot));
  EXPECT_TRUE(isTracedSeparately(g, 1, kMirrorSlot));
}

// A glass sphere's refraction chain (slot 2 the back surface inside, slot 6 the backdrop
// behind) with an internal reflection (slot 5) off the back surface: the chain's colour,
// which the pencil-traced leaf carries, leaves that reflection to ride with the glass.
TEST(Pencil, InternalReflectionsAreNotPartOfTheRefractionChain) {
  GBufferFrame g;
  g.allocate(1, 1, 15, {0, 1, 2, 5, 6, 12});
  auto put = [&](uint32_t slot, float weight, float radiance) {
    g.nodes[slot].objectId[0] = kPlane;
    if (slot != 0) g.nodes[slot].weight[0] = weight;  // slot 0 holds none: its weight is 1
    g.nodes[slot].r[0] = g.nodes[slot].g[0] = g.nodes[slot].b[0] = radiance;
  };
  put(0, 1.f, 0.01f);   // the glass's front surface
  put(2, 0.9f, 0.02f);  // its back surface, from inside
  put(5, 0.1f, 0.3f);   // the internal reflection there
  put(12, 0.08f, 0.5f); // what that reflection reaches after leaving the glass
  put(6, 0.8f, 0.6f);   // the backdrop: the chain's leaf
  ASSERT_EQ(refractionLeaf(g, 0), 6u);
  EXPECT_NEAR(refractionChainColour(g, 0).x, 0.9f * 0.02f + 0.8f * 0.6f, 1e-6f);
  EXPECT_NEAR(subtreeColour(g, 0, kRefractionSlot).x - refractionChainColour(g, 0).x, 0.1f * 0.3f + 0.08f * 0.5f, 1e-6f);
}
