// Shadow depth maps (Reeves, Salesin and Cook 1987): one per light per frame, so shadowing
// during re-shading costs a lookup per light. The renderer can store them with the
// G-buffer (shadow buffers, independent of scene complexity for the filter), or the filter
// rasterises them from the manifest's geometry at t0.
#pragma once

#include <array>
#include <vector>

#include "pixtrace/scene/scene.h"

namespace pixtrace {

/// One light's depth map: a single view for spot and directional lights, six cube faces
/// for point lights. Depth is the distance along each view's axis.
class ShadowMap {
 public:
  /// One rendered view of the map.
  struct View {
    Mat4 worldToLight;     ///< Light looks down -z.
    bool orthographic = false;
    float halfExtent = 1;  ///< Orthographic half width, or tan(half fov) for perspective.
    std::vector<float> depth;  ///< size x size distances along the view axis (+inf: nothing).
  };

  /// Rasterises every object of `scene` at state `t0` from light `light`. The depth arrays
  /// of `storage` (a map no longer needed), if given, are reused instead of allocated.
  ShadowMap(const Scene& scene, const FrameState& t0, const std::vector<std::vector<Vec3>>& objectPositions,
            const LightState& light, int size, ShadowMap* storage = nullptr);
  /// A map from stored views (their depth arrays must be size x size).
  ShadowMap(const LightState& light, int size, std::vector<View> views);
  /// Fraction of a 3x3 percentage-closer filter around world point p that sees the light.
  /// `cosine` is |n . l| at p, used for the slope-scaled bias.
  float visibility(Vec3 p, float cosine) const;
  int size() const { return size_; }
  /// The views, for storing the map.
  const std::vector<View>& views() const { return views_; }

 private:
  void rasterise(View& view, const std::vector<Vec3>& worldVertices, const std::vector<std::array<uint32_t, 3>>& tris);
  bool toTexel(const View& view, Vec3 p, float& tx, float& ty, float& depth) const;
  const View* viewFor(Vec3 p) const;

  int size_;
  Light::Kind kind_;
  Vec3 origin_;
  std::vector<View> views_;
};

}  // namespace pixtrace
