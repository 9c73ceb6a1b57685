#include "pixtrace/filter/flows.h"

#include <algorithm>
#include <cmath>
#include <bit>
#include <cstring>

#include <tbb/parallel_for.h>

namespace pixtrace {

namespace {
constexpr float kGaussianSigma = 0.5f;   // pixels
constexpr float kGaussianRadius = 1.5f;  // 3 sigma

float gaussian1D(float d) {
  return std::exp(-d * d / (2 * kGaussianSigma * kGaussianSigma)) / (std::sqrt(2 * kPi) * kGaussianSigma);
}
}  // namespace

KernelFootprint kernelFootprint(FilterKernel kernel, float x, float y) {
  KernelFootprint f;
  f.x = x;
  f.y = y;
  switch (kernel) {
    case FilterKernel::Box:
      f.x0 = static_cast<int>(std::floor(x));
      f.y0 = static_cast<int>(std::floor(y));
      f.size = 1;
      f.wx[0] = f.wy[0] = 1.f;
      break;
    case FilterKernel::Tent: {
      // Pixel centres within one pixel of the sample; weights 1 - |d| sum to 1 per axis.
      f.x0 = static_cast<int>(std::floor(x - 0.5f));
      f.y0 = static_cast<int>(std::floor(y - 0.5f));
      f.size = 2;
      float fx = x - 0.5f - f.x0, fy = y - 0.5f - f.y0;
      f.wx[0] = 1 - fx; f.wx[1] = fx;
      f.wy[0] = 1 - fy; f.wy[1] = fy;
      break;
    }
    case FilterKernel::Gaussian: {
      f.x0 = static_cast<int>(std::ceil(x - 0.5f - kGaussianRadius));
      f.y0 = static_cast<int>(std::ceil(y - 0.5f - kGaussianRadius));
      f.size = 4;
      // Sampled at unit spacing a sigma = 0.5 Gaussian sums to 1 +- 1.4%, depending on
      // the sub-pixel position; normalising each axis keeps every sample's mass exactly 1,
      // which the coverage estimate relies on.
      float sx = 0, sy = 0;
      for (int k = 0; k < 4; ++k) {
        sx += f.wx[k] = gaussian1D(f.x0 + k + 0.5f - x);
        sy += f.wy[k] = gaussian1D(f.y0 + k + 0.5f - y);
      }
      for (int k = 0; k < 4; ++k) {
        f.wx[k] /= sx;
        f.wy[k] /= sy;
      }
      break;
    }
  }
  return f;
}

void FlowBuffer::reset(int width, int height, int frames, int maxFlows, float depthTolerance) {
  width_ = width;
  height_ = height;
  frames_ = std::max(frames, 1);
  maxFlows_ = std::clamp(maxFlows, 1, kMaxFlows);
  depthTolerance_ = depthTolerance;
  size_t cells = static_cast<size_t>(width) * height;
  if (cells_.size() != cells || ++epoch_ == 0) {  // new size, or the stamp wrapped: start clean
    cells_.assign(cells, FlowCell{});
    epoch_ = 1;
  }
}

void FlowBuffer::add(FlowCell& cell, int quadrant, uint32_t object, float depth, float w, Vec3 colour,
                     uint64_t frameBit) const {
  if (cell.epoch != epoch_) {
    cell.epoch = epoch_;
    cell.count = 0;
  }
  uint32_t k = 0;
  for (; k < cell.count; ++k) {
    const Flow& f = cell.flows[k];
    if (f.object == object && (std::abs(depth - f.depth) <= depthTolerance_ * f.depth || depth == f.depth)) break;
  }
  if (k == cell.count) {
    if (cell.count < static_cast<uint32_t>(maxFlows_)) {
      Flow& fresh = cell.flows[k];
      fresh.object = object;
      fresh.depth = depth;
      fresh.seen = 0;
      for (int q = 0; q < kQuadrants; ++q) fresh.weight[q] = fresh.r[q] = fresh.g[q] = fresh.b[q] = 0;
      ++cell.count;
    } else {
      // Full: join the flow nearest in depth, so the pixel still gets the colour.
      float best = INFINITY;
      for (uint32_t j = 0; j < cell.count; ++j) {
        float gap = std::abs(depth - cell.flows[j].depth);
        if (gap < best || std::isnan(gap)) { best = gap; k = j; }
      }
      if (k == cell.count) k = cell.count - 1;
    }
  }
  Flow& flow = cell.flows[k];
  flow.seen |= frameBit;
  flow.weight[quadrant] += w;
  flow.r[quadrant] += w * colour.x;
  flow.g[quadrant] += w * colour.y;
  flow.b[quadrant] += w * colour.z;
}

namespace {
// Quadrant of pixel (px, py) that the sample at raster (x, y) falls in, or faces (for
// kernels wider than a pixel): the sign of its offset from the pixel centre on each axis.
int quadrantOf(float x, float y, int px, int py) {
  return (x >= px + 0.5f ? 1 : 0) + (y >= py + 0.5f ? 2 : 0);
}
}  // namespace

uint64_t FlowBuffer::frameBit(int frameIndex) const {
  // Windows longer than 64 frames share bits between consecutive frames.
  return uint64_t(1) << (static_cast<int64_t>(frameIndex) * 64 / std::max(frames_, 64));
}

void FlowBuffer::splatBox(float x, float y, float density, uint32_t object, float depth, Vec3 colour, int frameIndex) {
  int px = static_cast<int>(x), py = static_cast<int>(y);  // x, y >= 0: the tracer dropped off-screen samples
  if (px >= width_ || py >= height_) return;
  add(cells_[static_cast<size_t>(py) * width_ + px], quadrantOf(x, y, px, py), object, depth, density, colour,
      frameBit(frameIndex));
}

void FlowBuffer::splat(const KernelFootprint& f, float density, uint32_t object, float depth, Vec3 colour,
                       int frameIndex, int rowBegin, int rowEnd) {
  uint64_t bit = frameBit(frameIndex);
  for (int j = 0; j < f.size; ++j) {
    int y = f.y0 + j;
    if (y < rowBegin || y >= rowEnd || y < 0 || y >= height_) continue;
    for (int i = 0; i < f.size; ++i) {
      int x = f.x0 + i;
      if (x < 0 || x >= width_) continue;
      float w = f.wx[i] * f.wy[j] * density;
      if (w <= 0) continue;
      add(cells_[static_cast<size_t>(y) * width_ + x], quadrantOf(f.x, f.y, x, y), object, depth, w, colour, bit);
    }
  }
}

float FlowBuffer::framesSeen(int x, int y, uint32_t object, float depth) const {
  // The surface counts as observable near this pixel in a frame if that frame put one of
  // its samples here or in a neighbouring pixel, in a flow of the same object at about the
  // same depth.
  uint64_t seen = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      int xx = x + dx, yy = y + dy;
      if (xx < 0 || yy < 0 || xx >= width_ || yy >= height_) continue;
      const FlowCell& c = cells_[static_cast<size_t>(yy) * width_ + xx];
      for (uint32_t k = 0, count = liveCount(c); k < count; ++k)
        if (const Flow& f = c.flows[k];
            f.object == object && (f.depth == depth || std::abs(f.depth - depth) <= 3 * depthTolerance_ * depth))
          seen |= f.seen;
    }
  return static_cast<float>(std::popcount(seen)) * std::max(frames_, 64) / 64.f;
}

namespace {

/// Front-to-back blend of one quadrant's flows (already in depth order).
struct QuadrantBlend {
  Vec3 colour{0, 0, 0};
  float covered = 0, front = 0;
  std::array<float, kSurfaceClasses> share{};
};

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
      const FlowCell& cell = cells_[static_cast<size_t>(y) * width_ + x];
      const uint32_t count = liveCount(cell);
      uint32_t order[kMaxFlows];
      float expected[kMaxFlows];
      float total = 0;
      for (uint32_t k = 0; k < count; ++k) {
        order[k] = k;
        // A full quadrant collects a quarter of a frame's unit weight in every frame the surface was seen.
        expected[k] = std::max(framesSeen(x, y, cell.flows[k].object, cell.flows[k].depth), 1.f) / kQuadrants;
        for (int q = 0; q < kQuadrants; ++q) total += cell.flows[k].weight[q];
      }
      // Insertion sort by depth: at most kMaxFlows entries.
      for (uint32_t n = 1; n < count && n < kMaxFlows; ++n)
        for (uint32_t m = n; m > 0 && cell.flows[order[m]].depth < cell.flows[order[m - 1]].depth; --m) std::swap(order[m], order[m - 1]);
      Vec3 sum{0, 0, 0};
      std::array<float, kSurfaceClasses> classes{};
      float front = 0;
      int filled = 0;
      for (int q = 0; q < kQuadrants; ++q) {
        QuadrantBlend blend;
        bool first = true;
        for (uint32_t n = 0; n < count; ++n) {
          uint32_t k = order[n];
          float w = cell.flows[k].weight[q];
          if (w <= 0) continue;
          float alpha = std::min(1.f, w / expected[k]);
          float share = (1 - blend.covered) * alpha;
          blend.colour += Vec3{cell.flows[k].r[q], cell.flows[k].g[q], cell.flows[k].b[q]} * (share / w);
          if (surfaceClass && cell.flows[k].object < surfaceClass->size())
            for (int c = 0; c < kSurfaceClasses; ++c)
              if ((*surfaceClass)[cell.flows[k].object] & (1u << c)) blend.share[c] += share;
          if (first) blend.front = alpha, first = false;
          blend.covered += share;
        }
        if (blend.covered <= 0) continue;
        // Renormalise what the flows left uncovered (a sampling deficit, not a hole).
        sum += blend.colour / blend.covered;
        for (int c = 0; c < kSurfaceClasses; ++c) classes[c] += blend.share[c] / blend.covered;
        front += blend.front;
        ++filled;
      }
      size_t i = static_cast<size_t>(y) * width_ + x;
      colour.set(x, y, filled ? sum / static_cast<float>(filled) : fallback.rgb(x, y), 1.f);
      if (classShare && filled)
        for (int c = 0; c < kSurfaceClasses; ++c) (*classShare)[c][i] = classes[c] / filled;
      coverage.set(x, y, {total / frames_, static_cast<float>(count), filled ? front / filled : 0.f}, 1.f);
    }
  });
}

}  // namespace pixtrace
