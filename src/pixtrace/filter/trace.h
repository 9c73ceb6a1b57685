// Tracing G-buffer samples of frame t to frame t0's image plane (Sections 3.3.1-3.3.2).
//
// Every node follows one chain:  surface point at t0 (object space)
//   -> X(t0) world -> optical mapping O(t0) (identity, or a mirror's beam matrix)
//   -> S(t0) raster.
// Rigid and deformed nodes differ only in where the surface point comes from (stored
// point vs sigma(s, t0), Eq. 8); primary and mirrored nodes only in O. So all of them
// share ObjectRoute and traceSample; nothing is written per case.
#pragma once

#include <cstdint>
#include <vector>

#include "pixtrace/filter/frame_window.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

class Relighter;

/// Marks background (ray misses) in traced samples; sorts behind every surface.
constexpr uint32_t kBackgroundObject = 0xFFFFFFFEu;

/// Per-object data to take a node of frame t to t0's raster.
struct ObjectRoute {
  Mat4 toRasterT0;       ///< S(t0) O(t0) X(t0): object space at t0 -> homogeneous raster.
  Vec3 eyeObjectT0;      ///< Camera centre mapped into object space at t0 (through O^-1).
  Vec3 eyeObjectT;       ///< The same at t.
  float scaleT0 = 1, scaleT = 1;  ///< Uniform scale of O X at t0 and t (for the density term).
  const std::vector<Vec3>* positionsT0 = nullptr;  ///< Deformed vertices at t0; null for rigid objects.
  const std::vector<Vec3>* faceNormalsT0 = nullptr;
  const std::vector<Vec3>* faceNormalsT = nullptr;
  uint32_t changedLights = 0;  ///< Lights whose illumination of the object differs between t and t0.
};

/// A node traced to t0: where it lands, how much it counts, and its colour at t0.
struct TracedSamples {
  std::vector<float> x, y, depth, weight, r, g, b;
  std::vector<uint32_t> object;
  std::vector<uint8_t> reshaded;
  void resize(size_t n);
};

/// Why a traced node is not splatted.
enum class TraceOutcome : uint8_t { Landed, Offscreen, Hidden };

/// Geometry shared by every frame pair: rest face normals and t0's deformed vertices.
struct TraceGeometry {
  const Scene* scene = nullptr;
  std::vector<std::vector<Vec3>> restFaceNormals;   ///< Per mesh.
  std::vector<std::vector<Vec3>> positionsT0;       ///< Per object (deforming objects only).
  std::vector<std::vector<Vec3>> faceNormalsT0;     ///< Per object (deforming objects only).
};

/// Traces the slot-0 nodes of one source frame to t0.
class NodeTracer {
 public:
  NodeTracer(const TraceGeometry& geometry, const LoadedFrame& source, const LoadedFrame& target,
             const Relighter* relighter, bool useFinalColour);
  /// Traces source pixels [begin, end) into out (indexed by source pixel); returns counts of
  /// Landed, Offscreen and Hidden.
  std::array<uint64_t, 3> trace(size_t begin, size_t end, TracedSamples& out, uint64_t& reshadedCount) const;

 private:
  TraceOutcome traceSample(size_t i, TracedSamples& out, bool& reshaded) const;
  ObjectRoute makeRoute(uint32_t object) const;

  const TraceGeometry& geometry_;
  const LoadedFrame& source_;
  const LoadedFrame& target_;
  const Relighter* relighter_;
  bool useFinalColour_;
  std::vector<ObjectRoute> routes_;
  float focalRatio2_ = 1;
};

}  // namespace pixtrace
