#include "pixtrace/filter/flows.h"

#include <algorithm>
#include <cmath>
#include <bit>
#include <cstring>

#include <tbb/parallel_for.h>

#include "pixtrace/filter/trace.h"

namespace pixtrace {

void FlowBuffer::reset(int width, int height, int frames, int maxFlows, float depthTolerance,
                       const std::vector<float>& frameWeights, SubpixelStrata strata, FlowCoverage coverage) {
  width_ = width;
  flowCoverage_ = coverage;
  height_ = height;
  fine_ = strata == SubpixelStrata::Fine;
  plane_ = strata == SubpixelStrata::Plane;
  frames_ = std::max(frames, 1);
  setFrameWeights(frameWeights);
  maxFlows_ = std::clamp(maxFlows, 1, kMaxFlows);
  depthTolerance_ = depthTolerance;
  size_t cells = static_cast<size_t>(width) * height;
  if (cells_.size() != cells || ++epoch_ == 0) {  // new size, or the stamp wrapped: start clean
    cells_.assign(cells, FlowCell{});
    epoch_ = 1;
  }
  overflow_.resize((static_cast<size_t>(height) + kFlowBandRows - 1) / kFlowBandRows);
  for (auto& pool : overflow_) pool.clear();  // keeps the capacity for the next frame
  // Only the 4x4 mode pays for its sums; a flow clears its own when it is created.
  if (fine_ && fineSums_.size() != cells * kMaxFlows * kFineStrata * 4) fineSums_.assign(cells * kMaxFlows * kFineStrata * 4, 0.f);
  if (!fine_) std::vector<float>().swap(fineSums_);
}

void FlowBuffer::addElsewhere(size_t cellIndex, int stratum, uint32_t object, float depth, float w, Vec3 colour,
                              uint64_t frameBit) {
  FlowCell& cell = cells_[cellIndex];
  if (cell.epoch != epoch_) {
    cell.epoch = epoch_;
    cell.count = 0;
  }
  uint32_t k = 0;
  for (; k < cell.count; ++k)
    if (sameFlow(flowAt(cellIndex, k), object, depth)) break;
  if (k == cell.count) {
    if (cell.count < static_cast<uint32_t>(maxFlows_)) {
      if (k == 1) {  // a second surface: the cell takes a block of its band's pool
        std::vector<FlowOverflow>& pool = overflow_[bandOf(cellIndex)];
        cell.overflow = static_cast<uint32_t>(pool.size());
        pool.emplace_back();
      }
      Flow& fresh = flowAt(cellIndex, k);
      fresh.object = object;
      fresh.depth = depth;
      fresh.seen = 0;
      fresh.sum = {};
      if (fine_) std::fill_n(fineSums(cellIndex, k), kFineStrata * 4, 0.f);
      ++cell.count;
    } else {
      // Full: join the flow nearest in depth, so the pixel still gets the colour.
      float best = INFINITY;
      for (uint32_t j = 0; j < cell.count; ++j) {
        float gap = std::abs(depth - flowAt(cellIndex, j).depth);
        if (gap < best || std::isnan(gap)) { best = gap; k = j; }
      }
      if (k == cell.count) k = cell.count - 1;
    }
  }
  Flow& flow = flowAt(cellIndex, k);
  flow.seen |= frameBit;
  addSample(flow, plane_, stratum, w, colour);
  if (fine_) {
    float* sums = fineSums(cellIndex, k) + 4 * stratum;
    sums[0] += w;
    sums[1] += w * colour.x;
    sums[2] += w * colour.y;
    sums[3] += w * colour.z;
  }
}

void FlowBuffer::setFrameWeights(const std::vector<float>& weights) {
  // Normalised to a mean of 1 so the coverage AOV keeps its unit (weight per gathered frame).
  frameWeight_.assign(frames_, 1.f);
  if (weights.size() == static_cast<size_t>(frames_)) {
    double sum = 0;
    for (float w : weights) sum += w;
    if (sum > 0)
      for (int k = 0; k < frames_; ++k) frameWeight_[k] = static_cast<float>(weights[k] * frames_ / sum);
  }
  bitWeight_.fill(0.f);
  everyFrameBits_ = 0;
  for (int k = 0; k < frames_; ++k) {
    bitWeight_[bitOf(k)] += frameWeight_[k];
    everyFrameBits_ |= frameBit(k);
  }
  unitBitWeights_ = true;
  for (int b = 0; b < 64; ++b)
    if (everyFrameBits_ >> b & 1) unitBitWeights_ = unitBitWeights_ && bitWeight_[b] == 1.f;
  everyFrameWeight_ = seenWeight(everyFrameBits_);
}

void FlowBuffer::splatBox(float x, float y, float density, uint32_t object, float depth, Vec3 colour, int frameIndex) {
  int px = static_cast<int>(x), py = static_cast<int>(y);  // >= 0: the tracer dropped off-screen samples
  if (px >= width_ || py >= height_) return;
  add(static_cast<size_t>(py) * width_ + px, stratumOf(x, y, px, py), object, depth, density * frameWeight_[frameIndex],
      colour, frameBit(frameIndex));
}

void FlowBuffer::splatBoxes(const BoxSampleColumns& s, size_t count, int frameIndex, int band,
                            const BoxSampleLayout& layout) {
  const float frameWeight = frameWeight_[frameIndex];
  const uint64_t bit = frameBit(frameIndex);
  const size_t firstCell = static_cast<size_t>(band) * kFlowBandRows * width_;
  // Locals, not members: the stores into cells could alias the members and the columns'
  // pointers, which the loop would otherwise reload for every sample.
  const BoxSampleColumns columns = s;
  const BoxSampleLayout keys = layout;
  const uint32_t epoch = epoch_;
  const float tolerance = depthTolerance_;
  FlowCell* const cells = cells_.data() + firstCell;
  const bool fine = fine_, plane = plane_;
  for (size_t k = 0; k < count; ++k) {
    const uint32_t key = columns.key[k];
    const uint32_t cell = keys.cellOf(key);
    const int stratum = BoxSampleLayout::stratumOfKey(key);
    const uint32_t object = keys.objectOf(key);
    const float depth = columns.depth[k], w = columns.weight[k] * frameWeight;
    const Vec3 colour{columns.r[k], columns.g[k], columns.b[k]};
    if (!fine && addCommon(cells[cell], epoch, tolerance, plane, stratum, object, depth, w, colour, bit))
      continue;
    addElsewhere(firstCell + cell, stratum, object, depth, w, colour, bit);
  }
}

std::optional<BoxSampleLayout> BoxSampleLayout::of(int width, int height, size_t objects) {
  BoxSampleLayout layout;
  layout.width = width;
  layout.height = height;
  const uint64_t cells = static_cast<uint64_t>(std::max(width, 1)) * kFlowBandRows;
  layout.cellBits = std::bit_width(cells - 1);
  const int objectBits = 32 - 4 - layout.cellBits;
  if (objectBits < 1) return std::nullopt;
  layout.background = (uint32_t(1) << objectBits) - 1;
  if (objects >= layout.background) return std::nullopt;  // every id and the background need a code
  return layout;
}

void FlowBuffer::splat(const KernelFootprint& f, float density, uint32_t object, float depth, Vec3 colour,
                       int frameIndex, int rowBegin, int rowEnd) {
  uint64_t bit = frameBit(frameIndex);
  density *= frameWeight_[frameIndex];
  for (int j = 0; j < f.size; ++j) {
    int y = f.y0 + j;
    if (y < rowBegin || y >= rowEnd || y < 0 || y >= height_) continue;
    for (int i = 0; i < f.size; ++i) {
      int x = f.x0 + i;
      if (x < 0 || x >= width_) continue;
      float w = f.wx[i] * f.wy[j] * density;
      if (w <= 0) continue;
      add(static_cast<size_t>(y) * width_ + x, stratumOf(f.x, f.y, x, y), object, depth, w, colour, bit);
    }
  }
}

float FlowBuffer::framesSeen(int x, int y, const Flow& flow) const {
  // A flow every frame reached needs no neighbour to say so (the common case inside a surface).
  if (flow.seen == everyFrameBits_) return everyFrameWeight_;
  // The surface counts as observable near this pixel in a frame if that frame put one of
  // its samples here or in a neighbouring pixel, in a flow of the same object at about the
  // same depth.
  const uint32_t object = flow.object;
  const float depth = flow.depth;
  // The flow matches itself, so its own frames count; once every frame is seen the rest of
  // the neighbourhood can add none (a third of the flows at 720p reach this loop).
  uint64_t seen = flow.seen;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= width_ || yy >= height_) continue;
      const size_t c = static_cast<size_t>(yy) * width_ + xx;
      for (uint32_t k = 0, count = liveCount(cells_[c]); k < count; ++k)
        if (const Flow& f = flowAt(c, k);
            f.object == object && (f.depth == depth || std::abs(f.depth - depth) <= 3 * depthTolerance_ * depth))
          seen |= f.seen;
      if (seen == everyFrameBits_) return everyFrameWeight_;
    }
  // Each frame counts with its temporal weight, so a weighted window keeps the coverage
  // (flow weight over this) unbiased: a surface seen in every frame covers exactly 1.
  return seenWeight(seen);
}

float FlowBuffer::seenWeight(uint64_t seen) const {
  // A sum of n ones is n exactly, in any order: the box window's weights need no loop.
  if (unitBitWeights_) return static_cast<float>(std::popcount(seen & everyFrameBits_));
  float weight = 0;
  for (; seen; seen &= seen - 1) weight += bitWeight_[std::countr_zero(seen)];
  return weight;
}

namespace {

/// What one post-stratification cell shows once its flows are blended, normalised by the
/// part of the cell they cover (an uncovered rest is a sampling deficit, not a hole).
struct StratumShade {
  Vec3 colour{0, 0, 0};
  float front = 0;    ///< Coverage of the front flow.
  float surface = 0;  ///< Share that is a surface, not background (the alpha).
  std::array<float, kSurfaceClasses> share{};
  int filled = 0;     ///< Cells averaged into this (0: nothing landed).

  /// Adds a filled cell's shade to a running mean.
  void include(const StratumShade& cell) {
    if (!cell.filled) return;
    colour += cell.colour;
    front += cell.front;
    surface += cell.surface;
    for (int c = 0; c < kSurfaceClasses; ++c) share[c] += cell.share[c];
    ++filled;
  }
  /// The mean of the included cells, as one filled cell.
  StratumShade mean() const {
    StratumShade m;
    if (!filled) return m;
    float inv = 1.f / static_cast<float>(filled);
    m.colour = colour * inv;
    m.front = front * inv;
    m.surface = surface * inv;
    for (int c = 0; c < kSurfaceClasses; ++c) m.share[c] = share[c] * inv;
    m.filled = 1;
    return m;
  }
};

/// A flow's colour over its pixel in the plane mode: c(dx, dy) = a + bx dx + by dy per
/// channel, (dx, dy) from the pixel's centre.
struct ColourPlane {
  Vec3 a{0, 0, 0}, bx{0, 0, 0}, by{0, 0, 0};
  Vec3 at(float dx, float dy) const { return a + bx * dx + by * dy; }
};

/// The weighted least-squares plane through a flow's PlaneMoments, its slopes shrunk by
/// kPlaneRidge: the normal equations of (a, bx, by), solved by cofactors in double. With the
/// ridge the system is positive definite for any positive weight; a system that rounds to
/// singular gets the flow's mean, a flat plane (and a flow without weight, which the blend
/// skips, a black one).
ColourPlane fitPlane(const Flow& flow) {
  using namespace PlaneMoments;
  const float* m = of(flow);
  ColourPlane plane;
  const double w = m[kWeight];
  if (!(w > 0)) return plane;
  const double ridge = kPlaneRidge * w;
  const double a00 = w, a01 = m[kX], a02 = m[kY], a11 = m[kXX] + ridge, a12 = m[kXY], a22 = m[kYY] + ridge;
  const double c00 = a11 * a22 - a12 * a12, c01 = a02 * a12 - a01 * a22, c02 = a01 * a12 - a02 * a11;
  const double c11 = a00 * a22 - a02 * a02, c12 = a01 * a02 - a00 * a12, c22 = a00 * a11 - a01 * a01;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;
  float* a = &plane.a.x;
  float* bx = &plane.bx.x;
  float* by = &plane.by.x;
  for (int k = 0; k < 3; ++k) {
    const double r0 = m[kColour + k], r1 = m[kXColour + k], r2 = m[kYColour + k];
    if (!(det > 1e-12 * w * w * w)) {
      a[k] = static_cast<float>(r0 / w);
      continue;
    }
    a[k] = static_cast<float>((c00 * r0 + c01 * r1 + c02 * r2) / det);
    bx[k] = static_cast<float>((c01 * r0 + c11 * r1 + c12 * r2) / det);
    by[k] = static_cast<float>((c02 * r0 + c12 * r1 + c22 * r2) / det);
  }
  return plane;
}

/// A plane's value at (dx, dy), no channel below 0 (a steep fit through samples on one side
/// may reach below black at the centre; radiance cannot).
Vec3 planeColourAt(const ColourPlane& plane, float dx, float dy) {
  const Vec3 c = plane.at(dx, dy);
  return {std::max(c.x, 0.f), std::max(c.y, 0.f), std::max(c.z, 0.f)};
}

/// The total weight of flow f (a sum over its quadrants, or its plane's weight).
float flowWeight(const Flow& f, bool plane) {
  if (plane) return PlaneMoments::of(f)[PlaneMoments::kWeight];
  float total = 0;
  for (int q = 0; q < kQuadrants; ++q) total += f.sum[q][0];
  return total;
}

/// The flows of one cell in depth order, each with the weight a fully covered cell collects.
/// Only the first `count` entries of the arrays are set (resolve sets them): the arrays are
/// not cleared for every pixel.
struct CellFlows {
  std::array<const Flow*, kMaxFlows> flow;
  uint32_t count;
  uint32_t order[kMaxFlows];
  float expected[kMaxFlows];  ///< Per flow: the weight a fully covered pixel collects.
  const std::vector<uint8_t>* surfaceClass;
  FlowCoverage coverage;      ///< How the flows share the cell.
};

/// Front-to-back blend of one cell's flows. `sums(k)` gives flow k's weight, r, g, b in the
/// cell; `cellsPerPixel` scales the expected weight down to the cell's area.
template <class Sums>
StratumShade blendStratum(const CellFlows& flows, float cellsPerPixel, Sums sums) {
  StratumShade out;
  Vec3 colour{0, 0, 0};
  float covered = 0;
  bool first = true;
  std::array<std::array<float, 4>, kMaxFlows> cell;
  uint32_t back = flows.count;  // the rearmost flow with samples here
  for (uint32_t n = 0; n < flows.count; ++n)
    if ((cell[n] = sums(flows.order[n]))[0] > 0) back = n;
  for (uint32_t n = 0; n < flows.count; ++n) {
    uint32_t k = flows.order[n];
    const std::array<float, 4>& s = cell[n];
    if (s[0] <= 0) continue;
    float alpha = std::min(1.f, s[0] * cellsPerPixel / flows.expected[k]);
    if (n == back && flows.coverage == FlowCoverage::BackFills) alpha = 1.f;
    if (flows.coverage == FlowCoverage::Nearest) alpha = 1.f;  // the first flow with samples takes it all
    float share = (1 - covered) * alpha;
    colour += Vec3{s[1], s[2], s[3]} * (share / s[0]);
    uint32_t object = flows.flow[k]->object;
    if (flows.surfaceClass && object < flows.surfaceClass->size())
      for (int c = 0; c < kSurfaceClasses; ++c)
        if ((*flows.surfaceClass)[object] & (1u << c)) out.share[c] += share;
    if (first) out.front = alpha, first = false;
    if (object != kBackgroundObject) out.surface += share;
    covered += share;
  }
  if (covered <= 0) return out;
  out.colour = colour / covered;
  out.surface /= covered;
  // Without classes the shares are 0 and stay 0: their divisions are skipped (resolve's cost).
  if (flows.surfaceClass)
    for (int c = 0; c < kSurfaceClasses; ++c) out.share[c] /= covered;
  out.filled = 1;
  return out;
}

}  // namespace

void FlowBuffer::resolve(const Image& fallback, Image& colour, Image& coverage,
                         const std::vector<uint8_t>* surfaceClass,
                         std::array<std::vector<float>, kSurfaceClasses>* classShare) const {
  colour.resize(width_, height_);  // every pixel is written below
  coverage.resize(width_, height_);
  if (classShare)
    for (auto& plane : *classShare) plane.assign(cells_.size(), 0.f);
  tbb::parallel_for(0, height_, [&](int y) {
    for (int x = 0; x < width_; ++x) {
      const size_t i = static_cast<size_t>(y) * width_ + x;
      const FlowCell& cell = cells_[i];
      CellFlows flows;
      flows.count = liveCount(cell);
      flows.surfaceClass = surfaceClass;
      flows.coverage = flowCoverage_;
      float total = 0;
      for (uint32_t k = 0; k < flows.count; ++k) {
        flows.flow[k] = &flowAt(i, k);
        flows.order[k] = k;
        float seen = framesSeen(x, y, *flows.flow[k]);
        flows.expected[k] = seen > 0 ? seen : 1.f;  // one unit per frame seen, at that frame's weight
        total += flowWeight(*flows.flow[k], plane_);
      }
      // Insertion sort by depth: at most kMaxFlows entries.
      for (uint32_t n = 1; n < flows.count && n < kMaxFlows; ++n)
        for (uint32_t m = n; m > 0 && flows.flow[flows.order[m]]->depth < flows.flow[flows.order[m - 1]]->depth; --m)
          std::swap(flows.order[m], flows.order[m - 1]);
      StratumShade pixel;
      if (plane_) {
        // One cell: each flow's weight, with its plane's colour at the pixel's centre.
        std::array<Vec3, kMaxFlows> centre;
        for (uint32_t k = 0; k < flows.count; ++k) centre[k] = planeColourAt(fitPlane(*flows.flow[k]), 0, 0);
        pixel.include(blendStratum(flows, 1, [&](uint32_t k) {
          const float w = PlaneMoments::of(*flows.flow[k])[PlaneMoments::kWeight];
          return std::array<float, 4>{w, w * centre[k].x, w * centre[k].y, w * centre[k].z};
        }));
      }
      for (int q = 0; q < kQuadrants && !plane_; ++q) {
        if (!fine_) {
          pixel.include(blendStratum(flows, kQuadrants, [&](uint32_t k) {
            const Flow& f = *flows.flow[k];
            return f.sum[q];
          }));
          continue;
        }
        StratumShade quadrant;
        for (int s = 0; s < kFineStrata; ++s) {
          if (quadrantOfStratum(s) != q) continue;
          quadrant.include(blendStratum(flows, kFineStrata, [&](uint32_t k) {
            const float* sums = fineSums(i, k) + 4 * s;
            return std::array<float, 4>{sums[0], sums[1], sums[2], sums[3]};
          }));
        }
        pixel.include(quadrant.mean());
      }
      StratumShade mean = pixel.mean();
      if (mean.filled)
        colour.set(x, y, mean.colour, mean.surface);
      else
        colour.set(x, y, fallback.rgb(x, y), fallback.rgba[4 * i + 3]);
      if (classShare && mean.filled)
        for (int c = 0; c < kSurfaceClasses; ++c) (*classShare)[c][i] = mean.share[c];
      coverage.set(x, y, {total / frames_, static_cast<float>(flows.count), mean.front}, 1.f);
    }
  });
}

namespace {

/// Sums (weight, r, g, b) per quadrant of the flows an edge ray hitting `probe` at t0 sees:
/// the probe object's flows within `tolerance` (relative) of its depth, else all of that
/// object's flows (a surface split into flows by its depth range across the pixel).
struct ProbeSums {
  std::array<float, kQuadrants> weight{}, r{}, g{}, b{};
  bool found = false;

  template <class FlowAt>
  void gather(uint32_t count, FlowAt flowAt, const EdgeProbe& probe, float tolerance, const ColourPlane* planes) {
    for (int pass = 0; pass < 2 && !found; ++pass)
      for (uint32_t k = 0; k < count; ++k) {
        const Flow& f = flowAt(k);
        if (f.object != probe.object) continue;
        bool near = probe.object == kBackgroundObject || std::abs(f.depth - probe.depth) <= tolerance * probe.depth;
        if (pass == 0 && !near) continue;
        if (planes) addPlane(f, planes[k]);
        else
          for (int q = 0; q < kQuadrants; ++q) {
            weight[q] += f.sum[q][0]; r[q] += f.sum[q][1]; g[q] += f.sum[q][2]; b[q] += f.sum[q][3];
          }
        found = true;
      }
  }
  /// A plane-mode flow with its fitted plane: a quarter of its weight in each quadrant, at the
  /// plane's colour there.
  void addPlane(const Flow& f, const ColourPlane& fitted) {
    const float w = 0.25f * PlaneMoments::of(f)[PlaneMoments::kWeight];
    for (int q = 0; q < kQuadrants; ++q) {
      const Vec3 c = planeColourAt(fitted, (q & 1) ? 0.25f : -0.25f, (q & 2) ? 0.25f : -0.25f);
      weight[q] += w; r[q] += w * c.x; g[q] += w * c.y; b[q] += w * c.z;
    }
  }
  /// The mean colour in quadrant q, or over the pixel if no sample fell in q.
  Vec3 colour(int q) const {
    if (weight[q] > 0) return Vec3{r[q], g[q], b[q]} * (1.f / weight[q]);
    float w = 0;
    Vec3 sum{0, 0, 0};
    for (int k = 0; k < kQuadrants; ++k) {
      w += weight[k];
      sum += Vec3{r[k], g[k], b[k]};
    }
    return w > 0 ? sum * (1.f / w) : sum;
  }
};

}  // namespace

void FlowBuffer::resolveEdges(const EdgeVisibility& edges, Image& colour, const std::vector<uint8_t>* surfaceClass,
                              std::array<std::vector<float>, kSurfaceClasses>* classShare) const {
  const std::vector<uint32_t>& pixels = edges.pixels();
  const int rays = edges.raysPerPixel();
  tbb::parallel_for(size_t(0), pixels.size(), [&](size_t n) {
    const size_t i = pixels[n];
    const uint32_t count = liveCount(cells_[i]);
    const EdgeProbe* probes = edges.probes(n);
    Vec3 sum{0, 0, 0};
    float surface = 0;
    std::array<float, kSurfaceClasses> share{};
    int matched = 0;
    std::array<ColourPlane, kMaxFlows> planes;  // fitted once per pixel, not once per ray
    if (plane_)
      for (uint32_t k = 0; k < count; ++k) planes[k] = fitPlane(flowAt(i, k));
    for (int r = 0; r < rays; ++r) {
      ProbeSums sums;
      sums.gather(count, [&](uint32_t j) -> const Flow& { return flowAt(i, j); }, probes[r], 3 * depthTolerance_,
                  plane_ ? planes.data() : nullptr);
      if (!sums.found) continue;
      const uint32_t object = probes[r].object;
      sum += sums.colour(probes[r].quadrant);
      if (object != kBackgroundObject) surface += 1;
      if (surfaceClass && object < surfaceClass->size())
        for (int c = 0; c < kSurfaceClasses; ++c)
          if ((*surfaceClass)[object] & (1u << c)) share[c] += 1;
      ++matched;
    }
    if (matched == 0) return;
    const float inv = 1.f / static_cast<float>(matched);
    colour.set(static_cast<int>(i % width_), static_cast<int>(i / width_), sum * inv, surface * inv);
    if (classShare)
      for (int c = 0; c < kSurfaceClasses; ++c) (*classShare)[c][i] = share[c] * inv;
  });
}

}  // namespace pixtrace
