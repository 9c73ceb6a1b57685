// The block tracer's interface: primary nodes of rigid objects, and misses, traced in SIMD
// lanes of consecutive source pixels (trace_simd.cpp, Google Highway with runtime dispatch).
// Every other node (deformed objects, mirror and refraction slots) is flagged for
// NodeTracer::traceSample, and landed lanes are re-shaded by the scalar reshadeNode, so
// each special case keeps one implementation. The lanes settle only re-shading's common
// case, where the answer is certainly "no" (SimdTraceBlock::settled); every other landed
// lane asks Relighter::needsReshade.
// The lanes repeat traceSample's arithmetic operation for operation (separate multiplies
// and adds, exact division), so a lane's result is the same bits as the scalar path's.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pixtrace {

// Density correction bounds: beyond these the local linearisation (Eq. 2's dchi/dx) is
// unreliable (grazing views), and a single sample must not dominate a pixel.
constexpr float kMinDensity = 1.f / 16.f;
constexpr float kMaxDensity = 16.f;
// A sample is hidden at t0 when it lies this much (relative) behind every t0 surface near it.
constexpr float kHiddenDepthTolerance = 0.02f;

/// Pixels per call of the block tracer: enough to amortise the dispatch, small enough for L1.
constexpr size_t kSimdBlockPixels = 256;

/// A block pixel's status meaning "trace this node with the scalar traceSample".
constexpr int32_t kTraceScalar = -1;
/// SimdTraceBlock::band of a pixel the lanes did not file (not landed, or landed with
/// re-shading left to decide): the scalar loop after the lanes takes it.
constexpr int32_t kBandUnfiled = -2;

/// One object's route as the lanes read it: the X, Y and W rows of S(t0) O(t0) X(t0), how t0
/// sees the object, and its face normals; `simd` is false where the object needs the scalar
/// path (it deforms). What the node needs of its own frame t comes from PrimaryHits.
struct SimdRoute {
  std::array<float, 12> rows{};      ///< Rows 0, 1 and 3 of ObjectRoute::toRasterT0.
  std::array<float, 3> eyeT0{};      ///< ObjectRoute::viewT0.eye.
  float scaleT0 = 1;                 ///< ObjectRoute::viewT0.scale.
  const float* faceNormals = nullptr;  ///< x, y, z per face (the same at t and t0).
  std::array<float, 3> eyeT{};       ///< ObjectRoute::viewT.eye (the view-change test).
  uint32_t changedLights = 0;        ///< ObjectRoute::changedLights.
  bool viewDependent = false;        ///< Relighter::viewDependent of the object.
  bool simd = false;
};

/// What the block tracer reads: slot 0 of the source frame (ids, PrimaryHits), the routes,
/// and t0's depth maxima.
struct SimdTraceInput {
  const uint32_t* objectId = nullptr;  ///< Slot 0's NodeLayer channels.
  const uint32_t* faceId = nullptr;
  const float* pointX = nullptr;       ///< PrimaryHits of the source frame (a miss's raster position in x, y).
  const float* pointY = nullptr;
  const float* pointZ = nullptr;
  const float* areaT = nullptr;
  const SimdRoute* routes = nullptr;  ///< One per object.
  uint32_t objectCount = 0;
  int width = 0, height = 0;          ///< t0's raster (the source frame's too).
  float focalRatio2 = 1;              ///< (f(t0) / f(t))^2.
  const float* hidingDepth = nullptr; ///< depthMax2x2[0] (Nearest4) or depthMax3x3[0] (Neighbourhood9).
  bool nearest4 = true;               ///< HiddenTest::Nearest4: look up at the raster position, else at the landing pixel.
  /// Re-shading's common case (Relighter::settlesInLanes): slot 0's shadow bits and t0's
  /// LoadedFrame::uniformShadows[0] read as (shadow bits, object) word pairs; null where the
  /// lanes settle nothing (no re-shading decision for this frame pair, or ReshadeMode::Always).
  const uint32_t* shadowBits = nullptr;
  const uint32_t* uniformShadowsT0 = nullptr;
  float viewChangeCosine = 1;         ///< Relighter::kViewChangeCosine plus a margin for the lanes' rounding.
  /// The node's colour (GBufferFrame::pixelColour) where the lanes give it (slot 0 is the
  /// only traced path); null where NodeTracer::nodeColour decides.
  const float* colourR = nullptr;
  const float* colourG = nullptr;
  const float* colourB = nullptr;
  bool colourOfNode0 = false;  ///< r, g, b are node 0's and the colour is 0 + 1 x each (pixelColour); else they are the colour.
  /// Set: the lanes also pack each landed sample as the box kernel's band lists hold it
  /// (BoxSampleLayout::pack, flows.h), with this layout's cell bits and background code.
  bool packBoxes = false;
  int boxCellBits = 0;
  uint32_t boxBackground = 0;
  /// With packBoxes: landed surface lanes whose re-shading is not settled may still need it
  /// (a relighter, and t != t0), so they are not filed.
  bool reshadeUnsettled = false;
};

/// The block tracer's result per pixel: a TraceOutcome (as int32), or kTraceScalar; where
/// Landed, the landed sample's raster position, depth and density weight, its object-space
/// point (for re-shading), and whether re-shading is settled as not needed (non-zero: t0's
/// neighbourhood has the node's object and shadow bits, no light it sees changed, and the
/// view did not turn; zero: Relighter::needsReshade decides).
struct SimdTraceBlock {
  std::array<int32_t, kSimdBlockPixels> status, settled;
  std::array<float, kSimdBlockPixels> x, y, depth, weight;
  std::array<float, kSimdBlockPixels> px, py, pz;
  /// With SimdTraceInput::packBoxes: where filed, the node's colour, and the band and key of
  /// its packed record (PackedBoxSample::key); band -1 where pack() drops the sample (past
  /// the image's far edges), kBandUnfiled where the lanes did not file it.
  std::array<float, kSimdBlockPixels> r, g, b;
  std::array<int32_t, kSimdBlockPixels> band, key;
};

/// Traces source pixels [begin, begin + count) (count <= kSimdBlockPixels) on the best SIMD
/// target of this CPU.
void traceBlockSimd(const SimdTraceInput& input, size_t begin, size_t count, SimdTraceBlock& out);

/// The SIMD targets (Highway's names) the block tracer was compiled for that this CPU runs,
/// best first; while one is pinned, that one alone.
std::vector<std::string> simdTargetNames();

/// Makes traceBlockSimd run target k of simdTargetNames() (as PIXTRACE_SIMD_TARGET=NAME does
/// for a whole process), or the best again for k < 0 (for tests: every target must give the
/// scalar path's bits). Not for use while tracing.
void pinSimdTarget(int k);

}  // namespace pixtrace
