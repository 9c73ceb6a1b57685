// Re-shading gathered samples with t0's lighting (Section 3.2): the luminance function
// L_t0 evaluated from a sample's stored surface parameters, plus the step-2.2.2 test
// of when that is needed.
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "pixtrace/filter/settings.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/shade/shadow_map.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

/// Answers "which lights does world point p (normal n) see at t0": bit i = light i visible.
using ShadowQuery = std::function<uint32_t(Vec3 p, Vec3 n)>;

/// Shadow bits at t0 from one depth map per light.
class ShadowMapSet {
 public:
  /// Uses `maps` (one per light of t0, in order).
  ShadowMapSet(const FrameState& t0, std::vector<ShadowMap> maps);
  /// Bit i set when light i's map (3x3 PCF, majority) sees p.
  uint32_t visibleLights(Vec3 p, Vec3 n) const;
  /// Hands the maps back (for their storage to be reused).
  std::vector<ShadowMap> release() { return std::move(maps_); }

 private:
  const FrameState& t0_;
  std::vector<ShadowMap> maps_;
};

/// What re-shading one node at t0 takes (Relighter::needsReshade).
enum class ReshadeNeed {
  None,      ///< Its own shading holds at t0.
  Lighting,  ///< t0's samples around it agree on its shadow bits, but a light it sees changed or
             ///< its glossy view turned: shade again with those bits, without a shadow query.
  Shadows,   ///< Its visibility at t0 is in doubt: shade again with t0's shadow query.
};

/// Decides and performs re-shading of samples traced to one output frame t0. Made only for
/// ReshadeMode Auto or Always: under Never the filter has no relighter at all.
class Relighter {
 public:
  /// positionsT0: object-space vertices of every object at t0.
  Relighter(const Scene& scene, const FrameState& t0, const FramePositions& positionsT0,
            ReshadeMode mode, ShadowQuery shadows);

  /// Lights whose illumination of `object` differs between frame t and t0: the light's own
  /// state changed, or the object moved relative to it (rotating or translating under a
  /// point light changes its shading), or the object deforms. Computed once per object and
  /// frame pair.
  uint32_t changedLights(const FrameState& t, uint32_t object) const;

  /// Step 2.2.2 for a node of `object` in `slot` with shadow bits `shadowBits` landing at
  /// pixel `landing` of t0: Always -> Shadows; Auto -> Shadows when its shadow bits differ
  /// from t0's samples of the same object there (or next to it), else Lighting when a light it
  /// may see is in `changedLights` or its material is view dependent and the view direction
  /// changed, else None.
  ReshadeNeed needsReshade(uint32_t object, uint32_t shadowBits, uint32_t changedLights, const LoadedFrame& t0, uint32_t slot,
                    size_t landing, Vec3 eyeObjectT, Vec3 eyeObjectT0, Vec3 pointObject) const;
  /// needsReshade for a pencil-traced node (a curved reflection or a refraction chain's
  /// leaf): t0's samples to agree with are the leaves of the same `path` around `landing`.
  ReshadeNeed needsReshadeAlong(PencilPath path, uint32_t object, uint32_t shadowBits, uint32_t changedLights,
                         const LoadedFrame& t0, size_t landing, Vec3 eyeObjectT, Vec3 eyeObjectT0,
                         Vec3 pointObject) const;
  /// A view-dependent material is re-shaded when the view turns by more than this (cosine of
  /// about 0.5 degree: a highlight moves visibly).
  static constexpr float kViewChangeCosine = 0.99996f;
  /// True when needsReshade's common case may be settled in SIMD lanes (trace_simd.h): t0's
  /// uniformShadows agree, no changed light is seen, and the view did not turn (ReshadeMode::Auto).
  bool settlesInLanes() const { return mode_ == ReshadeMode::Auto; }
  /// True when `object`'s material shades differently seen from elsewhere.
  bool viewDependent(uint32_t object) const { return viewDependent_[object] != 0; }
  /// L_t0 at (object, face, u, v): local shading with t0's lights, seen from `eye` (the
  /// camera, or its mirror image for reflected nodes), for a node that needs re-shading
  /// (`need` is not None). The lights it sees are `shadowBits` under Lighting (t0's samples
  /// around agree on them: the shadow query would almost always say the same, at the cost of
  /// a ray or a shadow-map lookup per light), else t0's shadow query's.
  Vec3 shade(uint32_t object, uint32_t face, float u, float v, Vec3 eye, ReshadeNeed need, uint32_t shadowBits) const;

 private:
  /// The tests after the neighbourhood's: a changed light the node sees, or a turned view of a glossy material.
  ReshadeNeed lightingChanged(uint32_t object, uint32_t shadowBits, uint32_t changedLights, Vec3 eyeObjectT,
                       Vec3 eyeObjectT0, Vec3 pointObject) const;

  const Scene& scene_;
  const FrameState& t0_;
  const FramePositions& positionsT0_;
  ReshadeMode mode_;
  ShadowQuery shadows_;
  std::vector<Mat4> normalMatricesT0_;  ///< Per object, for surface normals at t0 (computed once).
  std::vector<uint8_t> viewDependent_;  ///< Per object: its material's shading depends on the view.
};

}  // namespace pixtrace
