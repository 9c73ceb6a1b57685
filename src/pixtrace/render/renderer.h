// The Whitted ray tracer: 1-spp jittered G-buffer frames (the filter's input) and N-spp
// stratified supersampled reference frames (the ground truth), from the same shading code.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "pixtrace/core/image.h"
#include "pixtrace/core/pixel_kernel.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/render/embree_scene.h"
#include "pixtrace/render/jitter.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// NodeLayer::z of a ray that hit nothing (FORMAT.md allows +inf in nodeK.Z only; the AOV Z uses kAovMissDepth).
constexpr float kMissDepth = std::numeric_limits<float>::infinity();

/// Work done by one render call.
struct RenderStats {
  uint64_t rays = 0;     ///< Every ray traced: primary, reflection, refraction and shadow rays.
  double seconds = 0;    ///< Wall-clock time of the call.
  double raysPerSecond() const { return seconds > 0 ? static_cast<double>(rays) / seconds : 0; }
};

/// Renders frames of one scene. Not thread safe itself; it parallelises internally over
/// 16x16 tiles with TBB, and its output depends only on the seed, never on the thread count.
class Renderer {
 public:
  /// Prepares the ray-tracing structures; `scene` must outlive the renderer.
  explicit Renderer(const Scene& scene);
  ~Renderer();

  /// The exact animation state of frame f (t = f / fps) for a width x height image.
  FrameState frameState(int frame, int width, int height) const;

  /// One jittered sample per pixel with its full ray tree (layout of gbuffer.h).
  GBufferFrame renderGBuffer(const FrameState& state, JitterMode jitter, uint64_t seed, RenderStats* stats = nullptr);
  /// The same into `frame`, reusing its storage: a sequence render then allocates (and the
  /// kernel zero-fills) the many node channels once instead of every frame.
  void renderGBuffer(const FrameState& state, JitterMode jitter, uint64_t seed, GBufferFrame& frame,
                     RenderStats* stats = nullptr);

  /// Fills frame.aovs for a frame renderGBuffer made at `state`: albedo, normal and finite depth
  /// of each primary hit, and each sample's exact screen motion to frame state.frame + 1 (the
  /// scene's transforms and deformers evaluated there, never image differences).
  void renderAovs(const FrameState& state, GBufferFrame& frame);

  /// `spp` stratified samples per pixel, exactly at state.time, filtered by `kernel` (the box:
  /// each pixel's own samples; tent and Gaussian: also its neighbours', weighted as the filter
  /// splats, normalised by the weight that reached the pixel); alpha is coverage, the weighted
  /// fraction of samples whose primary ray hit a surface (background 0).
  Image renderReference(const FrameState& state, int spp, uint64_t seed, RenderStats* stats = nullptr,
                        FilterKernel kernel = FilterKernel::Box);

  /// Pixels `pixels` (y * width + x) of the same reference frame, pixel k with spp[k]
  /// samples: each what renderReference would give it at that rate (rgb, alpha = coverage).
  std::vector<Vec4> renderReferencePixels(const FrameState& state, const std::vector<uint32_t>& pixels,
                                          const std::vector<int>& spp, uint64_t seed, RenderStats* stats = nullptr);
  /// The ray-query structure, positioned at the state of the last render or setFrame call.
  const RayScene& rayScene() const { return rays_; }
  /// Positions the ray scene at `state` (with `positions`, that state's vertices, when the
  /// caller has them), for rayScene() queries and the render calls that keep a position.
  void setFrame(const FrameState& state, const FramePositions* positions = nullptr);
  /// Frames per tracking epoch of the surface-tracked jitter modes (trackingAnchorFrame in
  /// render/jitter.h; 0 = one epoch anchored at frame 0). Default kTrackingEpochFrames.
  void setTrackingEpoch(int frames) { trackingEpoch_ = frames; }
  /// True when the ray scene already stands at `state` (renderAovs after renderGBuffer).
  bool positionedAt(const FrameState& state) const;

  /// Mesh-space plane (unit normal n, offset d with n.p = d) of each mesh if it is planar.
  struct Plane {
    bool planar = false;
    Vec3 normal{0, 1, 0};
    float offset = 0;
  };

 private:
  class SurfaceTracker;
  /// Whether object o's reflections get a beam matrix (a planar, rigid mirror: Section 3.3.2).
  bool beamTraced(uint32_t o) const;
  /// The surface tracker (for every mode of tracksSurfaces) of a width x height image and the
  /// tracking epoch of `frame`, built on first use.
  const SurfaceTracker& surfaceTracker(int width, int height, int frame);

  const Scene& scene_;
  RayScene rays_;
  std::vector<Plane> meshPlanes_;
  std::vector<uint32_t> storedSlots_;  ///< producibleSlots of the scene: the slots frames allocate.
  int trackingEpoch_ = kTrackingEpochFrames;  ///< setTrackingEpoch's value.
  std::unique_ptr<SurfaceTracker> tracker_;  ///< The current epoch's anchor view, for the surface-tracked jitter modes.
};

/// The world-space beam matrix (Eq. 9) of planar object o at `state`, given its mesh plane.
Mat4 worldMirrorMatrix(const Renderer::Plane& meshPlane, const Mat4& objectToWorld);

}  // namespace pixtrace
