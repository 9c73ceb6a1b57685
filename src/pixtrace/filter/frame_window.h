// The sliding window of Section 3.5: G-buffer frames are read once, in order, and
// evicted when no later output frame needs them, so memory is bounded by T frames. Evicted
// frames keep their storage for the next frame read, so a long sequence allocates (and
// page-faults) only while the window first fills.
#pragma once

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "pixtrace/filter/pencil.h"
#include "pixtrace/filter/primary_hits.h"
#include "pixtrace/filter/settings.h"
#include "pixtrace/gbuffer/gbuffer.h"
#include "pixtrace/gbuffer/source.h"
#include "pixtrace/scene/frame_positions.h"

namespace pixtrace {

/// One G-buffer frame in memory, with what the tracer derives from it once.
struct LoadedFrame {
  int frame = 0;
  /// Without the channels `primary` took the storage of (derivePrimary): frames of slot 0
  /// alone hold no sample offsets, and of those, in sequences where no object deforms, no slot-0 u, v.
  GBufferFrame gbuffer;
  const FrameState* state = nullptr;             ///< Points into the manifest.
  FramePositions positions;                      ///< Every object's vertices at this frame (for hit points).
  std::vector<std::vector<Vec3>> deformedFaceNormals;  ///< Per object: unit object-space face normals at this frame (deforming objects only).
  PrimaryHits primary;  ///< Slot 0's hit points and image areas at this frame, for tracing it to any t0.
  // The three maps below are read at t0 only, so the window derives them for its target
  // frame alone (FrameWindow::acquire) and they are empty on every other frame: at 1280x720
  // that is 5 MB per frame, 70 MB of a window of 16 (issue 8).
  /// Per traced slot (0: primary, 1: mirrored): view depth (virtual, through the mirror, for
  /// slot 1), max over each pixel's 3x3 neighbourhood; +inf near misses and absent nodes.
  /// Only for HiddenTest::Neighbourhood9, slot 1's only when frames store slot 1 (FrameNeeds);
  /// empty otherwise.
  std::array<std::vector<float>, 2> depthMax3x3;
  /// Per traced slot: the same depths, max over the 2x2 pixels (x..x+1, y..y+1) at each
  /// (x, y), clamped at the borders: the four t0 samples around a raster position
  /// (HiddenTest::Nearest4). Slot 1's only when frames store slot 1.
  std::array<std::vector<float>, 2> depthMax2x2;
  /// Per traced slot: shadowKey(object, shadow bits) of the pixel's node where every node of
  /// its object in its 3x3 neighbourhood has those bits (no shadow boundary there at this
  /// frame), kMixedShadows elsewhere and at misses: re-shading's common test is one load.
  /// Slot 1's empty when frames do not store slot 1.
  std::array<std::vector<uint64_t>, 2> uniformShadows;
  /// Where this frame's curved reflections and refractions reach (for pencil tracing into this frame).
  PencilMap pencil;
};

/// A node's object and shadow bits as one word (LoadedFrame::uniformShadows).
inline uint64_t shadowKey(uint32_t object, uint32_t shadowBits) { return uint64_t(object) << 32 | shadowBits; }
/// The uniformShadows entry of a pixel near a shadow boundary, or of a miss: no traced node's key.
inline constexpr uint64_t kMixedShadows = ~uint64_t(0);

/// The frames [first, last] of one output frame's window, inside the sequence.
struct WindowRange {
  int first = 0, last = 0;
  int count() const { return last - first + 1; }
};

/// The window of T frames around t0, [t0 - T/2, t0 - T/2 + T - 1], kept inside the
/// sequence's frame numbers [sequenceFirst, sequenceLast]: slid inward (Slide) or cut (Clip).
WindowRange windowAround(int t0, int windowFrames, int sequenceFirst, int sequenceLast, WindowEnds ends);

/// What the filter's settings need derived from every frame it loads, beyond what every
/// setting needs: the rest is neither computed nor held.
struct FrameNeeds {
  bool internalReflections = false;  ///< Pencil maps of the internal-reflection path (FilterSettings::internalReflections).
  bool depthMax3x3 = false;          ///< depthMax3x3 (besides depthMax2x2), for HiddenTest::Neighbourhood9.
  bool operator==(const FrameNeeds&) const = default;
};

/// Holds the frames of the current window; loading is strictly sequential.
class FrameWindow {
 public:
  /// Reads frames from `source`, whose manifest must outlive the window, deriving `needs` for each.
  FrameWindow(GBufferSource& source, FrameNeeds needs);
  /// What the window derives for each frame.
  const FrameNeeds& needs() const { return needs_; }
  /// The window of T frames around t0 in this sequence (windowAround).
  WindowRange rangeFor(int t0, int windowFrames, WindowEnds ends) const;
  /// Makes exactly the frames of `range` resident (evicting others) and returns them in order,
  /// with the hiding maps (depthMax2x2, depthMax3x3, uniformShadows) derived for frame
  /// `target` of the range (the output frame t0) and for no other.
  std::vector<const LoadedFrame*> acquire(WindowRange range, int target);
  /// The largest number of frames held at once.
  int peakResident() const { return peak_; }
  /// How many frame files have been read (each once when outputs run in increasing order).
  int framesRead() const { return reads_; }

 private:
  /// Reads frame f into a pooled frame (or a new one) and derives what the tracer needs of every frame.
  std::unique_ptr<LoadedFrame> load(int frame);
  /// load's work on the frame it took: reads frame f (manifest index `index`) into it and derives.
  void readInto(LoadedFrame& loaded, int frame, int index);
  /// Derives the hiding maps of `frame`, in the storage of the last target's.
  void deriveTargetMaps(LoadedFrame& frame);
  /// Derives frame.primary, in the storage of the channels of frame.gbuffer no tracing reads again.
  void derivePrimary(LoadedFrame& frame) const;

  GBufferSource& source_;
  const Manifest& manifest_;
  std::map<int, std::unique_ptr<LoadedFrame>> resident_;
  std::vector<std::unique_ptr<LoadedFrame>> pool_;
  std::vector<float> depthScratch_;  ///< Raw per-pixel depths before their 3x3 maximum.
  std::vector<std::vector<Vec3>> restFaceNormals_;  ///< Per mesh, for the rigid objects' PrimaryHits.
  LoadedFrame* target_ = nullptr;    ///< The frame (resident or pooled) that holds the hiding maps.
  int targetFrame_ = 0;              ///< The frame number they were derived for.
  int peak_ = 0;
  int reads_ = 0;
  FrameNeeds needs_;
};

/// Unit object-space normal of every face of a mesh whose vertices are `positions`.
std::vector<Vec3> faceNormals(const Mesh& mesh, const std::vector<Vec3>& positions);
/// Per mesh of `scene`: its face normals at rest (what rigid objects show in every frame).
std::vector<std::vector<Vec3>> restFaceNormals(const Scene& scene);

}  // namespace pixtrace
