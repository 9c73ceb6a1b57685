// The TAA baseline on synthetic G-buffer sequences built in memory: a screen-facing slab (one
// object at a fixed depth) in front of a background at infinity, seen by a pinhole camera.
// Every G-buffer sample and every box-filtered truth pixel comes from the same shade() function.
#include <algorithm>
#include <cmath>
#include <functional>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "pixtrace/core/error.h"
#include "pixtrace/core/random.h"
#include "pixtrace/eval/taa.h"

namespace pixtrace {
namespace {

constexpr float kDepth = 10;  // view depth of the slab

CameraState makeCamera(int w, int h, float yawRadians = 0) {
  CameraState camera;
  camera.width = w;
  camera.height = h;
  camera.fovYDegrees = 60;
  camera.cameraToWorld = Mat4::rotate(Quat::fromAxisAngle({0, 1, 0}, yawRadians));
  camera.worldToCamera = camera.cameraToWorld.inverse();
  return camera;
}

// World units per pixel on the slab: raster x = f X / depth + w/2 is exactly linear there.
float worldPerPixel(const CameraState& camera) { return kDepth / camera.focalPixels(); }

// A slab covering object-space x in [x0, x1] (all y), moving rigidly, over a background.
struct SlabScene {
  bool hasObject = false;
  float x0 = 0, x1 = 0;
  std::function<Vec3(Vec3 objectPoint)> objectColor = [](Vec3) { return Vec3(1.f); };
  std::function<Vec3(Vec2 raster)> backgroundColor = [](Vec2) { return Vec3(0.f); };
};

struct Hit {
  bool onObject = false;
  Vec3 objectPoint;
};

// The slab's geometry for TAA's reprojection: one object-space triangle in the slab's plane
// (z = -kDepth) large enough to hold every visible point, so (u, v) give the point back.
constexpr float kSlabHalfSize = 100;
const Scene& slabGeometry() {
  static const Scene scene = [] {
    Scene s;
    Mesh mesh;
    mesh.positions = {{-kSlabHalfSize, -kSlabHalfSize, -kDepth}, {kSlabHalfSize, -kSlabHalfSize, -kDepth},
                      {-kSlabHalfSize, kSlabHalfSize, -kDepth}};
    mesh.triangles = {{0, 1, 2}};
    s.meshes.push_back(mesh);
    s.materials.push_back(Material{});
    s.objects.push_back(Object{});
    return s;
  }();
  return scene;
}

// The colour seen through raster position `raster`, and what was hit.
Vec3 shade(const SlabScene& scene, const FrameState& state, Vec2 raster, Hit* hit = nullptr) {
  Vec3 d = state.camera.rayDirection(raster);
  Vec3 dCamera = state.camera.worldToCamera.vector(d);
  if (scene.hasObject && dCamera.z < 0) {
    Vec3 world = state.camera.eye + d * (kDepth / -dCamera.z);
    Vec3 p = state.objectToWorld[0].inverse().point(world);
    if (p.x >= scene.x0 && p.x <= scene.x1) {
      if (hit) *hit = {true, p};
      return scene.objectColor(p);
    }
  }
  return scene.backgroundColor(raster);
}

FrameState makeState(const CameraState& camera, Vec3 objectTranslation, int frame) {
  FrameState state;
  state.frame = frame;
  state.time = frame / 24.f;
  state.camera = camera;
  state.objectToWorld = {Mat4::translate(objectTranslation)};
  return state;
}

// One 1-spp G-buffer frame; every pixel is sampled at the same sub-pixel offset `jitter`.
GBufferFrame renderFrame(const SlabScene& scene, const FrameState& state, Vec2 jitter) {
  const int w = state.camera.width, h = state.camera.height;
  GBufferFrame frame;
  frame.allocate(w, h, 1, {0});
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      size_t i = static_cast<size_t>(y) * w + x;
      Hit hit;
      Vec3 c = shade(scene, state, {x + jitter.x, y + jitter.y}, &hit);
      frame.sampleX[i] = jitter.x;
      frame.sampleY[i] = jitter.y;
      if (hit.onObject) {
        NodeLayer& node = frame.nodes[0];
        node.objectId[i] = 0;
        node.faceId[i] = 0;
        node.u[i] = (hit.objectPoint.x + kSlabHalfSize) / (2 * kSlabHalfSize);
        node.v[i] = (hit.objectPoint.y + kSlabHalfSize) / (2 * kSlabHalfSize);
        node.z[i] = kDepth;
      }
      NodeLayer& node = frame.nodes[0];
      node.r[i] = c.x;
      node.g[i] = c.y;
      node.b[i] = c.z;
    }
  frame.derivePixelColour();
  return frame;
}

// The pixel-box-filtered truth by 16x16 stratified supersampling.
Image boxFilteredTruth(const SlabScene& scene, const FrameState& state) {
  const int w = state.camera.width, h = state.camera.height, n = 16;
  Image truth(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      Vec3 sum;
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) sum += shade(scene, state, {x + (i + 0.5f) / n, y + (j + 0.5f) / n});
      truth.set(x, y, sum / float(n * n));
    }
  return truth;
}

Vec2 haltonJitter(int frame) { return {radicalInverse(frame + 1, 2), radicalInverse(frame + 1, 3)}; }

Image colorOf(const GBufferFrame& frame) {
  Image image(frame.width, frame.height);
  for (int y = 0; y < frame.height; ++y)
    for (int x = 0; x < frame.width; ++x) {
      size_t i = static_cast<size_t>(y) * frame.width + x;
      image.set(x, y, frame.pixelColour(i));
    }
  return image;
}

// Mean absolute error over RGB of the pixels with xBegin <= x < xEnd.
double meanAbsError(const Image& a, const Image& b, int xBegin = 0, int xEnd = -1) {
  if (xEnd < 0) xEnd = a.width;
  double sum = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = xBegin; x < xEnd; ++x) {
      Vec3 d = a.rgb(x, y) - b.rgb(x, y);
      sum += std::abs(d.x) + std::abs(d.y) + std::abs(d.z);
    }
  return sum / (3.0 * a.height * (xEnd - xBegin));
}

float stripes(float u, float period) { return u / period - std::floor(u / period) < 0.5f ? 1.f : 0.f; }

// Runs TAA over `frames` frames of a scene whose object moves by `pixelsPerFrame` along x.
struct RunResult {
  Image taa, oneSpp, truth;
  TaaStats lastStats;
};
RunResult runMoving(const SlabScene& scene, int w, int h, int frames, float pixelsPerFrame, TaaSettings settings,
                    float startWorldX = 0) {
  CameraState camera = makeCamera(w, h);
  TemporalAntiAliasing taa(settings, &slabGeometry());
  RunResult r;
  for (int f = 0; f < frames; ++f) {
    FrameState state = makeState(camera, {startWorldX + f * pixelsPerFrame * worldPerPixel(camera), 0, 0}, f);
    GBufferFrame frame = renderFrame(scene, state, haltonJitter(f));
    r.taa = taa.process(frame, state);
    r.lastStats = taa.lastStats();
    if (f == frames - 1) {
      r.oneSpp = colorOf(frame);
      r.truth = boxFilteredTruth(scene, state);
    }
  }
  return r;
}

TEST(Taa, StaticJitteredSamplesConvergeTowardTheBoxFilteredTruth) {
  // Slanted stripes of period 8 px: every edge pixel is partially covered. One jittered sample
  // per pixel gets edge pixels wrong by about 2c(1-c); the exponential history averages ~19
  // Halton-jittered samples (alpha 0.1). Measured: 0.0128 against 0.129 for 1 spp (10x); the
  // bound of 5x leaves a factor 2 for changes in jitter sequence or history filter.
  SlabScene scene;
  scene.backgroundColor = [](Vec2 p) { return Vec3(stripes(p.x + 0.37f * p.y, 8)); };
  RunResult r = runMoving(scene, 32, 32, 64, 0, TaaSettings{});
  double taaError = meanAbsError(r.taa, r.truth), oneSppError = meanAbsError(r.oneSpp, r.truth);
  EXPECT_GT(oneSppError, 0.05);  // the test pattern does alias
  EXPECT_LT(taaError, oneSppError / 5) << "1 spp " << oneSppError;
  EXPECT_EQ(r.lastStats.historyRejected, 0u);
}

TEST(Taa, WithoutJitterThereIsNothingToAccumulate) {
  // The same static scene sampled at the pixel centre every frame: TAA can only reproduce the
  // aliased 1-spp image (the correlated-sampling failure the jitter exists to break).
  SlabScene scene;
  scene.backgroundColor = [](Vec2 p) { return Vec3(stripes(p.x + 0.37f * p.y, 8)); };
  CameraState camera = makeCamera(32, 32);
  TemporalAntiAliasing taa(TaaSettings{}, &slabGeometry());
  Image out;
  GBufferFrame frame;
  for (int f = 0; f < 16; ++f) {
    FrameState state = makeState(camera, {0, 0, 0}, f);
    frame = renderFrame(scene, state, {0.5f, 0.5f});
    out = taa.process(frame, state);
  }
  EXPECT_LT(meanAbsError(out, colorOf(frame)), 1e-5);
}

TEST(Taa, MovingObjectIsReprojectedAndStillConverges) {
  // A striped slab 40 px wide moving 3 px per frame: history must follow the object (exact
  // object-space reprojection; integer motion keeps the Catmull-Rom fetch exact), so the
  // interior converges like a static image. Measured: 0.0042 against 0.048 for 1 spp (11x);
  // with camera-only reprojection (objectId cleared) it is 0.16, worse than 1 spp. Bound: 5x.
  SlabScene scene;
  scene.hasObject = true;
  CameraState camera = makeCamera(96, 16);
  float px = worldPerPixel(camera);
  scene.x0 = -44 * px;  // screen x from 4 to 44 at frame 0 (the slab's centre line is screen x 48)
  scene.x1 = -4 * px;
  scene.objectColor = [px](Vec3 p) { return Vec3(stripes(p.x / px + 0.41f * p.y / px, 7), 0.5f, 0.f); };
  scene.backgroundColor = [](Vec2) { return Vec3(0, 0, 1); };
  const int frames = 16;
  RunResult r = runMoving(scene, 96, 16, frames, 3, TaaSettings{});
  // Interior at the last frame: the slab spans screen x [4 + 45, 44 + 45]; stay 3 px inside.
  int begin = 4 + 3 * (frames - 1) + 3, end = 44 + 3 * (frames - 1) - 3;
  double taaError = meanAbsError(r.taa, r.truth, begin, end);
  double oneSppError = meanAbsError(r.oneSpp, r.truth, begin, end);
  EXPECT_GT(oneSppError, 0.03);
  EXPECT_LT(taaError, oneSppError / 5) << "1 spp " << oneSppError;
}

TEST(Taa, DisoccludedBackgroundIsClampedInsteadOfGhosting) {
  // An orange slab jumps right 6 px over a blue background. Behind its trailing edge the
  // history still holds orange; the 3x3 YCoCg clamp must replace it by blue, while without
  // clamping the ghost remains (0.9 of the orange history).
  SlabScene scene;
  scene.hasObject = true;
  CameraState camera = makeCamera(64, 8);
  float px = worldPerPixel(camera);
  scene.x0 = -24 * px;  // screen x 8 to 24 at frame 0, 14 to 30 at frame 1
  scene.x1 = -8 * px;
  scene.objectColor = [](Vec3) { return Vec3(1, 0.5f, 0); };
  scene.backgroundColor = [](Vec2) { return Vec3(0, 0, 1); };
  const int frames = 2;
  // Pixels 9..12 were orange at frame 0 and are blue at frame 1 with only blue 3x3 neighbours
  // (so motion dilation does not pick up the slab's motion).
  auto trailingErrors = [](const Image& image) {
    std::vector<double> errors;
    for (int y = 0; y < image.height; ++y)
      for (int x = 9; x <= 12; ++x) errors.push_back(length(image.rgb(x, y) - Vec3(0, 0, 1)));
    return errors;
  };
  auto worst = [&](const Image& image) {
    auto e = trailingErrors(image);
    return *std::max_element(e.begin(), e.end());
  };
  auto best = [&](const Image& image) {
    auto e = trailingErrors(image);
    return *std::min_element(e.begin(), e.end());
  };
  TaaSettings clamped, unclamped;
  unclamped.clamp = TaaClamp::None;
  EXPECT_LT(worst(runMoving(scene, 64, 8, frames, 6, clamped).taa), 1e-4);
  EXPECT_GT(best(runMoving(scene, 64, 8, frames, 6, unclamped).taa), 0.5);
  TaaSettings variance;
  variance.clamp = TaaClamp::Variance;
  EXPECT_LT(worst(runMoving(scene, 64, 8, frames, 6, variance).taa), 1e-4);
}

TEST(Taa, HistoryFromOffScreenIsReset) {
  // The camera turns by 3 px (at the image centre) between two frames; the first frame is black
  // and the second white. Pixels whose history lies off-screen take the current (white) sample
  // unchanged; the rest blend 0.9 of the black history (no clamp) and stay dark. The image is
  // narrow (12 px, +-12 degrees) so the shift is 3.0-3.1 px everywhere: columns 0-2 reset.
  const int w = 12, h = 32;
  CameraState first = makeCamera(w, h);
  float yaw = std::atan(3.f / first.focalPixels());
  CameraState second = makeCamera(w, h, yaw);  // turning left: the scene moves right on screen
  SlabScene black, white;
  white.backgroundColor = [](Vec2) { return Vec3(1.f); };
  TaaSettings settings;
  settings.clamp = TaaClamp::None;
  TemporalAntiAliasing taa(settings, &slabGeometry());
  FrameState s0 = makeState(first, {0, 0, 0}, 0), s1 = makeState(second, {0, 0, 0}, 1);
  taa.process(renderFrame(black, s0, {0.5f, 0.5f}), s0);
  Image out = taa.process(renderFrame(white, s1, {0.5f, 0.5f}), s1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < 2; ++x) EXPECT_EQ(out.rgb(x, y).x, 1.f) << x << "," << y;
    for (int x = 5; x < w; ++x) EXPECT_NEAR(out.rgb(x, y).x, 0.1f, 1e-5) << x << "," << y;
  }
  // About 3 columns of 32 rows were reset.
  EXPECT_GE(taa.lastStats().historyRejected, 2u * h);
  EXPECT_LE(taa.lastStats().historyRejected, 4u * h);
}

TEST(Taa, OutputIsIndependentOfTheThreadCount) {
  SlabScene scene;
  scene.hasObject = true;
  CameraState camera = makeCamera(48, 24);
  float px = worldPerPixel(camera);
  scene.x0 = -20 * px;
  scene.x1 = 2 * px;
  scene.objectColor = [px](Vec3 p) { return Vec3(stripes(p.x / px + 0.3f * p.y / px, 5), 0.2f, 0.7f); };
  scene.backgroundColor = [](Vec2 p) { return Vec3(0.1f, stripes(p.x - 0.5f * p.y, 6), 0.3f); };
  TaaSettings settings;
  settings.clamp = TaaClamp::Variance;
  Image oneThread, allThreads;
  {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
    oneThread = runMoving(scene, 48, 24, 8, 1.3f, settings).taa;
  }
  allThreads = runMoving(scene, 48, 24, 8, 1.3f, settings).taa;
  EXPECT_EQ(oneThread.rgba, allThreads.rgba);
}

TEST(Taa, BadSettingsAreRejected) {
  TaaSettings settings;
  settings.alpha = 0;
  EXPECT_THROW((TemporalAntiAliasing{settings, &slabGeometry()}), Error);
  EXPECT_THROW(parseTaaClamp("box"), Error);
  EXPECT_EQ(parseTaaHistoryFilter("bilinear"), TaaHistoryFilter::Bilinear);
}

}  // namespace
}  // namespace pixtrace
