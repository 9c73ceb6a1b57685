// The optional AOV set of G-buffer frames (albedo, N, Z, motion; docs/FORMAT.md): each AOV
// equals what the scene's exact data says it is, the filter ignores the channels, and `--aovs`
// on render stores them.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "pixtrace/core/image.h"
#include "pixtrace/gbuffer/gbuffer_io.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/meshgen.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace pixtrace {
namespace {

constexpr Vec3 kAlbedo{0.2f, 0.5f, 0.7f};
constexpr float kDepth = 5;
// The sphere's world displacement per frame at 24 fps: parallel to the image plane, so every
// point keeps its view depth and moves f * d / depth pixels on the screen.
constexpr Vec3 kStepPerFrame{0.1f, 0.05f, 0};

// A unit sphere kDepth in front of a static camera, moving by kStepPerFrame every frame.
Scene movingSphere() {
  Scene s;
  s.name = "moving-sphere";
  s.meshes = {makeUvSphere(1, 48, 96)};
  Material material;
  material.diffuse.colorA = kAlbedo;
  s.materials = {material};
  Object sphere;
  sphere.mesh = 0;
  TransformKey start, end;
  start.translation = {0, 0, -kDepth};
  end.time = 1;
  end.translation = start.translation + kStepPerFrame * s.fps;
  sphere.motion.keys = {start, end};
  s.objects = {sphere};
  s.camera.eye.keys = {{0.f, Vec3{0, 0, 0}}};
  s.camera.target.keys = {{0.f, Vec3{0, 0, -kDepth}}};
  s.camera.fovYDegrees.keys = {{0.f, 30.f}};
  return s;
}

struct RenderedAovs {
  GBufferFrame frame;
  FrameState state;
};

RenderedAovs renderWithAovs(const Scene& scene, int frameNumber, int size) {
  Renderer renderer(scene);
  RenderedAovs r;
  r.state = renderer.frameState(frameNumber, size, size);
  renderer.renderGBuffer(r.state, JitterMode::Halton, 1, r.frame);
  renderer.renderAovs(r.state, r.frame);
  return r;
}

TEST(Aovs, MotionOfAMovingSphereIsItsAnalyticScreenDisplacementToTheNextFrame) {
  Scene scene = movingSphere();
  RenderedAovs r = renderWithAovs(scene, 3, 64);
  const AovLayer& a = r.frame.aovs;
  ASSERT_TRUE(a.present());
  const float f = r.state.camera.focalPixels();
  // Float raster positions near 64 carry ~1e-5 px of rounding per operation; 2e-3 px is far
  // above that and far below one frame's motion (about 2.4 px).
  const float tolerance = 2e-3f;
  int hits = 0;
  for (size_t i = 0; i < r.frame.pixelCount(); ++i) {
    if (!r.frame.nodes[0].present(i)) {
      EXPECT_NEAR(a.motionX[i], 0, tolerance) << "the background does not move under a static camera";
      EXPECT_NEAR(a.motionY[i], 0, tolerance);
      continue;
    }
    ++hits;
    float depth = a.depth[i];
    EXPECT_NEAR(a.motionX[i], f * kStepPerFrame.x / depth, tolerance) << "pixel " << i;
    EXPECT_NEAR(a.motionY[i], f * kStepPerFrame.y / depth, tolerance) << "+Y is up, as the world's y: pixel " << i;
  }
  EXPECT_GT(hits, 300);
}

TEST(Aovs, MotionOfADeformingSurfaceFollowsItsDeformerAtTheNextFrame) {
  // A screen-facing plane kDepth away whose vertices a travelling wave moves along world x (in
  // the plane, so depth stays kDepth): each point's motion is f * (its x at f+1 - at f) / depth,
  // with the vertices moved by the scene's own deformer at the two frame times.
  Scene s = movingSphere();
  s.meshes = {makePlane(4, 4, 32)};
  Object& plane = s.objects[0];
  TransformKey key;
  key.translation = {0, 0, -kDepth};
  key.rotation = Quat::fromAxisAngle({1, 0, 0}, kPi / 2);  // the plane's +y normal faces the camera
  plane.motion.keys = {key};
  plane.deformer.kind = Deformer::Kind::Wave;
  plane.deformer.axis = {1, 0, 0};
  plane.deformer.waveDirection = {0, 0, 1};
  plane.deformer.amplitude = 0.2f;
  plane.deformer.wavelength = 2;
  plane.deformer.speed = 4;
  const int frame = 5;
  RenderedAovs r = renderWithAovs(s, frame, 64);
  const Mesh& mesh = s.meshes[0];
  const float f = r.state.camera.focalPixels(), now = s.frameTime(frame), next = s.frameTime(frame + 1);
  const NodeLayer& primary = r.frame.nodes[0];
  int hits = 0;
  float largest = 0;
  for (size_t i = 0; i < r.frame.pixelCount(); ++i) {
    if (!primary.present(i)) continue;
    ++hits;
    // The surface point is (face, u, v) on the deformed vertices (docs/FORMAT.md), so its
    // displacement is the barycentric blend of its three vertices' displacements.
    const auto& tri = mesh.triangles[primary.faceId[i]];
    float weights[3] = {1 - primary.u[i] - primary.v[i], primary.u[i], primary.v[i]}, dx = 0;
    for (int k = 0; k < 3; ++k)
      dx += weights[k] * (plane.deformer.apply(mesh.positions[tri[k]], next).x -
                          plane.deformer.apply(mesh.positions[tri[k]], now).x);
    EXPECT_NEAR(r.frame.aovs.motionX[i], f * dx / kDepth, 2e-3f) << "pixel " << i;
    EXPECT_NEAR(r.frame.aovs.motionY[i], 0, 2e-3f) << "pixel " << i;
    largest = std::max(largest, std::abs(r.frame.aovs.motionX[i]));
  }
  EXPECT_GT(hits, 1000);
  EXPECT_GT(largest, 0.5f) << "the wave moves points by a visible fraction of a pixel";
}

TEST(Aovs, AlbedoIsTheMaterialColourNormalsFaceTheCameraAndDepthIsFinite) {
  RenderedAovs r = renderWithAovs(movingSphere(), 0, 32);
  const AovLayer& a = r.frame.aovs;
  int hits = 0, misses = 0;
  for (size_t i = 0; i < r.frame.pixelCount(); ++i) {
    if (!r.frame.nodes[0].present(i)) {
      ++misses;
      EXPECT_EQ(a.depth[i], kAovMissDepth) << "finite where node0.Z is +inf";
      EXPECT_TRUE(std::isinf(r.frame.nodes[0].z[i])) << "the filter's own depth keeps +inf";
      EXPECT_EQ(a.albedoR[i], 0.f);
      EXPECT_EQ(a.normalZ[i], 0.f);
      continue;
    }
    ++hits;
    EXPECT_EQ(a.albedoR[i], kAlbedo.x);
    EXPECT_EQ(a.albedoG[i], kAlbedo.y);
    EXPECT_EQ(a.albedoB[i], kAlbedo.z);
    EXPECT_EQ(a.depth[i], r.frame.nodes[0].z[i]);
    Vec3 n{a.normalX[i], a.normalY[i], a.normalZ[i]};
    EXPECT_NEAR(length(n), 1.f, 1e-4f);
    EXPECT_GT(n.z, 0.f) << "world +z points back at the camera, which looks down -z";
  }
  EXPECT_GT(hits, 50);
  EXPECT_GT(misses, 50);
}

TEST(Aovs, AFrameRenderedWithoutThemHasNone) {
  Scene scene = movingSphere();
  Renderer renderer(scene);
  GBufferFrame frame = renderer.renderGBuffer(renderer.frameState(0, 8, 8), JitterMode::None, 1);
  EXPECT_FALSE(frame.aovs.present());
}

// Every frame_*.exr of a directory, pixel data compared through readImage.
bool sameFilteredFrames(const std::string& a, const std::string& b) {
  int compared = 0;
  for (const auto& e : fs::directory_iterator(a)) {
    std::string name = e.path().filename().string();
    if (name.rfind("frame_", 0) != 0 || e.path().extension() != ".exr") continue;
    Image x = readImage(e.path().string()), y = readImage((fs::path(b) / name).string());
    if (x.rgba.size() != y.rgba.size() || std::memcmp(x.rgba.data(), y.rgba.data(), x.rgba.size() * sizeof(float)) != 0)
      return false;
    ++compared;
  }
  return compared > 0;
}

TEST(Aovs, RenderStoresThemAndTheFilterIgnoresThem) {
  std::string root = test::scratchDir("cli");
  std::string with = root + "/with", without = root + "/without";
  for (const auto& [dir, flag] : {std::pair{with, "--aovs"}, std::pair{without, ""}}) {
    auto r = test::runCli(fmt::format("render checker --frames 0:4 --width 24 --height 24 --quiet {} --out {}", flag, dir));
    ASSERT_EQ(r.exitCode, 0) << r.output;
    auto f = test::runCli(fmt::format("filter {} --window 4 --quiet --out {}-filtered", dir, dir));
    ASSERT_EQ(f.exitCode, 0) << f.output;
  }
  EXPECT_TRUE(readGBufferFrame(frameFilePath(with, 2)).aovs.present());
  EXPECT_FALSE(readGBufferFrame(frameFilePath(without, 2)).aovs.present());
  EXPECT_GT(fs::file_size(frameFilePath(with, 2)), fs::file_size(frameFilePath(without, 2)));
  EXPECT_TRUE(sameFilteredFrames(with + "-filtered", without + "-filtered")) << "AOVs change nothing the filter computes";
}

}  // namespace
}  // namespace pixtrace
