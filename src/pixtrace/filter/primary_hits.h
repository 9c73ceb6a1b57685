// What tracing a primary node needs of its own frame t, whatever the output frame t0
// (Section 3.3.1, Eq. 2): its object-space hit point and the image area at t of a unit of
// its surface, the denominator of the density correction dchi/dx. Every frame is traced to
// each output frame of its window, T + 1 of them, so the window derives these once when it
// loads the frame (FrameWindow::load) rather than once per frame pair, and the tracers read
// them as contiguous arrays instead of gathering vertices through faces.
#pragma once

#include <cstdint>
#include <vector>

#include "pixtrace/core/math.h"

namespace pixtrace {

struct CameraState;
struct FrameState;
struct GBufferFrame;
struct Scene;
class FramePositions;

/// How a camera sees an object through its optical mapping: what the density term needs.
struct ObjectView {
  Vec4 depthRow;   ///< Last row of S O X: an object-space point's view depth.
  Vec3 eye;        ///< The camera centre mapped into object space (through O^-1).
  float scale = 1; ///< Uniform scale of O X.
};

/// The view of an object whose object-to-world mapping (optics included) is `opticalObjectToWorld`.
ObjectView objectView(const CameraState& camera, const Mat4& opticalObjectToWorld);

/// The image area, divided by f^2, of a unit object-space area at point p of a face with unit
/// normal n: s^3 |n.(p - eye)| / z^3, or 0 where that is not positive (behind the eye, NaN).
/// Its sign bit is clear exactly where n.(p - eye) > 0 (the side of the face the eye sees),
/// so one float carries both.
float signedImageArea(const ObjectView& view, Vec3 n, Vec3 p);

/// The magnitude of a signedImageArea value.
inline float imageArea(float signedArea) { return std::abs(signedArea); }
/// True where a signedImageArea value says n.(p - eye) > 0.
inline bool facesPositive(float signedArea) { return !std::signbit(signedArea); }

/// Per pixel of one frame, slot 0's node as tracing it to any t0 reads it. A miss keeps its
/// raster position instead of a point: the background stays where it was sampled, and a
/// frame of slot 0 alone then needs no sample offsets once it is loaded (FrameWindow).
struct PrimaryHits {
  std::vector<float> x, y, z;  ///< Object-space hit point at t (rest or deformed vertices); at misses x, y are the raster position, z 0.
  std::vector<float> area;     ///< signedImageArea at t; 0 at misses.
  /// The hit point of pixel i.
  Vec3 point(size_t i) const { return {x[i], y[i], z[i]}; }
  /// The raster position of pixel i's sample where slot 0 missed.
  Vec2 missRaster(size_t i) const { return {x[i], y[i]}; }
};

/// Which of frame g's slot-0 channels PrimaryHits takes the storage of (FrameWindow): a
/// channel no tracing reads again once the hits are derived is moved into them, and the hits
/// are derived in place (each pixel read before it is written).
struct PrimaryStorage {
  bool offsets = false;  ///< x, y hold g's sample offsets on entry (tracing reads a miss's position from the hits).
  bool uv = false;       ///< z, area hold slot 0's u, v on entry (re-shading recovers them from the point).
};

/// The channels a frame gives its PrimaryHits, the one rule FrameWindow::derivePrimary and
/// the memory estimate share: its offsets where it stores no secondary slot (their pencils
/// and misses read them), and then its slot-0 u, v where no object of `scene` deforms (a
/// deformed point at t0 needs them; a reflection's re-shading reads its parent's, which may
/// be slot 0's, so they go only with the offsets).
PrimaryStorage primaryStorageFor(bool storesSecondarySlots, const Scene& scene);

/// Fills `hits` for frame `g` at `state`, whose vertices are `positions`; `faceNormals` holds
/// each object's unit face normals at this frame (indexed by object). `storage` says which
/// channels hits holds on entry instead of g.
void derivePrimaryHits(const Scene& scene, const GBufferFrame& g, const FrameState& state,
                       const FramePositions& positions, const std::vector<const std::vector<Vec3>*>& faceNormals,
                       PrimaryHits& hits, PrimaryStorage storage = {});

}  // namespace pixtrace
