// Tracing G-buffer samples of frame t to frame t0's image plane (Sections 3.3.1-3.3.2).
//
// Every node follows one chain:  surface point at t0 (object space)
//   -> X(t0) world -> optical mapping O(t0) (identity, or a planar mirror's beam matrix M)
//   -> S(t0) raster.
// Rigid and deformed nodes differ only in where the surface point comes from (stored
// point vs sigma(s, t0), Eq. 8); primary and mirrored nodes only in O (Eq. 9). So all of
// them share ObjectRoute and traceSample; nothing is written per case. Refracted nodes and
// reflections off curved mirrors end the chain with pencil tracing (Eq. 10-11, pencil.h) in
// place of S(t0) O(t0); their density term is the pencil's area ratio. Every traced node,
// optical ones included, is re-shaded with t0's lights where step 2.2.2 asks (Section 3.2);
// a pencil-traced leaf is lit as seen from its parent's point at t0.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "pixtrace/filter/flows.h"
#include "pixtrace/filter/frame_window.h"
#include "pixtrace/filter/primary_hits.h"
#include "pixtrace/filter/ray_tree.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/filter/trace_simd.h"
#include "pixtrace/scene/scene.h"

namespace pixtrace {

class Relighter;

/// Per-object data to take a node of frame t to t0's raster.
struct ObjectRoute {
  Mat4 toRasterT0;       ///< S(t0) O(t0) X(t0): object space at t0 -> homogeneous raster.
  ObjectView viewT0;     ///< How t0's camera sees the object through O(t0) (its eye in object space, scale).
  ObjectView viewT;      ///< The same at t (the density term's denominator).
  Vec3 eyeWorldT0;       ///< The (virtual) viewer in world space at t0, for view-dependent shading.
  Mat4 worldToObjectT, worldToObjectT0;  ///< X(t)^-1 and X(t0)^-1, for a pencil-traced leaf's viewer.
  const std::vector<Vec3>* positionsT = nullptr;   ///< Vertices at t (rest or deformed): the node's hit point.
  const std::vector<Vec3>* positionsT0 = nullptr;  ///< Deformed vertices at t0; null for rigid objects.
  const std::vector<Vec3>* faceNormalsT0 = nullptr;
  const std::vector<Vec3>* faceNormalsT = nullptr;
  uint32_t changedLights = 0;  ///< Lights whose illumination of the object differs between t and t0.
  uint32_t mirror = kNone;     ///< For mirrored nodes: the mirror that must be visible where they land.
};

/// A node traced to t0: where it lands, how much it counts, and its colour at t0. One
/// record of 32 bytes, so a landed sample is written once and read once, sequentially.
struct TracedSample {
  float x, y, depth, weight;  ///< Raster position at t0, view depth at t0, density weight.
  float r, g, b;              ///< Colour at t0 (re-shaded where needed).
  uint32_t object;            ///< Object id, or kBackgroundObject.
};

/// Why a traced node is not splatted.
enum class TraceOutcome : uint8_t { Landed, Offscreen, Hidden, Absent };

/// Counts one traced node's outcome.
inline void countOutcome(TraceCounts& counts, TraceOutcome outcome, bool reshaded) {
  counts.reshaded += reshaded;
  switch (outcome) {
    case TraceOutcome::Landed: ++counts.landed; break;
    case TraceOutcome::Offscreen: ++counts.offscreen; break;
    case TraceOutcome::Hidden: ++counts.hidden; break;
    case TraceOutcome::Absent: ++counts.absent; break;
  }
}

/// Geometry shared by every frame pair: rest face normals and t0's deformed vertices.
struct TraceGeometry {
  /// The geometry of `scene` at rest (its face normals and duals); positionsT0 unset.
  static TraceGeometry of(const Scene& scene);
  const Scene* scene = nullptr;
  std::vector<std::vector<Vec3>> restFaceNormals;   ///< Per mesh.
  /// Per mesh: each face's barycentric dual at rest, for the (u, v) of re-shaded rigid hits.
  std::vector<std::vector<BarycentricDual>> restFaceDuals;
  const FramePositions* positionsT0 = nullptr;      ///< Vertices at t0, for the current output frame.
  std::vector<std::vector<Vec3>> faceNormalsT0;     ///< Per object (deforming objects only).
};

/// Traces the nodes of one slot of one source frame to t0.
class NodeTracer {
 public:
  /// `slot` is the start slot of one of the first `tracedPaths` paths of kTracedPathSlot.
  /// slot 0: primary nodes, whose colour includes what the other traced paths do not carry
  /// (tracedPaths 1: everything). kMirrorSlot: the reflected subtree, by beam tracing off
  /// planar mirrors and pencil tracing off curved ones. kRefractionSlot and kInternalSlot:
  /// the refraction chain and the internal reflection's chain, by pencil tracing.
  NodeTracer(const TraceGeometry& geometry, const LoadedFrame& source, const LoadedFrame& target,
             const Relighter* relighter, uint32_t slot, uint32_t tracedPaths, HiddenTest hiddenTest);
  /// Traces source pixels [begin, end), hands each landed sample to `landed` in source order
  /// (a callable taking a const TracedSample&), and counts what happened.
  /// Takes the SIMD block tracer where it applies (simdApplies), else the scalar path.
  template <class Sink>
  TraceCounts trace(size_t begin, size_t end, Sink&& landed) const {
    return simd_ ? traceBlocks(begin, end, landed) : traceScalar(begin, end, landed);
  }
  /// trace on the scalar path alone: the reference the block tracer matches bit for bit.
  template <class Sink>
  TraceCounts traceScalar(size_t begin, size_t end, Sink&& landed) const {
    TraceCounts counts;
    TracedSample sample;
    for (size_t i = begin; i < end; ++i) {
      bool reshaded = false;
      TraceOutcome outcome = traceSample(i, sample, reshaded);
      countOutcome(counts, outcome, reshaded);
      if (outcome == TraceOutcome::Landed) landed(sample);
    }
    return counts;
  }
  /// trace with the block tracer (trace_simd.h), whose lanes that are not the common case
  /// are traced by traceSample in their turn, so samples still reach `landed` in source order.
  template <class Sink>
  TraceCounts traceBlocks(size_t begin, size_t end, Sink&& landed) const {
    return traceLaneBlocks(begin, end, simdInput_, landed, [](const SimdTraceBlock&, size_t, size_t, size_t) { return 0; });
  }
  /// trace for the box kernel: hands each landed sample to `packed` (a callable taking int band,
  /// const PackedBoxSample&) as the filter's band lists hold it (BoxSampleLayout::pack; a
  /// sample past the image's far edges is dropped), in source order. Where the block tracer
  /// applies and slot 0 is the only traced path, its lanes pack the samples that need no
  /// re-shading themselves; the records are the bits packing trace()'s samples gives.
  template <class Sink>
  TraceCounts traceBoxes(size_t begin, size_t end, const BoxSampleLayout& layout, Sink&& packed) const {
    return traceBoxes(begin, end, layout, packed, [&](int band, const SimdTraceBlock& block, size_t from, size_t to) {
      for (size_t k = from; k < to; ++k) packed(band, lanesRecord(block, k));
    });
  }
  /// traceBoxes, where the lanes' records come in runs: `packedRun(band, block, from, to)`
  /// takes block entries [from, to), consecutive samples of one band (their records are
  /// lanesRecord(block, k); lanesColumns(block, from) gives them by column), so the sink files
  /// a run with one look-up of its list.
  template <class Sink, class RunSink>
  TraceCounts traceBoxes(size_t begin, size_t end, const BoxSampleLayout& layout, Sink&& packed,
                         RunSink&& packedRun) const {
    auto pack = [&](const TracedSample& s) {
      int band = 0;
      uint32_t key = 0;
      if (layout.pack(s.x, s.y, s.object, band, key)) packed(band, PackedBoxSample{s.depth, s.weight, s.r, s.g, s.b, key});
    };
    if (!simd_ || !simdInput_.colourR) return trace(begin, end, pack);
    SimdTraceInput input = simdInput_;
    input.packBoxes = true;
    input.boxCellBits = layout.cellBits;
    input.boxBackground = layout.background;
    input.reshadeUnsettled = reshadePair_;
    return traceLaneBlocks(begin, end, input, pack, [&](const SimdTraceBlock& block, size_t k, size_t, size_t count) {
      // Filed by the lanes (landed with nothing to re-shade): the lanes' record is the sample.
      const int32_t band = block.band[k];
      if (band == kBandUnfiled) return size_t(0);
      size_t to = k + 1;
      while (to < count && block.band[to] == band) ++to;
      if (band >= 0) packedRun(band, block, k, to);  // else past the image's far edges: dropped as pack() drops it
      return to - k;
    });
  }
  /// The box kernel's record of block entry k, as the lanes packed it.
  static PackedBoxSample lanesRecord(const SimdTraceBlock& block, size_t k) {
    return {block.depth[k], block.weight[k], block.r[k], block.g[k], block.b[k], static_cast<uint32_t>(block.key[k])};
  }
  /// The box kernel's records of block entries k onwards, by column (lanesRecord's fields).
  static BoxSampleColumns lanesColumns(const SimdTraceBlock& block, size_t k) {
    return {block.depth.data() + k, block.weight.data() + k, block.r.data() + k, block.g.data() + k, block.b.data() + k,
            reinterpret_cast<const uint32_t*>(block.key.data()) + k};
  }
  /// True when this tracer can take the block tracer: slot 0, and PIXTRACE_SCALAR_TRACE
  /// unset (set, it forces the scalar path everywhere).
  bool simdApplies() const { return simdApplies_; }
  /// Of source pixels [begin, end): how many the block tracer's lanes trace themselves (the
  /// rest go to traceSample), and of those how many landed with re-shading settled as not
  /// needed in the lanes; zeros where it does not apply. For tests and diagnostics.
  struct SimdShare {
    size_t traced = 0, settled = 0;
  };
  SimdShare simdShare(size_t begin, size_t end) const {
    SimdShare share;
    SimdTraceBlock block;
    for (size_t first = begin; simd_ && first < end; first += kSimdBlockPixels) {
      size_t count = std::min(kSimdBlockPixels, end - first);
      traceBlockSimd(simdInput_, first, count, block);
      for (size_t k = 0; k < count; ++k) {
        share.traced += block.status[k] != kTraceScalar;
        share.settled += block.status[k] == static_cast<int32_t>(TraceOutcome::Landed) && block.settled[k];
      }
    }
    return share;
  }
  /// Turns the block tracer on or off for trace() (off is the scalar path); on only where it applies.
  void useSimd(bool on) { simd_ = on && simdApplies_; }

 private:
  /// Fills simdRoutes_ and simdInput_ and decides simdApplies_ (called by the constructor).
  void prepareSimd();
  /// The block loop of traceBlocks and traceBoxes: source pixels [begin, end) traced by the
  /// lanes as `input` asks, a block at a time. `direct(block, k, pixel, count)` may take a
  /// run of lanes from entry k on (it returns how many, or 0), each of them Landed and not
  /// re-shaded, as the counts take them; every other landed
  /// sample goes to `landed` as a TracedSample (traceSample's lanes in their turn, so the
  /// order is the source order).
  template <class Sink, class Direct>
  TraceCounts traceLaneBlocks(size_t begin, size_t end, const SimdTraceInput& input, Sink&& landed,
                              Direct&& direct) const {
    TraceCounts counts;
    TracedSample sample;
    SimdTraceBlock block;
    for (size_t first = begin; first < end; first += kSimdBlockPixels) {
      size_t count = std::min(kSimdBlockPixels, end - first);
      traceBlockSimd(input, first, count, block);
      for (size_t k = 0; k < count; ++k) {
        bool reshaded = false;
        TraceOutcome outcome;
        if (block.status[k] == kTraceScalar) {
          outcome = traceSample(first + k, sample, reshaded);
          if (outcome == TraceOutcome::Landed) landed(sample);
        } else if (const size_t taken = direct(block, k, first + k, count)) {
          counts.landed += taken;  // every one Landed, none re-shaded
          k += taken - 1;
          continue;
        } else {
          // A record of its own, never passed by address: the compiler keeps it in registers, so
          // the sink does not reload from the stack what was just stored there (a stall).
          TracedSample lane;
          outcome = blockSample(block, k, first + k, lane, reshaded);
          if (outcome == TraceOutcome::Landed) landed(lane);
        }
        countOutcome(counts, outcome, reshaded);
      }
    }
    return counts;
  }
  /// The record of block pixel k (source pixel i) that the lanes traced, re-shaded as
  /// traceSample would.
  TraceOutcome blockSample(const SimdTraceBlock& block, size_t k, size_t i, TracedSample& out, bool& reshaded) const {
    auto outcome = static_cast<TraceOutcome>(block.status[k]);
    if (outcome != TraceOutcome::Landed) return outcome;
    uint32_t object = source_.gbuffer.nodes[0].objectId[i];
    Vec3 colour = nodeColour(i);
    if (object == kNone) {
      object = kBackgroundObject;  // the background is never re-shaded
    } else if (reshadePair_ && !block.settled[k]) {
      size_t landing = static_cast<size_t>(block.y[k]) * target_.gbuffer.width + static_cast<size_t>(block.x[k]);
      reshaded = reshadeNode(i, object, routes_[object], landing, {block.px[k], block.py[k], block.pz[k]}, colour);
    }
    out.x = block.x[k];
    out.y = block.y[k];
    out.depth = block.depth[k];
    out.weight = block.weight[k];
    out.object = object;
    out.r = colour.x; out.g = colour.y; out.b = colour.z;
    return outcome;
  }
  /// The barycentric (u, v) of the node of `object` at source pixel i (slot_) whose point at
  /// t0 is pointT0: stored, or recovered from the point where the frame gave them away.
  Vec2 surfaceUv(size_t i, uint32_t object, Vec3 pointT0) const;
  /// Step 2.2.2 for a node of `object` (slot_, source pixel i) landing in pixel `landing`
  /// with object-space point pointT0: re-shades its own part of `colour` with t0's lights
  /// when needed; true if it did.
  bool reshadeNode(size_t i, uint32_t object, const ObjectRoute& route, size_t landing, Vec3 pointT0,
                   Vec3& colour) const;
  TraceOutcome traceSample(size_t i, TracedSample& out, bool& reshaded) const;
  TraceOutcome tracePencil(size_t i, PencilPath path, TracedSample& out, bool& reshaded) const;
  /// Step 2.2.2 for a pencil-traced leaf landing in pixel `landing`: re-shades its own part of
  /// `colour` with t0's lights (seen from its parent's point at t0) when needed; true if it did.
  bool reshadeLeaf(size_t i, uint32_t leaf, PencilPath path, Vec3 pointT0, size_t landing, Vec3& colour) const;
  ObjectRoute makeRoute(uint32_t object, const Mat4& opticalT, const Mat4& opticalT0, uint32_t mirror) const;
  const ObjectRoute* routeFor(size_t i, uint32_t object) const;
  bool mirrorVisibleAt(uint32_t mirror, size_t landing) const;
  /// The depth a node landing at raster (x, y) in pixel `landing` must not lie behind (HiddenTest).
  float hidingDepth(float x, float y, size_t landing) const;
  /// The colour node i carries on this tracer's path. Inline for the common case, slot 0
  /// with no other path traced (its stored colour), so the lanes' caller keeps it in registers.
  Vec3 nodeColour(size_t i) const {
    const GBufferFrame& g = source_.gbuffer;
    if (slot_ == 0 && tracedPaths_ <= 1) return g.pixelColour(i);
    return pathColour(i);
  }
  /// nodeColour where other paths carry part of the colour, or for the other slots.
  Vec3 pathColour(size_t i) const;

  const TraceGeometry& geometry_;
  const LoadedFrame& source_;
  const LoadedFrame& target_;
  const Relighter* relighter_;
  uint32_t slot_;
  uint32_t tracedPaths_;
  HiddenTest hiddenTest_;
  std::vector<ObjectRoute> routes_;                  ///< One per object, under its own motion.
  std::vector<std::vector<ObjectRoute>> mirrorRoutes_;  ///< Slot 1, beam-traced: per source-frame matrix, per object.
  float focalRatio2_ = 1;
  std::vector<SimdRoute> simdRoutes_;  ///< routes_ as the block tracer reads them.
  SimdTraceInput simdInput_;
  bool simdApplies_ = false, simd_ = false;
  bool reshadePair_ = false;  ///< Landed nodes may need re-shading: a relighter, and t != t0.
};

}  // namespace pixtrace
