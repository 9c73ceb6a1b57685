// Tracked jitter in planar mirrors (issue 11): a pixel that sees a mirror follows the surface
// reflected there, so a moving object's reflected samples stay at fixed positions on its
// reflected image, as the samples of a surface seen directly stay on the surface.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pixtrace/render/jitter.h"
#include "pixtrace/render/renderer.h"
#include "pixtrace/scene/frame_positions.h"
#include "pixtrace/scene/scene_io.h"

namespace pixtrace {
namespace {

constexpr int kSize = 128;
constexpr uint64_t kSeed = 3;

/// The index of the scene's object called `name`.
uint32_t objectNamed(const Scene& scene, const std::string& name) {
  for (uint32_t o = 0; o < scene.objects.size(); ++o)
    if (scene.objects[o].name == name) return o;
  ADD_FAILURE() << "no object " << name;
  return kNone;
}

/// Distance of v from the nearest integer (in [0, 0.5]).
float wrappedDistance(float v) { return std::abs(v - std::round(v)); }

/// Of the pixels of frame `frame` inside the tube's image in the mirror floor: how many
/// there are, and the fraction whose reflected point, placed where the frame's tracking anchor
/// showed it in the mirror, lies within `tolerance` px of the sequence's unshifted point (mod 1). Following
/// the reflected image puts every such sample at the frame's Halton point on that image.
struct ReflectedSamples {
  int count = 0;
  double onTheirPoint = 0;
};

ReflectedSamples reflectedTubeSamples(JitterMode mode, int frame, float tolerance) {
  Scene scene = builtinScene("mirror");
  uint32_t mirror = objectNamed(scene, "mirror"), tube = objectNamed(scene, "tube");
  Renderer renderer(scene);
  const int anchor = trackingAnchorFrame(frame, kTrackingEpochFrames);
  GBufferFrame then = renderer.renderGBuffer(renderer.frameState(anchor, kSize, kSize), mode, kSeed);
  GBufferFrame now = renderer.renderGBuffer(renderer.frameState(frame, kSize, kSize), mode, kSeed);
  // The anchor's mirror plane, as the renderer records it for the filter's beam tracing.
  Mat4 mirrorThen;
  for (const OpticalMatrix& m : then.matrices)
    if (m.objectId == mirror) mirrorThen = m.matrix;
  FrameState state0 = renderer.frameState(anchor, kSize, kSize);
  FramePositions positions0(scene, state0.time);
  Mat4 toRaster0 = state0.camera.worldToRaster();
  Vec2 point = jitterOffset(mode, kSeed, frame, 0, 0);  // the frame's point before any shift
  const NodeLayer &primary = now.nodes[0], &reflected = now.nodes[reflectionSlot(0)];
  ReflectedSamples out;
  int close = 0;
  auto seesTubeInMirror = [&](size_t i) { return primary.objectId[i] == mirror && reflected.objectId[i] == tube; };
  for (size_t i = kSize; i + kSize < now.pixelCount(); ++i) {
    // Inside the reflected image: where the pixel centre sees something else (its edge), the
    // shift follows that instead.
    if (!seesTubeInMirror(i) || !seesTubeInMirror(i - 1) || !seesTubeInMirror(i + 1) ||
        !seesTubeInMirror(i - kSize) || !seesTubeInMirror(i + kSize))
      continue;
    Vec3 p = state0.objectToWorld[tube].point(positions0.point(tube, reflected.faceId[i], reflected.u[i], reflected.v[i]));
    Vec4 r = toRaster0 * Vec4(mirrorThen.point(p), 1.f);
    ++out.count;
    close += wrappedDistance(r.x / r.w - point.x) < tolerance && wrappedDistance(r.y / r.w - point.y) < tolerance;
  }
  out.onTheirPoint = out.count ? static_cast<double>(close) / out.count : 0;
  return out;
}

TEST(MirrorTracking, AMovingObjectsReflectedSamplesStayOnTheirPointsOfItsReflectedImage) {
  // Six frames after its epoch's anchor the tube has moved several pixels in the mirror and
  // turned a few degrees; the shift taken at the pixel centre is off by at most a few
  // hundredths of a pixel at the sample (reflected images get no second-order correction:
  // with one, from the neighbours' shifts, only 95% stayed within 0.1 px at the rim of the
  // tube's curved image). Unrelated positions would fall within 0.1 px on both axes 4% of the time.
  const int frame = trackingAnchorFrame(0, kTrackingEpochFrames) + 6;
  ReflectedSamples tracked = reflectedTubeSamples(JitterMode::Tracked, frame, 0.1f);
  ReflectedSamples primary = reflectedTubeSamples(JitterMode::TrackedPrimary, frame, 0.1f);
  RecordProperty("reflected_tube_samples", tracked.count);
  RecordProperty("on_point_tracked", std::to_string(tracked.onTheirPoint));
  RecordProperty("on_point_tracked_primary", std::to_string(primary.onTheirPoint));
  ASSERT_GT(tracked.count, 30) << "the tube must show in the mirror";
  EXPECT_GT(tracked.onTheirPoint, 0.95) << "tracked: the reflected samples must sit on the image's Halton point";
  EXPECT_LT(primary.onTheirPoint, 0.5) << "tracked-primary follows the static mirror, not the image moving in it";
}

// How far checker's samples at `frame` lie, where the anchor frame saw their surface points,
// from the frame's lattice point (mod 1): the mean and the largest, in pixels, over the
// pixels whose 3x3 neighbourhood sees the ground.
struct DirectSamples {
  double mean = 0, largest = 0;
  int count = 0;
};

DirectSamples directGroundSamples(int frame) {
  Scene scene = builtinScene("checker");
  uint32_t ground = objectNamed(scene, "ground");
  Renderer renderer(scene);
  const int anchor = trackingAnchorFrame(frame, kTrackingEpochFrames);
  GBufferFrame now = renderer.renderGBuffer(renderer.frameState(frame, kSize, kSize), JitterMode::Lattice64, kSeed);
  FrameState state0 = renderer.frameState(anchor, kSize, kSize);
  FramePositions positions0(scene, state0.time);
  Mat4 toRaster0 = state0.camera.worldToRaster();
  Vec2 point = jitterOffset(JitterMode::Lattice64, kSeed, frame, 0, 0);
  const NodeLayer& primary = now.nodes[0];
  DirectSamples out;
  for (int y = 1; y + 1 < kSize; ++y)
    for (int x = 1; x + 1 < kSize; ++x) {
      bool inside = true;
      for (int d = 0; d < 9; ++d) inside = inside && primary.objectId[(y + d / 3 - 1) * kSize + x + d % 3 - 1] == ground;
      if (!inside) continue;
      const size_t i = static_cast<size_t>(y) * kSize + x;
      Vec3 p = state0.objectToWorld[ground].point(positions0.point(ground, primary.faceId[i], primary.u[i], primary.v[i]));
      Vec4 r = toRaster0 * Vec4(p, 1.f);
      const double off = std::hypot(wrappedDistance(r.x / r.w - point.x), wrappedDistance(r.y / r.w - point.y));
      out.mean += off;
      out.largest = std::max(out.largest, off);
      ++out.count;
    }
  out.mean /= std::max(out.count, 1);
  return out;
}

TEST(MirrorTracking, DirectlySeenSamplesSitOnTheirPointToSecondOrder) {
  // Checker's camera pans and turns: 12 frames from the anchor the ground's motion differs
  // across a pixel, so the shift taken at the pixel centre misses the sample's lattice point
  // by the motion's gradient times the sample's distance from the centre. The renderer
  // corrects by the gradient (from the neighbours' shifts). Measured at frame anchor + 12 over
  // 9630 pixels: mean miss 0.050 px without the correction, 0.010 px with it.
  DirectSamples late = directGroundSamples(trackingAnchorFrame(0, kTrackingEpochFrames) + 12);
  RecordProperty("ground_samples", late.count);
  RecordProperty("mean_miss_px", std::to_string(late.mean));
  RecordProperty("largest_miss_px", std::to_string(late.largest));
  ASSERT_GT(late.count, 1000) << "the ground must fill much of the image";
  EXPECT_LT(late.mean, 0.025) << "the samples must sit on their lattice point to second order";
}

TEST(MirrorTracking, TrackingCastsRaysThroughAboutAThirdOfThePixels) {
  // The tracked jitter needs the shift of the surface at every pixel centre. Rays go through
  // every second pixel of every second row (and each tile's last ones); pixels between take
  // their blend where the four see one surface. Checker at 128x128: 0.33 tracking rays per
  // pixel (1.0 with a ray per pixel), counted as the lattice64 render's rays beyond Halton's.
  Scene scene = builtinScene("checker");
  Renderer renderer(scene);
  const FrameState state = renderer.frameState(trackingAnchorFrame(0, kTrackingEpochFrames) + 12, kSize, kSize);
  RenderStats halton, tracked;
  renderer.renderGBuffer(state, JitterMode::Halton, kSeed, &halton);
  renderer.renderGBuffer(state, JitterMode::Lattice64, kSeed, &tracked);
  const double extra = (static_cast<double>(tracked.rays) - static_cast<double>(halton.rays)) / (kSize * kSize);
  RecordProperty("tracking_rays_per_pixel", std::to_string(extra));
  EXPECT_GT(extra, 0.2) << "every tile casts some";
  EXPECT_LT(extra, 0.5) << "most pixels take their corners' blend";
}

TEST(MirrorTracking, ScenesWithoutMirrorsJitterExactlyAsTrackingTheMirrorItself) {
  // The mirror rule only applies where a pixel centre sees a planar mirror: elsewhere the
  // two modes must write the same offsets to the last bit.
  Scene scene = builtinScene("checker");
  Renderer renderer(scene);
  FrameState state = renderer.frameState(9, 40, 32);
  GBufferFrame a = renderer.renderGBuffer(state, JitterMode::Tracked, kSeed);
  GBufferFrame b = renderer.renderGBuffer(state, JitterMode::TrackedPrimary, kSeed);
  EXPECT_EQ(a.sampleX, b.sampleX);
  EXPECT_EQ(a.sampleY, b.sampleY);
}

}  // namespace
}  // namespace pixtrace
