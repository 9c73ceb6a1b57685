// Occluding flows (SHINYA93): the samples gathered into one pixel of t0 are separated by
// surface (object and depth), each flow is normalised on its own, and the flows are
// alpha-blended front to back with a coverage estimated from their kernel weight.
//
// Samples arrive at random sub-pixel positions (they were traced from other frames), so
// each pixel is post-stratified into 2x2 quadrants: flows are normalised and blended per
// quadrant and the quadrants averaged. That weighs a clump of samples in one corner no
// more than a lone sample in another, as stratified supersampling does. The 4x4 mode
// (SubpixelStrata::Fine, issue 11) post-stratifies into 16 cells instead; a cell no sample
// reached takes the mean of its quadrant's filled cells, and an empty quadrant the mean of
// the filled quadrants. The plane mode (SubpixelStrata::Plane, issue 11) keeps one cell per
// pixel: a flow's samples fit a least-squares colour plane over their positions (4x4 cell
// centres), and the flow shows that plane's value at the pixel's centre, the box-filtered
// mean of a linear colour whatever the samples' spread; its coverage comes from its weight.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>
#include <vector>

#include "pixtrace/core/image.h"
#include "pixtrace/core/pixel_kernel.h"
#include "pixtrace/filter/edge_visibility.h"
#include "pixtrace/filter/settings.h"

namespace pixtrace {

struct TracedSample;

/// Marks background (ray misses) in traced samples; sorts behind every surface.
constexpr uint32_t kBackgroundObject = 0xFFFFFFFEu;

/// Most flows one pixel can hold (FilterSettings::maxFlows is clamped to it).
constexpr int kMaxFlows = 4;
/// Classes of surfaces whose pixel share resolve() reports (1 = mirror, 2 = glass; 0 unused).
constexpr int kSurfaceClasses = 3;
/// Post-stratification cells per pixel (2x2 quadrants).
constexpr int kQuadrants = 4;
/// Post-stratification cells per pixel in the 4x4 mode.
constexpr int kFineStrata = 16;
/// The quadrant (0..3) that 4x4 stratum s (row-major) lies in.
constexpr int quadrantOfStratum(int s) { return ((s & 3) >> 1) + 2 * (s >> 3); }

/// One flow of a pixel: a surface (object at about one depth) and what its samples summed to.
struct Flow {
  uint32_t object;
  float depth;                 ///< Depth of the flow's first sample: its key.
  uint64_t seen;               ///< Bit per gathered frame (or group of frames) that contributed.
  /// Per quadrant: the sums of kernel weight x density and of weight x r, g, b, side by
  /// side so a splat adds one vector of four. The plane mode keeps its moments here instead
  /// (PlaneMoments).
  std::array<std::array<float, 4>, kQuadrants> sum;
};

/// The plane mode's use of Flow::sum: with w a sample's weight, c its colour and (dx, dy) the
/// centre of its 4x4 cell from the pixel's centre, the sums of w, w dx, w dy, w dx^2,
/// w dx dy, w dy^2, then of w c, w dx c and w dy c per channel (15 of the 16 floats).
namespace PlaneMoments {
constexpr int kWeight = 0, kX = 1, kY = 2, kXX = 3, kXY = 4, kYY = 5, kColour = 6, kXColour = 9, kYColour = 12;
/// Flow f's moments.
inline float* of(Flow& f) { return f.sum[0].data(); }
inline const float* of(const Flow& f) { return f.sum[0].data(); }
}  // namespace PlaneMoments

/// The slopes of the plane mode's colour plane are shrunk by a ridge of this much per unit of
/// weight (a quarter of the variance of positions spread evenly over a pixel), so that few or
/// clustered samples do not fit slopes they cannot support. Checker over all 96 frames scored
/// 41.44, 41.45, 41.41 and 41.20 dB with 0.01, 0.02, 0.035 and 0.08 (docs/RESULTS.md, issue 11).
constexpr double kPlaneRidge = 0.02;

/// log2 of kFlowBandRows (the lanes find a sample's band by this shift).
constexpr int kFlowBandShift = 3;
/// Rows of the output image whose cells one parallel splat task owns (filter.cpp bins
/// samples by these bands); each band keeps its own pool of overflow flows.
constexpr int kFlowBandRows = 1 << kFlowBandShift;

/// The flows of one pixel. Most pixels show one surface, so the first flow is inline and
/// a cell is 96 bytes (a quarter of holding kMaxFlows inline: a region of the gather keeps
/// its cells in cache for the whole window only while they are small); a second surface
/// takes a block of kMaxFlows - 1 flows from its band's pool.
struct FlowCell {
  uint32_t count;
  uint32_t epoch;     ///< The output frame the cell belongs to: cells of older frames count as empty.
  uint32_t overflow;  ///< Index of the cell's extra flows in its band's pool (count > 1).
  uint32_t unused;
  Flow first;
};
/// The extra flows of one cell.
using FlowOverflow = std::array<Flow, kMaxFlows - 1>;

/// Rows of the output image per region of the gather for images `height` rows tall: a
/// sixteenth of the height in whole bands, from 16 to 32 rows. One task per region traces the
/// region's source rows of every frame of the window and splats at once the samples that land
/// in the region's own rows, whose cells then stay in cache for the whole window; the samples
/// that land in another region (motion across its edge) are filed and splatted after every
/// region's own (filter.cpp). So a cell adds its own region's samples in window order, then
/// the others' in window order, region by region. Before, the filter filed every sample and
/// splatted it from memory later: that round trip was 45% of the tracing time at 1280x720.
/// Taller regions file fewer samples (on checker at 720p, 32 rows file 9% of them in 34 MB,
/// 16 rows 17% in 66 MB) but keep fewer cells in cache (64 rows were 8% slower); with fewer
/// than 16 regions the threads wait on the last ones (docs/RESULTS.md, issue 8).
constexpr int gatherRegionRows(int height) {
  return std::clamp(height / 16 / kFlowBandRows * kFlowBandRows, 2 * kFlowBandRows, 4 * kFlowBandRows);
}

/// Column (row) of the 4x4 stratum of pixel column (row) p that raster coordinate v falls in,
/// or faces (for kernels wider than a pixel): the nearest column inside the pixel.
inline int stratumColumn(float v, int p) { return std::clamp(static_cast<int>((v - static_cast<float>(p)) * 4.f), 0, 3); }
/// The 4x4 stratum (0..15, row-major) of pixel (px, py) that the sample at (x, y) falls in or faces.
inline int stratumOf(float x, float y, int px, int py) { return stratumColumn(x, px) + 4 * stratumColumn(y, py); }

/// A box-kernel sample as its band's list holds it: 24 bytes where a TracedSample takes 32
/// (issue 8: the samples filed across the gather's regions are a large buffer at 720p).
/// The box kernel needs only the sample's pixel and 4x4 stratum of its raster position, so
/// those and the object share one word; the splat sums exactly what it would from the floats.
struct PackedBoxSample {
  float depth, weight;  ///< View depth at t0, density weight.
  float r, g, b;        ///< Colour at t0.
  uint32_t key;         ///< Object code, pixel within the band, stratum (BoxSampleLayout).
};

/// A run of box-kernel samples by field, a column each (BoxSampleList's blocks): the lanes
/// file a run as six copies of their own arrays instead of building records one by one.
struct BoxSampleColumns {
  const float* depth;
  const float* weight;
  const float* r;
  const float* g;
  const float* b;
  const uint32_t* key;
  /// The columns of one record (a run of one sample).
  static BoxSampleColumns of(const PackedBoxSample& s) { return {&s.depth, &s.weight, &s.r, &s.g, &s.b, &s.key}; }
};

/// How PackedBoxSample::key packs, for images of one size and a scene's objects:
/// object code << (cellBits + 4) | pixel within the band (row in band x width + column) << 4 | stratum.
struct BoxSampleLayout {
  int width = 0, height = 0;
  int cellBits = 0;         ///< Bits of the pixel index within a band of kFlowBandRows rows.
  uint32_t background = 0;  ///< The object code of kBackgroundObject: the largest code.

  /// The layout for images of `width` x `height` showing objects 0..objects-1, or nullopt
  /// where the pixel and object indices do not fit in one word together (the filter then
  /// keeps TracedSample).
  static std::optional<BoxSampleLayout> of(int width, int height, size_t objects);
  /// The band and key of a sample of `object` (an id, or kBackgroundObject) at raster (x, y),
  /// both >= 0; false where it lies past the image's far edges, where splatting drops it.
  bool pack(float x, float y, uint32_t object, int& band, uint32_t& key) const {
    // In quarter pixels: 4x is exact, so its whole part is 4 px plus stratumColumn(x, px),
    // the same bits as stratumOf with two conversions instead of four.
    const int qx = static_cast<int>(x * 4.f), qy = static_cast<int>(y * 4.f);
    const int px = qx >> 2, py = qy >> 2;
    if (px >= width || py >= height) return false;
    band = py / kFlowBandRows;
    const auto cell = static_cast<uint32_t>((py - band * kFlowBandRows) * width + px);
    const uint32_t code = object == kBackgroundObject ? background : object;
    key = code << (cellBits + 4) | cell << 4 | static_cast<uint32_t>((qx & 3) + 4 * (qy & 3));
    return true;
  }
  /// The object id (or kBackgroundObject) of `key`.
  uint32_t objectOf(uint32_t key) const {
    const uint32_t code = key >> (cellBits + 4);
    return code == background ? kBackgroundObject : code;
  }
  /// The pixel within its band of `key`.
  uint32_t cellOf(uint32_t key) const { return (key >> 4) & ((uint32_t(1) << cellBits) - 1); }
  /// The 4x4 stratum of `key`.
  static int stratumOfKey(uint32_t key) { return static_cast<int>(key & 15); }
};

/// The accumulation buffer of one output frame.
class FlowBuffer {
 public:
  /// Empties the buffer for a window of `frames` gathered frames whose samples weigh
  /// `frameWeights[k]` (empty: 1 each; any positive scale), post-stratified by `strata`
  /// and blended by `coverage` (settings.h). Cells are not cleared here but on first
  /// touch (an epoch stamp), so a frame pays only for the cells it uses.
  void reset(int width, int height, int frames, int maxFlows, float depthTolerance,
             const std::vector<float>& frameWeights = {}, SubpixelStrata strata = SubpixelStrata::Quadrants,
             FlowCoverage coverage = FlowCoverage::Estimated);
  /// Adds a sample of gathered frame `frameIndex` (0-based in the window) to every pixel of
  /// its footprint whose row lies in [rowBegin, rowEnd).
  void splat(const KernelFootprint& footprint, float density, uint32_t object, float depth, Vec3 colour,
             int frameIndex, int rowBegin, int rowEnd);
  /// The box kernel's splat (one pixel, weight 1), without building a footprint: the hot path.
  void splatBox(float x, float y, float density, uint32_t object, float depth, Vec3 colour, int frameIndex);
  /// splatBox for each of `count` packed samples of gathered frame `frameIndex` in band `band`
  /// (of kFlowBandRows rows), in order.
  void splatBoxes(const BoxSampleColumns& samples, size_t count, int frameIndex, int band, const BoxSampleLayout& layout);
  /// Normalises each flow and blends them front to back. A flow's coverage is its weight
  /// over the weight a fully covered pixel collects in the frames where that surface was
  /// seen at or next to the pixel (one unit per frame): frames in which it was off screen
  /// or occluded are not held against it. Pixels with no samples take `fallback`'s colour.
  /// Writes the colour, its alpha (the share of the pixel covered by surfaces rather than
  /// background: 0 on background, 1 inside objects, fractional at silhouettes; `fallback`'s
  /// alpha where no sample landed) and the coverage AOV.
  /// If `surfaceClass` is given (a bit mask per object: bit c = class c), `classShare[c]`
  /// receives per pixel the blend weight of the flows of class-c objects: how much of the
  /// pixel shows a mirror (class 1) or glass (class 2). An object may be in both.
  void resolve(const Image& fallback, Image& colour, Image& coverage,
               const std::vector<uint8_t>* surfaceClass = nullptr,
               std::array<std::vector<float>, kSurfaceClasses>* classShare = nullptr) const;
  /// True if samples of more than one object (background included) landed in pixel `pixel`.
  bool holdsSeveralObjects(size_t pixel) const {
    const uint32_t count = liveCount(cells_[pixel]);
    for (uint32_t k = 1; k < count; ++k)
      if (flowAt(pixel, k).object != flowAt(pixel, 0).object) return true;
    return false;
  }
  /// Re-resolves the pixels `edges` cast visibility rays through (after resolve()): each ray
  /// takes the colour of the flows of the object it hit at t0 (those at its depth, else all
  /// of that object's; its quadrant's samples, else the whole pixel's), and the pixel their mean, so each
  /// surface's share of the pixel is t0's exact one. Rays whose surface left no sample here
  /// are left out; a pixel where no ray found a flow keeps resolve()'s value. Alpha and the
  /// class shares follow the rays too.
  void resolveEdges(const EdgeVisibility& edges, Image& colour, const std::vector<uint8_t>* surfaceClass = nullptr,
                    std::array<std::vector<float>, kSurfaceClasses>* classShare = nullptr) const;
  /// Bytes the cells (and the 4x4 mode's sums) occupy.
  size_t bytes() const {
    size_t bytes = cells_.size() * sizeof(FlowCell) + fineSums_.size() * sizeof(float);
    for (const auto& pool : overflow_) bytes += pool.capacity() * sizeof(FlowOverflow);
    return bytes;
  }

 private:
  uint64_t frameBit(int frameIndex) const { return uint64_t(1) << bitOf(frameIndex); }
  /// The bit of Flow::seen that gathered frame `frameIndex` sets; windows longer than 64
  /// frames share bits between consecutive frames.
  int bitOf(int frameIndex) const {
    return static_cast<int>(static_cast<int64_t>(frameIndex) * 64 / std::max(frames_, 64));
  }
  /// Stores the frames' weights (normalised) and each seen-bit's share of them.
  void setFrameWeights(const std::vector<float>& weights);
  /// Adds weight w of a sample in 4x4 stratum `stratum` to the matching flow of cell `cellIndex`.
  /// Inline for the common cases, a cell's first sample of this frame and a sample of its
  /// first flow: every splat passes here (issue 8's hot path).
  void add(size_t cellIndex, int stratum, uint32_t object, float depth, float w, Vec3 colour, uint64_t frameBit) {
    if (!fine_ && addCommon(cells_[cellIndex], epoch_, depthTolerance_, plane_, stratum, object, depth, w, colour,
                            frameBit))
      return;
    addElsewhere(cellIndex, stratum, object, depth, w, colour, frameBit);
  }
  /// add's two common cases in the 2x2 and plane modes (`plane`), for the current stamp
  /// `epoch` and depth tolerance `tolerance`: a cell's first sample of this frame becomes its
  /// first flow, and a sample of its first flow joins it. False for every other case
  /// (addElsewhere's). Static, with the members passed in, so a loop over samples holds them
  /// in registers: the stores into cells could alias them.
  static bool addCommon(FlowCell& cell, uint32_t epoch, float tolerance, bool plane, int stratum, uint32_t object,
                        float depth, float w, Vec3 colour, uint64_t frameBit) {
    if (cell.epoch != epoch) {  // the cell's first sample: its first flow
      cell.epoch = epoch;
      cell.count = 1;
      Flow& fresh = cell.first;
      fresh.object = object;
      fresh.depth = depth;
      fresh.seen = frameBit;
      fresh.sum = {};
      addSample(fresh, plane, stratum, w, colour);
      return true;
    }
    if (cell.count > 0 && sameFlowWithin(cell.first, object, depth, tolerance)) {
      cell.first.seen |= frameBit;
      addSample(cell.first, plane, stratum, w, colour);
      return true;
    }
    return false;
  }
  /// Adds weight w of colour `colour` in 4x4 stratum `stratum` to flow f: to its quadrant's
  /// sums, or to its plane moments (`plane`).
  static void addSample(Flow& f, bool plane, int stratum, float w, Vec3 colour) {
    if (plane) addToPlane(f, stratum, w, colour);
    else addTo(f, quadrantOfStratum(stratum), w, colour);
  }
  /// The plane mode's addSample: four vectors of four added to the moments (PlaneMoments'
  /// layout), where the quadrants add one (13-15% of the filter's time at 720p).
  static void addToPlane(Flow& f, int stratum, float w, Vec3 c) {
    // The 4x4 cell centres' offsets from the pixel's centre, in pixels.
    constexpr float kOffset[4] = {-0.375f, -0.125f, 0.125f, 0.375f};
    const float dx = kOffset[stratum & 3], dy = kOffset[stratum >> 2];
    const float wx = w * dx, wy = w * dy;
    // The compilers' vector extension (GCC and Clang, SIMD on every target): a loop of 16
    // scalar adds did not vectorise.
    using Float4 = float __attribute__((vector_size(16)));
    const Float4 add[4] = {Float4{w, w, w, wx} * Float4{1.f, dx, dy, dx}, Float4{wx, wy, w, w} * Float4{dy, dy, c.x, c.y},
                           Float4{w, wx, wx, wx} * Float4{c.z, c.x, c.y, c.z},
                           Float4{wy, wy, wy, 0.f} * Float4{c.x, c.y, c.z, 0.f}};
    for (int k = 0; k < 4; ++k) {
      Float4 sum;
      std::memcpy(&sum, f.sum[k].data(), sizeof sum);
      sum += add[k];
      std::memcpy(f.sum[k].data(), &sum, sizeof sum);
    }
  }
  /// add for every other case: a cell of an older frame in the 4x4 mode, a sample of a
  /// later flow, a new flow, a full cell.
  void addElsewhere(size_t cellIndex, int stratum, uint32_t object, float depth, float w, Vec3 colour,
                    uint64_t frameBit);
  /// Whether a sample of `object` at `depth` belongs to flow f: the same object at about its depth.
  bool sameFlow(const Flow& f, uint32_t object, float depth) const {
    return sameFlowWithin(f, object, depth, depthTolerance_);
  }
  /// sameFlow for relative depth tolerance `tolerance`.
  static bool sameFlowWithin(const Flow& f, uint32_t object, float depth, float tolerance) {
    return f.object == object && (std::abs(depth - f.depth) <= tolerance * f.depth || depth == f.depth);
  }
  /// Adds weight w of colour `colour` to quadrant q of flow f.
  static void addTo(Flow& f, int q, float w, Vec3 colour) {
    std::array<float, 4>& s = f.sum[q];
    s[0] += w;
    s[1] += w * colour.x;
    s[2] += w * colour.y;
    s[3] += w * colour.z;
  }
  /// The 4x4 mode's sums of flow k of a cell: per stratum weight, r, g, b.
  float* fineSums(size_t cellIndex, uint32_t k) { return &fineSums_[(cellIndex * kMaxFlows + k) * kFineStrata * 4]; }
  const float* fineSums(size_t cellIndex, uint32_t k) const {
    return &fineSums_[(cellIndex * kMaxFlows + k) * kFineStrata * 4];
  }
  /// Weight a fully covered pixel collects from the frames in which the surface of `flow`
  /// (a flow of pixel (x, y)) was seen near (x, y): the sum of those frames' weights.
  float framesSeen(int x, int y, const Flow& flow) const;
  /// The sum of the weights of the frames (bits) in `seen`, in bit order.
  float seenWeight(uint64_t seen) const;
  /// Flows the cell holds in the current frame (0 for a cell last used by an older frame).
  uint32_t liveCount(const FlowCell& cell) const { return cell.epoch == epoch_ ? cell.count : 0; }
  /// Flow k of cell `cellIndex` (k < its count).
  Flow& flowAt(size_t cellIndex, uint32_t k) {
    FlowCell& cell = cells_[cellIndex];
    return k == 0 ? cell.first : overflow_[bandOf(cellIndex)][cell.overflow][k - 1];
  }
  const Flow& flowAt(size_t cellIndex, uint32_t k) const {
    const FlowCell& cell = cells_[cellIndex];
    return k == 0 ? cell.first : overflow_[bandOf(cellIndex)][cell.overflow][k - 1];
  }
  size_t bandOf(size_t cellIndex) const { return cellIndex / width_ / kFlowBandRows; }

  int width_ = 0, height_ = 0, frames_ = 1, maxFlows_ = kMaxFlows;
  float depthTolerance_ = 0.03f;
  uint32_t epoch_ = 0;
  std::vector<FlowCell> cells_;
  std::vector<std::vector<FlowOverflow>> overflow_;  ///< Per band of kFlowBandRows rows.
  FlowCoverage flowCoverage_ = FlowCoverage::Estimated;  ///< How the flows of a stratum share it.
  bool fine_ = false;             ///< 4x4 post-stratification (SubpixelStrata::Fine).
  std::vector<float> fineSums_;   ///< Its per-stratum sums, kFineStrata x 4 floats per flow slot.
  bool plane_ = false;            ///< A colour plane per flow (SubpixelStrata::Plane).
  std::vector<float> frameWeight_;   ///< Per gathered frame, normalised to sum to frames_.
  std::array<float, 64> bitWeight_{};  ///< Per bit of Flow::seen: the weight of the frames sharing it.
  uint64_t everyFrameBits_ = 0;    ///< Flow::seen of a flow every gathered frame reached.
  float everyFrameWeight_ = 0;     ///< seenWeight(everyFrameBits_).
  bool unitBitWeights_ = false;    ///< Every bit of everyFrameBits_ weighs exactly 1 (a box window of <= 64 frames).
};

}  // namespace pixtrace
